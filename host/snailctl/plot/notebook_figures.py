"""Figures of recorded trials beside the model: a trial's feet over time (Fig. 7, 8), a phase sweep (Fig. 9).

They take the notebook's records (trial rows as dicts, trajectory points), never the file itself.
Measured feet are drawn from where the model's feet start (each foot's own offset removed), so the
solid and the dashed line of a foot compare displacements, as the paper's figures do.
"""
import json

import numpy as np

from snailctl.gait import gaitfile
from snailctl.model import quasistatic as model
from snailctl.plot.canvas import FEET_COLOURS, SERIES_MARKERS, ZERO_LINE, figure, legend_outside, series_style
from snailctl.plot.model_figures import schedule_data

SWEEP_POINTS = 240
DEVICE_WORDS = {"simulated": "simulated (snailsim://)", "emulated": "emulated firmware (avrsim://)"}


def measured_feet(points, start_mm):
    """{foot: (t, x)} from trajectory rows (t_s, x1, x2, x3): time from the first row, each foot moved to
    start at start_mm[foot - 1]; feet that were not tracked are left out."""
    out = {}
    if not points:
        return out
    t0 = points[0][0]
    for foot in (1, 2, 3):
        rows = [(t - t0, xs[foot - 1]) for t, *xs in points if xs[foot - 1] is not None]
        if rows:
            t, x = (np.array(v, dtype=float) for v in zip(*rows))
            out[foot] = (t, x - x[0] + start_mm[foot - 1])
    return out


def trajectory(trial, points):
    """The model's feet over the trial's cycles (solid) and the tracked feet (dashed), foot 1 red, 2 green,
    3 blue; where the board reported the feet's displacement, its end points as markers."""
    gait = gaitfile.from_json(json.loads(trial["gait_json"]))
    t, _, _, feet = schedule_data(gait, trial["cycles"])
    fig = figure(figsize=(10, 5), layout="constrained")
    ax = fig.subplots()
    starts = [float(x[0]) for x in feet]
    for i, x in enumerate(feet):
        ax.plot(t, x, color=FEET_COLOURS[i], gid=f"predicted{i + 1}", label=f"foot {i + 1}, model")
    how = "tracked from video" if trial.get("measured_source") == "tracked-video" else "measured"
    for foot, (tm, xm) in measured_feet(points, starts).items():
        ax.plot(tm, xm, color=FEET_COLOURS[foot - 1], linestyle="--", gid=f"measured{foot}",
                label=f"foot {foot}, {how}")
    if trial["device_feet_json"]:
        moved = json.loads(trial["device_feet_json"])
        ax.plot([t[-1]] * 3, [s + m for s, m in zip(starts, moved)], linestyle="none", marker="o",
                color="black", gid="device", label=DEVICE_WORDS.get(trial["device_kind"], "board") + ", at the end")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("foot position (mm)")
    ax.set_title(f"foot positions against time, trial {trial['id']}: {gait.waveform}, T = {gait.period_s:g} s, phi = {trial['phase_label']}, "
                 f"{trial['cycles']} cycles")
    legend_outside(ax)
    return fig


def analytic_va(gait, points=SWEEP_POINTS):
    """(phi / T, Va in mm/s) of the model over the whole cycle, both ends included."""
    preds = model.sweep(gait, points)
    phase = np.array([p.phase_s for p in preds] + [gait.cycle_s])
    va = np.array([p.va_mm_s for p in preds] + [preds[0].va_mm_s])
    return phase / gait.period_s, va


def trial_va(trial, key):
    """Va in mm/s from a trial's displacement `key` (device_mm or measured_mm) over its cycles, or None."""
    mm = trial[key]
    if mm is None:
        return None
    cycle_s = gaitfile.from_json(json.loads(trial["gait_json"])).cycle_s
    return mm / (trial["cycles"] * cycle_s)


def sweep_data(trials):
    """{period_s: {"gait", "phase_t", "device_va", "device_kind", "measured_phase_t", "measured_va"}}."""
    out = {}
    for trial in trials:
        period = trial["period_s"]
        group = out.setdefault(period, {"gait": gaitfile.from_json(json.loads(trial["gait_json"])), "phase_t": [],
                                        "device_va": [], "device_kind": None, "measured_phase_t": [],
                                        "measured_va": []})
        device_va = trial_va(trial, "device_mm")
        if device_va is not None:
            group["phase_t"].append(trial["phase_s"] / period)
            group["device_va"].append(device_va)
            group["device_kind"] = trial["device_kind"]
        measured_va = trial_va(trial, "measured_mm")
        if measured_va is not None:
            group["measured_phase_t"].append(trial["phase_s"] / period)
            group["measured_va"].append(measured_va)
    return out


def sweep_title(groups, label):
    """What the sweep figure draws: Va against phi / T, for which waveform and periods, from `label`."""
    waveforms = sorted({g["gait"].waveform if g["gait"].waveform != "file" else "gait file" for g in groups.values()})
    periods = " and ".join(f"{p:g}" for p in sorted(groups, reverse=True))
    return f"mean velocity Va against phi / T: {', '.join(waveforms)}, T = {periods} s ({label})"


def sweep(trials, label):
    """Va against phi / T: the model's line per period, the board's and the measured points (Fig. 9). A colour, a
    line style and a marker a period (none of them the feet's colours); a period drawn later is thinner, its
    points smaller, so that where two periods agree (pure cosine: 0 everywhere) both show."""
    fig = figure(figsize=(10, 5), layout="constrained")
    ax = fig.subplots()
    groups = sweep_data(trials)
    count = len(groups)
    for k, (period, group) in enumerate(sorted(groups.items(), reverse=True)):
        style = series_style(k, count)
        marker = {"marker": SERIES_MARKERS[k % len(SERIES_MARKERS)], "markersize": 5 + 3 * (count - 1 - k),
                  "markeredgecolor": style["color"], "zorder": style["zorder"] + 0.5}
        x, va = analytic_va(group["gait"])
        ax.plot(x, va, gid=f"analytic T={period:g}", label=f"model, T = {period:g} s", **style)
        if group["device_va"]:
            ax.plot(group["phase_t"], group["device_va"], linestyle="none", markerfacecolor="white",
                    markeredgewidth=1.5, gid=f"device T={period:g}", color=style["color"],
                    label=f"{DEVICE_WORDS.get(group['device_kind'], 'board')}, T = {period:g} s", **marker)
        if group["measured_va"]:
            ax.plot(group["measured_phase_t"], group["measured_va"], linestyle="none", color=style["color"],
                    markerfacecolor=style["color"], gid=f"measured T={period:g}",
                    label=f"measured, T = {period:g} s", **dict(marker, marker="x", markeredgewidth=2.0))
    ax.axhline(0.0, gid="zero", **ZERO_LINE)
    scale = max(4 * (g["gait"].amplitude_mm or 0) / (3 * g["gait"].period_s) for g in groups.values())
    low, high = ax.get_ylim()          # at least the cosine-line's top speed: pure cosine's zero stays flat
    ax.set_ylim(min(low, -1.1 * scale), max(high, 1.1 * scale))
    ax.set_xlabel("phase difference phi / T")
    ax.set_ylabel("mean velocity Va (mm/s)")
    ax.set_title(sweep_title(groups, label))
    legend_outside(ax)
    return fig
