"""Servo calibration: the linear map between a foot distance L (mm) and a servo pulse (us), and its limits.

pulse_us = us0 + us_per_mm * (L_mm - mm0), allowed within [min_us, max_us] (inside 500..2500 us).
Channel 0 is the tail servo (pin D9, L1), channel 1 the head servo (pin D10, L2). A calibration file
is TOML with one table per servo; every key but `pin` and `max_mm_s` is required, `pin` must match
if given:

    [tail]            # pin 9, L1
    mm0 = 113.0       # the distance (mm) at which the servo gets us0
    us0 = 1500.0      # also the home pulse the firmware ramps from after power-up: within the limits
    us_per_mm = 20.0  # sign: which way the servo turns (the head servo is mirror-mounted: -20)
    min_us = 800.0
    max_us = 2200.0
    max_mm_s = 200.0  # optional: the fastest the servo moves its foot, mm/s (default below)
    jitter_us = 0.0   # optional: the servo's pulse-to-position jitter, +-us (the dynamic model's)
    backlash_mm = 0.0 # optional: the play of its gears and rack, mm (the dynamic model's)
    [head]            # pin 10, L2
    ...

The default speed limit, DEFAULT_MAX_MM_S = 200 mm/s, is a typical hobby servo (SG90, MG90S: 0.1 s
per 60 degrees unloaded, about 0.15 s loaded, i.e. 400 degrees/s) at 10 us of pulse per degree
through the default rack of 20 us/mm: 400 * 10 / 20 = 200 mm/s at the foot.

load() reads the given path, or gives DEFAULT (the CLI's --calibration also reads $SNAILCTL_CALIBRATION).
"""
import math
from dataclasses import asdict, dataclass

import numpy as np

from snailctl.errors import CalibrationError
from snailctl.textfile import read_toml


PULSE_MIN_US, PULSE_MAX_US = 500.0, 2500.0
NAMES = ("tail", "head")
PINS = (9, 10)
KEYS = ("mm0", "us0", "us_per_mm", "min_us", "max_us")
OPTIONAL_KEYS = ("max_mm_s", "jitter_us", "backlash_mm")
DEFAULT_MAX_MM_S = 200.0
MM0_MAX = 10_000.0                 # |mm0|: a foot distance beyond 10 m is a typo
US_PER_MM_RANGE = (0.1, 1000.0)    # |us_per_mm|: below, a 1000 us swing would take a 10 m rack
MAX_MM_S_MAX = 100_000.0
JITTER_US_MAX = 1000.0
BACKLASH_MM_MAX = 100.0
FILE_BYTES_MAX = 64 * 1024         # a calibration is a few hundred bytes: never read more than this


@dataclass(frozen=True)
class Channel:
    """One servo's calibration: pin, name, the linear map (mm0, us0, us_per_mm) and its pulse limits."""

    pin: int
    name: str
    mm0: float
    us0: float
    us_per_mm: float
    min_us: float
    max_us: float
    max_mm_s: float = DEFAULT_MAX_MM_S
    jitter_us: float = 0.0
    backlash_mm: float = 0.0


@dataclass(frozen=True)
class Calibration:
    """Both servos' calibration, channel 0 (tail, L1) then channel 1 (head, L2)."""

    channels: tuple

    def channel(self, ch):
        """The Channel for an index (0, 1) or a name ('tail', 'head')."""
        return self.channels[NAMES.index(ch) if isinstance(ch, str) else int(ch)]

    def mm_to_us(self, ch, mm):
        """The pulse in us that puts channel ch at distance mm (numpy-friendly, not clamped)."""
        c = self.channel(ch)
        return c.us0 + c.us_per_mm * (np.asarray(mm, dtype=float) - c.mm0)

    def us_to_mm(self, ch, us):
        """The distance in mm that pulse us gives on channel ch (numpy-friendly)."""
        c = self.channel(ch)
        return c.mm0 + (np.asarray(us, dtype=float) - c.us0) / c.us_per_mm

    def as_dict(self):
        return {"channels": [asdict(c) for c in self.channels]}


DEFAULT = Calibration((
    Channel(pin=9, name="tail", mm0=113.0, us0=1500.0, us_per_mm=20.0, min_us=800.0, max_us=2200.0),
    Channel(pin=10, name="head", mm0=113.0, us0=1500.0, us_per_mm=-20.0, min_us=800.0, max_us=2200.0),
))


def toml_text(value):
    """A value as TOML spells it, for sentences about a calibration file (true, "x", 1.5)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (int, float)):
        return f"{value:g}" if isinstance(value, float) or abs(value) < 10 ** 15 else "an integer too large"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return str(value)


def _number(where, name, key, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CalibrationError(f"{where}: {name}.{key} must be a finite number, not {toml_text(value)}.")
    try:
        number = float(value)
    except OverflowError:
        raise CalibrationError(f"{where}: {name}.{key} must be a finite number, not an integer too large.") from None
    if not math.isfinite(number):
        raise CalibrationError(f"{where}: {name}.{key} must be a finite number, not {toml_text(value)}.")
    return number


def _channel(where, index, table):
    name, pin = NAMES[index], PINS[index]
    if not isinstance(table, dict):
        raise CalibrationError(f"{where}: [{name}] must be a table of {', '.join(KEYS)}.")
    unknown = sorted(set(table) - set(KEYS) - set(OPTIONAL_KEYS) - {"pin"})
    if unknown:
        raise CalibrationError(f"{where}: [{name}] has an unknown key {unknown[0]!r} "
                               f"(keys: {', '.join(KEYS + OPTIONAL_KEYS)}).")
    if "pin" in table and (isinstance(table["pin"], bool) or table["pin"] != pin):
        raise CalibrationError(f"{where}: the {name} servo is on pin {pin}, not {toml_text(table['pin'])}.")
    values = {}
    for key in KEYS:
        if key not in table:
            raise CalibrationError(f"{where}: [{name}] is missing the key {key!r}.")
        values[key] = _number(where, name, key, table[key])
    values["max_mm_s"] = _number(where, name, "max_mm_s", table.get("max_mm_s", DEFAULT_MAX_MM_S))
    values["jitter_us"] = _number(where, name, "jitter_us", table.get("jitter_us", 0.0))
    values["backlash_mm"] = _number(where, name, "backlash_mm", table.get("backlash_mm", 0.0))
    if abs(values["mm0"]) > MM0_MAX:
        raise CalibrationError(f"{where}: {name}.mm0 must be within +-{MM0_MAX:g} mm, not {values['mm0']:g} mm.")
    lo, hi = US_PER_MM_RANGE
    if not lo <= abs(values["us_per_mm"]) <= hi:
        raise CalibrationError(f"{where}: {name}.us_per_mm must be {lo:g} to {hi:g} us/mm in size (either sign), "
                               f"not {values['us_per_mm']:g}.")
    if not PULSE_MIN_US <= values["min_us"] < values["max_us"] <= PULSE_MAX_US:
        raise CalibrationError(
            f"{where}: the {name} limits must satisfy {PULSE_MIN_US:g} <= min_us < max_us <= "
            f"{PULSE_MAX_US:g}, not {values['min_us']:g}..{values['max_us']:g} us.")
    if not values["min_us"] <= values["us0"] <= values["max_us"]:
        raise CalibrationError(f"{where}: {name}.us0 ({values['us0']:g} us, the home pulse) must lie within "
                               f"its limits {values['min_us']:g}..{values['max_us']:g} us.")
    if not 0 < values["max_mm_s"] <= MAX_MM_S_MAX:
        raise CalibrationError(f"{where}: {name}.max_mm_s must be above 0 and at most {MAX_MM_S_MAX:g} mm/s, "
                               f"not {values['max_mm_s']:g}.")
    for key, top, unit in (("jitter_us", JITTER_US_MAX, "us"), ("backlash_mm", BACKLASH_MM_MAX, "mm")):
        if not 0 <= values[key] <= top:
            raise CalibrationError(f"{where}: {name}.{key} must be from 0 to {top:g} {unit}, not {values[key]:g}.")
    return Channel(pin=pin, name=name, **values)


def channel_from_table(where, index, table):
    """The checked Channel `index` (0 tail, 1 head) of a [tail] or [head] table's values; CalibrationError if bad."""
    return _channel(where, index, table)


def from_dict(data, where="calibration"):
    """The Calibration for parsed TOML data ({'tail': {...}, 'head': {...}}); CalibrationError if invalid."""
    unknown = sorted(set(data) - set(NAMES))
    if unknown:
        raise CalibrationError(f"{where}: unknown table [{unknown[0]}] (use [tail] and [head]).")
    for name in NAMES:
        if name not in data:
            raise CalibrationError(f"{where}: the [{name}] table is missing.")
    return Calibration(tuple(_channel(where, i, data[name]) for i, name in enumerate(NAMES)))


def load(path=None):
    """The calibration from the TOML file `path`, or DEFAULT for None."""
    if path is None:
        return DEFAULT
    data = read_toml(path, "calibration file", FILE_BYTES_MAX, CalibrationError, "calibration_path")
    return from_dict(data, where=str(path))


def to_toml(calibration, comment=""):
    """A calibration file's text (what load() reads back to the same Calibration), `comment` lines on top."""
    lines = [f"# {line}" for line in comment.splitlines()]
    for channel in calibration.channels:
        lines += ["", f"[{channel.name}]", f"pin = {channel.pin}"]
        lines += [f"{key} = {float(getattr(channel, key))!r}" for key in KEYS + OPTIONAL_KEYS]
    return "\n".join(lines).lstrip("\n") + "\n"
