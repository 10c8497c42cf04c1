"""Read a phase difference as written ("T/2", "3T/4", "0.5T", "1.25*T", "2.5s", "2.5"; --phase and the phases
of a protocol file) in seconds.

Forms (whitespace anywhere, T or t, optional leading sign):
  [k][*]T[/d]   a multiple of the period T: T, T/2, 3T/4, 0.5T, 1.25*T, 3*T/4
  x[s|ms]       seconds: 2.5s, 2.5, 0, 500ms
The result is not wrapped here (parse_phase does not know the waveform's cycle); Gait wraps any
phase, negative or beyond the cycle, modulo the cycle: -T/4 of a cosine-line gait is 5T/4.
"""
import math
import re

from snailctl.errors import UsageError

_NUMBER = r"(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
_PERIOD_FORM = re.compile(
    rf"(?P<sign>[+-]?)(?:(?P<k>{_NUMBER})\*?)?[tT](?:/(?P<d>{_NUMBER}))?")
_SECONDS_FORM = re.compile(rf"(?P<sign>[+-]?)(?P<x>{_NUMBER})(?P<unit>s|ms)?")
_UNIT_S = {None: 1.0, "s": 1.0, "ms": 1e-3}

FORMS = "T/2, 3T/4, 0.5T, 1.25*T, T, or a time like 2.5s, 2.5 or 500ms"


def read_seconds(text):
    """The seconds of a time written 2.5, 2.5s, 2.5 s or 500ms (1e999: inf), or None for any other text."""
    match = _SECONDS_FORM.fullmatch(re.sub(r"\s+", "", text))
    if not match:
        return None
    value = float(match["x"]) * _UNIT_S[match["unit"]]
    return -value if match["sign"] == "-" else value


def _bad(text, why=""):
    return UsageError(f"cannot read the phase {text!r}{why}: write it like {FORMS}.", "phase_s")


def parse_phase(text: str, period_s: float) -> float:
    """The phase in seconds (unwrapped) for `text`, with period T = period_s; UsageError otherwise."""
    if not isinstance(text, str):
        raise _bad(str(text))
    compact = re.sub(r"\s+", "", text)
    period = _PERIOD_FORM.fullmatch(compact)
    if period:
        k = float(period["k"]) if period["k"] else 1.0
        d = float(period["d"]) if period["d"] else 1.0
        if d == 0:
            raise _bad(text, " (division by zero)")
        if not (math.isfinite(k) and math.isfinite(d)):
            raise _bad(text, " (too large)")
        value = k / d * period_s
        sign = period["sign"]
    else:
        value = read_seconds(compact)
        if value is None:
            raise _bad(text)
        sign = ""
    if not math.isfinite(value):
        raise _bad(text, " (too large)")
    return -value if sign == "-" else value
