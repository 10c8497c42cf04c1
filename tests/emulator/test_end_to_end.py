"""End to end on the emulated firmware: measured pulses equal the host's bit-exact prediction, turn back
into the paper's motion, and have no jitter (Table I gaits: cosine-line T/2, 3T/4, T; pure cosine T/4)."""
import json

import numpy as np
import pytest
import serial
from click.testing import CliRunner

from snailctl.board import ports
from snailctl.board.client import BoardClient
from snailctl.cli import cli
from snailctl.gait.schedule import Gait
from snailctl.model import measure, quasistatic as model
from snailctl.table import calibration, build
from snailctl.wire import defs as P
from snailctl.wire.defs import FRAME_S

from tests.support.boards import align, lag_of
from tests.support.paths import ELF

pytestmark = pytest.mark.avr   # the firmware in simavr: `make firmware harness`

CAL = calibration.DEFAULT
TWO_A = 2 * 29.0
CASES = [("cosine-line", 0.5), ("cosine-line", 0.75), ("cosine-line", 1.0), ("cosine", 0.25)]


def run_on_firmware(table, frames, board="bare"):
    """Upload and play one cycle on snailfw in simavr (board=uno: behind optiboot, reset by the open); the
    measured frames after START."""
    port = serial.serial_for_url(f"avrsim://{ELF}?board={board}", baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    try:
        dev = BoardClient(port, observer=port.observer)
        dev.connect()
        assert dev.upload(table) == table.crc32
        port.clear_pulses()
        dev.start(1)
        port.sleep(frames * FRAME_S)
        assert dev.status()["cycles_done"] == 1
        return port.frames()
    finally:
        port.close()


@pytest.mark.parametrize("board", ["bare", "uno"])
@pytest.mark.parametrize("period_s", [10.0, 5.0])
@pytest.mark.parametrize("waveform, phase_of_t", CASES)
def test_a_cycle_on_the_emulated_firmware(waveform, phase_of_t, period_s, board):
    gait = Gait(waveform, period_s=period_s, phase_s=phase_of_t * period_s)
    table = build.build_table(gait, CAL)
    ramp = build.ramp_frames(table)
    cycle = int(round(table.cycle_frames))
    frames = ramp + cycle + 30
    measured = run_on_firmware(table, frames, board)
    ticks = [(round(f.ch0_ticks), round(f.ch1_ticks)) for f in measured]

    # 1. Every frame's pulse is the host's bit-exact prediction (simavr shows an OCR write a frame early).
    predicted = [tuple(p) for p in build.predicted_pulses(table, frames - 10, cycles=1)]
    lag = align(ticks, predicted, lag_of("uno" if board == "uno" else "avrsim"))

    # 2. The measured pulses, turned back into L1, L2 and fed to the model, walk as the exact model says.
    first = measure.playback_start(ticks, table)
    assert first == lag + ramp - 1  # the ramp's last frame reaches the first setpoint
    measured_net, _ = measure.displacement_mm(ticks[first:first + cycle + 2], CAL)  # one cycle, closed
    exact = model.predict(gait).net_mm_per_cycle
    assert abs(measured_net - exact) <= 0.01 * TWO_A, (measured_net, exact)
    if abs(exact) > 1.0:
        assert abs(measured_net - exact) <= 0.01 * abs(exact)
    expected = {0.5: TWO_A, 0.75: 0.0, 1.0: -TWO_A, 0.25: 0.0}[phase_of_t]
    assert exact == pytest.approx(expected, abs=1e-9)

    # 3. No jitter: a frame whose setpoint did not change repeats its width to the CPU cycle.
    for ch in (0, 1):
        widths = np.array([f.ch0_ticks if ch == 0 else f.ch1_ticks for f in measured]) * 8  # in cycles
        same = np.array([a[ch] == b[ch] for a, b in zip(ticks, ticks[1:])])
        assert same.sum() > 30  # the hold segment and the final hold
        assert np.max(np.abs(np.diff(widths)[same])) <= 1.0
    starts = np.array([f.start_cycle for f in measured])
    assert np.all(np.abs(np.diff(starts) - 320000) <= 1)  # every frame lasts 20 ms


@pytest.mark.parametrize("query", ["", "?board=uno", "?board=uno&reset_on_open=0"])
def test_snailctl_run_on_the_emulated_firmware_measures_the_walk(query):
    result = CliRunner().invoke(cli, ["run", "--phase", "T/2", "--port", f"avrsim://{ELF}{query}", "--json"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert out["cycles"] == 1 and out["predicted_mm"] == pytest.approx(TWO_A)
    assert out["measured_mm"] == pytest.approx(TWO_A, rel=0.01)
