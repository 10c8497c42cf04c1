"""snailctl commands that need no board: predict, sweep, calibration."""
import functools
import json
import os

import click

from snailctl.cli import render
from snailctl.cli.options import (calibration_option, gait_options, gait_options_optional_phase, json_option,
                                  make_gait)
from snailctl.errors import UsageError
from snailctl.gait import calibration as calib
from snailctl.gait import dynamic, model
from snailctl.gait import robot as robots
from snailctl.gait.schedule import Gait


def model_options(fn):
    """--friction-n, --robot, --model and the dynamic model's servo options; the command gets `physics`
    (robot, model name, servos: the checked values) ."""
    options = [
        click.option("--friction-n", "friction_n", type=float, default=None, metavar="N",
                     help="The paper's robot: kinetic friction on each moving foot, in N (scales Pa)  [default: 1]."),
        click.option("--robot", "robot_path", metavar="FILE", envvar=robots.ENV_VAR, show_envvar=True, default=None,
                     help="Robot TOML file ([[foot]] tables: mass, load, friction each way); default: the paper's."),
        click.option("--model", "model_name", type=click.Choice(dynamic.MODELS), default="quasi-static",
                     show_default=True, help="quasi-static (no inertia, exact) or dynamic (mass, stick-slip, servos)."),
        calibration_option,
        click.option("--servo-speed", "speed_mm_s", type=float, default=None, metavar="MM/S",
                     help=f"Dynamic: each servo's speed limit in mm/s of length  [default: {dynamic.DEFAULT_SPEED_MM_S:g}]."),
        click.option("--jitter-us", "jitter_us", type=float, default=None, metavar="US",
                     help="Dynamic: a fresh random offset within +-US on each servo's pulse every 20 ms frame."),
        click.option("--backlash-mm", "backlash_mm", type=float, default=None, metavar="MM",
                     help="Dynamic: the play of each servo's gears and rack, in mm."),
        click.option("--seed", "seed", type=int, default=None, help="Dynamic: the jitter's random seed  [default: 0]."),
    ]

    @functools.wraps(fn)
    def wrapper(friction_n, robot_path, model_name, calibration_path, speed_mm_s, jitter_us, backlash_mm, seed,
                **kwargs):
        robot = robots.load(robot_path)
        model.robot_for(robot, friction_n)  # refuses --friction-n with a robot file
        servos = dynamic.servos_for(model_name, calib.load(calibration_path), speed_mm_s, jitter_us, backlash_mm,
                                    seed)
        return fn(physics=(robot, friction_n, servos), **kwargs)

    for option in reversed(options):
        wrapper = option(wrapper)
    return wrapper


def _predict(gait, physics):
    robot, friction_n, servos = physics
    if servos is None:
        return model.predict(gait, friction_n, robot)
    return dynamic.predict(gait, robot, friction_n, servos)


def _text(gait, pred, physics):
    robot, friction_n, servos = physics
    if robot is None and servos is None:
        return render.prediction(gait, pred, friction_n or 1.0)
    return render.model_prediction(gait, pred, robot, friction_n, servos)


@click.command()
@gait_options
@model_options
@json_option
def predict(gait_args, physics, as_json):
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
    pred = _predict(gait, physics)
    click.echo(json.dumps(pred.as_dict()) if as_json else _text(gait, pred, physics))


@click.command()
@click.option("--over", type=click.Choice(["phase", "period"]), default="phase", show_default=True,
              help="phase: N phases across the cycle; period: the periods of --periods at one --phase.")
@click.option("--points", type=int, default=12, show_default=True, metavar="N",
              help="Number of equidistant phases k * cycle / N (--over phase).")
@click.option("--periods", "periods_text", default=None, metavar="LIST",
              help="Periods T in s (--over period)  [default: 0.5,1,2,5,10].")
@gait_options_optional_phase
@model_options
@json_option
def sweep(over, points, periods_text, gait_args, physics, as_json):
    """Predict the motion at N equidistant phases over one cycle, or at several periods for one phase.

    \b
    Example:
      snailctl sweep --points 24 --waveform cosine
      snailctl sweep --over period --phase T/2 --periods 0.5,1,2,5 --model dynamic --robot my-robot.toml
    """
    robot, friction_n, servos = physics
    if over == "phase":
        if gait_args["phase_text"] is not None:
            raise UsageError("this command goes through every phase: leave --phase out.")
        if periods_text is not None:
            raise UsageError("--periods belongs to sweep --over period.")
        gait = make_gait(gait_args)
        preds = (model.sweep(gait, points, friction_n, robot) if servos is None
                 else dynamic.sweep(gait, points, robot, friction_n, servos))
        text = "\n".join(([] if robot is None and servos is None else [render.model_line(preds[0].model, robot, servos)])
                         + [render.sweep(gait, preds)])
    else:
        periods = model.periods_from_text("0.5,1,2,5,10" if periods_text is None else periods_text)
        args = dict(gait_args, phase_text=gait_args["phase_text"] or "T/2")
        gaits = [Gait.from_text(**dict(args, period_s=period_s)) for period_s in periods]
        preds = [_predict(g, physics) for g in gaits]
        text = "\n".join([render.model_line(preds[0].model, robot, servos),
                          render.period_sweep(gaits[0], args["phase_text"], preds)])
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
