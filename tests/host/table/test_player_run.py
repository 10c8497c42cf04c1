"""Player.run(frames) is tick() `frames` times, bit for bit: pulses, phase, cycles, frame counter, state, faults."""
import copy
import random

import numpy as np
import pytest

from snailctl.gait.schedule import Gait
from snailctl.table import build, calibration
from snailctl.table.player import Player
from snailctl.wire.defs import Fault, State
from tests.support.tables import hand_table

TABLES = [build.build_table(Gait(w, T, phase_s=ph * T), calibration.DEFAULT)
          for w, T, ph in [("cosine-line", 10, .5), ("cosine-line", 3.7, .75), ("cosine", 5, .25), ("cosine", 1.0, .1)]]
TABLES.append(hand_table([900, 3000, 4800, 2500], [5000, 1000, 0, 3000], cycle_frames=30.5, lo=(1600, 1500),
                         hi=(4400, 4500)))   # clamps on both channels, a cycle of 30.5 frames


@pytest.mark.parametrize("seed", range(40))
def test_run_is_tick_repeated(seed):
    rng = random.Random(seed)
    table = rng.choice(TABLES)
    a = Player()
    a.load(table)
    a.start(rng.choice([0, 1, 2, 5]))
    while a.state == State.RAMP:
        a.tick()
    for _ in range(rng.randrange(0, 400)):
        a.tick()
    b = copy.deepcopy(a)
    frames = rng.randrange(1, 4000)
    expected = np.array([a.tick() for _ in range(frames)], dtype=np.int64)
    assert np.array_equal(b.run(frames), expected)
    for attr in ("pos", "cur", "state", "cycles_done", "frame_in_cycle", "faults"):
        assert getattr(b, attr) == getattr(a, attr), attr


def test_the_clamped_fault_shows_as_tick_shows_it():
    p = Player()
    p.load(TABLES[-1])
    p.start(0)
    while p.state == State.RAMP:
        p.tick()
    p.faults = 0
    p.run(100)
    assert p.faults & Fault.CLAMPED


def test_run_refuses_the_states_it_does_not_play():
    p = Player()
    p.load(TABLES[0])
    with pytest.raises(ValueError):
        p.run(3)
