"""Parse a phase difference typed by the user ("T/2", "3T/4", "0.5T", "1.25*T", "2.5s", "2.5") into seconds.

Forms (whitespace anywhere, T or t, optional leading sign):
  [k][*]T[/d]   a multiple of the period T: T, T/2, 3T/4, 0.5T, 1.25*T, 3*T/4
  x[s]          seconds: 2.5s, 2.5, 0
The result is not wrapped here (parse_phase does not know the waveform's cycle); Gait wraps any
phase, negative or beyond the cycle, modulo the cycle: -T/4 of a cosine-line gait is 5T/4.
"""
import math
import re

from snailctl.errors import UsageError

_NUMBER = r"(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
_PERIOD_FORM = re.compile(
    rf"(?P<sign>[+-]?)(?:(?P<k>{_NUMBER})\*?)?[tT](?:/(?P<d>{_NUMBER}))?")
_SECONDS_FORM = re.compile(rf"(?P<sign>[+-]?)(?P<x>{_NUMBER})s?")

FORMS = "T/2, 3T/4, 0.5T, 1.25*T, T, or seconds like 2.5s or 2.5"


def _bad(text, why=""):
    return UsageError(f"cannot read the phase {text!r}{why}: write it like {FORMS}.")


def parse_phase(text: str, period_s: float) -> float:
    """The phase in seconds (unwrapped) for `text`, with period T = period_s; UsageError otherwise."""
    if not isinstance(text, str):
        raise _bad(str(text))
    compact = re.sub(r"\s+", "", text)
    period = _PERIOD_FORM.fullmatch(compact)
    seconds = _SECONDS_FORM.fullmatch(compact)
    if period:
        k = float(period["k"]) if period["k"] else 1.0
        d = float(period["d"]) if period["d"] else 1.0
        if d == 0:
            raise _bad(text, " (division by zero)")
        if not (math.isfinite(k) and math.isfinite(d)):
            raise _bad(text, " (too large)")
        value = k / d * period_s
        sign = period["sign"]
    elif seconds:
        value = float(seconds["x"])
        sign = seconds["sign"]
    else:
        raise _bad(text)
    if not math.isfinite(value):
        raise _bad(text, " (too large)")
    return -value if sign == "-" else value
