"""snailctl commands that talk to a board: run, info, status, stop, release, ports. Each opens its port once."""
import contextlib
import sys

import click

from click.core import ParameterSource

from snailctl.cli import render
from snailctl.cli.experiment_commands import notebook_option
from snailctl.cli.options import (calibration_option, feedback_options, gait_options, json_option, json_text,
                                  make_gait, option, port_option, speed_limit_option)
from snailctl.cli.progress import ProgressDisplay
from snailctl.errors import UsageError, exit_code_stopped_by

# The core (numpy, pyserial) is imported by each command when it runs, so that --help starts fast.


@click.command()
@gait_options
@option("--cycles", type=int, default=1, show_default=True, metavar="N", help="Cycles to play.")
@port_option
@option("--dry-run", is_flag=True,
        help="Run on the simulated board: snailsim://, or the snailsim:// URL given with --port.")
@option("--autorun", is_flag=True,
        help="Also save the table to play the same cycles at every power-up (see `snailctl save`).")
@calibration_option
@speed_limit_option
@feedback_options
@notebook_option
@json_option
@click.pass_context
def run(ctx, gait_args, cycles, port_url, dry_run, autorun, calibration_path, ignore_speed_limit, feedback,
        slip_target_mm, slip_event_mm, robot_path, notebook_path, as_json):
    """Plan a gait, check it, upload it, play it and summarise the motion.

    Everything is checked before a port is opened: bad input sends nothing to the board. Ctrl-C
    sends STOP (the servos hold where they are). On the simulated board the summary also gives
    the displacement of the simulated feet. With --autorun the table is also saved in the board's
    EEPROM before it plays, and plays the same cycles at every power-up, untethered.

    \b
    Example:
      snailctl run --phase T/2 --dry-run
      snailctl run --phase 3T/4 --period 8 --cycles 3 --port /dev/ttyACM0
      snailctl run --phase T/2 --cycles 10 --autorun --port /dev/ttyACM0
      snailctl run --phase T/2 --period 1.3 --cycles 40 --feedback slip --port /dev/ttyACM0
    """
    from snailctl.board import session
    from snailctl.model import measure
    from snailctl.table import build, calibration
    gait = make_gait(gait_args)
    cal = calibration.load(calibration_path)
    the_plan = build.make_plan(gait, cal, cycles, ignore_speed_limit=ignore_speed_limit)
    fb_plan = feedback_plan(ctx, the_plan, feedback, slip_target_mm, slip_event_mm, robot_path)
    url = _dry_run_url(ctx, port_url) if dry_run else port_url
    session.check_run(url, the_plan)
    with contextlib.ExitStack() as stack:
        progress = None if as_json else stack.enter_context(ProgressDisplay())
        book = None if fb_plan is None else stack.enter_context(_feedback_book(notebook_path))
        board = stack.enter_context(session.connected(url, cal, progress))
        run_id = None if book is None else _start_feedback_record(book, board, gait, cal, fb_plan)
        record = None
        try:
            record = session.run(board, the_plan, progress=progress, autorun=autorun, feedback=fb_plan)
        finally:
            if run_id is not None:
                _finish_feedback_record(book, run_id, record)
    motion = measure.run_motion(the_plan, record)
    if as_json:
        click.echo(json_text(_json_out().run(gait, record, motion)))
    else:
        click.echo(render.run_summary(gait, record, motion))
    if record.interrupted:
        sys.exit(exit_code_stopped_by(record.stopped_by))


def feedback_plan(ctx, the_plan, feedback, target_mm, event_mm, robot_path):
    """The FEEDBACK request for --feedback (None without it), checked before the port opens; the slip options
    and --robot without --feedback are refused (they would do nothing)."""
    if feedback is None:
        given = [name for name, param in (("--slip-target", "slip_target_mm"), ("--slip-event", "slip_event_mm"),
                                          ("--robot", "robot_path"))
                 if ctx.get_parameter_source(param) == ParameterSource.COMMANDLINE]
        if given:
            raise UsageError(f"{' and '.join(given)} {'set' if len(given) > 1 else 'sets'} the slip feedback: add "
                             "--feedback slip (or detect), or leave them out.")
        return None
    from snailctl.board import feedback as fb
    from snailctl.model import robot as robots
    robot = None if robot_path is None else robots.load(robot_path)
    return fb.make(the_plan, robot, feedback, target_mm, event_mm)


@contextlib.contextmanager
def _feedback_book(notebook_path):
    """The notebook a feedback run is recorded in, checked writable before the port opens."""
    from snailctl.experiment import notebook
    with notebook.open_notebook(notebook_path) as book:
        book.check_writable()
        yield book


def _start_feedback_record(book, board, gait, cal, fb_plan):
    import dataclasses

    from snailctl import __version__
    from snailctl.experiment import feedback_record
    request = dict(fb_plan.fields, window=dataclasses.asdict(fb_plan.window))
    return feedback_record.start(book, board.name, dataclasses.asdict(gait), cal, request, board.info, __version__)


def _finish_feedback_record(book, run_id, record):
    from snailctl.experiment import feedback_record
    cycles = [] if record is None else [c.as_dict() for c in record.feedback_cycles]
    feedback_record.finish(book, run_id, cycles, None if record is None else record.feedback)


def _json_out():
    """snailctl.cli.json_out, imported for --json only (a text run does without it)."""
    from snailctl.cli import json_out
    return json_out


def _dry_run_url(ctx, port_url):
    """--dry-run's port: snailsim://, or the snailsim:// URL given on the command line with its options."""
    from snailctl.board import ports
    if ctx.get_parameter_source("port_url") is not ParameterSource.COMMANDLINE:
        return ports.SIM_URL   # a default or a SNAILCTL_PORT of the user's real board: not for a dry run
    if ports.scheme(port_url) != "snailsim":
        raise UsageError(f"--dry-run runs on the simulated board, not on {port_url}: leave --port out, "
                         "or give a snailsim:// URL with its options (--port 'snailsim://?drop=0.01').")
    return port_url


@click.command()
@port_option
@json_option
def info(port_url, as_json):
    """Identify the board: protocol version, firmware build, table capacity, timing.

    \b
    Example:
      snailctl info --port /dev/ttyACM0
    """
    from snailctl.board import session
    with session.connected(port_url) as board:
        fields = session.identify(board)
    click.echo(json_text(_json_out().info(fields)) if as_json else render.info(fields))


@click.command()
@port_option
@json_option
def status(port_url, as_json):
    """Show the board's state, progress, pulses, faults, saved table and link counters.

    Opening an UNO's port resets it (unless its auto-reset is disabled), so on hardware this
    usually shows a freshly booted, idle board.

    \b
    Example:
      snailctl status --port snailsim:// --json
    """
    from snailctl.board import session
    with session.connected(port_url) as board:
        fields = session.status(board)
    click.echo(json_text(_json_out().status(fields)) if as_json else render.status(fields))


@click.command()
@port_option
@json_option
def stop(port_url, as_json):
    """Stop playing: the servos hold their current pulses.

    \b
    Example:
      snailctl stop --port /dev/ttyACM0
    """
    from snailctl.board import session
    with session.connected(port_url) as board:
        fields = session.stop(board)
    click.echo(json_text(_json_out().status(fields)) if as_json else render.status(fields))


@click.command()
@port_option
@json_option
def release(port_url, as_json):
    """Stop sending pulses: the servos go limp, as after power-up.

    The next run then ramps from the calibration's centre, whatever the servos held before (a
    board refuses to start a table from servos held outside its limits).

    \b
    Example:
      snailctl release --port /dev/ttyACM0
    """
    from snailctl.board import session
    with session.connected(port_url) as board:
        fields = session.release(board)
    click.echo(json_text(_json_out().status(fields)) if as_json else render.status(fields))


@click.command("ports")
@json_option
def ports_cmd(as_json):
    """List the serial ports and mark the ones whose USB ids look like an Arduino UNO.

    \b
    Example:
      snailctl ports
    """
    from snailctl.board import ports
    infos = ports.list_ports()
    click.echo(json_text(_json_out().ports(infos)) if as_json else render.ports(infos))
