"""The gait problems' linear programmes against the closed forms of docs/gaits.md, and against random gaits
(none may beat the programme's optimum or the energy bound)."""
import math

import numpy as np
import pytest

from snailctl.design import programmes, rates, search
from snailctl.errors import UsageError
from snailctl.gait.knots import KnotGait
from snailctl.gait.schedule import CYCLE_MAX_S, CYCLE_MIN_S
from snailctl.model import quasistatic as model
from snailctl.model import robot as robots
from tests.support.paths import ROOT

PAPER = robots.Robot.paper(1.0)
RNG = np.random.default_rng(14)
ROBOTS = {"paper": PAPER, **{name: robots.load(name)
                             for name in ("anchored", "slippery")}}


def random_robot():
    feet = [{"mass_kg": 0.1, "load_n": float(RNG.uniform(0.5, 2)), "mu_forward": float(RNG.uniform(0.1, 0.5)),
             "mu_backward": float(RNG.uniform(0.1, 0.5))} for _ in range(3)]
    return robots.from_dict({"foot": feet}, where="random")


def test_no_rate_walks_faster_than_a_third_of_the_servo_speed_on_the_papers_robot():
    s = 200.0
    a, b = np.meshgrid(np.linspace(-s, s, 401), np.linspace(-s, s, 401))
    V, P = rates.velocity_and_power(np.stack([a, b], -1), PAPER)
    assert V.max() == pytest.approx(s / 3, rel=1e-12)
    top = np.argwhere(V >= s / 3 * (1 - 1e-12))
    best = {(float(a[i, j]), float(b[i, j])) for i, j in top}
    assert best == {(0.0, s), (-s, 0.0), (s, -s)}      # the inchworm's three phases, and only they
    assert np.all(P >= 3 * np.maximum(V, 0) - 1e-9)    # power >= bound x speed at every instant


@pytest.mark.parametrize("name", ["paper", "anchored", "slippery", "random"])
def test_velocity_and_power_are_linear_between_the_rate_vertices(name):
    robot = random_robot() if name == "random" else ROBOTS[name]
    verts = rates.vertices((200.0, 120.0))[1:]
    angles = np.arctan2(verts[:, 1], verts[:, 0])
    order = np.argsort(angles)
    for k in range(len(order)):      # each triangle (origin, two neighbouring vertices)
        p, q = verts[order[k]], verts[order[(k + 1) % len(order)]]
        x, y = RNG.uniform(0, 1, (2, 50))
        x, y = np.minimum(x, 1 - y), np.minimum(y, 1 - x)
        inside = x[:, None] * p + y[:, None] * q
        V, P = rates.velocity_and_power(inside, robot)
        (Vp, Pp), (Vq, Pq) = (rates.velocity_and_power(v, robot) for v in (p, q))
        assert np.allclose(V, x * Vp + y * Vq, atol=1e-9) and np.allclose(P, x * Pp + y * Pq, atol=1e-9)


@pytest.mark.parametrize("s", [50.0, 120.0, 200.0, 333.0])
def test_the_fastest_gait_of_the_papers_robot_walks_at_a_third_of_the_servo_speed(s):
    mix = programmes.fastest(PAPER, (s, s))
    assert mix.va_mm_s == pytest.approx(s / 3, rel=1e-9)
    assert mix.pa_mw == pytest.approx(s, rel=1e-9)          # one foot at a time, at s, against 1 N
    vertices, weights = mix.moving()
    assert sorted(map(tuple, vertices)) == sorted([(0.0, s), (-s, 0.0), (s, -s)])
    assert np.allclose(weights, 1 / 3)


@pytest.mark.parametrize("s1, s2", [(100.0, 200.0), (200.0, 100.0), (80.0, 90.0)])
def test_with_unequal_servos_the_fastest_gait_is_the_inchworm_at_each_servos_speed(s1, s2):
    assert programmes.fastest(PAPER, (s1, s2)).va_mm_s == pytest.approx(1 / (1 / s1 + 1 / s2 + 1 / min(s1, s2)))


@pytest.mark.parametrize("name", ["paper", "anchored", "slippery", "random"])
def test_the_least_energy_per_mm_is_the_feet_forward_friction_at_any_reachable_speed(name):
    robot = random_robot() if name == "random" else ROBOTS[name]
    top = programmes.fastest(robot, (200.0, 200.0)).va_mm_s
    bound = search.energy_bound(robot)
    assert bound == pytest.approx(float(robot.kinetic_n()[0].sum()))
    if name in ("paper", "anchored", "slippery"):   # equal feet: the inchworm (or the ratchet) reaches it
        for v in (0.1 * top, 0.5 * top, top):
            mix = programmes.most_efficient(robot, (200.0, 200.0), v)
            assert mix.va_mm_s == pytest.approx(v) and mix.energy_mj_per_mm == pytest.approx(bound, rel=1e-9)
    elif top > 1e-9:
        assert programmes.most_efficient(robot, (200.0, 200.0), 0.5 * top).energy_mj_per_mm >= bound * (1 - 1e-9)
    else:   # a foot heavier than the other two together: nothing walks, and the programme says so
        with pytest.raises(UsageError, match="no gait within the servos' limits walks forward"):
            programmes.most_efficient(robot, (200.0, 200.0), 1.0)


def test_a_speed_no_gait_reaches_is_one_sentence():
    with pytest.raises(UsageError, match=r"^no gait within the servos' limits walks forward at 70 mm/s: the fastest "
                                         r"walks at 66.67 mm/s \(give --speed above 0 and at most that\).$"):
        programmes.most_efficient(PAPER, (200.0, 200.0), 70.0)
    with pytest.raises(UsageError, match="walks forward at -1 mm/s"):
        programmes.most_efficient(PAPER, (200.0, 200.0), -1.0)


@pytest.mark.parametrize("name", ["paper", "anchored", "slippery", "random"])
def test_no_random_gait_beats_the_optimum_or_the_bound(name):
    robot = random_robot() if name == "random" else ROBOTS[name]
    s = 200.0
    top = programmes.fastest(robot, (s, s)).va_mm_s
    bound = search.energy_bound(robot)
    for _ in range(60):
        n = int(RNG.integers(3, 12))
        L = RNG.uniform(80, 140, (n, 2))
        t = np.concatenate([[0.0], np.sort(RNG.uniform(0, 1, n - 1))])
        closed = np.vstack([L, L[:1]])
        dt = np.diff(np.append(t, 1.0))
        cycle = float(np.max(np.abs(np.diff(closed, axis=0)) / dt[:, None]) / s) * 1.0000001   # at the speed limit
        if not CYCLE_MIN_S <= cycle <= CYCLE_MAX_S:   # knots so close that no board plays the cycle: not a gait
            continue
        gait = KnotGait(tuple(t * cycle), tuple(L[:, 0]), tuple(L[:, 1]), cycle)
        pred = model.predict(gait, robot=None if name == "paper" else robot)
        assert pred.va_mm_s <= top * (1 + 1e-9)
        if pred.va_mm_s > 1e-9:
            assert pred.pa_mw / pred.va_mm_s >= bound * (1 - 1e-9)
    assert math.isfinite(top)
