"""snailctl calibrate: the servos' calibration without a text editor (jog, measure, fit, write the TOML)."""
import re
import sys

import click

from snailctl.cli.options import calibration_option, json_option, json_text, option, port_option
from snailctl.errors import UsageError

KEY_HELP = ("keys: t / h tail or head servo, <- -> (or - +) jog by the step, [ ] smaller or larger step, "
            "m measure L here, e mark an end of the usable range, d done (fit and write), q quit")
STEPS_US = (1, 5, 10, 50, 100)
LINE_CHARS_MAX = 200
LINES_MAX = 10_000
_PULSE = re.compile(r"^([+-]?)(\d+(?:\.\d*)?|\.\d+)\s*(us)?$")
_LENGTH = re.compile(r"^(\d+(?:\.\d*)?|\.\d+)\s*(mm|cm)?$")


def pulse_of(text, held_us):
    """A jog's target pulse: `1650us`, `1650`, or relative `+10us`, `-5` from held_us; None if not a pulse."""
    m = _PULSE.match(text.strip())
    if not m:
        return None
    value = float(m.group(2))
    return held_us + value if m.group(1) == "+" else held_us - value if m.group(1) == "-" else value


def length_of(text):
    """A measured length in mm from `121.5mm`, `121.5` or `12.15cm`; None if not one."""
    m = _LENGTH.match(text.strip())
    if not m:
        return None
    return float(m.group(1)) * (10.0 if m.group(2) == "cm" else 1.0)


@click.command("calibrate")
@port_option
@option("--output", "-o", "output_path", metavar="FILE", required=True, help="Write the calibration TOML here.")
@calibration_option
@option("--commands", "commands_path", metavar="FILE", default=None,
        help="Read the command lines from FILE instead of stdin (a calibration session written down).")
@option("--step", "step_us", type=float, default=10.0, show_default=True, metavar="US",
        help="Keys: the first jog step in us ([ and ] change it).")
@json_option
def calibrate(port_url, output_path, calibration_path, commands_path, step_us, as_json):
    """Calibrate the servos without a text editor: jog each, measure L at three or more pulses, write the file.

    Jogs one servo at a time within the limits of --calibration (default built in, 800-2200 us) at the
    board's own ramp speed; at each pulse you measure the servo's length (L1 = x2 - x1 for the tail,
    L2 = x3 - x2 for the head) and type it. `done` fits us0 and us_per_mm by least squares (with the
    residual and uncertainties), takes the usable range from the ends you marked (else the start
    limits) and writes the calibration TOML; too few points, or lengths not monotonic in the pulse,
    are refused in one sentence and nothing is written.

    On a terminal, keys (t, h, arrows, m, e, d, q); else lines on stdin, one command a line:
    `tail 1650us` (pick the servo and jog it), `+10us` or `1700` (jog the one picked), `measure
    121.5mm`, `end` (this pulse is an end of the usable range), `done` (or `quit`); # starts a comment.

    \b
    Example:
      printf 'tail 1300us\\nmeasure 103.4mm\\n...\\ndone\\n' | snailctl calibrate --port /dev/ttyACM0 -o servos.toml
    """
    from snailctl.board import session
    from snailctl.table import calibration as calib
    from snailctl.table import calibration_fit
    from snailctl.textfile import check_path
    check_path(output_path, "calibration file", "output_path")
    start = calib.load(calibration_path)
    if isinstance(step_us, bool) or not 1 <= step_us <= 100:
        raise UsageError(f"the jog step must be from 1 to 100 us, not {step_us:g} us.", "step_us")
    lines = None
    if commands_path is not None:
        from snailctl.textfile import read_text
        lines = read_text(commands_path, "commands file", LINE_CHARS_MAX * LINES_MAX, UsageError,
                          "commands_path").splitlines(keepends=True)
    keys = lines is None and sys.stdin.isatty() and not as_json
    with session.connected(port_url, start) as board:
        wizard = calibration_fit.Measurements(start)
        jog = _Jogger(board, start, session, wizard)
        jog.home()
        if keys:
            done = _keys(jog, wizard, step_us)
        else:
            done = _lines(jog, wizard, as_json, sys.stdin if lines is None else lines,
                          "stdin" if lines is None else commands_path)
    if not done:
        click.echo("quit: nothing written (the servos hold where they are).", err=True)
        sys.exit(1)
    text = calib.to_toml(done.calibration, f"Written by `snailctl calibrate` from {done.points} measured points.")
    try:
        with open(output_path, "w", encoding="utf-8") as f:
            f.write(text)
    except OSError as e:
        raise UsageError(f"cannot write the calibration file {output_path}: {e.strerror or e}.", "output_path") from None
    calib.load(output_path)          # what was written reads back (a test holds it equal too)
    if as_json:
        click.echo(json_text({"calibration_file": output_path, "servos": [f.as_dict() for f in done.fits],
                              "calibration": dict(done.calibration.as_dict(), source=output_path)}))
    else:
        for f in done.fits:
            click.echo(_fit_line(f))
        click.echo(f"calibration written to {output_path}")


def _fit_line(f):
    c = f.channel
    sigma = ("" if f.us_per_mm_sigma is None else
             f" (us_per_mm +- {f.us_per_mm_sigma:.3g}, us0 +- {f.us0_sigma_us:.3g} us)")
    sign = "-" if c.us_per_mm < 0 else "+"
    return (f"{c.name}: us = {c.us0:g} {sign} {abs(c.us_per_mm):g} us/mm * (L - {c.mm0:g} mm){sigma}, residual RMS "
            f"{f.residual_rms_us:.3g} us over {f.points} points; usable {c.min_us:g}..{c.max_us:g} us")


class _Jogger:
    """The servos' held pulses and the one picked; each jog a hold table played on the board (session.run)."""

    def __init__(self, board, start, session, wizard):
        self.board, self.start, self.session, self.wizard = board, start, session, wizard
        self.servo = "tail"
        self.pulses = [c.us0 for c in start.channels]

    def home(self):
        self._play()

    def jog(self, target_us):
        from snailctl.table.calibration import NAMES
        index = NAMES.index(self.servo)
        pulses = list(self.pulses)
        pulses[index] = round(float(target_us), 1)
        self._play(pulses)

    def _play(self, pulses=None):
        from snailctl.table import build
        plan = build.hold_plan(self.start, pulses or self.pulses)    # LimitError outside the limits: nothing sent
        record = self.session.run(self.board, plan)
        if record.interrupted:
            raise KeyboardInterrupt()
        self.pulses = list(pulses or self.pulses)

    @property
    def held_us(self):
        from snailctl.table.calibration import NAMES
        return self.pulses[NAMES.index(self.servo)]

    def where(self):
        """`tail servo at 1650 us` and, on a simulated board, the length it shows."""
        text = f"{self.servo} servo at {self.held_us:g} us"
        feet = self.board.observer.feet_mm() if self.board.observer is not None else None
        if feet is not None:
            length = feet[1] - feet[0] if self.servo == "tail" else feet[2] - feet[1]
            text += f" ({self.board.name} shows L{1 if self.servo == 'tail' else 2} = {length:.2f} mm)"
        return text


def _lines(jog, wizard, as_json, source, name):
    """Commands from `source` (stdin or a file's lines), one a line; the Done of `done`, None after `quit`. A bad
    line: UsageError naming it (nothing written; the servos hold where the last jog left them)."""
    for number, raw in enumerate(source, start=1):
        if number > LINES_MAX:
            raise UsageError(f"{name} has more than {LINES_MAX} lines: a calibration takes a few dozen.")
        if len(raw) > LINE_CHARS_MAX:
            raise UsageError(f"line {number} of {name} is {len(raw)} characters long: at most {LINE_CHARS_MAX}.")
        line = raw.split("#", 1)[0].strip().lower()
        if not line:
            continue
        try:
            outcome = _command(jog, wizard, line)
        except UsageError as e:
            raise UsageError(f"line {number} of {name} ({line!r}): {e}") from None
        if outcome == "quit":
            return None
        if not isinstance(outcome, str):
            return outcome
        if not as_json:
            click.echo(outcome, err=True)
    raise UsageError(f"{name} ended before `done`: nothing written (end the commands with a line `done`).")


def _command(jog, wizard, line):
    """Do one command line; "quit", a Done, or a line saying where things are."""
    from snailctl.table.calibration_fit import check_length
    word, _, rest = line.partition(" ")
    rest = rest.strip()
    if word in ("tail", "head"):
        jog.servo = word
        if rest:
            target = pulse_of(rest, jog.held_us)
            if target is None:
                raise UsageError(f"{rest!r} is not a pulse: write it as 1650us, or +10us / -10us from here.")
            jog.jog(target)
        return jog.where()
    if word == "measure":
        mm = length_of(rest)
        if mm is None:
            raise UsageError(f"{rest or 'nothing'!r} is not a length: write it as measure 121.5mm (or 12.15cm).")
        count = wizard.measure(jog.servo, jog.held_us, check_length(mm, jog.servo))
        return f"{jog.servo}: L = {mm:g} mm at {jog.held_us:g} us, {count} point{'' if count == 1 else 's'}"
    if word == "end" and not rest:
        wizard.mark_end(jog.servo, jog.held_us)
        return f"{jog.servo}: an end of the usable range at {jog.held_us:g} us"
    if word == "done" and not rest:
        return wizard.done()
    if word == "quit" and not rest:
        return "quit"
    target = pulse_of(line, jog.held_us)
    if target is None:
        raise UsageError("not a command: use tail/head [PULSE], a pulse (1650us, +10us), measure 121.5mm, end, "
                         "done or quit.")
    jog.jog(target)
    return jog.where()


ARROWS = {"\x1b[C": +1, "\x1b[D": -1, "+": +1, "=": +1, "-": -1, "\x1bOC": +1, "\x1bOD": -1}


def _split_keys(text):
    """The keys in what one read of the terminal gave: an escape sequence whole, else one character each (a key
    held down, or typed during a jog, arrives as several)."""
    keys = []
    while text:
        n = 3 if text.startswith(("\x1b[", "\x1bO")) and len(text) >= 3 else 1
        keys.append(text[:n])
        text = text[n:]
    return keys


class _Cbreak:
    """The terminal in cbreak mode (keys at once, not echoed) for the whole session, so that a key typed during a
    jog is neither echoed nor held in a line; cooked(): the terminal as it was, for a prompt."""

    def __init__(self, stream):
        self.fd, self.saved = None, None
        try:
            import termios
            import tty
            self.fd = stream.fileno()
            self.saved = termios.tcgetattr(self.fd)
            tty.setcbreak(self.fd, termios.TCSADRAIN)    # (TCSAFLUSH, the default, would drop keys typed ahead)
        except (ImportError, OSError, ValueError, AttributeError):   # no termios (Windows): click's own mode only
            self.fd = None

    def _set(self, attrs):
        if self.fd is not None:
            import termios
            termios.tcsetattr(self.fd, termios.TCSADRAIN, attrs)

    def cooked(self):
        import contextlib

        @contextlib.contextmanager
        def as_it_was():
            if self.fd is None:
                yield
                return
            import termios
            import tty
            self._set(self.saved)
            try:
                yield
            finally:
                tty.setcbreak(self.fd, termios.TCSADRAIN)
        return as_it_was()

    def read(self):
        """What the next read of the terminal gives (a key, or several typed during a jog). click.getchar would
        switch the terminal to raw mode for each key through TCSAFLUSH, dropping the keys typed meanwhile."""
        if self.fd is None:
            return click.getchar()
        import os
        data = os.read(self.fd, 32)
        if not data:
            raise click.Abort()
        return data.decode(errors="replace")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.saved is not None:
            self._set(self.saved)


def _keys(jog, wizard, step_us):
    """Keys on a terminal; the Done of `d`, None after `q`. A refused jog or point is said and the keys go on."""
    with _Cbreak(sys.stdin) as terminal:
        return _key_loop(jog, wizard, step_us, terminal)


def _key_loop(jog, wizard, step_us, terminal):
    from snailctl.table.calibration_fit import check_length
    step = min(STEPS_US, key=lambda s: abs(s - step_us))
    click.echo(KEY_HELP, err=True)
    click.echo(f"{jog.where()}, step {step:g} us", err=True)
    pending = []
    while True:
        if not pending:
            pending = _split_keys(terminal.read())
        key = pending.pop(0)
        try:
            if key in ("t", "h"):
                jog.servo = "tail" if key == "t" else "head"
            elif key in ARROWS:
                jog.jog(min(max(jog.held_us + ARROWS[key] * step, _limit(jog, 0)), _limit(jog, 1)))
            elif key in ("[", "]", "\x1b[A", "\x1b[B"):
                i = STEPS_US.index(step) + (1 if key in ("]", "\x1b[A") else -1)
                step = STEPS_US[min(max(i, 0), len(STEPS_US) - 1)]
            elif key == "m":
                with terminal.cooked():
                    text = click.prompt(f"L{1 if jog.servo == 'tail' else 2} at {jog.held_us:g} us, in mm",
                                        err=True, default="", show_default=False)
                mm = length_of(text)
                if mm is None:
                    raise UsageError(f"{text!r} is not a length: type it as 121.5 (mm) or 12.15cm.")
                count = wizard.measure(jog.servo, jog.held_us, check_length(mm, jog.servo))
                click.echo(f"{jog.servo}: {count} point{'' if count == 1 else 's'}", err=True)
            elif key == "e":
                wizard.mark_end(jog.servo, jog.held_us)
                click.echo(f"{jog.servo}: an end of the usable range at {jog.held_us:g} us", err=True)
            elif key == "d":
                return wizard.done()
            elif key == "q":
                return None
            else:
                click.echo(KEY_HELP, err=True)
                continue
        except UsageError as e:
            click.echo(f"refused: {e}", err=True)
            continue
        click.echo(f"{jog.where()}, step {step:g} us", err=True)


def _limit(jog, high):
    from snailctl.table.calibration import NAMES
    c = jog.start.channels[NAMES.index(jog.servo)]
    return c.max_us if high else c.min_us
