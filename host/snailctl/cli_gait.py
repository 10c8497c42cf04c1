"""snailctl commands that need no board: predict, sweep, calibration."""
import json
import os

import click

from . import calibration as calib
from . import cli_text, model
from .cli_options import (calibration_option, gait_options, gait_options_without_phase, json_option, make_gait,
                          reports_errors)
from .errors import UsageError


@click.command()
@gait_options
@click.option("--friction-n", "friction_n", type=float, default=1.0, show_default=True, metavar="N",
              help="Kinetic friction on each moving foot, in N (scales Pa).")
@json_option
@reports_errors
def predict(gait_args, friction_n, as_json):
    """Predict the motion of one gait with the quasi-static friction model.

    Prints the net displacement per cycle, the mean velocity Va, the mean power Pa and each
    foot's displacement per cycle.

    \b
    Example:
      snailctl predict --phase 3T/4 --period 10 --json
    """
    gait = make_gait(gait_args)
    if not friction_n > 0 or friction_n == float("inf"):
        raise UsageError(f"the friction must be a finite force above 0 N, not {friction_n:g} N.")
    pred = model.predict(gait, friction_n)
    click.echo(json.dumps(pred.as_dict()) if as_json else cli_text.prediction(gait, pred, friction_n))


@click.command()
@click.option("--points", type=int, default=12, show_default=True, metavar="N",
              help="Number of equidistant phases k * cycle / N.")
@gait_options_without_phase
@click.option("--friction-n", "friction_n", type=float, default=1.0, show_default=True, metavar="N",
              help="Kinetic friction on each moving foot, in N.")
@json_option
@reports_errors
def sweep(points, gait_args, friction_n, as_json):
    """Predict the motion at N equidistant phases over one cycle.

    \b
    Example:
      snailctl sweep --points 24 --waveform cosine
    """
    gait = make_gait(gait_args)
    if not 1 <= points <= 100000:
        raise UsageError(f"the number of points must be from 1 to 100000, not {points}.")
    if not friction_n > 0 or friction_n == float("inf"):
        raise UsageError(f"the friction must be a finite force above 0 N, not {friction_n:g} N.")
    preds = model.sweep(gait, points, friction_n)
    if as_json:
        click.echo(json.dumps([p.as_dict() for p in preds]))
    else:
        click.echo(cli_text.sweep(gait, preds))


@click.command("calibration")
@calibration_option
@json_option
@reports_errors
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
        click.echo(cli_text.calibration(cal, source))
