"""Player.run(frames) is tick() `frames` times, bit for bit: pulses, phase, cycles, frame counter, state, faults;
and a run of n cycles ends on the last cycle's closing sample."""
import copy
import math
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


@pytest.mark.parametrize("cycles, cycle_frames", [(1, 8), (3, 8), (2, 8.5), (5, 7.25)])
def test_a_run_of_n_cycles_ends_on_the_cycles_closing_sample(cycles, cycle_frames):
    # A triangle of 4 samples (2000, 2400, 2800, 2400 ticks on ch0; ch1 its mirror about 3000): the frames
    # at phases k * step below n cycles, one at phase n exactly (sample 0 again), then HOLD of it.
    table = hand_table([2000, 2400, 2800, 2400], [4000, 3600, 3200, 3600], cycle_frames=cycle_frames)
    exact = 4 * 2 ** 24 / table.step                  # the cycle in frames, after step's rounding
    regular = math.ceil(cycles * exact)               # the frames at phases k / exact below n cycles
    p = Player()
    p.load(table)
    p.start(cycles)
    while p.state == State.RAMP:
        p.tick()
    out = []
    while p.state == State.RUN:
        out.append(p.tick())
    assert len(out) == regular + 1
    for k, (a, b) in enumerate(out[:-1]):
        x = (k / exact) % 1 * 4                       # the phase in samples
        tri = 2000 + 400 * (x if x < 2 else 4 - x)
        assert abs(a - tri) <= 1 and abs(b - (6000 - tri)) <= 1, k
    assert out[-1] == (2000, 4000)
    assert p.state == State.HOLD and p.cycles_done == cycles and p.frame_in_cycle == 0
    assert [p.tick() for _ in range(3)] == [(2000, 4000)] * 3
