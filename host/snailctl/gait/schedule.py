"""The actuation schedules of Table I of the paper (cosine-line and pure cosine): L1, L2 in mm over time.

Cosine-line (cycle 3T/2): L1(t) = A cos(2 pi t / T) + B for t in [0, T), A + B for t in [T, 3T/2);
L2(t) = L1(t - phi), the same shape started at phi and wrapped within the cycle.
Pure cosine (cycle T): L1(t) = A cos(2 pi t / T) + B, L2(t) = A cos(2 pi (t - phi) / T) + B.
Defaults A = 29 mm, B = 113 mm, T = 10 s, phi = T/2. Every time and phase is in seconds; a phase
outside [0, cycle) wraps modulo the cycle (a negative phase -x is the phase cycle - x).
"""
import math
from dataclasses import dataclass

import numpy as np

from snailctl.errors import UsageError
from snailctl.gait.waveforms import WAVEFORMS

PERIOD_MAX_S = 1e6            # about 11 days: longer is a typo
LENGTH_MAX_MM = 10_000.0      # an amplitude or offset of 10 m is a typo


def cycle_of(waveform, period_s):
    """The schedule's cycle in seconds: 3T/2 for cosine-line, T for pure cosine."""
    return 1.5 * period_s if waveform == "cosine-line" else period_s


def shape_at(waveform, period_s, amplitude_mm, offset_mm, t):
    """(L, dL/dt) of the L1 shape at times t (any shape, wrapped modulo the cycle), in mm and mm/s."""
    t = np.asarray(t, dtype=float)
    omega = 2.0 * math.pi / period_s
    u = np.mod(t, cycle_of(waveform, period_s))
    length_mm = amplitude_mm * np.cos(omega * u) + offset_mm
    rate_mm_s = -amplitude_mm * omega * np.sin(omega * u)
    if waveform == "cosine-line":
        on_cosine = u < period_s
        length_mm = np.where(on_cosine, length_mm, amplitude_mm + offset_mm)
        rate_mm_s = np.where(on_cosine, rate_mm_s, 0.0)
    return length_mm, rate_mm_s


_FIELDS = {"period": "period_s", "amplitude": "amplitude_mm", "offset": "offset_mm", "phase": "phase_s"}


def _number(name, value):
    field = _FIELDS[name]
    if isinstance(value, bool):
        raise UsageError(f"the {name} must be a number, not {value!r}.", field)
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise UsageError(f"the {name} must be a number, not {value!r}.", field) from None
    if not math.isfinite(number):
        raise UsageError(f"the {name} must be a finite number, not {value!r}.", field)
    return number


@dataclass(frozen=True)
class Gait:
    """One schedule: waveform, period T, amplitude A, offset B and the phase phi of L2 behind L1."""

    waveform: str
    period_s: float = 10.0
    amplitude_mm: float = 29.0
    offset_mm: float = 113.0
    phase_s: float = None

    def __post_init__(self):
        if self.waveform not in WAVEFORMS:
            raise UsageError(f"unknown waveform {self.waveform!r}: use one of {', '.join(WAVEFORMS)}.", "waveform")
        period_s = _number("period", self.period_s)
        if period_s <= 0:
            raise UsageError(f"the period must be above 0 s, not {period_s:g} s.", "period_s")
        if period_s > PERIOD_MAX_S:
            raise UsageError(f"the period must be at most {PERIOD_MAX_S:g} s, not {period_s:g} s.", "period_s")
        amplitude_mm = _number("amplitude", self.amplitude_mm)
        if amplitude_mm < 0:
            raise UsageError(f"the amplitude must be 0 mm or more, not {amplitude_mm:g} mm.", "amplitude_mm")
        offset_mm = _number("offset", self.offset_mm)
        for name, value in (("amplitude", amplitude_mm), ("offset", offset_mm)):
            if abs(value) > LENGTH_MAX_MM:
                raise UsageError(f"the {name} must be at most {LENGTH_MAX_MM:g} mm, not {value:g} mm.", _FIELDS[name])
        if offset_mm - amplitude_mm <= 0:
            raise UsageError(
                f"the offset ({offset_mm:g} mm) must exceed the amplitude ({amplitude_mm:g} mm), "
                "or the feet would collide.", "offset_mm")
        phase_s = period_s / 2 if self.phase_s is None else _number("phase", self.phase_s)
        cycle_s = cycle_of(self.waveform, period_s)
        phase_s = math.fmod(phase_s, cycle_s)
        if phase_s < 0:
            phase_s += cycle_s
        if phase_s >= cycle_s:
            phase_s = 0.0
        for name, value in (("period_s", period_s), ("amplitude_mm", amplitude_mm),
                            ("offset_mm", offset_mm), ("phase_s", phase_s)):
            object.__setattr__(self, name, value)

    @classmethod
    def make(cls, waveform="cosine-line", **kwargs):
        """The validated gait (UsageError for a bad value); same as Gait(...)."""
        return cls(waveform, **kwargs)

    @property
    def cycle_s(self):
        return cycle_of(self.waveform, self.period_s)

    def _shape(self, t):
        return shape_at(self.waveform, self.period_s, self.amplitude_mm, self.offset_mm, t)

    def lengths(self, t):
        """(L1, L2) in mm at times t in seconds (numpy, any shape, wrapped modulo the cycle)."""
        t = np.asarray(t, dtype=float)
        return self._shape(t)[0], self._shape(t - self.phase_s)[0]

    def rates(self, t):
        """(dL1/dt, dL2/dt) in mm/s at times t in seconds."""
        t = np.asarray(t, dtype=float)
        return self._shape(t)[1], self._shape(t - self.phase_s)[1]


def is_knot_gait(gait):
    """True for a gait from knots (snailctl.gait.knots.KnotGait), False for a built-in Gait: the two kinds of
    gait (decided here, so that a module that only asks does not load the knots)."""
    return not isinstance(gait, Gait)
