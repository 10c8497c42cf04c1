"""snailctl commands that keep a table on the board across power cycles: save, forget."""

import click

from snailctl.cli import json_out, render
from snailctl.cli.options import (calibration_option, feedback_options, gait_options, json_option, make_gait, option,
                                  port_option, speed_limit_option)
from snailctl.errors import UsageError


@click.command()
@gait_options
@option("--autorun/--no-autorun", envvar="SNAILCTL_AUTORUN", default=False, show_default=True,
              help="Play the table at every power-up (untethered), or only load it.")
@option("--cycles", type=int, default=None, metavar="N",
              help="Cycles to play at each power-up with --autorun  [default: until power-off].")
@port_option
@calibration_option
@speed_limit_option
@feedback_options
@json_option
@click.pass_context
def save(ctx, gait_args, autorun, cycles, port_url, calibration_path, ignore_speed_limit, feedback, slip_target_mm,
         slip_event_mm, robot_path, as_json):
    """Plan a gait, check it, upload it and save it in the board's EEPROM.

    At power-up the board loads the saved table; with --autorun it also plays it (the ramp from
    home, then the cycles), so the robot walks without a computer. Opening the port resets an
    UNO, so save uploads the table itself. Saving writes about 600 EEPROM bytes: 2 s.

    \b
    Example:
      snailctl save --phase T/2 --autorun --port /dev/ttyACM0
      snailctl save --phase 3T/4 --autorun --cycles 20 --port snailsim://
      snailctl save --phase T/2 --period 1.3 --autorun --feedback slip --port /dev/ttyACM0
    """
    if cycles is not None and not autorun:
        raise UsageError("--cycles sets how long the saved table plays at power-up: add --autorun, "
                         "or leave --cycles out.")
    from snailctl.board import session
    from snailctl.table import build, calibration
    gait = make_gait(gait_args)
    cal = calibration.load(calibration_path)
    the_plan = build.make_plan(gait, cal, cycles, saved=True, ignore_speed_limit=ignore_speed_limit)
    from snailctl.cli.board_commands import feedback_plan
    fb_plan = feedback_plan(ctx, the_plan, feedback, slip_target_mm, slip_event_mm, robot_path)
    with session.connected(port_url, cal) as board:
        result = session.save(board, the_plan, autorun, feedback=fb_plan)
    click.echo(json_out.dumps(json_out.save(gait, result)) if as_json else render.save_summary(gait, result))


@click.command()
@port_option
@json_option
def forget(port_url, as_json):
    """Invalidate the table saved in the board's EEPROM: it boots with no table from then on.

    Opening an UNO's port resets it, which autoruns a saved autorun table: forget also stops it
    (the servos hold where they are).

    \b
    Example:
      snailctl forget --port /dev/ttyACM0
    """
    from snailctl.board import session
    with session.connected(port_url) as board:
        fields = session.forget(board)
    click.echo(json_out.dumps(json_out.status(fields)) if as_json else render.status(fields))
