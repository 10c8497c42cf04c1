"""Tests for snailctl.model.measure.run_motion: a run's record (what a board did) as motion, without a board."""
from types import SimpleNamespace

import numpy as np
import pytest

from snailctl.gait.schedule import Gait
from snailctl.model import measure
from snailctl.table import build, calibration

PLAN = build.make_plan(Gait("cosine-line", 10.0, phase_s=5.0), calibration.DEFAULT, 2)


def record(cycles_done=2, frame_in_cycle=0, pulses=None, feet_mm=None):
    return SimpleNamespace(cycles_done=cycles_done, frame_in_cycle=frame_in_cycle, pulses=pulses, feet_mm=feet_mm)


def test_the_prediction_counts_the_frames_played():
    assert measure.run_motion(PLAN, record()).predicted_mm == pytest.approx(116.0)
    half = round(PLAN.table.cycle_frames / 2)
    cut = measure.run_motion(PLAN, record(1, half))     # stopped half-way through cycle 2
    assert cut.predicted_mm == measure.predicted_displacement_mm(PLAN.gait, 1, half)
    assert 58.0 < cut.predicted_mm < 116.0 and cut.predicted_mm_s == pytest.approx(4 * 29 / 30)
    assert (cut.simulated_mm, cut.measured_mm) == (None, None)      # a real board: the model only


def test_simulated_feet_give_the_simulated_motion_and_the_pulses_are_then_not_measured():
    moved = measure.run_motion(PLAN, record(pulses=np.zeros((5, 2), dtype=np.int64),
                                            feet_mm=((-142.0, 0.0, 142.0), (-26.0, 116.0, 258.0))))
    assert moved.simulated_feet_mm == (116.0, 116.0, 116.0) and moved.simulated_mm == 116.0
    assert moved.measured_mm is None
    assert moved.as_dict() == {"predicted_mm": moved.predicted_mm, "predicted_mm_s": moved.predicted_mm_s,
                               "simulated_mm": 116.0, "simulated_feet_mm": [116.0, 116.0, 116.0]}
    never = measure.run_motion(PLAN, record(0, feet_mm=(None, (-142.0, 0.0, 142.0))))   # stopped in the ramp
    assert (never.simulated_mm, never.measured_mm) == (None, None)


def test_measured_pulses_count_from_the_end_of_the_ramp():
    frames = build.ramp_frames(PLAN.table) + round(2 * PLAN.table.cycle_frames) + 1
    pulses = build.predicted_pulses(PLAN.table, frames, cycles=2)
    motion = measure.run_motion(PLAN, record(pulses=pulses))
    assert motion.measured_mm == pytest.approx(116.0, abs=0.5) and len(motion.measured_feet_mm) == 3
    assert "measured_mm" in motion.as_dict() and motion.simulated_mm is None
    assert measure.run_motion(PLAN, record(pulses=pulses[:3])).measured_mm is None   # the ramp never ended
