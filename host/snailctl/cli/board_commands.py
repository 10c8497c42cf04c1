"""snailctl commands that talk to a board: run, info, status, stop, release, ports."""
import json
import sys

import click

from snailctl.board import ports, session
from snailctl.cli import render
from snailctl.cli.options import calibration_option, gait_options, json_option, make_gait, port_option
from snailctl.errors import EXIT_INTERRUPTED
from snailctl.gait import build, calibration


class _Progress:
    """A progress bar on stderr, shown from the first report on (after the upload succeeded)."""

    def __init__(self, frames_total):
        self.frames_total, self.bar, self.done = frames_total, None, 0

    def __call__(self, frames):
        if self.bar is None:
            self.bar = click.progressbar(length=self.frames_total, label="playing", file=sys.stderr,
                                         show_eta=False).__enter__()
        self.bar.update(max(0, int(frames) - self.done))
        self.done = max(self.done, int(frames))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)


@click.command()
@gait_options
@click.option("--cycles", type=int, default=1, show_default=True, metavar="N", help="Cycles to play.")
@port_option
@click.option("--dry-run", is_flag=True, help="Run on the simulated board (same as --port snailsim://).")
@click.option("--autorun", is_flag=True,
              help="Also save the table to play the same cycles at every power-up (see `snailctl save`).")
@calibration_option
@json_option
def run(gait_args, cycles, port_url, dry_run, autorun, calibration_path, as_json):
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
    """
    gait = make_gait(gait_args)
    cal = calibration.load(calibration_path)
    the_plan = build.make_plan(gait, cal, cycles)
    url = ports.SIM_URL if dry_run else port_url
    if as_json:
        result = session.run(the_plan, url, autorun=autorun)
    else:
        with _Progress(int(the_plan.frames_total) + 1) as progress:
            result = session.run(the_plan, url, progress=progress, autorun=autorun)
    if as_json:
        click.echo(json.dumps(result.as_dict()))
    else:
        click.echo(render.run_summary(gait, result))
    if result.interrupted:
        sys.exit(EXIT_INTERRUPTED)


@click.command()
@port_option
@json_option
def info(port_url, as_json):
    """Identify the board: protocol version, firmware build, table capacity, timing.

    \b
    Example:
      snailctl info --port /dev/ttyACM0
    """
    fields = session.identify(port_url)
    click.echo(json.dumps(fields) if as_json else render.info(fields))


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
    fields = session.status(port_url)
    click.echo(json.dumps(fields) if as_json else render.status(fields))


@click.command()
@port_option
@json_option
def stop(port_url, as_json):
    """Stop playing: the servos hold their current pulses.

    \b
    Example:
      snailctl stop --port /dev/ttyACM0
    """
    fields = session.stop(port_url)
    click.echo(json.dumps(fields) if as_json else render.status(fields))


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
    fields = session.release(port_url)
    click.echo(json.dumps(fields) if as_json else render.status(fields))


@click.command("ports")
@json_option
def ports_cmd(as_json):
    """List the serial ports and mark the ones whose USB ids look like an Arduino UNO.

    \b
    Example:
      snailctl ports
    """
    infos = ports.list_ports()
    click.echo(json.dumps([p.as_dict() for p in infos]) if as_json else render.ports(infos))
