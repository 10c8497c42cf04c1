"""The slip detector's feasibility on the robot for the board (host/snailctl/model/robots/slippery.toml) with the
cosine-line at phase T/2 (A = 29 mm, B = 113 mm), T from 1.4 s down to 0.9 s:

- the true slip a cycle, the quasi-static body travel minus the dynamic one: by snailctl.model.dynamic.predict
  (the gait's smooth lengths) and by the board's own body model (snailctl.model.imu.BodySensor fed the table's
  frames: the frame steps, one frame of servo latency), steady state after 2 cycles;
- the detector's slip estimate s a cycle on snailsim://?robot=slippery&imu=1 (FEEDBACK detect, the window and
  travel from the quasi-static model: tests/support/feedback_window.py): mean and standard deviation over
  --cycles cycles, beside the standard deviation the sensor's noise gives in closed form (tests/emulator/
  test_imu_agreement.py: 400 ug/sqrt(Hz) through the estimate's weights, the body at rest at both ends);
- the false-alarm rate on a walk that does not slip (T = --quiet-period): the share of cycles with s > event_um
  for event_um = 1, 2, 3 mm, measured over --quiet-cycles cycles, beside the Gaussian tail of the closed form.

    .venv/bin/python bench/slip_detector.py [--cycles 20] [--quiet-cycles 120]
"""
import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import serial

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from snailctl.board import ports  # noqa: E402,F401  (registers snailsim://)
from snailctl.board.client import BoardClient  # noqa: E402
from snailctl.gait.schedule import Gait  # noqa: E402
from snailctl.model import dynamic, imu, quasistatic, robot as robots  # noqa: E402
from snailctl.table import build, calibration  # noqa: E402
from snailctl.table.player import Player  # noqa: E402
from snailctl.wire import defs as P  # noqa: E402

from tests.emulator.test_imu_agreement import slip_sigma_um  # noqa: E402
from tests.support import feedback_window  # noqa: E402

PERIODS = (1.4, 1.3, 1.2, 1.1, 1.05, 1.0, 0.95, 0.9)
EVENTS_MM = (1, 2, 3)
ROBOT = "slippery"
CAL = calibration.DEFAULT


def gait(period_s):
    return Gait("cosine-line", period_s=period_s, phase_s=period_s / 2)


def table_of(period_s):
    table = build.build_table(gait(period_s), CAL)
    return table, feedback_window.window(table, CAL)


def true_slip_predict_mm(period_s):
    robot = robots.load(ROBOT)
    g = gait(period_s)
    return quasistatic.predict(g).feet_mm_per_cycle[1] - dynamic.predict(g, robot=robot).feet_mm_per_cycle[1]


def true_slip_board_mm(period_s, cycles=5, warmup=2):
    """The table's quasi-static travel minus the body model's, a cycle, over the cycles after `warmup`."""
    table, (_, _, travel_um) = table_of(period_s)
    sensor = imu.BodySensor(robots.load(ROBOT), CAL, noise_g_rt_hz=0.0)
    player = Player()
    player.load(table)
    player.start(warmup + cycles + 1)
    frame_ns, k, marks = imu.FRAME_NS, 0, {}
    while player.state != P.State.HOLD:
        done = player.cycles_done
        ticks = player.tick()
        sensor.add_frame(k * frame_ns, ticks)
        sensor.advance((k + 1) * frame_ns)
        if player.cycles_done > done:
            marks[player.cycles_done] = sensor.feet_mm()[1]   # the body as each cycle ends (a frame's lag aside)
        k += 1
    walked = (marks[warmup + cycles] - marks[warmup]) / cycles
    return travel_um / 1000 - walked


def detector(period_s, cycles, seed):
    """The slip estimates (um) of every evaluated cycle on snailsim, and the closed form's sigma (um)."""
    table, (start, end, travel) = table_of(period_s)
    port = serial.serial_for_url(f"snailsim://?robot={ROBOT}&imu=1&imu_seed={seed}", baudrate=P.BAUD,
                                 timeout=P.REPLY_TIMEOUT_S)
    board = BoardClient(port, name="snailsim", observer=port.observer)
    board.connect()
    board.upload(table)
    board.feedback(P.FB_MODE_DETECT, start, end, travel, event_um=1000)
    board.start(cycles + 1)
    slips = {}
    while board.status()["state"] != P.State.HOLD:
        port.sleep(0.1)
        fs = board.feedback_status()
        slips[fs["cycles"]] = fs["last_slip_um"]
    port.close()
    cycle_samples = round(table.wrap / table.step) * P.FB_SAMPLES_PER_FRAME
    window = round((((end - start) % 65536) + P.FB_SETTLE) / 65536 * cycle_samples)
    return [slips[c] for c in sorted(slips) if c > 0], slip_sigma_um(window)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cycles", type=int, default=20)
    parser.add_argument("--quiet-cycles", type=int, default=120)
    parser.add_argument("--quiet-period", type=float, default=1.4)
    parser.add_argument("--periods", type=str, default=",".join(str(p) for p in PERIODS))
    args = parser.parse_args()
    t0 = time.monotonic()
    print(f"slip detector on {ROBOT}, cosine-line at T/2 (A = 29 mm, B = 113 mm), snailsim imu=1")
    print(f"{'T s':>5} {'true slip mm':>13} {'(board model)':>14} {'s mean mm':>10} {'s sd mm':>8} "
          f"{'sd (noise) mm':>14} {'cycles':>7}")
    for i, period in enumerate(float(p) for p in args.periods.split(",")):
        slips, sigma = detector(period, args.cycles, seed=100 + i)
        print(f"{period:5.2f} {true_slip_predict_mm(period):13.2f} {true_slip_board_mm(period):14.2f} "
              f"{statistics.mean(slips) / 1000:10.2f} {statistics.stdev(slips) / 1000:8.2f} {sigma / 1000:14.2f} "
              f"{len(slips):7d}", flush=True)
    slips, sigma = [], 0
    seed = 1000
    while len(slips) < args.quiet_cycles:
        more, sigma = detector(args.quiet_period, min(40, args.quiet_cycles - len(slips) + 1), seed)
        slips += more
        seed += 1
    mean = statistics.mean(slips)
    print(f"false alarms on a walk that does not slip (T = {args.quiet_period:g} s, {len(slips)} cycles: s mean "
          f"{mean / 1000:.2f} mm, sd {statistics.stdev(slips) / 1000:.2f} mm, closed form sd {sigma / 1000:.2f} mm)")
    print(f"{'event_um':>9} {'measured':>9} {'Gaussian (closed-form sd, measured mean)':>42}")
    for event_mm in EVENTS_MM:
        rate = sum(s > 1000 * event_mm for s in slips) / len(slips)
        tail = 0.5 * math.erfc((1000 * event_mm - mean) / sigma / math.sqrt(2))
        print(f"{1000 * event_mm:9d} {rate:9.3f} {tail:42.4f}")
    print(f"({time.monotonic() - t0:.0f} s)")


if __name__ == "__main__":
    main()
