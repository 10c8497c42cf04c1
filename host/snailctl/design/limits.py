"""What a designed gait must respect: each servo's length range (the calibration's pulse limits), speed
(max_mm_s) and, if given, acceleration."""
import math
from dataclasses import dataclass

from snailctl.errors import UsageError

MARGIN_US = 1.0   # kept from each pulse limit: a built-in table's pre-correction reaches 0.2 us past its extremes


@dataclass(frozen=True)
class Limits:
    """Per channel (tail, head): lengths lo_mm..hi_mm, |dL/dt| <= speed_mm_s; accel_mm_s2 None or a bound."""

    lo_mm: tuple
    hi_mm: tuple
    speed_mm_s: tuple
    accel_mm_s2: float = None

    @property
    def range_mm(self):
        return tuple(h - lo for lo, h in zip(self.lo_mm, self.hi_mm))


def check_accel(accel_mm_s2):
    """The acceleration limit in mm/s^2: None, or a finite number above 0 (UsageError otherwise)."""
    if accel_mm_s2 is None:
        return None
    if isinstance(accel_mm_s2, bool) or not isinstance(accel_mm_s2, (int, float)) \
            or not 0 < accel_mm_s2 < math.inf:
        raise UsageError(f"the acceleration limit must be a finite number of mm/s^2 above 0, not {accel_mm_s2!r}.", "accel_mm_s2")
    return float(accel_mm_s2)


def from_calibration(calibration, accel_mm_s2=None, margin_us=MARGIN_US):
    """The Limits of a calibration: its pulse range less margin_us each side, its servos' max_mm_s."""
    lo, hi = [], []
    for ch, c in enumerate(calibration.channels):
        ends = sorted(float(calibration.us_to_mm(ch, us)) for us in (c.min_us + margin_us, c.max_us - margin_us))
        lo.append(ends[0])
        hi.append(ends[1])
    return Limits(tuple(lo), tuple(hi), tuple(float(c.max_mm_s) for c in calibration.channels),
                  check_accel(accel_mm_s2))
