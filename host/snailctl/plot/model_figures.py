"""Figures of the model alone: the schedule and the feet over time (Fig. 3-5), Va and Pa against phi (Fig. 6).

Each plotted line carries a gid naming what it shows (`L1`, `foot1`, `va`, ...), so a test can
compare its data with the model's.
"""
import math
import pathlib

import numpy as np

from snailctl.gait import gaitfile
from snailctl.model import quasistatic as model
from snailctl.plot.canvas import FEET_COLOURS, SERIES_COLOURS, ZERO_LINE, figure, legend_outside

SAMPLES_PER_CYCLE = 600
POLAR_POINTS = 240


def schedule_data(gait, cycles=1, samples_per_cycle=SAMPLES_PER_CYCLE):
    """(t, L1, L2, (x1, x2, x3)) sampled over `cycles` cycles: the schedule and the model's feet."""
    t = np.linspace(0.0, cycles * gait.cycle_s, cycles * samples_per_cycle + 1)
    L1, L2 = gait.lengths(t)
    return t, L1, L2, model.feet_from_lengths(L1, L2)


def title(gait, with_phase=True):
    """The gait in a figure's title: a built-in one's parameters, or the gait file's name and cycle."""
    if gait.waveform == "file":
        return f"gait file {pathlib.PurePath(gait.source).name}, cycle {gait.cycle_s:g} s, {len(gait.times_s)} knots ({gait.interpolation})"
    phase = f", phi = {gait.phase_s / gait.period_s:.3g} T" if with_phase else ""
    return f"{gait.waveform}, T = {gait.period_s:g} s{phase}, A = {gait.amplitude_mm:g} mm, B = {gait.offset_mm:g} mm"


def schedule(gait, cycles=1):
    """L1 and L2 against time, and the three feet's positions (foot 1 red, 2 green, 3 blue); legends beside."""
    t, L1, L2, feet = schedule_data(gait, cycles)
    fig = figure(figsize=(10, 6), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(t, L1, color=SERIES_COLOURS[0], gid="L1", label="L1 = x2 - x1\n(tail servo)")
    top.plot(t, L2, color=SERIES_COLOURS[1], linestyle="--", gid="L2", label="L2 = x3 - x2\n(head servo)")
    top.set_ylabel("length (mm)")
    legend_outside(top)
    top.set_title(f"servo lengths and foot positions (model): {title(gait)}")
    for i, x in enumerate(feet):
        bottom.plot(t, x, color=FEET_COLOURS[i], gid=f"foot{i + 1}", label=f"foot {i + 1}")
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("foot position (mm)")
    legend_outside(bottom)
    return fig


def polar_data(gait, points=POLAR_POINTS, friction_n=1.0):
    """(phase_s, Va in mm/s, Pa in mW) at `points` equidistant phases over the cycle, closed at the end."""
    preds = model.sweep(gait, points, friction_n)
    phase = np.array([p.phase_s for p in preds] + [gait.cycle_s])
    va = np.array([p.va_mm_s for p in preds] + [preds[0].va_mm_s])
    pa = np.array([p.pa_mw for p in preds] + [preds[0].pa_mw])
    return phase, va, pa


def _phase_ticks(ax, gait):
    quarters = int(round(gait.cycle_s / gait.period_s * 4))
    labels = ["0", "T/4", "T/2", "3T/4", "T", "5T/4"][:quarters]
    ax.set_xticks([2 * math.pi * k / quarters for k in range(quarters)], labels)


def _round_step(span, ticks=4):
    """A round tick step (1, 2 or 5 times a power of ten) giving about `ticks` ticks over `span`."""
    raw = span / ticks
    power = 10 ** math.floor(math.log10(raw))
    return next(m * power for m in (1, 2, 5, 10) if m * power >= raw)


def label_angle(theta, radius, ticks, margin):
    """The angle (degrees, a multiple of 5) at which radial tick labels at `ticks` stay furthest from the curve
    (theta, radius): as far from every tick but 0 as can be (0 is on the zero ring, where a curve of 0 lies)."""
    ticks = [t for t in ticks if t != 0] or [0.0]
    best, best_gap = 0.0, -math.inf
    for degrees in range(0, 360, 5):
        angle = math.radians(degrees)
        near = np.abs((theta - angle + math.pi) % (2 * math.pi) - math.pi) < math.radians(12)
        if not near.any():
            continue
        gap = min(float(np.min(np.abs(radius[near][:, None] - np.asarray(ticks)[None, :]))), margin * 10)
        if gap > best_gap:
            best, best_gap = float(degrees), gap
    return best


def polar(gait, friction_n=1.0):
    """Va and Pa against the phase phi, on the paper's polar axes (the full turn is one cycle). Va is signed: the
    centre is a round speed below the slowest, a bold ring is 0 mm/s (inside it the robot walks backward); the
    radial labels sit where the curve is not."""
    phase, va, pa = polar_data(gait, friction_n=friction_n)
    theta = 2 * math.pi * phase / gait.cycle_s
    fig = figure(figsize=(11, 5.5), layout="constrained")
    ax_va = fig.add_subplot(1, 2, 1, projection="polar")
    ax_pa = fig.add_subplot(1, 2, 2, projection="polar")
    v_max = max(float(np.max(np.abs(va))), 4 * (gait.amplitude_mm or 0) / (3 * gait.period_s), 1e-9)
    step = _round_step(2 * v_max)
    v_top = step * math.ceil(1.05 * v_max / step)
    ticks = np.arange(-v_top, v_top + step / 2, step)
    ax_va.plot(theta, va, color=SERIES_COLOURS[0], linewidth=2.0, gid="va", label="Va")
    ring = np.linspace(0.0, 2 * math.pi, 361)
    ax_va.plot(ring, np.zeros_like(ring), gid="zero", label="Va = 0 (no motion)", **dict(ZERO_LINE, linewidth=1.8))
    ax_va.set_ylim(-v_top, v_top)
    ax_va.set_yticks(ticks)
    ax_va.set_rlabel_position(label_angle(theta, va, ticks, step / 4))
    ax_va.set_title("mean velocity Va (mm/s) against phi\n(centre: backward, bold ring: 0)")
    pa_step = _round_step(max(float(np.max(pa)), 1e-9))
    pa_top = pa_step * math.ceil(1.05 * max(float(np.max(pa)), 1e-9) / pa_step)
    pa_ticks = np.arange(0.0, pa_top + pa_step / 2, pa_step)
    ax_pa.plot(theta, pa, color=SERIES_COLOURS[1], linewidth=2.0, gid="pa", label="Pa")
    ax_pa.set_ylim(0, pa_top)
    ax_pa.set_yticks(pa_ticks)
    ax_pa.set_rlabel_position(label_angle(theta, pa, pa_ticks, pa_step / 4))
    ax_pa.set_title(f"mean power Pa (mW, {friction_n:g} N friction per foot) against phi")
    for ax in (ax_va, ax_pa):
        _phase_ticks(ax, gait)
    fig.suptitle(f"speed and power against the phase difference phi: {title(gait, with_phase=False)}")
    return fig


def gait_of(stored):
    """The gait (a Gait or a KnotGait) of a notebook trial's gait_json dict."""
    return gaitfile.from_json(stored)
