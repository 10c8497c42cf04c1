"""snailctl commands that need no board: predict, sweep, calibration."""
import json
import os

import click

from snailctl.cli import render
from snailctl.cli.options import calibration_option, gait_options, gait_options_without_phase, json_option, make_gait
from snailctl.gait import calibration as calib
from snailctl.gait import model


@click.command()
@gait_options
@click.option("--friction-n", "friction_n", type=float, default=1.0, show_default=True, metavar="N",
              help="Kinetic friction on each moving foot, in N (scales Pa).")
@json_option
def predict(gait_args, friction_n, as_json):
    """Predict the motion of one gait with the quasi-static friction model.

    Prints the net displacement per cycle, the mean velocity Va, the mean power Pa and each
    foot's displacement per cycle.

    \b
    Example:
      snailctl predict --phase 3T/4 --period 10 --json
    """
    gait = make_gait(gait_args)
    pred = model.predict(gait, friction_n)
    click.echo(json.dumps(pred.as_dict()) if as_json else render.prediction(gait, pred, friction_n))


@click.command()
@click.option("--points", type=int, default=12, show_default=True, metavar="N",
              help="Number of equidistant phases k * cycle / N.")
@gait_options_without_phase
@click.option("--friction-n", "friction_n", type=float, default=1.0, show_default=True, metavar="N",
              help="Kinetic friction on each moving foot, in N.")
@json_option
def sweep(points, gait_args, friction_n, as_json):
    """Predict the motion at N equidistant phases over one cycle.

    \b
    Example:
      snailctl sweep --points 24 --waveform cosine
    """
    gait = make_gait(gait_args)
    preds = model.sweep(gait, points, friction_n)
    if as_json:
        click.echo(json.dumps([p.as_dict() for p in preds]))
    else:
        click.echo(render.sweep(gait, preds))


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
