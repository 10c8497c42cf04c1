"""Tests for snailctl.model.dynamic: Moreau stepping resolves stick and slip exactly, converges to the
quasi-static model as masses vanish or periods grow, and shows the paper's slip (short periods,
jitter, static above kinetic friction, backlash)."""
import json
import math

import numpy as np
import pytest

from snailctl.errors import UsageError
from snailctl.gait.schedule import Gait
from snailctl.model import dynamic, friction, predictions, quasistatic as model
from snailctl.model.robot import Foot, Robot
from snailctl.table.calibration import DEFAULT as CAL

FAST = dynamic.Servos(speed_mm_s=math.inf)


def feet(mass_kg=0.1, mu=0.3, mu_static=None, n=3, load_n=None):
    mu_static = mu if mu_static is None else mu_static
    load = mass_kg * 9.81 if load_n is None else load_n
    return Robot((Foot(mass_kg, load, mu, mu, mu_static, mu_static),) * n, source="test")


def test_every_step_obeys_momentum_and_coulomb_exactly():
    rng = np.random.default_rng(7)
    rob = Robot((Foot(0.05, 0.5, 0.3, 0.2, 0.4, 0.3), Foot(0.2, 2.0, 0.3, 0.3, 0.35, 0.3),
                 Foot(0.1, 1.0, 0.1, 0.5, 0.2, 0.5), Foot(0.08, 0.7, 0.3, 0.3, 0.3, 0.3)), source="test")
    lengths = np.full((64, 3), 100.0)
    chain = dynamic.Chain(rob, lengths, 0.004)
    m = rob.masses_kg
    rested = 0
    for _ in range(400):
        lengths = lengths + rng.normal(0, 0.3, lengths.shape) * rng.integers(0, 2, lengths.shape)
        was_resting, v_old = chain.resting.copy(), chain.u[:, None] + chain.c
        chain.step(lengths)
        v = chain.u[:, None] + chain.c
        force = (v - v_old) @ m / chain.h / 1000   # N: the friction sum that changed the momentum
        fw = np.where(was_resting, rob.static_n()[0], rob.kinetic_n()[0])
        bw = np.where(was_resting, rob.static_n()[1], rob.kinetic_n()[1])
        sliding = np.where(v > 0, -fw, np.where(v < 0, bw, 0.0)).sum(axis=1)
        held = force - sliding                      # what the resting feet carry
        rest = v == 0
        lo, hi = (-fw * rest).sum(axis=1), (bw * rest).sum(axis=1)
        assert np.all(held >= lo - 1e-9) and np.all(held <= hi + 1e-9)
        assert np.all(np.abs(held[~rest.any(axis=1)]) < 1e-9)  # nobody resting: friction alone
        rested += rest.sum()
        assert np.allclose(chain.positions_mm()[:, 1:] - chain.positions_mm()[:, :-1], lengths)
    assert rested > 1000


def test_massless_dynamic_is_the_quasi_static_step():
    g = Gait("cosine-line", 10.0, phase_s=3.1)
    p = dynamic.predict(g, servos=FAST, step_s=0.01)
    t = np.linspace(0, g.cycle_s, 1501)
    L = np.stack(g.lengths(t), axis=1)
    d = np.diff(friction.relative_velocities(L), axis=0)
    u, _ = friction.balance(d, 1.0, 1.0)
    assert np.allclose(p.feet_mm_per_cycle, (u[:, None] + d).sum(axis=0), atol=1e-9)
    q = model.predict(g)
    assert p.va_mm_s == pytest.approx(q.va_mm_s, rel=2e-3) and p.pa_mw == pytest.approx(q.pa_mw, rel=2e-3)


def _va(rob, T, fraction=0.5, servos=FAST, step_s=0.001):
    return dynamic.predict(Gait("cosine-line", T, phase_s=fraction * T), rob, servos=servos, step_s=step_s)


@pytest.fixture(scope="module")
def va_as_the_masses_vanish():
    """{phase in s: Va at each mass, 0.1 kg down to 0}, T = 1 s: one sweep a mass, its 16 phases (k * 0.1 s, both ends) side by side
    (as dear as one phase), shared by the phases tested."""
    out = {}
    for mass_kg in (0.1, 0.01, 0.003, 0.001, 0.0):
        for p in dynamic.sweep(Gait("cosine-line", 1.0), 16, feet(mass_kg, 0.1, load_n=0.0981), servos=FAST,
                               step_s=0.001):
            out.setdefault(round(p.phase_s, 9), []).append(p.va_mm_s)
    return out


@pytest.mark.xdist_group("dynamic-masses")   # one worker computes the module fixture for both
@pytest.mark.parametrize("fraction", [0.5, 0.3])
def test_converges_to_quasi_static_as_the_masses_vanish(fraction, va_as_the_masses_vanish):
    # Fixed loads, shrinking masses: inertia against friction shrinks; below a threshold nothing slips
    # that would not slip without mass, and the answer is the massless one (the quasi-static step).
    qs = model.predict(Gait("cosine-line", 1.0, phase_s=fraction), robot=feet(0.0, 0.1, load_n=0.0981))
    errors = [abs(va - qs.va_mm_s) for va in va_as_the_masses_vanish[fraction]]
    assert errors[0] > 5 and errors[1] > 0.1 and errors[0] > errors[1] > errors[2]
    assert max(errors[2:]) < 1e-3 * qs.va_mm_s


def test_converges_to_quasi_static_as_the_period_grows():
    rob = feet(0.1, 0.1)
    ratios = []
    for T in (0.5, 0.7, 1.0, 2.0, 4.0):
        ratios.append(_va(rob, T, step_s=T / 1000).va_mm_s / (4 * 29 / (3 * T)))
    assert ratios[0] < 0.7                       # less forward motion at short periods
    assert all(a <= b + 1e-9 for a, b in zip(ratios, ratios[1:]))
    assert ratios[-1] == pytest.approx(1.0, abs=1e-6)


def test_no_slip_at_the_best_phase_without_disturbance():
    p = _va(feet(0.1, 0.3), 10.0, servos=dynamic.Servos(), step_s=0.005)
    assert p.model == "dynamic" and max(p.slip_mm_per_cycle) < 1e-6
    assert p.net_mm_per_cycle == pytest.approx(58.0, rel=1e-9)


def test_jitter_makes_feet_slip_backward():
    rob = feet(0.1, 0.3)
    slips, nets = [], []
    for jitter_us in (0.0, 2.0, 4.0, 10.0):
        p = _va(rob, 1.0, servos=dynamic.Servos.from_pulses(CAL, jitter_us=jitter_us, seed=1), step_s=0.002)
        slips.append(sum(p.slip_mm_per_cycle))
        nets.append(p.net_mm_per_cycle)
    assert slips[0] < 1e-6 and all(a < b for a, b in zip(slips, slips[1:]))
    assert nets[0] == pytest.approx(58.0) and all(n < 58.0 for n in nets[1:])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_static_above_kinetic_slips_more(seed):
    servos = dynamic.Servos(jitter_mm=0.2, seed=seed)
    results = [_va(feet(0.1, mu, 0.4), 0.6, servos=servos) for mu in (0.4, 0.3, 0.2)]
    slips = [sum(p.slip_mm_per_cycle) for p in results]
    assert slips[0] < slips[1] < slips[2]
    assert results[0].net_mm_per_cycle > results[2].net_mm_per_cycle


def test_backlash_loses_its_play_every_stroke():
    for backlash_mm in (0.0, 1.0, 4.0):
        p = _va(feet(0.0, 0.3, load_n=1.0), 10.0, servos=dynamic.Servos(math.inf, backlash_mm=backlash_mm),
                step_s=0.01)
        assert p.net_mm_per_cycle == pytest.approx(58.0 - backlash_mm, abs=1e-6)


def test_a_slow_servo_shortens_the_stroke():
    fast = _va(feet(0.0, 0.3, load_n=1.0), 1.0, servos=dynamic.Servos(1000.0))
    slow = _va(feet(0.0, 0.3, load_n=1.0), 1.0, servos=dynamic.Servos(60.0))
    assert fast.net_mm_per_cycle == pytest.approx(58.0, rel=1e-3) and slow.net_mm_per_cycle < 40


def test_sweep_is_predict_side_by_side_and_json_has_slip():
    g = Gait("cosine", 2.0)
    rob = Robot((Foot(0.1, 0.98, 0.2, 0.5, 0.25, 0.5),) * 3, source="test")
    preds = dynamic.sweep(g, 5, rob, step_s=0.004)   # 5 phases over the cycle, both ends: k * 2 s / 4
    assert len(preds) == 5
    for k, p in enumerate(preds):
        q = dynamic.predict(Gait("cosine", 2.0, phase_s=k * 0.5), rob, step_s=0.004)
        assert p.feet_mm_per_cycle == pytest.approx(q.feet_mm_per_cycle, abs=1e-9)
        assert p.va_mm_s > 0.5  # directional friction: pure cosine moves
    d = preds[1].as_dict()
    assert d["model"] == "dynamic" and len(d["slip_mm_per_cycle"]) == 3 and json.loads(json.dumps(d)) == d


@pytest.mark.parametrize("kwargs,sentence", [
    (dict(speed_mm_s=0.0), "the servo speed must be a number above 0, not 0.0."),
    (dict(jitter_mm=-1.0), "the jitter must be a number from 0 to 1000, not -1.0."),
    (dict(backlash_mm=float("nan")), "the backlash must be a number from 0 to 1000, not nan."),
])
def test_bad_servos(kwargs, sentence):
    with pytest.raises(UsageError) as e:
        dynamic.Servos(**kwargs)
    assert str(e.value) == sentence


def test_bad_step_and_model_options():
    with pytest.raises(UsageError, match="the time step must be a finite number of seconds above 0, not 0.0."):
        dynamic.predict(Gait("cosine"), step_s=0.0)
    with pytest.raises(UsageError, match="--jitter-us belongs to the dynamic model: add --model dynamic."):
        predictions.servos_for("quasi-static", CAL, jitter_us=2.0)
    assert predictions.servos_for("quasi-static", CAL) is None
    assert predictions.servos_for("dynamic", CAL, jitter_us=4.0).jitter_mm == pytest.approx(0.2)
