"""The best cosine-line gait under the same limits: the largest amplitude the ranges allow, the fastest
period the servos allow (2 pi A / T <= speed and, if given, A (2 pi / T)^2 <= acceleration) and the best
phase (the fastest, or for efficiency the least energy per mm among the phases that walk forward)."""
import math

from snailctl.gait.schedule import Gait

PHASES = 361        # k * cycle / 360, both ends: T/2 (k = 120) is among them
DYNAMIC_PHASES = 25  # k * cycle / 24: T/2 is k = 8


def fastest_cosine_line(limits, phase_s=None):
    """The cosine-line Gait of the largest amplitude and shortest period within `limits` (phase T/2 unless
    given)."""
    lo, hi = max(limits.lo_mm), min(limits.hi_mm)
    amplitude, offset = (hi - lo) / 2, (hi + lo) / 2
    period = 2 * math.pi * amplitude / min(limits.speed_mm_s) * (1 + 1e-12)
    if limits.accel_mm_s2 is not None:
        period = max(period, 2 * math.pi * math.sqrt(amplitude / limits.accel_mm_s2) * (1 + 1e-12))
    return Gait("cosine-line", period, amplitude, offset, period / 2 if phase_s is None else phase_s)


def _score(pred, objective):
    if objective == "speed":
        return pred.va_mm_s
    return -pred.pa_mw / pred.va_mm_s if pred.va_mm_s > 1e-9 else -math.inf


def best_cosine_line(limits, objective, sweep):
    """(gait, prediction): the fastest cosine-line at its best phase for `objective`; sweep(gait, points)
    gives the model's predictions at `points` equidistant phases."""
    gait = fastest_cosine_line(limits)
    preds = sweep(gait)
    best = max(range(len(preds)), key=lambda i: (_score(preds[i], objective), -abs(preds[i].phase_s - gait.phase_s)))
    pred = preds[best]
    return Gait("cosine-line", gait.period_s, gait.amplitude_mm, gait.offset_mm, pred.phase_s), pred

