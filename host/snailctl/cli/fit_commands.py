"""snailctl fit: robot and servo parameters from an experiment's measured trials (needs the fit extra: scipy)."""
import sys

import click

from snailctl.cli import json_out, parse
from snailctl.cli.experiment_commands import notebook_option, open_book
from snailctl.cli.options import json_option, option
from snailctl.errors import exit_code_stopped_by

# snailctl.experiment.fit_params.DEFAULT_PARAMS (a test holds them equal): importing it would load numpy.
DEFAULT_PARAMS = "mu_forward,mu_backward"


@click.command("fit")
@click.argument("experiment_id", metavar="EXPERIMENT")
@option("--params", "params_text", default=DEFAULT_PARAMS, show_default=True, metavar="LIST",
        help="What to fit, comma-separated: robot keys for every foot (mu_forward, mu_backward, mu_static_forward, "
             "mu_static_backward, mass_kg, load_n) or one foot's (foot2.mass_kg), servo keys (max_mm_s, jitter_us, "
             "backlash_mm).")
@notebook_option
@option("--robot", "robot_path", metavar="FILE", default=None,
        help="The robot file to start from (and to keep what is not fitted); default: the paper's robot.")
@option("--model", "model_name", type=click.Choice(["dynamic"]), default="dynamic", show_default=True,
        help="The model fitted: the dynamic one (the quasi-static model's displacements are a step function of the "
             "coefficients: nothing to fit).")
@option("--bootstrap", "bootstrap", type=int, default=0, show_default=True, metavar="N",
        help="Uncertainties from N refits to resampled residuals (N times the fit's time), for a model too "
             "non-linear for its Jacobian (the report says when); 0: the Jacobian at the optimum.")
@option("--seed", "seed", type=int, default=0, show_default=True,
        help="The seed of the dynamic model's jitter (the model: its mean over 16 realisations).")
@option("--output", "-o", "output_path", metavar="FILE", default=None,
        help="Write the fitted robot file here (else it is printed).")
@option("--calibration-out", "calibration_out", metavar="FILE", default=None,
        help="Write the experiment's calibration with the fitted servo keys here.")
@json_option
def fit(experiment_id, params_text, notebook_path, robot_path, model_name, seed, bootstrap, output_path,
        calibration_out, as_json):
    """Fit robot and servo parameters to the measured trials of an experiment, by least squares.

    Uses each trial's tracked trajectory where there is one, else its measured displacement; a trial
    without either is left out. Prints each parameter with its standard uncertainty, its 95 % interval
    and the residual before and after, and writes the fitted robot file (-o: robot keys in its [[foot]]
    tables, servo keys in its [servos] table) and calibration (--calibration-out). On a terminal, stderr
    shows each evaluation; Ctrl-C keeps and writes the best values found so far.

    \b
    Example:
      snailctl fit 3 --params mu_forward,mu_backward --robot my-robot.toml -o fitted.toml
      snailctl fit 3 --params backlash_mm,jitter_us --calibration-out fitted-calibration.toml
    """
    from snailctl.experiment import fit as fitting
    from snailctl.experiment import fit_params
    fit_params.check_outputs(output_path=output_path, calibration_out=calibration_out)
    with open_book(notebook_path) as book:
        row = book.experiment(experiment_id)
        params = fit_params.from_names(parse.names(params_text))
        start = fit_params.start(robot_path, book.decoded(row, "calibration_json"), seed)
        from snailctl.cli.progress import FitProgress
        with FitProgress() as progress:
            result = fitting.fit(book, experiment_id, params, start, model_name, progress, bootstrap)
    stopped = f" (stopped by {result.stopped_by}: the best so far)" if result.stopped_by else ""
    comment = (f"Fitted by `snailctl fit {result.experiment_id} --params {','.join(p.name for p in params)}` to "
               f"{result.measurements} measurements,\nstarting from {start.source}; "
               f"residual RMS {result.rms_before_mm:.4g} -> {result.rms_after_mm:.4g} mm{stopped}.")
    robot_text = fit_params.robot_toml(result.tables, comment, result.servos)
    if output_path is not None:
        fit_params.write(output_path, robot_text, "robot file", "output_path")
    if calibration_out is not None:
        fit_params.write(calibration_out, fit_params.calibration_toml(start.calibration, result.servo_values, comment),
                         "calibration file", "calibration_out")
    if as_json:
        click.echo(json_out.dumps(_json(result, output_path, calibration_out)))
    else:
        click.echo(_text(result, robot_text, output_path, calibration_out))
    if result.stopped_by:
        kept = [p for p in (output_path, calibration_out) if p]
        click.echo(f"stopped by {result.stopped_by} after {result.evaluations} evaluations: the best values so far "
                   f"kept{' and written to ' + ' and '.join(kept) if kept else ''}, without uncertainties.", err=True)
        sys.exit(exit_code_stopped_by(result.stopped_by))


def _json(result, output_path, calibration_out):
    return {"experiment_id": result.experiment_id, "model": "dynamic", "measurements": result.measurements,
            "trials_used": result.trials_used, "trials_left_out": result.trials_left_out,
            "parameters": [f.as_dict() for f in result.fitted], "rms_before_mm": result.rms_before_mm,
            "rms_after_mm": result.rms_after_mm, "evaluations": result.evaluations, "converged": result.converged,
            "stopped_by": result.stopped_by, "bootstrap_refits": result.bootstrap_refits,
            "robot": {"feet": result.tables, "servos": result.servos}, "robot_file": output_path,
            "calibration_keys": {f.param.key: f.value for f in result.servo_fitted},
            "calibration_file": calibration_out}


def _text(result, robot_text, output_path, calibration_out):
    used, out = len(result.trials_used), len(result.trials_left_out)
    refits = f", {result.bootstrap_refits} bootstrap refits" if result.bootstrap_refits else ""
    lines = [f"experiment {result.experiment_id}: {used} measured trial{'' if used == 1 else 's'} "
             f"({result.measurements} measurements), {out} left out without a measurement; the dynamic model, "
             f"{result.evaluations} evaluations{refits}",
             f"{'parameter':<22} {'start':>12} {'fitted':>12} {'uncertainty':>14}  95 % interval"]
    for f in result.fitted:
        if f.uncertainty is None:
            sigma, interval = ("not computed", "") if result.stopped_by else ("not determined", "")
        else:
            sigma = f"+- {f.uncertainty:.3g}"
            interval = f"{f.interval[0]:.6g} .. {f.interval[1]:.6g}" + (" (bootstrap)" if f.method == "bootstrap"
                                                                        else "")
        lines.append(f"{f.param.name:<22} {f.start:>12.6g} {f.value:>12.6g} {sigma:>14}  {interval}".rstrip())
    if any(f.nonlinear and f.method == "linearised" for f in result.fitted):
        lines.append("the model is far from linear over the uncertainty (the local and the central Jacobian "
                     "disagree): --bootstrap 100 gives intervals that do not rely on it")
    lines.append(f"residual RMS: {result.rms_before_mm:.4g} mm before, {result.rms_after_mm:.4g} mm after"
                 + ("" if result.converged else f" (stopped after {result.evaluations} evaluations, not converged)"))
    servo = result.servo_fitted
    if servo and calibration_out is None:
        keys = ", ".join(f"{f.param.key} = {f.value:.6g}" for f in servo)
        lines.append(f"in the robot file's [servos]: {keys} (or in the calibration: --calibration-out FILE)")
    elif servo:
        lines.append(f"calibration written to {calibration_out}")
    if output_path is None:
        lines += ["", robot_text.rstrip()]
    else:
        lines.append(f"robot file written to {output_path}")
    return "\n".join(lines)
