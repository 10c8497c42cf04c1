"""Gaits from knots: the interpolation, the exact quasi-static model of a polyline (against brute-force
stepping of the balance), L2's delay, the cycle's scaling, and the dynamic model's massless limit."""
import numpy as np
import pytest

from snailctl.gait.knots import KnotGait
from snailctl.model import dynamic, friction, quasistatic as model
from snailctl.model import robot as robots
from tests.support.paths import ROOT

RNG = np.random.default_rng(7)


def random_gait(knots=9, interpolation="linear"):
    t = np.sort(RNG.uniform(0, 2.0, knots - 1))
    return KnotGait(tuple(np.concatenate([[0.0], t])), tuple(RNG.uniform(80, 140, knots)),
                    tuple(RNG.uniform(80, 140, knots)), 2.0 + RNG.uniform(0.01, 0.5), interpolation)


def brute_force(gait, robot, steps=20_000):
    """Step the friction balance on the gait's lengths sampled `steps` times a cycle and at its knots."""
    t = np.union1d(np.arange(steps + 1) * (gait.cycle_s / steps), gait.times_s)
    L = np.stack(gait.lengths(t), axis=-1)
    c = friction.relative_velocities(np.diff(L, axis=0))
    forward, backward = robot.kinetic_n()
    u, _ = friction.balance(c, forward, backward)
    v = u[:, None] + c
    return v.sum(axis=0), np.where(v > 0, v * forward, -v * backward).sum()


def test_for_the_papers_robot_the_polyline_walks_as_eq_3_says():
    gait = random_gait()
    t = np.union1d(np.linspace(0, gait.cycle_s, 5001), gait.times_s)
    x = model.feet_from_lengths(*gait.lengths(t))
    assert np.allclose(model.predict(gait).feet_mm_per_cycle, [xi[-1] - xi[0] for xi in x], atol=1e-9)


def test_linear_knots_are_met_exactly_and_joined_by_straight_lines():
    g = KnotGait((0.0, 1.0, 3.0), (80.0, 100.0, 90.0), (120.0, 100.0, 110.0), 4.0)
    L1, L2 = g.lengths(np.array([0.0, 0.5, 1.0, 2.0, 3.5, 4.0, 4.5]))
    assert L1.tolist() == [80.0, 90.0, 100.0, 95.0, 85.0, 80.0, 90.0]
    assert L2.tolist() == [120.0, 110.0, 100.0, 105.0, 115.0, 120.0, 110.0]
    assert g.fastest_rates_mm_s() == (20.0, 20.0)
    r1, _ = g.rates(np.array([0.5, 2.0, 3.5]))
    assert r1.tolist() == [20.0, -5.0, -10.0]


def test_the_cubic_meets_its_knots_and_is_exact_for_a_parabola_between_them():
    t = np.linspace(0, 1, 11)[:-1]
    g = KnotGait(tuple(t), tuple(100 + 5 * t), tuple(100 + 5 * t), 1.0, "cubic")
    assert np.array_equal(g.lengths(t)[0], 100 + 5 * t)
    parabola = KnotGait(tuple(t), tuple(100 + 30 * (t - 0.5) ** 2), tuple(100 + 30 * (t - 0.5) ** 2), 1.0, "cubic")
    inner = np.linspace(0.15, 0.85, 57)
    assert np.allclose(parabola.lengths(inner)[0], 100 + 30 * (inner - 0.5) ** 2, atol=1e-12)


@pytest.mark.parametrize("robot_file", [None, "anchored.toml", "slippery.toml"])
def test_a_polyline_gait_is_integrated_exactly(robot_file):
    robot = robots.Robot.paper(1.0) if robot_file is None else robots.load(robot_file.removesuffix(".toml"))
    for _ in range(4):
        gait = random_gait()
        pred = model.predict(gait, robot=None if robot_file is None else robot)
        feet, work = brute_force(gait, robot)
        assert np.allclose(pred.feet_mm_per_cycle, feet, atol=1e-9)
        assert pred.pa_mw * gait.cycle_s == pytest.approx(work, rel=1e-9)


def test_a_delay_of_l2_is_exact_and_a_whole_cycle_changes_nothing():
    gait = random_gait()
    for delay in (0.3, 1.1):
        shifted = gait.shifted(delay)
        t = RNG.uniform(0, gait.cycle_s, 50)
        assert np.allclose(shifted.lengths(t)[0], gait.lengths(t)[0], atol=1e-12)
        assert np.allclose(shifted.lengths(t)[1], gait.lengths(t - delay)[1], atol=1e-12)
    same = model.sweep(gait, 4)[0]
    assert same.feet_mm_per_cycle == model.predict(gait).feet_mm_per_cycle


def test_a_longer_cycle_walks_as_far_more_slowly():
    gait = random_gait()
    slow = gait.with_cycle(3 * gait.cycle_s)
    a, b = model.predict(gait), model.predict(slow)
    assert b.net_mm_per_cycle == pytest.approx(a.net_mm_per_cycle, abs=1e-9)
    assert b.va_mm_s == pytest.approx(a.va_mm_s / 3, rel=1e-12)


def test_the_massless_dynamic_model_of_a_knot_gait_is_its_sampled_quasi_static_model():
    gait = KnotGait((0.0, 0.32, 0.64), (81.0, 145.0, 81.0), (145.0, 81.0, 81.0), 0.96)
    pred = dynamic.predict(gait, servos=dynamic.Servos(speed_mm_s=1e9))
    assert pred.net_mm_per_cycle == pytest.approx(model.predict(gait).net_mm_per_cycle, abs=1e-9)
    assert pred.net_mm_per_cycle == pytest.approx(64.0, abs=1e-9)
