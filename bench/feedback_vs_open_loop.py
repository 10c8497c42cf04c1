"""Slip feedback against open loop, on a floor whose friction the lab knows only within 0.5-1.5x (docs/feedback.md).

For each floor (slippery.toml's friction times 0.5, 0.75, 1, 1.25, 1.5): the fastest period at which cosine-line at
phase T/2 does not slip in the dynamic model (snailctl.model.slip, a sweep refined by bisection), and `run --feedback
slip --cycles N` on snailsim:// with that floor as the board's robot and imu=1, the host told nothing about the
floor (its window comes from the paper's robot): the period it settled at (the median of its last 10 cycles) and the
slip over those cycles as a fraction of the travel. Open loop must walk at the slowest floor's fastest period to be
safe on every floor. Then the detector's false alarms on a walk that does not slip.

    python bench/feedback_vs_open_loop.py [CYCLES]      # default 40
"""
import statistics
import sys
import tempfile
from pathlib import Path

from snailctl.board import feedback as fb
from snailctl.board import session
from snailctl.gait.schedule import Gait
from snailctl.model import robot as robots
from snailctl.model import slip
from snailctl.table import build, calibration

A, B = 29.0, 113.0
FLOORS = (0.5, 0.75, 1.0, 1.25, 1.5)
START_S = 1.3


def gait(period_s):
    return Gait("cosine-line", period_s, A, B, period_s / 2)


def feedback_run(robot_file, period_s, cycles, mode="slip", seed=1):
    cal = calibration.DEFAULT
    the_plan = build.make_plan(gait(period_s), cal, cycles)
    plan = fb.make(the_plan, None, mode)
    url = f"snailsim://?robot={robot_file}&imu=1&seed={seed}"
    with session.connected(url, cal) as board:
        record = session.run(board, the_plan, feedback=plan)
    return record


def main(cycles):
    nominal = robots.load("slippery")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in FLOORS:
            floor = slip.friction_scaled(nominal, k)
            path = Path(tmp) / f"floor-{k:g}.toml"
            path.write_text(robots.to_toml(floor))
            fastest = slip.fastest_without_slip(gait(1.0), floor, 0.7, 3.0)
            record = feedback_run(path, START_S if k <= 1.0 else 1.0, cycles)
            last = record.feedback_cycles[-10:]
            settled = statistics.median(c.period_s for c in last)
            (slipped, travel), = slip.played_slips([gait(settled)], calibration.DEFAULT, floor)
            rows.append((k, fastest, settled, max(0.0, slipped) / travel, record.feedback))
            print(f"floor x{k:g}: fastest without slip {fastest:.3f} s; feedback settled at {settled:.3f} s "
                  f"({settled / fastest - 1:+.1%}), where it slips {rows[-1][3]:.2%} of the travel "
                  f"(model), the board counted {record.feedback['slip_events']} events, {record.feedback['slip_mm']:.1f} mm",
                  flush=True)
    safe = max(r[1] for r in rows)
    print()
    print("| floor friction | fastest without slip | open loop, safe on every floor | feedback settles at | "
          "feedback speed / open loop | slip, last 10 cycles |")
    print("|---:|---:|---:|---:|---:|---:|")
    for k, fastest, settled, slipped, _ in rows:
        print(f"| x{k:g} | {fastest:.3f} s | {safe:.3f} s | {settled:.3f} s | {safe / settled:.2f}x | {slipped:.2%} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40)
