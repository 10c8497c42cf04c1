"""Servo calibration: the linear map between a foot distance L (mm) and a servo pulse (us), and its limits.

pulse_us = us0 + us_per_mm * (L_mm - mm0), allowed within [min_us, max_us] (inside 500..2500 us).
Channel 0 is the tail servo (pin D9, L1), channel 1 the head servo (pin D10, L2). A calibration file
is TOML with one table per servo; every key but `pin` is required, `pin` must match if given:

    [tail]            # pin 9, L1
    mm0 = 113.0       # the distance (mm) at which the servo gets us0
    us0 = 1500.0      # also the home pulse the firmware ramps from after power-up
    us_per_mm = 20.0  # sign: which way the servo turns (the head servo is mirror-mounted: -20)
    min_us = 800.0
    max_us = 2200.0
    [head]            # pin 10, L2
    ...

load() reads the given path, else the file named by $SNAILCTL_CALIBRATION, else uses DEFAULT.
"""
import math
import os
from dataclasses import asdict, dataclass

import numpy as np

from snailctl.errors import CalibrationError

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

ENV_VAR = "SNAILCTL_CALIBRATION"
PULSE_MIN_US, PULSE_MAX_US = 500.0, 2500.0
NAMES = ("tail", "head")
PINS = (9, 10)
KEYS = ("mm0", "us0", "us_per_mm", "min_us", "max_us")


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


def _channel(where, index, table):
    name, pin = NAMES[index], PINS[index]
    if not isinstance(table, dict):
        raise CalibrationError(f"{where}: [{name}] must be a table of {', '.join(KEYS)}.")
    unknown = sorted(set(table) - set(KEYS) - {"pin"})
    if unknown:
        raise CalibrationError(f"{where}: [{name}] has an unknown key {unknown[0]!r} (keys: {', '.join(KEYS)}).")
    if "pin" in table and (isinstance(table["pin"], bool) or table["pin"] != pin):
        raise CalibrationError(f"{where}: the {name} servo is on pin {pin}, not {table['pin']!r}.")
    values = {}
    for key in KEYS:
        if key not in table:
            raise CalibrationError(f"{where}: [{name}] is missing the key {key!r}.")
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise CalibrationError(f"{where}: {name}.{key} must be a finite number, not {value!r}.")
        values[key] = float(value)
    if values["us_per_mm"] == 0:
        raise CalibrationError(f"{where}: {name}.us_per_mm must not be 0.")
    if not PULSE_MIN_US <= values["min_us"] < values["max_us"] <= PULSE_MAX_US:
        raise CalibrationError(
            f"{where}: the {name} limits must satisfy {PULSE_MIN_US:g} <= min_us < max_us <= "
            f"{PULSE_MAX_US:g}, not {values['min_us']:g}..{values['max_us']:g} us.")
    return Channel(pin=pin, name=name, **values)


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
    """The calibration from `path`, else from $SNAILCTL_CALIBRATION, else DEFAULT."""
    path = path if path is not None else os.environ.get(ENV_VAR) or None
    if path is None:
        return DEFAULT
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as e:
        raise CalibrationError(f"cannot read the calibration file {path}: {e.strerror or e}.") from None
    except tomllib.TOMLDecodeError as e:
        raise CalibrationError(f"the calibration file {path} is not valid TOML: {e}.") from None
    return from_dict(data, where=str(path))
