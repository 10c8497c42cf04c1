#!/usr/bin/env python3
"""Print how fast snailsim:// plays: simulated seconds per wall second for 100 cycles in process (best of 3),
the dry run of 100 cycles as a whole process, and that process against `python -c "import click"`.

    .venv/bin/python bench/snailsim_speed.py
"""
import json
import subprocess
import sys
import time
from pathlib import Path

from snailctl.board import session
from snailctl.gait.schedule import Gait
from snailctl.table import build, calibration

SNAILCTL = Path(sys.executable).with_name("snailctl")


def in_process(cycles=100):
    plan = build.make_plan(Gait("cosine-line"), calibration.DEFAULT, cycles)
    best = None
    for _ in range(3):
        t0 = time.perf_counter()
        with session.connected("snailsim://", plan.calibration) as board:
            result = session.run(board, plan)
        wall = time.perf_counter() - t0
        best = wall if best is None else min(best, wall)
    return result.duration_s, best


def process_s(args, runs=5):
    """The best wall time of `args` as a whole process over `runs` runs."""
    best = None
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(args, check=True, capture_output=True)
        wall = time.perf_counter() - t0
        best = wall if best is None else min(best, wall)
    return best


def main():
    played_s, wall_s = in_process()
    dry_s = process_s([str(SNAILCTL), "run", "--dry-run", "--cycles", "100", "--json"])
    click_s = process_s([sys.executable, "-c", "import click"])
    help_s = process_s([str(SNAILCTL), "--help"])
    predict_s = process_s([str(SNAILCTL), "predict"])
    rows = [("snailsim:// 100 cycles in process", played_s / wall_s, "x real time", 10_000),
            ("run --dry-run --cycles 100, whole process", dry_s, "s", 0.5),
            ("snailctl --help minus import click", help_s - click_s, "s", 0.060),
            ("snailctl predict minus import click", predict_s - click_s, "s", 0.060)]
    for name, value, unit, limit in rows:
        print(f"{name:<52} {value:10.3f} {unit:<12} limit {limit:g}")
    print(json.dumps([{"figure": n, "measured": v, "unit": u, "limit": lim} for n, v, u, lim in rows]))


if __name__ == "__main__":
    main()
