#!/usr/bin/env python3
"""How well `snailctl fit` recovers known parameters, and whether its stated uncertainties hold: for each
case, a lab (a protocol run on snailsim://, each trial measured as the dynamic model moves the true robot,
plus Gaussian noise) is fitted again and again with fresh noise (and its servos' own jitter); printed:
the mean fit and its scatter, the mean stated uncertainty, how often the truth lies within 1 and 2 stated
uncertainties (a standard uncertainty that holds: about 68 % and 95 %) and within the stated 95 % interval
(Student's t; `snailctl fit`'s), with the binomial standard error of that coverage, the bias (the mean fit
minus the truth, +- its standard error), evaluations and wall time per fit, and the machine's mean load
average (1 minute) over the fits.

    .venv/bin/python bench/fit_recovery.py [RUNS [CASE]]   # default 10 runs of each case (CASE: 1 or 2)
"""
import os
import sys
import tempfile
import time

import numpy as np

from snailctl.experiment import fit, fit_params, fit_stats, notebook, protocols, runner
from snailctl.model import dynamic
from snailctl.model import robot as robots
from snailctl.table import calibration as calib

PHASES = ["0", "T/4", "T/2", "3T/4", "T", "5T/4", "3T/2"]
DIRECTIONAL = robots.from_dict({"foot": [{"mass_kg": 0.1, "mu_forward": 0.09, "mu_backward": 0.11}] * 3})
START_TABLES = [{"mass_kg": 0.1, "mu_forward": 0.1, "mu_backward": 0.1}] * 3
CASES = [
    # name, params, truth, true robot, true servos of run k, noise (mm), start tables (None: paper's robot)
    ("0.1 kg robot, directional kinetic friction, T = 1 s", "mu_forward,mu_backward",
     {"mu_forward": 0.09, "mu_backward": 0.11}, DIRECTIONAL, lambda seed: dynamic.Servos(), 0.3, START_TABLES),
    ("paper's robot, servo backlash and jitter (each lab's own jitter; the fit's model the mean of "
     f"{fit.JITTER_SEEDS} realisations of its own), T = 1 s",
     "backlash_mm,jitter_us",
     {"backlash_mm": 0.6, "jitter_us": 3.0}, robots.Robot.paper(),
     lambda seed: dynamic.Servos.from_pulses(calib.DEFAULT, 200.0, 3.0, 0.6, seed=1 + seed), 0.1, None),
]


def lab(where):
    book = notebook.Notebook(os.path.join(where, "nb.sqlite"))
    protocol = protocols.from_dict({"name": "bench", "waveform": "cosine-line", "periods_s": [1], "phases": PHASES,
                                    "cycles": 1}, where="bench")
    outcome = runner.run(book, protocol, calib.DEFAULT, "snailsim://")
    return book, outcome.experiment_id, outcome.trials


def truth_mm(trials, robot, servos):
    phases = np.array([[0.0, t.phase_s] for t in trials])
    feet, _, _ = dynamic.simulate(robot, "cosine-line", 1.0, 29.0, 113.0, phases, servos, warmup_cycles=0)
    return feet.mean(axis=1)


def start_for(where, tables):
    if tables is None:
        return fit_params.start(None, calib.DEFAULT)
    path = os.path.join(where, "start.toml")
    with open(path, "w") as f:
        f.write(fit_params.robot_toml(tables, "start"))
    return fit_params.start(path, calib.DEFAULT)


def recording_the_linearised(kept):
    """fit_stats.with_realisations, keeping the intervals it was given (the jitter's realisations left out) in
    `kept`: the bench prints how often those hold the truth too."""
    real = fit_stats.with_realisations

    def with_realisations(uncertainties, *args, **options):
        kept.append([(u.low, u.high) for u in uncertainties])
        return real(uncertainties, *args, **options)
    fit_stats.with_realisations = with_realisations


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    linearised = []
    recording_the_linearised(linearised)
    cases = CASES if len(sys.argv) < 3 else [CASES[int(sys.argv[2]) - 1]]
    for name, params_text, truth, robot, servos, noise_mm, tables in cases:
        with tempfile.TemporaryDirectory() as where:
            book, eid, trials = lab(where)
            params, start = fit_params.from_names(params_text.split(",")), start_for(where, tables)
            rows, walls, evaluations, loads, alone = [], [], [], [], []
            del linearised[:]
            for seed in range(runs):
                noise = np.random.default_rng(100 + seed).normal(0.0, noise_mm, len(trials))
                for trial, mm in zip(trials, truth_mm(trials, robot, servos(seed)) + noise):
                    book.set_measured(trial.id, float(mm), "manual")
                t0 = time.perf_counter()
                result = fit.fit(book, eid, params, start)
                walls.append(time.perf_counter() - t0)
                loads.append(os.getloadavg()[0])
                evaluations.append(result.evaluations)
                rows.append([(f.value, f.uncertainty, *f.interval) for f in result.fitted])
                alone.append(linearised[-1] if linearised else None)   # the fit's, if it had the jitter's
                del linearised[:]
                if (seed + 1) % 10 == 0:      # a running tally on stderr: a long bench shows where it is
                    inside = [np.mean([r[i][2] is not None and r[i][2] <= truth[p.name] <= r[i][3] for r in rows])
                              for i, p in enumerate(params)]
                    print(f"  {seed + 1} runs: inside the 95 % interval " + ", ".join(f"{v:.0%}" for v in inside),
                          file=sys.stderr, flush=True)
            print(f"{name}: {len(trials)} trials, noise {noise_mm:g} mm, {runs} runs, "
                  f"{np.mean(evaluations):.0f} evaluations and {np.mean(walls):.1f} s a fit (median "
                  f"{np.median(walls):.1f} s; the machine's load average {np.mean(loads):.1f} on "
                  f"{os.cpu_count()} cores)")
            for i, p in enumerate(params):
                values = np.array([r[i][0] for r in rows])
                sigmas = np.array([np.nan if r[i][1] is None else r[i][1] for r in rows])
                z = np.abs(values - truth[p.name]) / sigmas
                inside = np.array([r[i][2] is not None and r[i][2] <= truth[p.name] <= r[i][3] for r in rows])
                cover = inside.mean()
                print(f"  {p.name:<12} truth {truth[p.name]:<8g} fit {values.mean():.4g} (scatter {values.std():.2g},"
                      f" bias {values.mean() - truth[p.name]:+.2g} +- {values.std(ddof=1) / np.sqrt(runs):.1g})"
                      f"  stated uncertainty {np.nanmean(sigmas):.2g}  within 1: {np.mean(z <= 1):4.0%}"
                      f"  within 2: {np.mean(z <= 2):4.0%}  within the 95 % interval: {cover:4.0%}"
                      f" (+- {np.sqrt(cover * (1 - cover) / runs):.0%})", flush=True)
                if any(a is not None for a in alone):
                    held = np.mean([a is not None and a[i][0] is not None and a[i][0] <= truth[p.name] <= a[i][1]
                                    for a in alone])
                    print(f"  {'':<12} without the jitter's realisations (s^2 (J^T J)^-1 alone): {held:4.0%}"
                          f" (+- {np.sqrt(held * (1 - held) / runs):.0%})", flush=True)
            book.close()


if __name__ == "__main__":
    main()
