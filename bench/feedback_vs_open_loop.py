"""Slip feedback against open loop, on a floor whose friction the lab knows only within 0.5-1.5x (docs/feedback.md).

For each floor (slippery.toml's friction times 0.5, 0.75, 1, 1.25, 1.5): the fastest period at which cosine-line at
phase T/2 does not slip in the dynamic model (snailctl.model.slip, a sweep refined by bisection), and `run --feedback
slip --cycles N` on snailsim:// with that floor as the board's robot and imu=1, once for each of SEEDS sensor-noise
seeds (imu_seed=1..SEEDS), the host told nothing about the floor (its window comes from the paper's robot): the period
it settled at (the median of its last 10 cycles) and the slip there, by the dynamic model on that floor, as a fraction
of the travel. Open loop must walk at the slowest floor's fastest period to be safe on every floor. The runs go two
at a time (separate processes).

    python bench/feedback_vs_open_loop.py [CYCLES [SEEDS]]      # default 40 cycles, 8 seeds
"""
import statistics
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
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


def start_s(k):
    return START_S if k <= 1.0 else 1.0


def feedback_run(robot_file, period_s, cycles, seed, mode="slip"):
    cal = calibration.DEFAULT
    the_plan = build.make_plan(gait(period_s), cal, cycles)
    plan = fb.make(the_plan, None, mode)
    url = f"snailsim://?robot={robot_file}&imu=1&imu_seed={seed}"
    with session.connected(url, cal) as board:
        record = session.run(board, the_plan, feedback=plan)
    return record


def settle(job):
    """One run: (floor, seed, settled period, slip fraction at it, events, slip mm the board counted)."""
    k, seed, path, cycles = job
    floor = robots.load(path)
    record = feedback_run(path, start_s(k), cycles, seed)
    settled = statistics.median(c.period_s for c in record.feedback_cycles[-10:])
    (slipped, travel), = slip.played_slips([gait(settled)], calibration.DEFAULT, floor)
    return k, seed, settled, max(0.0, slipped) / travel, record.feedback["slip_events"], record.feedback["slip_mm"]


def main(cycles, seeds):
    t0 = time.monotonic()
    nominal = robots.load("slippery")
    fastest, jobs = {}, []
    with tempfile.TemporaryDirectory() as tmp:
        for k in FLOORS:
            floor = slip.friction_scaled(nominal, k)
            path = Path(tmp) / f"floor-{k:g}.toml"
            path.write_text(robots.to_toml(floor))
            fastest[k] = slip.fastest_without_slip(gait(1.0), floor, 0.7, 3.0)
            jobs += [(k, seed, str(path), cycles) for seed in range(1, seeds + 1)]
        runs = {k: [] for k in FLOORS}
        with ProcessPoolExecutor(2) as pool:
            for k, seed, settled, slipped, events, slip_mm in pool.map(settle, jobs):
                runs[k].append((settled, slipped))
                print(f"floor x{k:g} imu_seed {seed}: settled at {settled:.3f} s ({settled / fastest[k] - 1:+.1%} of "
                      f"{fastest[k]:.3f} s), slip there {slipped:.2%} (model); the board counted {events} events, "
                      f"{slip_mm:.1f} mm", flush=True)
    safe = max(fastest.values())
    print()
    print(f"| floor friction | fastest without slip | open loop, safe on every floor | feedback settles at, median "
          f"(range) | within 10 % | feedback speed / open loop, median (lowest) | slip at the settled period, median "
          f"(highest) |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for k in FLOORS:
        periods = [p for p, _ in runs[k]]
        slips = [s for _, s in runs[k]]
        within = sum(abs(p / fastest[k] - 1) < 0.10 for p in periods)
        print(f"| x{k:g} | {fastest[k]:.3f} s | {safe:.3f} s | {statistics.median(periods):.3f} s ({min(periods):.3f}-"
              f"{max(periods):.3f}) | {within} of {len(periods)} | {safe / statistics.median(periods):.2f}x "
              f"({safe / max(periods):.2f}x) | {statistics.median(slips):.2%} ({max(slips):.2%}) |")
    print(f"({len(jobs)} runs of {cycles} cycles, {time.monotonic() - t0:.0f} s)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40, int(sys.argv[2]) if len(sys.argv) > 2 else 8)
