"""From a Mix (phases at constant rates, snailctl.design.programmes) to a gait the firmware plays exactly.

The phases run in some order, each for a whole number of 20 ms frames n_p (sum n_p = F, the cycle's
frames); F divides the table's 144 samples, so every phase boundary is a sample time k * cycle / 144 and
the table's straight lines between samples are the gait itself (snailctl.gait.knot_table: no miss but the
rounding). Rounding w_p F to n_p changes the time fractions, so each phase's rate is rescaled by
w_p F / n_p: the lengths still return every cycle and the mean velocity is the Mix's. Then all rates are
scaled by one k <= 1 so that no rate exceeds its servo's speed, each length's travel fits its range and
(if given) the slope changes stay within the acceleration limit; the speed of the gait is k times the Mix's.
"""
import itertools

import numpy as np

from snailctl.gait.knots import KnotGait
from snailctl.wire.defs import FRAME_S

TABLE_SAMPLES = 144
CYCLE_FRAMES = tuple(f for f in range(2, TABLE_SAMPLES + 1) if TABLE_SAMPLES % f == 0)


def _frames(weights, total):
    """Whole frames per phase, at least 1 each, summing to `total` (largest remainders)."""
    raw = np.asarray(weights) * total
    n = np.maximum(np.floor(raw).astype(int), 1)
    while n.sum() > total:
        n[np.argmax(n - raw)] -= 1
    for i in np.argsort(-(raw - n))[: total - n.sum()]:
        n[i] += 1
    return n


def orders(count):
    """The cyclic orders of `count` phases (the first fixed; a cycle can start anywhere)."""
    return [(0,) + p for p in itertools.permutations(range(1, count))]


def build(vertices, weights, frames, order, limits, source="optimize", scale_max=1.0):
    """The KnotGait of phases at `vertices` (p, 2) for fractions `weights` in `order`, a cycle of `frames`
    frames, within `limits`; None if the phases do not fit the frames. The rates are scaled by at most
    scale_max (below 1: slower than the limits allow, for the efficiency objective's speed)."""
    if len(weights) > frames:
        return None
    vertices, weights = np.asarray(vertices)[list(order)], np.asarray(weights)[list(order)]
    n = _frames(weights, frames)
    r = vertices * (weights * frames / n)[:, None]
    steps = r * (n * FRAME_S)[:, None]                                   # length change of each phase, mm
    path = np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])
    extent = path.max(axis=0) - path.min(axis=0)
    k = float(scale_max)
    for ch in (0, 1):
        top = np.abs(r[:, ch]).max()
        if top > 0:
            k = min(k, limits.speed_mm_s[ch] / top)
        if extent[ch] > 0:
            k = min(k, limits.range_mm[ch] / extent[ch])
    if limits.accel_mm_s2 is not None:
        jump = np.abs(r - np.roll(r, 1, axis=0)) / ((n + np.roll(n, 1)) * FRAME_S / 2)[:, None]
        if jump.max() > 0:
            k = min(k, limits.accel_mm_s2 / jump.max())
    cycle_s = frames * FRAME_S
    boundary = np.concatenate([[0], np.cumsum(n)[:-1]]) * (TABLE_SAMPLES // frames)
    times = boundary * (cycle_s / TABLE_SAMPLES)
    lengths = k * path[:-1]
    centre = [(lo + hi) / 2 - k * (path[:, c].max() + path[:, c].min()) / 2
              for c, (lo, hi) in enumerate(zip(limits.lo_mm, limits.hi_mm))]
    return KnotGait(tuple(times), tuple(lengths[:, 0] + centre[0]), tuple(lengths[:, 1] + centre[1]), cycle_s,
                    "linear", source)
