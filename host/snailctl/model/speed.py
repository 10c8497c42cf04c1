"""The phase that walks at a given mean speed (--speed): the model inverted on the branch of phases from T/2
through 3T/4 to T, where the cosine-line drive goes from its fastest forward (+4A/3T at T/2) through standing
still (3T/4) to its fastest backward (-4A/3T at T). No I/O.

Va is sampled at BRANCH_POINTS phases across the branch (each a prediction of `phys`, the model the command uses);
the speed is bracketed between two neighbours and the phase found by bisection to PHASE_TOLERANCE of the period.
A speed outside the branch's reach is refused in one sentence that gives the reach.
"""
import math

from snailctl.errors import UsageError
from snailctl.gait.schedule import Gait, is_knot_gait
from snailctl.model import predictions

BRANCH_POINTS = 17
PHASE_TOLERANCE = 1e-9      # of the period: far below a table's 2^-24 of a sample
SPEED_MAX_MM_S = 1e6        # |--speed| above a km/s is a typo


def _va(gait, phase_s, phys):
    return predictions.predict(Gait(gait.waveform, gait.period_s, gait.amplitude_mm, gait.offset_mm, phase_s),
                               phys).va_mm_s


def check_speed_value(speed_mm_s):
    """`speed_mm_s` as a float if it is a finite number of at most SPEED_MAX_MM_S, else UsageError."""
    if isinstance(speed_mm_s, bool):
        raise UsageError(f"the speed must be a number of mm/s, not {speed_mm_s!r}.", "target_speed_mm_s")
    try:
        speed = float(speed_mm_s)
    except (TypeError, ValueError, OverflowError):
        raise UsageError(f"the speed must be a number of mm/s, not {speed_mm_s!r}.", "target_speed_mm_s") from None
    if not math.isfinite(speed) or abs(speed) > SPEED_MAX_MM_S:
        raise UsageError(f"the speed must be a finite number of mm/s, at most {SPEED_MAX_MM_S:g} either way, "
                         f"not {speed_mm_s!r}.", "target_speed_mm_s")
    return speed


def reach(gait, phys=predictions.Physics()):
    """(slowest, fastest) mean speed in mm/s on the branch T/2..T of `gait`'s period: its (backward, forward) reach."""
    vs = [_va(gait, phase, phys) for phase in _branch(gait)]
    return min(vs), max(vs)


def _branch(gait):
    T = gait.period_s
    return [T / 2 + k * (T / 2) / (BRANCH_POINTS - 1) for k in range(BRANCH_POINTS)]


def phase_for_speed(gait, speed_mm_s, phys=predictions.Physics()):
    """The phase in seconds, within [T/2, T], at which `gait` (a built-in waveform; its own phase is ignored) walks
    at a mean speed of speed_mm_s (negative: backward) in the model `phys`; UsageError beyond its reach."""
    speed = check_speed_value(speed_mm_s)
    if is_knot_gait(gait):
        raise UsageError("--speed picks the phase of a built-in waveform (cosine-line or cosine): give a gait "
                         "file's L2 delay with --phase instead.", "target_speed_mm_s")
    phases = _branch(gait)
    vs = [_va(gait, phase, phys) for phase in phases]
    lo, hi = min(vs), max(vs)
    slack = 1e-9 * max(abs(lo), abs(hi), 1e-12)
    if not lo - slack <= speed <= hi + slack:
        raise UsageError(
            f"{_mm_s(speed)} is beyond this gait's reach: at T = {gait.period_s:g} s the {gait.waveform} drive walks "
            f"from {_mm_s(lo)} to {_mm_s(hi)} over the phases T/2 to T.", "target_speed_mm_s")
    speed = min(max(speed, lo), hi)
    for k in range(len(phases) - 1):     # the first neighbours that bracket the speed
        a, b = vs[k] - speed, vs[k + 1] - speed
        if a == 0:
            return phases[k]
        if a * b <= 0:
            return _bisect(gait, phys, speed, phases[k], phases[k + 1], a)
    return phases[min(range(len(vs)), key=lambda k: abs(vs[k] - speed))]


def _bisect(gait, phys, speed, left, right, f_left):
    tolerance = PHASE_TOLERANCE * gait.period_s
    while right - left > tolerance:
        mid = (left + right) / 2
        f_mid = _va(gait, mid, phys) - speed
        if f_mid == 0:
            return mid
        if (f_mid > 0) == (f_left > 0):
            left, f_left = mid, f_mid
        else:
            right = mid
    return (left + right) / 2


def _mm_s(x):
    return f"{x:+.4g} mm/s" if x else "0 mm/s"
