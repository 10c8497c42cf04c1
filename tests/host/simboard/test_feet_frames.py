"""The simulated feet after every frame (what the virtual camera films): one row a frame of pulses, ending where
the board's feet are, and, with servos that keep up, the quasi-static model's feet of the pulses themselves."""
import numpy as np
import pytest

import snailctl
from snailctl.model import measure
from snailctl.model import quasistatic as model


def played(url, cycles=1):
    gait = snailctl.Gait("cosine-line", period_s=2.0, phase_s=1.0)
    plan = snailctl.make_plan(gait, snailctl.DEFAULT_CALIBRATION, cycles=cycles)
    with snailctl.connected(url, plan.calibration) as board:
        return plan, snailctl.run(board, plan)


@pytest.mark.parametrize("url", ["snailsim://", "snailsim://?deadband_us=2",
                                 "snailsim://?robot=host/snailctl/model/robots/slippery.toml"])
def test_one_row_a_frame_of_pulses_ending_where_the_feet_are(url, monkeypatch):
    from tests.support.paths import ROOT
    monkeypatch.chdir(ROOT)
    plan, record = played(url)
    assert record.feet_frames_mm.shape == (len(record.pulses), 3)
    start, end = record.feet_mm
    assert np.allclose(record.feet_frames_mm[-1], end, atol=1e-9)
    first = measure.playback_start(record.pulses, plan.table)
    assert np.allclose(record.feet_frames_mm[first], start, atol=1e-9)


def test_servos_that_keep_up_give_the_model_feet_of_the_pulses():
    plan, record = played("snailsim://", cycles=2)
    first = measure.playback_start(record.pulses, plan.table)
    x = np.stack(model.feet_from_lengths(*measure.lengths_mm(record.pulses[first:], plan.calibration)), axis=-1)
    got = record.feet_frames_mm[first:]
    assert np.allclose(got - got[0], x - x[0], atol=1e-9)
    assert (got[-1] - got[0]).mean() == pytest.approx(2 * 2 * 29.0)     # 2A a cycle (A = 29 mm), 2 cycles
