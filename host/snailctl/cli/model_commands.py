"""snailctl commands that need no board: predict, sweep, calibration."""
import json

import click

from snailctl.cli import json_out, render
from snailctl.cli.options import (calibration_option, friction_option, gait_options, gait_options_without_phase,
                                  json_option, make_gait, option, speed_limit_option)


def _check_speed(gait, calibration_path, ignore_speed_limit):
    """Refuse a gait the servos cannot follow (as run and save do), unless told to ignore the limit."""
    from snailctl.gait import build, calibration
    if not ignore_speed_limit:
        build.check_speed(gait, calibration.load(calibration_path))


@click.command()
@gait_options
@friction_option
@calibration_option
@speed_limit_option
@json_option
def predict(gait_args, friction_n, calibration_path, ignore_speed_limit, as_json):
    """Predict the motion of one gait with the quasi-static friction model.

    Prints the net displacement per cycle, the mean velocity Va, the mean power Pa and each
    foot's displacement per cycle. A gait faster than the calibration's servos can follow is
    refused, as `run` refuses it.

    \b
    Example:
      snailctl predict --phase 3T/4 --period 10 --json
    """
    gait = make_gait(gait_args)
    _check_speed(gait, calibration_path, ignore_speed_limit)
    from snailctl.gait import model
    pred = model.predict(gait, friction_n)
    click.echo(json.dumps(json_out.predict(gait, pred, friction_n)) if as_json
               else render.prediction(gait, pred, friction_n))


@click.command()
@option("--points", type=int, default=12, show_default=True, metavar="N",
        help="Number of equidistant phases k * cycle / N.")
@gait_options_without_phase
@friction_option
@calibration_option
@speed_limit_option
@json_option
def sweep(points, gait_args, friction_n, calibration_path, ignore_speed_limit, as_json):
    """Predict the motion at N equidistant phases over one cycle.

    \b
    Example:
      snailctl sweep --points 24 --waveform cosine
    """
    gait = make_gait(gait_args)
    _check_speed(gait, calibration_path, ignore_speed_limit)
    from snailctl.gait import model
    preds = model.sweep(gait, points, friction_n)
    click.echo(json.dumps(json_out.sweep(gait, preds, friction_n)) if as_json else render.sweep(gait, preds))


@click.command("calibration")
@calibration_option
@json_option
def calibration_cmd(calibration_path, as_json):
    """Print the servo calibration in effect (from --calibration, $SNAILCTL_CALIBRATION or built in).

    \b
    Example:
      snailctl calibration --calibration my-robot.toml --json
    """
    from snailctl.gait import calibration
    cal = calibration.load(calibration_path)
    source = calibration_path or "built-in defaults"
    click.echo(json.dumps(json_out.calibration(cal, source)) if as_json else render.calibration(cal, source))
