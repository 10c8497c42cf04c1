"""Tests for snailctl.model.speed: --speed's phase against the model evaluated independently (Eq. 3 on the lengths of
Table I sampled finely, no chain integration) and against the paper's closed form at the branch's ends."""
import math

import numpy as np
import pytest

from snailctl.errors import UsageError
from snailctl.gait.schedule import Gait
from snailctl.model.quasistatic import feet_from_lengths
from snailctl.model.speed import phase_for_speed, reach

from tests.support.schedules import table_i_lengths_mm

SAMPLES = 60_000   # a cycle: 4 ppm of the cycle a sample, the sampled Va within 0.1% of the exact one


def sampled_va(T, A, phase_s):
    """Va of the paper's robot from Table I's lengths sampled SAMPLES times a cycle and Eq. 3, step by step."""
    cycle_s, lengths = table_i_lengths_mm("cosine-line", T, A, 113.0, phase_s)
    t = np.arange(SAMPLES + 1) * (cycle_s / SAMPLES)
    L = np.array([lengths(x) for x in t])
    x1, x2, x3 = feet_from_lengths(L[:, 0], L[:, 1])
    return (x1[-1] - x1[0] + x2[-1] - x2[0] + x3[-1] - x3[0]) / 3 / cycle_s


@pytest.mark.parametrize("T,A,speed", [(10.0, 29.0, 2.0), (10.0, 29.0, -1.5), (5.0, 29.0, 6.0), (8.0, 20.0, -2.5),
                                       (10.0, 29.0, 0.0)])
def test_the_phase_walks_at_the_speed_asked(T, A, speed):
    gait = Gait("cosine-line", T, A, 113.0)
    phase = phase_for_speed(gait, speed)
    assert T / 2 <= phase <= T
    assert sampled_va(T, A, phase) == pytest.approx(speed, abs=2e-3 * 4 * A / (3 * T))


def test_the_branch_ends_are_the_papers_fastest_and_standing_still_is_3T_4():
    T, A = 10.0, 29.0
    gait = Gait("cosine-line", T, A, 113.0)
    fastest = 4 * A / (3 * T)
    assert phase_for_speed(gait, fastest) == pytest.approx(T / 2, abs=1e-6)
    assert phase_for_speed(gait, -fastest) == pytest.approx(T, abs=1e-6)
    assert phase_for_speed(gait, 0.0) == pytest.approx(0.75 * T, abs=1e-6)
    assert reach(gait) == pytest.approx((-fastest, fastest), rel=1e-9)


def test_a_speed_beyond_the_reach_is_one_sentence_with_the_reach():
    with pytest.raises(UsageError) as e:
        phase_for_speed(Gait("cosine-line", 10.0), 4.0)
    assert str(e.value) == ("+4 mm/s is beyond this gait's reach: at T = 10 s the cosine-line drive walks from "
                            "-3.867 mm/s to +3.867 mm/s over the phases T/2 to T.")
    assert e.value.field == "target_speed_mm_s"


@pytest.mark.parametrize("bad", [math.nan, math.inf, 1e7, "x", True])
def test_bad_speeds(bad):
    with pytest.raises(UsageError):
        phase_for_speed(Gait("cosine-line", 10.0), bad)


def test_pure_cosine_reaches_nothing_but_standing_still():
    gait = Gait("cosine", 10.0)
    lo, hi = reach(gait)
    assert abs(lo) < 1e-9 and abs(hi) < 1e-9
    with pytest.raises(UsageError, match="beyond this gait's reach"):
        phase_for_speed(gait, 0.5)
