"""The optimiser's gaits, as the firmware will play them, against the true optimum and the bound (docs/gaits.md),
beside the best cosine-line under the same limits."""
import math

import numpy as np
import pytest

from snailctl.design import limits as design_limits
from snailctl.design import search
from snailctl.errors import UsageError
from snailctl.model import predictions, quasistatic
from snailctl.model import robot as robots
from snailctl.table import build, calibration
from tests.support.paths import ROOT

ANCHORED = "anchored"
SLIPPERY = "slippery"


def calibration_with(max_mm_s, min_us=800.0, max_us=2200.0):
    channel = {"mm0": 113.0, "us0": 1500.0, "min_us": min_us, "max_us": max_us, "max_mm_s": max_mm_s}
    return calibration.from_dict({"tail": dict(channel, us_per_mm=20.0), "head": dict(channel, us_per_mm=-20.0)},
                                 where="test")


def optimize(objective, cal, robot_path=None, model_name="quasi-static", accel=None, speed=None):
    phys = predictions.physics(robot_path, None, model_name)
    robot, predict, sweep = search.models(phys)
    return search.optimize(objective, robot, design_limits.from_calibration(cal, accel), predict, sweep, speed)


@pytest.mark.parametrize("s, min_us, max_us", [(200.0, 800.0, 2200.0), (50.0, 800.0, 2200.0),
                                                (333.0, 800.0, 2200.0), (120.0, 1200.0, 1800.0)])
def test_the_fastest_gait_reaches_the_true_optimum_and_the_servos_can_play_it(s, min_us, max_us):
    cal = calibration_with(s, min_us, max_us)
    d = optimize("speed", cal)
    assert d.prediction.va_mm_s >= (s / 3) * 0.99 and d.prediction.va_mm_s <= (s / 3) * (1 + 1e-9)
    assert d.prediction.pa_mw / d.prediction.va_mm_s == pytest.approx(3.0, rel=1e-9)   # on the bound
    plan = build.make_plan(d.gait, cal)             # within the pulse limits and the speed limit, playable
    assert max(d.gait.fastest_rates_mm_s()) <= s * (1 + 1e-12)
    assert quasistatic.predict(plan.gait).va_mm_s == d.prediction.va_mm_s
    # the best cosine-line: the widest amplitude, the fastest period, phase T/2: Va = 4A/3T = 2s/(3 pi)
    g = d.baseline_gait
    assert g.phase_s == pytest.approx(g.period_s / 2, abs=1e-12)
    assert 2 * math.pi * g.amplitude_mm / g.period_s == pytest.approx(s, rel=1e-9)
    assert d.baseline_prediction.va_mm_s == pytest.approx(2 * s / (3 * math.pi), rel=1e-9)
    assert d.baseline_prediction.pa_mw / d.baseline_prediction.va_mm_s == pytest.approx(3.0, rel=1e-9)
    assert d.prediction.va_mm_s / d.baseline_prediction.va_mm_s == pytest.approx(math.pi / 2, rel=0.01)
    build.make_plan(g, cal)


@pytest.mark.parametrize("target", [None, 10.0, 60.0])
def test_the_most_efficient_gait_sits_on_the_energy_bound_at_the_speed_asked(target):
    cal = calibration_with(200.0)
    d = optimize("efficiency", cal, speed=target)
    asked = d.baseline_prediction.va_mm_s if target is None else target
    assert d.prediction.va_mm_s == pytest.approx(asked, rel=0.01)
    assert d.prediction.pa_mw / d.prediction.va_mm_s == pytest.approx(d.energy_bound_mj_per_mm, rel=0.01)
    assert d.energy_bound_mj_per_mm == 3.0
    build.make_plan(d.gait, cal)


def test_directional_friction_makes_a_ratchet_as_fast_as_the_servos():
    d = optimize("speed", calibration_with(200.0), ANCHORED)
    assert d.prediction.va_mm_s == pytest.approx(200.0, rel=1e-9)
    assert d.prediction.pa_mw / d.prediction.va_mm_s == pytest.approx(d.energy_bound_mj_per_mm, rel=1e-9)
    assert d.prediction.va_mm_s > 2 * d.baseline_prediction.va_mm_s


@pytest.mark.parametrize("accel", [300.0, 1000.0, 3000.0, 30000.0])
def test_an_acceleration_limit_is_kept_and_the_result_is_about_the_cosine_line_or_better(accel):
    cal = calibration_with(200.0)
    d = optimize("speed", cal, accel=accel)
    assert max(d.gait.fastest_acceleration_mm_s2()) <= accel * (1 + 1e-6)   # at the servos' 20 ms frames
    assert max(d.gait.fastest_rates_mm_s()) <= 200.0 * (1 + 1e-12)
    g = d.baseline_gait
    assert g.amplitude_mm * (2 * math.pi / g.period_s) ** 2 <= accel * (1 + 1e-9)
    # the cubic of a gait file: a little slower (0.967 of it at 300 mm/s^2 with the table's 120 samples, 0.97 with 144)
    assert d.prediction.va_mm_s >= d.baseline_prediction.va_mm_s * 0.96
    assert d.prediction.va_mm_s <= optimize("speed", cal).prediction.va_mm_s
    build.make_plan(d.gait, cal)
    if accel >= 3000:   # ramped phases beat the cosine once the ramps are short
        assert d.prediction.va_mm_s > 1.05 * d.baseline_prediction.va_mm_s
    with pytest.raises(UsageError, match=r"the acceleration limit must be a number from 0.01 to 1e\+07 mm/s"):
        design_limits.from_calibration(cal, -1.0)


def test_a_ramped_gait_keeps_its_lengths_returning_and_its_rates_within_the_servo_speed():
    from snailctl.design import construct
    lim = design_limits.from_calibration(calibration_with(200.0), 3000.0)
    s = 200.0
    g = construct.build([(0, s), (-s, 0), (s, -s)], [1 / 3] * 3, 40, (0, 1, 2), lim)   # 40 frames: divides 120
    assert len(g.times_s) == 40 and g.times_s[1] == pytest.approx(0.02)
    _, L = g.polyline()
    assert np.array_equal(L[0], L[-1])
    assert max(g.fastest_acceleration_mm_s2()) == pytest.approx(3000.0, rel=0.2)


def test_the_dynamic_model_scores_the_gaits_of_a_robot_with_inertia():
    d = optimize("speed", calibration_with(200.0), SLIPPERY, "dynamic")
    assert d.prediction.model == "dynamic" and d.baseline_prediction.model == "dynamic"
    assert d.prediction.va_mm_s > 1.5 * d.baseline_prediction.va_mm_s
    e = optimize("efficiency", calibration_with(200.0), SLIPPERY, "dynamic")
    energy = lambda p: p.pa_mw / p.va_mm_s   # noqa: E731
    assert energy(e.prediction) < energy(e.baseline_prediction)
    assert energy(e.prediction) >= e.energy_bound_mj_per_mm * (1 - 1e-6)
    assert e.prediction.va_mm_s == pytest.approx(e.baseline_prediction.va_mm_s, rel=0.01)


def test_bad_objectives_and_options_are_one_sentence():
    with pytest.raises(UsageError, match=r"^unknown objective 'slow': use speed or efficiency.$"):
        optimize("slow", calibration_with(200.0))
    with pytest.raises(UsageError, match=r"^--speed is the speed of --objective efficiency: leave it out for speed.$"):
        optimize("speed", calibration_with(200.0), speed=3.0)


def test_the_design_behind_the_command_line():
    d, phys, limits = search.design("speed", calibration_path=None)
    assert phys.model_name == "quasi-static" and limits.speed_mm_s == (200.0, 200.0)
    assert np.isclose(d.prediction.va_mm_s, 200 / 3)
    assert robots.load(None) is None


def test_the_public_api_designs_and_loads_gaits(tmp_path):
    import snailctl
    design, _, _ = snailctl.design_gait("speed")
    path = tmp_path / "g.toml"
    from snailctl.gait import gaitfile
    gaitfile.save(design.gait, path)
    gait = snailctl.load_gait(path)
    assert isinstance(gait, snailctl.KnotGait) and snailctl.predict(gait).va_mm_s == pytest.approx(200 / 3)
