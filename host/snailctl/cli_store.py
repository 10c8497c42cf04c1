"""snailctl commands that keep a table on the board across power cycles: save, forget."""
import json

import click

from . import cli_text, commands
from .cli_options import (calibration_option, gait_options, json_option, load_calibration, make_gait,
                          port_option, reports_errors)
from .errors import UsageError


@click.command()
@gait_options
@click.option("--autorun/--no-autorun", default=False, show_default=True,
              help="Play the table at every power-up (untethered), or only load it.")
@click.option("--cycles", type=int, default=None, metavar="N",
              help="Cycles to play at each power-up with --autorun  [default: until power-off].")
@port_option
@calibration_option
@json_option
@reports_errors
def save(gait_args, autorun, cycles, port_url, calibration_path, as_json):
    """Plan a gait, check it, upload it and save it in the board's EEPROM.

    At power-up the board loads the saved table; with --autorun it also plays it (the ramp from
    home, then the cycles), so the robot walks without a computer. Opening the port resets an
    UNO, so save uploads the table itself. Saving writes about 600 EEPROM bytes: 2 s.

    \b
    Example:
      snailctl save --phase T/2 --autorun --port /dev/ttyACM0
      snailctl save --phase 3T/4 --autorun --cycles 20 --port snailsim://
    """
    if cycles is not None and not autorun:
        raise UsageError("--cycles sets how long the saved table plays at power-up: add --autorun, "
                         "or leave --cycles out.")
    gait = make_gait(gait_args)
    cal = load_calibration(calibration_path)
    if cycles is not None:
        try:
            commands.check_cycles(cycles)
        except UsageError as e:
            raise UsageError(f"{str(e).rstrip('.')} (leave --cycles out to play until power-off).") from None
    the_plan = commands.make_plan(gait, cal, commands.ENDLESS if cycles is None else cycles, endless_ok=True)
    result = commands.save(the_plan, port_url, autorun)
    click.echo(json.dumps(result.as_dict()) if as_json else cli_text.save_summary(gait, result))


@click.command()
@port_option
@json_option
@reports_errors
def forget(port_url, as_json):
    """Invalidate the table saved in the board's EEPROM: it boots with no table from then on.

    Opening an UNO's port resets it, which autoruns a saved autorun table: forget also stops it
    (the servos hold where they are).

    \b
    Example:
      snailctl forget --port /dev/ttyACM0
    """
    fields = commands.forget(port_url)
    click.echo(json.dumps(fields) if as_json else cli_text.status(fields))
