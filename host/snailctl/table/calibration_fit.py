"""A servo's calibration from measurements: the foot distance L (mm) measured at three or more pulses, fitted
by least squares (numpy) to us = us0 + us_per_mm * (L - mm0), with its residual and uncertainties; the usable
range from the ends the user marked. No I/O: `snailctl calibrate` jogs the servos and asks.

mm0 is the mean measured L (rounded to 0.1 mm), us0 the fitted pulse there; us_per_mm's sign is the servo's
direction. The uncertainties are the least-squares standard errors sqrt(diag(s^2 (A^T A)^-1)), s^2 the
residual variance over m - 2 degrees of freedom (0 with exactly three points on a line: none then).
"""
import math
from dataclasses import dataclass

import numpy as np

from snailctl.errors import CalibrationError
from snailctl.table import calibration as calib

POINTS_MIN = 3
POINTS_MAX = 100
MM_RANGE = (0.0, calib.MM0_MAX)      # a measured length: above 0 and at most 10 m


@dataclass(frozen=True)
class ChannelFit:
    """What the points of one servo give: the channel, the residual RMS (us) and the standard uncertainties."""

    channel: calib.Channel
    points: int
    residual_rms_us: float
    us0_sigma_us: float        # None with no degree of freedom left (exactly POINTS_MIN points... see above)
    us_per_mm_sigma: float

    def as_dict(self):
        return {"name": self.channel.name, "points": self.points, "mm0": self.channel.mm0, "us0": self.channel.us0,
                "us_per_mm": self.channel.us_per_mm, "min_us": self.channel.min_us, "max_us": self.channel.max_us,
                "residual_rms_us": self.residual_rms_us, "us0_sigma_us": self.us0_sigma_us,
                "us_per_mm_sigma": self.us_per_mm_sigma}


def check_length(mm, name):
    """A measured length in mm: a finite number above 0 and at most MM_RANGE[1] (CalibrationError otherwise)."""
    if isinstance(mm, bool) or not isinstance(mm, (int, float)) or not math.isfinite(mm) \
            or not MM_RANGE[0] < mm <= MM_RANGE[1]:
        raise CalibrationError(f"a measured length of the {name} servo must be above 0 and at most "
                               f"{MM_RANGE[1]:g} mm, not {mm!r} mm.", "measure")
    return float(mm)


def fit_channel(start, points, ends_us=()):
    """The ChannelFit of servo `start` (its Channel: pin, name, max_mm_s and the limits kept unless the user
    marked ends) from points [(pulse_us, measured_mm), ...] and the marked ends of its usable range (pulses);
    CalibrationError in one sentence if too few, not monotonic, or the range is not one."""
    name = start.name
    if len(points) < POINTS_MIN:
        raise CalibrationError(f"the {name} servo has {len(points)} measured point{'' if len(points) == 1 else 's'}: "
                               f"measure L at {POINTS_MIN} or more pulses (`measure 121.5mm` after each jog).",
                               "points")
    if len(points) > POINTS_MAX:
        raise CalibrationError(f"the {name} servo has {len(points)} measured points: at most {POINTS_MAX}.", "points")
    pulses = np.array([p for p, _ in points], dtype=float)
    lengths = np.array([check_length(mm, name) for _, mm in points], dtype=float)
    order = np.argsort(pulses, kind="stable")
    pulses, lengths = pulses[order], lengths[order]
    if np.any(np.diff(pulses) == 0):
        twice = pulses[1:][np.diff(pulses) == 0][0]
        raise CalibrationError(f"the {name} servo was measured twice at {twice:g} us: measure each pulse once.",
                               "points")
    steps = np.sign(np.diff(lengths))
    if not (np.all(steps > 0) or np.all(steps < 0)):
        k = int(np.flatnonzero((steps != steps[0]) | (steps == 0))[0]) + 1
        raise CalibrationError(f"the {name} servo's lengths are not monotonic in its pulse ({lengths[k - 1]:g} mm at "
                               f"{pulses[k - 1]:g} us, then {lengths[k]:g} mm at {pulses[k]:g} us): measure again.",
                               "points")
    mm0 = round(float(lengths.mean()), 1)
    design = np.stack([np.ones_like(lengths), lengths - mm0], axis=1)
    (us0, us_per_mm), *_ = np.linalg.lstsq(design, pulses, rcond=None)
    residual = pulses - design @ np.array([us0, us_per_mm])
    dof = len(points) - 2
    rms = float(math.sqrt(residual @ residual / len(points)))
    sigmas = (None, None)
    if dof > 0:
        cov = (residual @ residual / dof) * np.linalg.inv(design.T @ design)
        sigmas = tuple(float(math.sqrt(max(v, 0.0))) for v in np.diag(cov))
    if ends_us:
        low, high = float(min(ends_us)), float(max(ends_us))
        if len(set(ends_us)) < 2:
            raise CalibrationError(f"the {name} servo's usable range needs two different ends, not {low:g} us alone "
                                   "(`end` at each).", "ends")
    else:
        low, high = start.min_us, start.max_us
    if not low <= us0 <= high:
        raise CalibrationError(f"the {name} servo's fitted pulse at {mm0:g} mm, {us0:.1f} us, lies outside its usable "
                               f"range {low:g}..{high:g} us: mark the range's ends around the measured points.", "ends")
    values = {"mm0": mm0, "us0": round(float(us0), 3), "us_per_mm": round(float(us_per_mm), 5), "min_us": low,
              "max_us": high, "max_mm_s": start.max_mm_s, "jitter_us": start.jitter_us,
              "backlash_mm": start.backlash_mm}
    channel = calib.channel_from_table(f"the {name} servo's measurements", calib.NAMES.index(name), values)
    return ChannelFit(channel, len(points), rms, *sigmas)


@dataclass(frozen=True)
class Done:
    """The calibration the measurements give, and each servo's ChannelFit."""

    calibration: calib.Calibration
    fits: tuple

    @property
    def points(self):
        return sum(f.points for f in self.fits)


class Measurements:
    """What a calibration session has measured: (pulse, L) points and marked range ends, a servo each."""

    def __init__(self, start):
        self.start = start
        self.points = {name: [] for name in calib.NAMES}
        self.ends = {name: [] for name in calib.NAMES}

    def measure(self, servo, pulse_us, mm):
        """Record L = mm at pulse_us (a pulse measured again replaces its point); the servo's point count."""
        mm = check_length(mm, servo)
        kept = [(p, m) for p, m in self.points[servo] if p != pulse_us]
        if len(kept) >= POINTS_MAX:
            raise CalibrationError(f"the {servo} servo has {POINTS_MAX} measured points already: the most it takes.",
                                   "points")
        self.points[servo] = kept + [(float(pulse_us), mm)]
        return len(self.points[servo])

    def mark_end(self, servo, pulse_us):
        """Mark pulse_us as an end of the servo's usable range (the last two marks are its ends)."""
        self.ends[servo] = (self.ends[servo] + [float(pulse_us)])[-2:]

    def done(self):
        """The Done of both servos' points (CalibrationError naming the servo if one falls short)."""
        fits = tuple(fit_channel(self.start.channel(name), self.points[name], tuple(self.ends[name]))
                     for name in calib.NAMES)
        return Done(calib.Calibration(tuple(f.channel for f in fits)), fits)
