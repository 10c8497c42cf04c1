"""snailctl commands that need no board: predict, sweep, calibration."""
import functools
import json
import os

import click

from snailctl.cli import render
from snailctl.cli.options import (calibration_option, gait_options, gait_options_optional_phase, json_option,
                                  make_gait)
from snailctl.gait import calibration as calib
from snailctl.gait import dynamic, predictions
from snailctl.gait import robot as robots


def model_options(fn):
    """--friction-n, --robot, --model and the dynamic model's servo options; the command gets `phys`
    (snailctl.gait.predictions.Physics, checked)."""
    options = [
        click.option("--friction-n", "friction_n", type=float, default=None, metavar="N",
                     help="The paper's robot: kinetic friction on each moving foot, in N (scales Pa)  [default: 1]."),
        click.option("--robot", "robot_path", metavar="FILE", envvar=robots.ENV_VAR, show_envvar=True, default=None,
                     help="Robot TOML file ([[foot]] tables: mass, load, friction each way); default: the paper's."),
        click.option("--model", "model_name", type=click.Choice(dynamic.MODELS), default="quasi-static",
                     show_default=True, help="quasi-static (no inertia, exact) or dynamic (mass, stick-slip, servos)."),
        calibration_option,
        click.option("--servo-speed", "speed_mm_s", type=float, default=None, metavar="MM/S",
                     help="Dynamic: each servo's speed limit in mm/s of length  "
                          f"[default: {dynamic.DEFAULT_SPEED_MM_S:g}]."),
        click.option("--jitter-us", "jitter_us", type=float, default=None, metavar="US",
                     help="Dynamic: a fresh random offset within +-US on each servo's pulse every 20 ms frame."),
        click.option("--backlash-mm", "backlash_mm", type=float, default=None, metavar="MM",
                     help="Dynamic: the play of each servo's gears and rack, in mm."),
        click.option("--seed", "seed", type=int, default=None, help="Dynamic: the jitter's random seed  [default: 0]."),
    ]

    @functools.wraps(fn)
    def wrapper(friction_n, robot_path, model_name, calibration_path, speed_mm_s, jitter_us, backlash_mm, seed,
                **kwargs):
        phys = predictions.physics(robot_path, friction_n, model_name, calibration_path, speed_mm_s, jitter_us,
                                   backlash_mm, seed)
        return fn(phys=phys, **kwargs)

    for option in reversed(options):
        wrapper = option(wrapper)
    return wrapper


def _header(phys):
    return [] if phys.is_papers else [render.model_line(phys.model_name, phys.robot, phys.servos)]


@click.command()
@gait_options
@model_options
@json_option
def predict(gait_args, phys, as_json):
    """Predict the motion of one gait: the quasi-static friction model, or the dynamic one.

    Prints the net displacement per cycle, the mean velocity Va, the mean power Pa (dissipated by
    friction) and each foot's displacement per cycle; the dynamic model also how far each foot slid
    backward.

    \b
    Example:
      snailctl predict --phase 3T/4 --period 10 --json
      snailctl predict --waveform cosine --phase T/4 --robot my-robot.toml
      snailctl predict --model dynamic --period 1 --jitter-us 4 --robot my-robot.toml
    """
    gait = make_gait(gait_args)
    pred = predictions.predict(gait, phys)
    if as_json:
        click.echo(json.dumps(pred.as_dict()))
    elif phys.is_papers:
        click.echo(render.prediction(gait, pred, phys.friction_n or 1.0))
    else:
        click.echo(render.model_prediction(gait, pred, phys.robot, phys.friction_n, phys.servos))


@click.command()
@click.option("--over", type=click.Choice(["phase", "period"]), default="phase", show_default=True,
              help="phase: N phases across the cycle; period: the periods of --periods at one --phase.")
@click.option("--points", type=int, default=12, show_default=True, metavar="N",
              help="Number of equidistant phases k * cycle / N (--over phase).")
@click.option("--periods", "periods_text", default=None, metavar="LIST",
              help=f"Periods T in s for --over period, in place of --period  [default: {predictions.DEFAULT_PERIODS}].")
@gait_options_optional_phase
@model_options
@json_option
def sweep(over, points, periods_text, gait_args, phys, as_json):
    """Predict the motion at N equidistant phases over one cycle, or at several periods for one phase.

    \b
    Example:
      snailctl sweep --points 24 --waveform cosine
      snailctl sweep --over period --phase T/2 --periods 0.5,1,2,5 --model dynamic --robot my-robot.toml
    """
    if over == "phase":
        gait, preds = predictions.sweep_phases(gait_args, points, phys, periods_text)
        text = "\n".join(_header(phys) + [render.sweep(gait, preds)])
    else:
        gaits, preds = predictions.sweep_periods(gait_args, periods_text, phys)
        text = "\n".join([render.model_line(phys.model_name, phys.robot, phys.servos),
                          render.period_sweep(gaits[0], gait_args["phase_text"] or "T/2", preds)])
    click.echo(json.dumps([p.as_dict() for p in preds]) if as_json else text)


@click.command("calibration")
@calibration_option
@json_option
def calibration_cmd(calibration_path, as_json):
    """Print the servo calibration in effect (from --calibration, $SNAILCTL_CALIBRATION or built in).

    \b
    Example:
      snailctl calibration --calibration my-robot.toml --json
    """
    cal = calib.load(calibration_path)
    if as_json:
        click.echo(json.dumps(cal.as_dict()))
    else:
        source = calibration_path or os.environ.get(calib.ENV_VAR) or "built-in defaults"
        click.echo(render.calibration(cal, source))
