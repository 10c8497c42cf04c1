"""The optimiser's gaits run: uploaded to the emulated firmware, every frame's pulse is the host's bit-exact
prediction, and the measured pulses, turned back into motion, walk as the model predicts within 1 %."""
import json

import numpy as np
import pytest
import serial
from click.testing import CliRunner

from snailctl.board.client import BoardClient
from snailctl.cli import cli
from snailctl.design import search
from snailctl.gait import gaitfile
from snailctl.model import chain, measure, quasistatic as model
from snailctl.model import robot as robots
from snailctl.table import build, calibration
from snailctl.wire import defs as P
from snailctl.wire.defs import FRAME_S
from tests.support.boards import align, lag_of
from tests.support.paths import ELF, ROOT

pytestmark = pytest.mark.avr   # the firmware in simavr: `make firmware harness`

CAL = calibration.DEFAULT


def play(table, cycles, frames):
    port = serial.serial_for_url(f"avrsim://{ELF}", baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    try:
        dev = BoardClient(port, observer=port.observer)
        dev.connect()
        assert dev.upload(table) == table.crc32
        port.clear_pulses()
        dev.start(cycles)
        port.sleep(frames * FRAME_S)
        assert dev.status()["cycles_done"] == cycles
        return [(round(f.ch0_ticks), round(f.ch1_ticks)) for f in port.frames()]
    finally:
        port.close()


@pytest.mark.parametrize("objective, robot", [("speed", None), ("efficiency", None),
                                              ("speed", "anchored")])
def test_the_optimised_gait_on_the_emulated_firmware_walks_as_predicted(objective, robot, tmp_path):
    design, _, _ = search.design(objective, robot)
    gait = gaitfile.save(design.gait, tmp_path / "gait.csv")    # through its file, as a user runs it
    plan = build.make_plan(gait, CAL, cycles=2)
    table, cycle = plan.table, int(round(plan.table.cycle_frames))
    ramp = build.ramp_frames(table)
    ticks = play(table, 2, ramp + 2 * cycle + 20)
    lag = align(ticks, build.predicted_pulses(table, ramp + 2 * cycle + 10, cycles=2), lag_of("avrsim"))
    first = measure.playback_start(ticks, table)
    assert first == lag + ramp - 1
    # one whole cycle of measured pulses (the ramp's last frame, RUN's first at phase 0, ..., the next
    # cycle's first), turned back into lengths and walked through the robot's own friction balance
    lengths = np.column_stack(measure.lengths_mm(ticks[first + 1:first + cycle + 2], CAL))
    feet, _, _ = chain.integrate_polyline(lengths[None], *model.robot_for(robots.load(robot), None).kinetic_n())
    feet = feet[0].tolist()
    measured_net = sum(feet) / 3
    exact = design.prediction.net_mm_per_cycle
    assert abs(measured_net - exact) <= 0.01 * abs(exact), (measured_net, exact)
    assert all(abs(f - exact) <= 0.01 * abs(exact) for f in feet)


def test_snailctl_optimize_then_run_on_the_emulated_firmware(tmp_path):
    path = tmp_path / "fastest.toml"
    out = json.loads(CliRunner().invoke(cli, ["optimize", "-o", str(path), "--json"]).stdout)
    assert out["gait_file"] == str(path) and out["va_mm_s"] == pytest.approx(200 / 3)
    result = CliRunner().invoke(cli, ["run", "--gait", str(path), "--cycles", "4", "--port", f"avrsim://{ELF}",
                                      "--json"])
    assert result.exit_code == 0, result.output
    run = json.loads(result.stdout)
    assert run["predicted_mm"] == pytest.approx(4 * 40.0) and run["faults"] == []
    # the board ends its last cycle on the cycle's closing sample: each cycle's three 40 mm strokes (one foot
    # at a time, 10 frames at 200 mm/s in the 30-frame cycle the 120-sample table allows; the body s/3 a stroke)
    # walk 40 mm, so 4 cycles measure 160 mm
    assert run["measured_mm"] == pytest.approx(4 * 40.0, abs=0.01)
