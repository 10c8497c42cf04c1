"""snailctl commands that need no board: predict, sweep, calibration."""
import functools

import click

from snailctl.cli import json_out, parse, render
from snailctl.cli.options import (calibration_option, gait_options, gait_options_optional_phase, json_option,
                                  json_text, make_gait, option, speed_limit_option)
from snailctl.errors import UsageError

# snailctl.model.predictions.MODELS and snailctl.model.predictions.DEFAULT_PERIODS_S (a test holds them equal):
# importing them here would load numpy for every --help.
MODELS = ("quasi-static", "dynamic")
DEFAULT_PERIODS = "0.5,1,2,5,10"


def model_options(fn):
    """--friction-n, --robot, --model, --calibration, the speed-limit override and the dynamic model's servo
    options; the command gets `phys` (snailctl.model.predictions.Physics, checked), `calibration_path` and
    `ignore_speed_limit`."""
    options = [
        option("--friction-n", "friction_n", type=float, default=None, metavar="N",
               help="The paper's robot: kinetic friction on each moving foot, in N (scales Pa)  [default: 1]."),
        option("--robot", "robot_path", metavar="FILE", default=None,
               help="Robot TOML file ([[foot]] tables: mass, load, friction each way); default: the paper's."),
        option("--model", "model_name", type=click.Choice(MODELS), default="quasi-static", show_default=True,
               help="quasi-static (no inertia, exact) or dynamic (mass, stick-slip, servos)."),
        calibration_option,
        speed_limit_option,
        option("--servo-speed", "speed_mm_s", type=float, default=None, metavar="MM/S",
               help="Dynamic: each servo's speed in mm/s of length  [default: the calibration's max_mm_s]."),
        option("--jitter-us", "jitter_us", type=float, default=None, metavar="US",
               help="Dynamic: a fresh random offset within +-US on each servo's pulse every 20 ms frame  "
                    "[default: the calibration's jitter_us]."),
        option("--backlash-mm", "backlash_mm", type=float, default=None, metavar="MM",
               help="Dynamic: the play of each servo's gears and rack, in mm  [default: the calibration's]."),
        option("--seed", "seed", type=int, default=None, help="Dynamic: the jitter's random seed  [default: 0]."),
    ]

    @functools.wraps(fn)
    def wrapper(friction_n, robot_path, model_name, calibration_path, ignore_speed_limit, speed_mm_s, jitter_us,
                backlash_mm, seed, **kwargs):
        from snailctl.model import predictions
        phys = predictions.physics(robot_path, friction_n, model_name, calibration_path, speed_mm_s, jitter_us,
                                   backlash_mm, seed)
        return fn(phys=phys, calibration_path=calibration_path, ignore_speed_limit=ignore_speed_limit, **kwargs)

    for opt in reversed(options):
        wrapper = opt(wrapper)
    return wrapper


def _check_speed(gaits, calibration_path, ignore_speed_limit, phys):
    """Refuse a gait the servos cannot follow (as run and save do), unless told to ignore the limit or the
    dynamic model, which moves the servos at their own speed (--servo-speed), is to show what happens."""
    from snailctl.table import calibration, limits
    if not ignore_speed_limit and phys.servos is None:
        cal = calibration.load(calibration_path)
        for gait in gaits:
            limits.check_speed(gait, cal)


def _header(phys):
    return [] if phys.is_papers else [render.model_line(phys.model_name, phys.robot, phys.servos)]


@click.command()
@gait_options
@model_options
@json_option
def predict(gait_args, phys, calibration_path, ignore_speed_limit, as_json):
    """Predict the motion of one gait: the quasi-static friction model, or the dynamic one.

    Prints the net displacement per cycle, the mean velocity Va, the mean power Pa (dissipated by
    friction) and each foot's displacement per cycle; the dynamic model also how far each foot slid
    backward. A gait faster than the calibration's servos can follow (max_mm_s) is refused, as `run`
    refuses it, but for the dynamic model, whose servos move at their own speed.

    \b
    Example:
      snailctl predict --phase 3T/4 --period 10 --json
      snailctl predict --waveform cosine --phase T/4 --robot my-robot.toml
      snailctl predict --model dynamic --period 1 --jitter-us 4 --robot my-robot.toml
    """
    from snailctl.model import predictions
    gait = make_gait(gait_args, phys=phys)
    _check_speed([gait], calibration_path, ignore_speed_limit, phys)
    pred = predictions.predict(gait, phys)
    if as_json:
        click.echo(json_text(json_out.predict(gait, pred, phys.friction_n)))
    elif phys.is_papers:
        click.echo(render.prediction(gait, pred, phys.friction_n or 1.0))
    else:
        click.echo(render.model_prediction(gait, pred, phys.robot, phys.friction_n, phys.servos))


@click.command()
@option("--over", type=click.Choice(["phase", "period"]), default="phase", show_default=True,
        help="phase: N phases across the cycle; period: the periods of --periods at one --phase.")
@option("--points", type=int, default=12, show_default=True, metavar="N",
        help="Number of equidistant phases k * cycle / N (--over phase).")
@option("--periods", "periods_text", default=None, metavar="LIST",
        help=f"Periods T in s for --over period, in place of --period  [default: {DEFAULT_PERIODS}].")
@gait_options_optional_phase
@model_options
@json_option
def sweep(over, points, periods_text, gait_args, phys, calibration_path, ignore_speed_limit, as_json):
    """Predict the motion at N equidistant phases over one cycle, or at several periods for one phase.

    \b
    Example:
      snailctl sweep --points 24 --waveform cosine
      snailctl sweep --over period --phase T/2 --periods 0.5,1,2,5 --model dynamic --robot my-robot.toml
    """
    from snailctl.model import predictions
    if over == "phase":
        if gait_args.get("phase_text") is not None or gait_args.get("speed_text") is not None:
            raise UsageError("this command goes through every phase: leave "
                             f"{'--phase' if gait_args.get('speed_text') is None else '--speed'} out.")
        if periods_text is not None:
            raise UsageError("--periods belongs to sweep --over period.")
        gait = make_gait(gait_args)
        _check_speed([gait], calibration_path, ignore_speed_limit, phys)
        from snailctl.cli.progress import IterationProgress
        with IterationProgress(f"dynamic model, {points} phases side by side: steps") as progress:
            preds = predictions.sweep_phases(gait, points, phys, progress)
        doc = json_out.sweep(gait, preds, phys.friction_n)
        text = "\n".join(_header(phys) + [render.sweep(gait, preds)])
    else:
        periods_text = DEFAULT_PERIODS if periods_text is None else periods_text
        waveform = "file" if gait_args.get("gait_path") is not None else gait_args["waveform"]
        periods = predictions.check_periods(parse.seconds_list(periods_text, "periods", "periods"), periods_text,
                                            waveform)
        if gait_args.get("gait_path") is not None:   # a gait file: each period is the cycle of its knots
            gait = make_gait(gait_args)
            gaits = [gait.with_cycle(period_s) for period_s in periods]
        else:   # the phase (default T/2) taken relative to each period
            gaits = [make_gait(dict(gait_args, phase_text=gait_args["phase_text"] or "T/2"), period_s, phys)
                     for period_s in periods]
        _check_speed(gaits, calibration_path, ignore_speed_limit, phys)
        from snailctl.cli.progress import IterationProgress
        preds, stopped = [], None
        try:
            with IterationProgress("dynamic model: periods") as progress:
                predictions.sweep_periods(gaits, phys, progress, preds)
        except KeyboardInterrupt as e:
            from snailctl.errors import stopped_by
            if not preds:
                raise
            stopped, gaits = stopped_by(e), gaits[:len(preds)]
        doc = json_out.period_sweep(gaits, preds, phys.friction_n)
        text = "\n".join([render.model_line(phys.model_name, phys.robot, phys.servos),
                          render.period_sweep(gaits[0], gait_args["phase_text"] or "T/2", preds)])
        if stopped:
            click.echo(json_text(doc) if as_json else text)
            import sys
            from snailctl.errors import exit_code_stopped_by
            click.echo(f"stopped by {stopped} after {len(preds)} of {len(periods)} periods: those are kept above.",
                       err=True)
            sys.exit(exit_code_stopped_by(stopped))
    click.echo(json_text(doc) if as_json else text)


@click.command("calibration")
@calibration_option
@json_option
def calibration_cmd(calibration_path, as_json):
    """Print the servo calibration in effect (from --calibration, $SNAILCTL_CALIBRATION or built in).

    \b
    Example:
      snailctl calibration --calibration my-robot.toml --json
    """
    from snailctl.table import calibration
    cal = calibration.load(calibration_path)
    source = calibration_path or "built-in defaults"
    click.echo(json_text(json_out.calibration(cal, source)) if as_json else render.calibration(cal, source))
