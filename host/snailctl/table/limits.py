"""What a calibration allows a gait, before any table is built: every pulse within a servo's limits, and no
servo asked to move faster than its max_mm_s; each refused in one sentence (LimitError).

Apart from snailctl.table.build so that `predict`, which checks the speed, loads no table builder.
"""
import math

from snailctl.errors import LimitError
from snailctl.gait.schedule import is_knot_gait

_TOLERANCE_US = 1e-9


def _num(x):
    """A number for a sentence: at most one decimal, no trailing zeros."""
    return f"{x:.1f}".rstrip("0").rstrip(".")


def _extremes(gait):
    """Per channel, (L, t) at the schedule's largest and smallest distance."""
    if is_knot_gait(gait):
        return gait.extremes()
    a, b, phi, half = gait.amplitude_mm, gait.offset_mm, gait.phase_s, gait.period_s / 2
    return (((b + a, 0.0), (b - a, half)),
            ((b + a, phi), (b - a, math.fmod(phi + half, gait.cycle_s))))


def check_limits(gait, calibration):
    """Raise LimitError naming the worst excursion if the schedule leaves a channel's pulse limits."""
    worst = None
    for ch, points in enumerate(_extremes(gait)):
        c = calibration.channel(ch)
        for length_mm, t_s in points:
            us = float(calibration.mm_to_us(ch, length_mm))
            for excess, side, limit in ((us - c.max_us, "above", c.max_us), (c.min_us - us, "below", c.min_us)):
                if excess > _TOLERANCE_US and (worst is None or excess > worst[0]):
                    worst = (excess, c.name, us, ch, length_mm, t_s, side, limit)
    if worst:
        excess, name, us, ch, length_mm, t_s, side, limit = worst
        raise LimitError(
            f"the {name} servo would need {_num(us)} us at L{ch + 1} = {_num(length_mm)} mm "
            f"(t = {t_s:.2f} s), {_num(excess)} us {side} its {_num(limit)} us limit.")


def fastest_rate_mm_s(gait):
    """(tail, head): the fastest |dL/dt| the schedule asks of each servo, mm/s (the cosine's 2 pi A / T)."""
    if is_knot_gait(gait):
        return gait.fastest_rates_mm_s()
    rate = gait.amplitude_mm * 2 * math.pi / gait.period_s
    return rate, rate


def check_speed(gait, calibration):
    """Raise LimitError if the schedule asks a servo to move faster than its calibrated max_mm_s."""
    for ch, rate in enumerate(fastest_rate_mm_s(gait)):
        c = calibration.channel(ch)
        if rate > c.max_mm_s * (1 + 1e-12):
            if is_knot_gait(gait):
                raise LimitError(
                    f"the {c.name} servo would have to move L{ch + 1} at {_num(rate)} mm/s in {gait.source}, "
                    f"faster than its {_num(c.max_mm_s)} mm/s limit (max_mm_s in the calibration): use a cycle of "
                    f"at least {gait.cycle_s * rate / c.max_mm_s:.4g} s, or --ignore-speed-limit to try it anyway.")
            slowest_s = gait.amplitude_mm * 2 * math.pi / c.max_mm_s
            raise LimitError(
                f"the {c.name} servo would have to move L{ch + 1} at {_num(rate)} mm/s, faster than its "
                f"{_num(c.max_mm_s)} mm/s limit (max_mm_s in the calibration): use a period of at least "
                f"{slowest_s:.3g} s or a smaller amplitude, or --ignore-speed-limit to try it anyway.")
