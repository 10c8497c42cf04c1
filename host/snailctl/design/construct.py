"""From a Mix (phases at constant rates, snailctl.design.programmes) to a gait the firmware plays exactly.

The phases run in some order, each for a whole number of 20 ms frames n_p (sum n_p = F, the cycle's
frames); F divides the table's 144 samples, so every phase boundary is a sample time k * cycle / 144 and
the table's straight lines between samples are the gait itself (snailctl.table.fidelity: no miss but the
rounding). Rounding w_p F to n_p changes the time fractions, so each phase's rate is rescaled by
w_p F / n_p: the lengths still return every cycle and the mean velocity is the Mix's. Then all rates are
scaled by one k <= 1 so that no rate exceeds its servo's speed, each length's travel fits its range and
(if given) the rates ramp across each phase boundary over as many frames as the acceleration limit needs
(a linear ramp centred on the boundary keeps the distance each pair of phases travels, so the lengths
still return), k then being the largest whose ramps fit their phases. Without ramps the gait's speed is
k times the Mix's.
"""
import itertools

import numpy as np

from snailctl.gait.knots import KnotGait
from snailctl.wire.defs import FRAME_S, TABLE_SAMPLES_MAX

CYCLE_FRAMES = tuple(f for f in range(2, TABLE_SAMPLES_MAX + 1) if TABLE_SAMPLES_MAX % f == 0)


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


def _half_ramps(r, n, accel, scale):
    """Frames each side of every phase boundary that a linear ramp of the rates (scaled by `scale`) needs to
    change by no more than accel x frame per frame; None if they do not fit the phases."""
    jump = np.abs(r - np.roll(r, 1, axis=0)).max(axis=1) * scale          # boundary b: before phase b
    half = np.ceil(jump / (2 * accel * FRAME_S) - 1e-9).astype(int)
    return half if np.all(half + np.roll(half, -1) <= n) else None


def _frame_rates(r, n, half):
    """(F, 2) the rate in each frame: phase p's rate, with a ramp of 2 * half[b] frames centred on each
    boundary b (rates linear in the frame's middle: the length each phase pair travels is kept)."""
    frames = int(n.sum())
    starts = np.concatenate([[0], np.cumsum(n)[:-1]])
    R = np.repeat(r, n, axis=0)
    for b, (s, h) in enumerate(zip(starts, half)):
        before = r[b - 1]
        for j in range(-h, h):
            R[(s + j) % frames] = before + (j + h + 0.5) / (2 * h) * (r[b] - before)
    return R


def build(vertices, weights, frames, order, limits, source="optimize", scale_max=1.0):
    """The KnotGait of phases at `vertices` (p, 2) for fractions `weights` in `order`, a cycle of `frames`
    frames, within `limits`; None if the phases do not fit the frames. The rates are scaled by at most
    scale_max (below 1: slower than the limits allow, for the efficiency objective's speed). With an
    acceleration limit the rates ramp across each boundary (a knot every frame), and the scale is the
    largest whose ramps fit their phases."""
    if len(weights) > frames:
        return None
    vertices, weights = np.asarray(vertices)[list(order)], np.asarray(weights)[list(order)]
    n = _frames(weights, frames)
    r = vertices * (weights * frames / n)[:, None]
    path = np.vstack([np.zeros(2), np.cumsum(r * (n * FRAME_S)[:, None], axis=0)])
    extent = path.max(axis=0) - path.min(axis=0)
    k = float(scale_max)
    for ch in (0, 1):
        top = np.abs(r[:, ch]).max()
        if top > 0:
            k = min(k, limits.speed_mm_s[ch] / top)
        if extent[ch] > 0:
            k = min(k, limits.range_mm[ch] / extent[ch])
    if limits.accel_mm_s2 is None:
        per_frame, knot_frames = r, np.concatenate([[0], np.cumsum(n)[:-1]])
    else:
        if _half_ramps(r, n, limits.accel_mm_s2, k) is None:
            lo, hi = 0.0, k
            for _ in range(60):
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if _half_ramps(r, n, limits.accel_mm_s2, mid) is not None else (lo, mid)
            k = lo
        if k <= 0:
            return None
        per_frame = _frame_rates(r, n, _half_ramps(r, n, limits.accel_mm_s2, k))
        knot_frames = np.arange(frames)
        path = np.vstack([np.zeros(2), np.cumsum(per_frame * FRAME_S, axis=0)])
        n = np.ones(frames, dtype=int)
    cycle_s = frames * FRAME_S
    lengths = k * np.vstack([np.zeros(2), np.cumsum(per_frame * (n * FRAME_S)[:, None], axis=0)])[:-1]
    times = knot_frames * (TABLE_SAMPLES_MAX // frames) * (cycle_s / TABLE_SAMPLES_MAX)
    centre = [(lo + hi) / 2 - (lengths[:, c].max() + lengths[:, c].min()) / 2
              for c, (lo, hi) in enumerate(zip(limits.lo_mm, limits.hi_mm))]
    return KnotGait(tuple(times), tuple(lengths[:, 0] + centre[0]), tuple(lengths[:, 1] + centre[1]), cycle_s,
                    "linear", source)
