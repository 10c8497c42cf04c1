#!/usr/bin/env python3
"""Print how fast snailsim:// plays: simulated seconds per wall second for 100 cycles in process (best of 3),
the dry run of 100 cycles as a whole process, and the three start-up ratios of bench/startup.py (--help,
predict and that dry run, each against the bare imports it needs, side by side); the last line is JSON.

    .venv/bin/python bench/snailsim_speed.py
"""
import json
import subprocess
import sys
import time
from pathlib import Path

import startup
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
    rows = [("snailsim:// 100 cycles in process", played_s / wall_s, "x real time", 10_000),
            ("run --dry-run --cycles 100, whole process", dry_s, "s", 0.5)]
    rows = [{"figure": n, "measured": v, "unit": u, "limit": lim} for n, v, u, lim in rows] + startup.rows(pairs=11)
    for r in rows:
        print(f"{r['figure']:<72} {r['measured']:10.3f} {r['unit']:<12} limit {r['limit']:g}")
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
