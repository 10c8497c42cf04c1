"""The drive lines of `snailctl drive` (one a line on stdin, or from a key in a terminal), read without I/O.

    phase PHI      the phase of L2 behind L1: T/2, 3T/4, 0.5T, 2.5s (of the period then in effect)
    period S       the period T: 5, 5s, 500ms
    speed MM_S     the mean speed to walk at: -3, -3mm/s, 2.5 mm/s (the model's phase for it)
    wait S         let S seconds pass on the board's clock
    stop           hold the servos where they are
    release        no pulses: the servos go limp
    quit           end the session (the board keeps what it does)

Blank lines and lines starting with # are skipped (parse_line gives None). A bad line is one sentence (UsageError).
"""
import math
import re
from dataclasses import dataclass

from snailctl.errors import UsageError
from snailctl.gait.phase import TEXT_CHARS_MAX, parse_phase, read_seconds

LINE_CHARS_MAX = 200
WAIT_MAX_S = 24 * 3600.0      # a wait of more than a day of board time is a typo
SPEED_UNITS = {"": 1.0, "mm/s": 1.0, "cm/s": 10.0, "m/s": 1000.0}
FORMS = "phase PHI, period S, speed MM_S, wait S, stop, release or quit"
_SPEED = re.compile(r"(?P<x>[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*(?P<unit>mm/s|cm/s|m/s)?")
_NO_ARGUMENT = ("stop", "release", "quit")
_ARGUMENT = ("phase", "period", "speed", "wait")


@dataclass(frozen=True)
class Command:
    """One drive line: `name` (phase, period, speed, wait, stop, release, quit) and its argument: the phase as
    written (resolved against the period in effect when it plays), seconds for period and wait, mm/s for speed."""

    name: str
    phase_text: str = None
    seconds: float = None
    mm_s: float = None

    def phase_s(self, period_s):
        """The phase in seconds for a period of period_s (phase lines only)."""
        return parse_phase(self.phase_text, period_s)


def _shown(text):
    return repr(text) if len(text) <= 60 else repr(text[:40]) + "..."


def _bad(line, why):
    return UsageError(f"cannot read the drive line {_shown(line)}: {why}.", "line")


def _seconds(line, name, text):
    value = read_seconds(text)
    if value is None or not math.isfinite(value):
        raise _bad(line, f"{name} takes a time such as 5, 5s or 500ms, not {_shown(text)}")
    return value


def parse_line(line):
    """The Command of one drive line, or None for a blank line or a comment; UsageError for anything else."""
    if not isinstance(line, str):
        raise UsageError(f"a drive line is text, not {type(line).__name__}.", "line")
    if len(line) > LINE_CHARS_MAX:
        raise UsageError(f"the drive line {_shown(line)} is {len(line)} characters: a line is at most "
                         f"{LINE_CHARS_MAX}.", "line")
    text = line.strip()
    if not text or text.startswith("#"):
        return None
    word, _, rest = text.partition(" ")
    word, rest = word.lower(), rest.strip()
    if word in _NO_ARGUMENT:
        if rest:
            raise _bad(line, f"{word} takes nothing after it")
        return Command(word)
    if word not in _ARGUMENT:
        raise _bad(line, f"write {FORMS}")
    if not rest:
        raise _bad(line, f"{word} needs a value")
    if word == "phase":
        if len(rest) > TEXT_CHARS_MAX:
            raise _bad(line, f"a phase is at most {TEXT_CHARS_MAX} characters")
        try:
            parse_phase(rest, 1.0)
        except UsageError as e:
            why = str(e)
            raise UsageError(f"cannot read the drive line {_shown(line)}: {why[0].lower()}{why[1:]}", "line") from None
        return Command("phase", phase_text=rest)
    if word == "speed":
        match = _SPEED.fullmatch(rest)
        if not match:
            raise _bad(line, f"speed takes mm/s such as -3, -3mm/s or 2.5 mm/s, not {_shown(rest)}")
        mm_s = float(match["x"]) * SPEED_UNITS[match["unit"] or ""]
        if not math.isfinite(mm_s):
            raise _bad(line, "the speed must be a finite number")
        return Command("speed", mm_s=mm_s)
    seconds = _seconds(line, word, rest)
    if word == "period":
        if seconds <= 0:
            raise _bad(line, f"the period must be above 0 s, not {seconds:g} s")
        return Command("period", seconds=seconds)
    if not 0 <= seconds <= WAIT_MAX_S:
        raise _bad(line, f"a wait is from 0 s to {WAIT_MAX_S:g} s, not {seconds:g} s")
    return Command("wait", seconds=seconds)
