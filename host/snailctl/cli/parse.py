"""Command-line text into the values the core takes: times with their units, numbers, comma lists.

Only reading happens here; the core checks the values (a period above 0, a whole number of cycles) and
says so in its own sentence. Each error carries the core's field name, so that the one error handler
(snailctl.cli.app) names the option, or the environment variable, the text came from.
"""
import math
import re

from snailctl.errors import UsageError
from snailctl.gait.phase import read_seconds
from snailctl.textfile import shown_path


def _shown(text):
    """Text as a sentence quotes it: its repr, shortened when long."""
    return shown_path(repr(text))


def number(text, name, field):
    """The finite float of `text` ('29', '1e3'); a number given as such is passed on for the core to check.
    UsageError("the <name> must be a (finite) number, not '<text>'.", field) otherwise."""
    if not isinstance(text, str):
        return text
    try:
        value = float(text)
    except ValueError:
        raise UsageError(f"the {name} must be a number, not {_shown(text)}.", field) from None
    if not math.isfinite(value):
        raise UsageError(f"the {name} must be a finite number, not {_shown(text)}.", field)
    return value


def _seconds(text):
    """The seconds of `text` (10, 10s, 10 s, 500ms, 1e999: inf), or None if it is not a time."""
    value = read_seconds(text)
    if value is not None:
        return value
    try:
        return float(text)   # nan, inf
    except ValueError:
        return None


def speed(text, name, field):
    """A speed typed with or without its unit (-3, -3mm/s, 2.5 mm/s) in mm/s; a number given as such is passed on.
    UsageError("the <name> must be a (finite) number of mm/s, not '<text>'.", field) otherwise."""
    if not isinstance(text, str):
        return text
    compact = re.sub(r"\s+", "", text)
    compact = compact[:-4] if compact.endswith("mm/s") else compact
    try:
        value = float(compact)
    except ValueError:
        raise UsageError(f"the {name} must be a number of mm/s (-3 or -3mm/s), not {_shown(text)}.", field) from None
    if not math.isfinite(value):
        raise UsageError(f"the {name} must be a finite number of mm/s, not {_shown(text)}.", field)
    return value


def seconds(text, name, field):
    """A time typed with or without its unit (10, 10s, 10 s, 500ms) in seconds; a number given as such is
    passed on. UsageError("the <name> must be a (finite) number, not '<text>'.", field) otherwise."""
    if not isinstance(text, str):
        return text
    value = _seconds(text)
    if value is None:
        raise UsageError(f"the {name} must be a number, not {_shown(text)}.", field)
    if not math.isfinite(value):
        raise UsageError(f"the {name} must be a finite number, not {_shown(text)}.", field)
    return value


def seconds_list(text, name, field):
    """The times of a comma-separated list ('0.5,1,2s'), each read as seconds() reads one (the core checks
    their values); UsageError if an item is not a time."""
    values = tuple(_seconds(item) for item in str(text).split(","))
    if None in values:
        raise UsageError(f"the {name} must be numbers of seconds separated by commas, not {_shown(text)}.", field)
    return values


def names(text):
    """The names of a comma-separated list ('mu_backward, jitter_us'), blanks dropped."""
    return tuple(n.strip() for n in str(text).split(",") if n.strip())
