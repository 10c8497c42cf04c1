"""Tests for snailctl.simboard.servo's DynamicFeet: the simulated feet through the dynamic model."""
import numpy as np
import pytest

from snailctl.gait.schedule import Gait
from snailctl.model.robot import Foot, Robot
from snailctl.simboard.servo import DynamicFeet, Feet, make_feet
from snailctl.wire.defs import FRAME_S


def frames(gait, cycles=2):
    t = np.arange(1, int(round(cycles * gait.cycle_s / FRAME_S)) + 1) * FRAME_S
    return np.stack(gait.lengths(t), axis=1)


def test_a_massless_isotropic_robot_is_the_papers_feet():
    g = Gait("cosine-line", 4.0, phase_s=1.3)
    quasi, dyn = Feet(*g.lengths(0.0)), make_feet(Robot.paper(), *g.lengths(0.0))
    assert isinstance(dyn, DynamicFeet)
    for l1, l2 in frames(g):
        quasi.add(l1, l2)
        dyn.add(l1, l2)
    assert dyn.positions_mm() == pytest.approx(quasi.positions_mm(), abs=1e-9)


def test_a_slippery_robot_slips_on_the_simulated_board():
    g = Gait("cosine-line", 1.0, phase_s=0.5)
    slippery = Robot((Foot(0.1, 0.981, 0.08, 0.08, 0.1, 0.1),) * 3)
    feet = make_feet(slippery, *g.lengths(0.0))
    start = feet.positions_mm()
    for l1, l2 in frames(g):
        feet.add(l1, l2)
    moved = np.subtract(feet.positions_mm(), start)
    assert 100 < moved.mean() < 2 * 58 - 1 and max(feet.slip_mm()) > 1
    assert np.allclose(np.diff(feet.positions_mm()), g.lengths(2 * g.cycle_s))
