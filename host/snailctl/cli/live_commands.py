"""snailctl drive: steer a board live, from the keys of a terminal or from drive lines on stdin (snailctl.live)."""
import dataclasses
import sys

import click

from snailctl.cli.experiment_commands import notebook_option
from snailctl.cli.options import (calibration_option, gait_options_optional_phase, json_option, make_gait, option,
                                  port_option, speed_limit_option)
from snailctl.errors import SnailError, exit_code_stopped_by, stopped_by

KEYS_HELP = "up/down faster/slower, left/right backward/forward, space stops, r releases, q quits"


@click.command()
@gait_options_optional_phase
@port_option
@calibration_option
@speed_limit_option
@option("--speed-step", "speed_step_text", default=None, metavar="MM_S",
        help="How much an up or down key changes the speed  [default: an eighth of the gait's reach].")
@notebook_option
@json_option
def drive(gait_args, port_url, calibration_path, ignore_speed_limit, speed_step_text, notebook_path, as_json):
    """Steer the robot live: speed and direction while it walks, without stopping it.

    In a terminal: up/down faster/slower, left/right backward/forward, space stops (the servos hold),
    r releases (they go limp), q quits, under a status line (state, phase, T, speed, feet or pulses).
    With stdin not a terminal it reads one command a line: `phase T/2`, `period 5s`, `speed -3mm/s`,
    `wait 20s` (on the board's clock), `stop`, `release`, `quit`; a bad or refused line is one sentence on
    stderr and is skipped (exit 2 at the end). Each change is checked before it is sent: a period or a
    phase the servos could not follow is refused. --phase or --speed starts walking at once. --json
    prints one JSON object a line for each state change (docs/live.md). The session is recorded in the lab
    notebook (every state the board reported, every command and its outcome): `snailctl notebook sessions`.

    \b
    Example:
      snailctl drive --port /dev/ttyACM0
      printf 'phase T/2\\nwait 30s\\nphase T\\nwait 30s\\nstop\\n' | snailctl drive --port snailsim:// --json
    """
    from snailctl.board import session
    from snailctl.cli import parse
    from snailctl.live.driver import Driver
    from snailctl.table import calibration
    cal = calibration.load(calibration_path)
    first = gait_args.get("phase_text") is not None or gait_args.get("speed_text") is not None
    gait = make_gait(gait_args if first else dict(gait_args, phase_text="T/2"))
    step = None if speed_step_text is None else parse.speed(speed_step_text, "speed step", "speed_step")
    terminal = sys.stdin.isatty()
    with session.connected(port_url, cal) as board:
        driver = Driver(board, gait, cal, ignore_speed_limit=ignore_speed_limit)
        if step is None and terminal and not driver.knots:
            from snailctl.model import speed
            step = max(abs(x) for x in speed.reach(driver.gait_at(driver.period_s))) / 8
        from snailctl.serve.record import SessionRecorder
        recorder = SessionRecorder(notebook_path, "drive", board.name, dataclasses.asdict(gait), cal, board.info)
        _record_commands(driver, recorder)
        driver.subscribe(recorder.add_frame)
        try:
            if as_json:
                from snailctl.cli.json_out import dumps
                driver.subscribe(lambda state: click.echo(dumps(state)))
            if first:
                driver.set_phase(gait.phase_s)
            refused = _keys(driver, step, not as_json) if terminal else _lines(driver)
        except KeyboardInterrupt as e:   # Ctrl-C, SIGTERM, SIGHUP, SIGQUIT: the servos hold
            board.stop()
            _close(recorder)
            sys.exit(exit_code_stopped_by(stopped_by(e)))
        except BaseException:
            _close(recorder)
            raise
        _close(recorder)
    if refused:
        sys.exit(2)


def _close(recorder):
    recorder.close()
    if recorder.error is not None:
        click.echo(f"Error: the live session {recorder.session_id} could not all be written to {recorder.path}: "
                   f"{recorder.error}.", err=True)


COMMANDS = ("set_phase", "set_period", "set_speed", "stop", "release", "wait")


def _record_commands(driver, recorder):
    """Every command the driver is given (a line, a key) goes into the session's record with its outcome."""
    for name in COMMANDS:
        def recorded(*args, _call=getattr(driver, name), _name=name.removeprefix("set_")):
            try:
                result = _call(*args)
            except SnailError as e:
                recorder.add_event(driver.t_s(), _name, list(args), {"error": str(e)})
                raise
            recorder.add_event(driver.t_s(), _name, list(args), {"ok": True})
            return result
        setattr(driver, name, recorded)


def _lines(driver):
    """Play the drive lines of stdin until quit or its end; how many were refused."""
    from snailctl.live.commands import parse_line
    refused = 0
    for number, line in enumerate(sys.stdin, 1):
        try:
            command = parse_line(line.rstrip("\n"))
            if command is not None and not driver.apply(command):
                break
        except SnailError as e:
            if e.exit_code != 2:
                raise
            refused += 1
            click.echo(f"Error: {str(e).rstrip('.')} (line {number}).", err=True)
    return refused


def _keys(driver, step, status_line):
    """Steer from the terminal's keys until q; how many keys were refused (their sentence on the status line)."""
    from snailctl.cli.live_terminal import KeyReader, status_text
    refused, magnitude, direction, note = 0, 0.0, 1.0, KEYS_HELP
    with KeyReader() as keys:
        while True:
            for key in keys.read(0.1, driver):
                try:
                    if key == "q":
                        if status_line:
                            click.echo("")
                        return refused
                    if key == " ":
                        driver.stop()
                    elif key == "r":
                        driver.release()
                    elif key in ("up", "down", "left", "right") and step is not None:
                        if key in ("up", "down"):
                            magnitude = max(0.0, magnitude + (step if key == "up" else -step))
                        else:
                            direction = -1.0 if key == "left" else 1.0
                        driver.set_speed(direction * magnitude)
                    note = ""
                except SnailError as e:
                    if e.exit_code != 2:
                        raise
                    refused, note = refused + 1, str(e)
            if status_line:
                click.echo("\r" + status_text(driver.state(), note) + "\x1b[K", nl=False)
