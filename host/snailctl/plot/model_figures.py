"""Figures of the model alone: the schedule and the feet over time (Fig. 3-5), Va and Pa against phi (Fig. 6).

Each plotted line carries a gid naming what it shows (`L1`, `foot1`, `va`, ...), so a test can
compare its data with the model's.
"""
import math
import pathlib

import numpy as np

from snailctl.gait import gaitfile
from snailctl.model import quasistatic as model
from snailctl.plot.canvas import FEET_COLOURS, figure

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
    """L1 and L2 against time, and the three feet's positions (foot 1 red, 2 green, 3 blue)."""
    t, L1, L2, feet = schedule_data(gait, cycles)
    fig = figure(figsize=(8, 6), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(t, L1, color="black", gid="L1", label="L1 = x2 - x1 (tail servo)")
    top.plot(t, L2, color="grey", linestyle="--", gid="L2", label="L2 = x3 - x2 (head servo)")
    top.set_ylabel("length (mm)")
    top.legend(loc="upper right")
    top.set_title(title(gait))
    for i, x in enumerate(feet):
        bottom.plot(t, x, color=FEET_COLOURS[i], gid=f"foot{i + 1}", label=f"foot {i + 1}")
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("foot position (mm)")
    bottom.legend(loc="upper left")
    return fig


def polar_data(gait, points=POLAR_POINTS, friction_n=1.0):
    """(phase_s, Va in mm/s, Pa in mW) at `points` equidistant phases over the cycle, closed at the end."""
    preds = model.sweep(gait, points + 1, friction_n)   # the sweep's points include the cycle's end
    phase = np.array([p.phase_s for p in preds])
    va = np.array([p.va_mm_s for p in preds])
    pa = np.array([p.pa_mw for p in preds])
    return phase, va, pa


def _phase_ticks(ax, gait):
    quarters = int(round(gait.cycle_s / gait.period_s * 4))
    labels = ["0", "T/4", "T/2", "3T/4", "T", "5T/4"][:quarters]
    ax.set_xticks([2 * math.pi * k / quarters for k in range(quarters)], labels)


def polar(gait, friction_n=1.0):
    """Va and Pa against the phase phi, on the paper's polar axes (the full turn is one cycle)."""
    phase, va, pa = polar_data(gait, friction_n=friction_n)
    theta = 2 * math.pi * phase / gait.cycle_s
    fig = figure(figsize=(10, 5), layout="constrained")
    ax_va = fig.add_subplot(1, 2, 1, projection="polar")
    ax_pa = fig.add_subplot(1, 2, 2, projection="polar")
    v_max = max(float(np.max(np.abs(va))), 4 * (gait.amplitude_mm or 0) / (3 * gait.period_s), 1e-9)
    ax_va.plot(theta, va, color="red", gid="va")
    ax_va.set_ylim(-1.1 * v_max, 1.1 * v_max)
    ax_va.set_title("mean velocity Va (mm/s) against phi")
    ax_pa.plot(theta, pa, color="blue", gid="pa")
    ax_pa.set_ylim(0, 1.1 * max(float(np.max(pa)), 1e-9))
    ax_pa.set_title(f"mean power Pa (mW, {friction_n:g} N friction per foot) against phi")
    for ax in (ax_va, ax_pa):
        _phase_ticks(ax, gait)
    fig.suptitle(title(gait, with_phase=False))
    return fig


def gait_of(stored):
    """The gait (a Gait or a KnotGait) of a notebook trial's gait_json dict."""
    return gaitfile.from_json(stored)
