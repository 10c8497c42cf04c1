"""The issue's done-when on the emulated firmware: `phase T/2, wait 30s, phase T, wait 30s, stop` walks forward then
backward, the measured pulses never step by more than the servos' limit from one frame to the next nor leave the
limits, and the board never leaves RUN between the two gaits; through the Driver (the pulses measured on D9/D10) and
through the README's command line. The emulated time this takes is printed (`pytest -s`)."""
import json
import os
import re
import subprocess
import sys
import time

import numpy as np
import pytest

from snailctl.board.session import connected
from snailctl.gait.schedule import Gait
from snailctl.live.commands import parse_line
from snailctl.live.driver import Driver
from snailctl.model.quasistatic import feet_from_lengths
from snailctl.table import live
from snailctl.table.calibration import DEFAULT as CALIBRATION

from tests.support.paths import ELF, ROOT

LINES = ["phase T/2", "wait 30s", "phase T", "wait 30s", "stop"]
VA = 4 * 29.0 / (3 * 10.0)


def _x2_from_pulses(pulses):
    """The middle foot from the measured pulses, through the calibration and Eq. 3 (as `run` turns them to motion)."""
    L1 = CALIBRATION.us_to_mm(0, pulses[:, 0] / 2)
    L2 = CALIBRATION.us_to_mm(1, pulses[:, 1] / 2)
    return feet_from_lengths(L1, L2)[1]


def test_forward_then_backward_on_the_firmware():
    with connected(f"avrsim://{ELF}", CALIBRATION) as board:
        driver = Driver(board, Gait("cosine-line"), CALIBRATION)
        states = []
        driver.subscribe(states.append)
        board.observer.clear_pulses()
        start_emulated, start_wall = board.observer.clock_s(), time.perf_counter()
        for line in LINES:
            driver.apply(parse_line(line))
            if line == "phase T":
                turn = len(board.observer.pulses())
        emulated, wall = board.observer.clock_s() - start_emulated, time.perf_counter() - start_wall
        pulses = board.observer.pulses()
    print(f"\ndone-when on avrsim: {emulated:.2f} s emulated ({emulated * 16e6 / 1e6:.0f} M cycles) "
          f"in {wall:.1f} s of this machine's time, {len(pulses)} frames measured")
    names = [s["state"] for s in states]
    first_run = names.index("RUN")
    assert names[:first_run] == ["IDLE", "RAMP"] and set(names[first_run:-1]) == {"RUN"} and names[-1] == "HOLD"
    table = driver.table
    for ch in (0, 1):
        steps = np.abs(np.diff(pulses[:, ch]))
        assert steps.max() <= live.ticks_per_frame_max(CALIBRATION, ch)
        assert table.min_ticks[ch] <= pulses[:, ch].min() and pulses[:, ch].max() <= table.max_ticks[ch]
    x2 = _x2_from_pulses(pulses)
    forward, backward = x2[turn] - x2[0], x2[-1] - x2[turn]
    assert forward == pytest.approx(VA * 30, rel=0.08)      # the ramp's second or so is in the first half
    assert backward == pytest.approx(-VA * 30, rel=0.08)
    assert 60.0 <= emulated <= 62.0                         # the emulated time the test costs, bounded


def test_the_readmes_command_line():
    line = next(text.strip() for text in (ROOT / "README.md").read_text().splitlines()
                if text.strip().startswith("printf 'phase T/2") and "snailctl drive" in text)
    snailctl = os.path.join(os.path.dirname(sys.executable), "snailctl")
    done = subprocess.run(line.replace("snailctl drive", f"{snailctl} drive", 1), shell=True, cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    states = [json.loads(text) for text in done.stdout.splitlines()]
    names = [s["state"] for s in states]
    first_run = names.index("RUN")
    assert set(names[first_run:-1]) == {"RUN"} and names[-1] == "HOLD"
    turned = next(s for s in states if s["target_phase_s"] > 7.5)
    assert turned["state"] == "RUN" and states[-1]["phase_T"] == pytest.approx(1.0, abs=1e-6)
    assert any(s["speed_mm_s"] > 3.8 for s in states) and any(s["speed_mm_s"] < -3.8 for s in states)
    assert re.fullmatch(r"avrsim://build/firmware/snailfw\.elf", line.split("--port ")[1].split()[0])
