"""Tests for the generalised quasi-static model (snailctl.model.friction, chain, model with a robot): the
paper's model as a special case to 1e-12, loads, directional friction, N feet, against brute force."""
import numpy as np
import pytest

from snailctl.errors import UsageError
from snailctl.gait.schedule import Gait, cycle_of, shape_at
from snailctl.model import chain, friction
from snailctl.model.quasistatic import classify, feet_steps, predict, predict_chain, sweep
from snailctl.model.robot import Foot, Robot


def robot(*feet):
    """A robot from (load_n, mu_forward, mu_backward) per foot, massless, static = kinetic."""
    return Robot(tuple(Foot(0.0, n, f, b, f, b) for n, f, b in feet), source="test")


def _paper_reference(waveform, T, A, B, phases):
    """Today's model, written independently: Eq. 3 on the paper's breakpoints (zeros of dL1, dL2, dL1 +- dL2)."""
    cycle = cycle_of(waveform, T)
    out = []
    for phase in phases:
        t = np.sort(np.clip(np.concatenate([
            [0.0, T, cycle], T / 2 * np.arange(4), np.mod(phase, T / 2) + T / 2 * np.arange(4),
            np.mod(phase / 2, T / 4) + T / 4 * np.arange(8)]), 0, cycle))
        L1, L2 = shape_at(waveform, T, A, B, t)[0], shape_at(waveform, T, A, B, t - phase)[0]
        mid = (t[1:] + t[:-1]) / 2
        r1, r2 = shape_at(waveform, T, A, B, mid)[1], shape_at(waveform, T, A, B, mid - phase)[1]
        foot = classify(r1, r2)
        d1, d2 = np.diff(L1), np.diff(L2)
        steps = np.where(foot[:, None] == 2, np.stack([-d1, 0 * d1, d2], 1),
                         np.where(foot[:, None] == 1, np.stack([0 * d1, d1, d1 + d2], 1),
                                  np.stack([-d1 - d2, -d2, 0 * d1], 1)))
        out.append((steps.sum(axis=0), np.abs(steps).sum()))
    return out


@pytest.mark.parametrize("waveform,T,A", [("cosine-line", 10.0, 29.0), ("cosine-line", 3.7, 12.0),
                                          ("cosine", 10.0, 29.0), ("cosine", 5.0, 20.0)])
@pytest.mark.parametrize("load_n", [1.0, 0.35, 2.5])
def test_equal_isotropic_feet_reduce_to_todays_model_to_1e_12(waveform, T, A, load_n):
    g = Gait(waveform, T, amplitude_mm=A)
    same = robot(*[(load_n, 0.3, 0.3)] * 3)
    for p, q, (feet, travel) in zip(sweep(g, 240, robot=same), sweep(g, 240, friction_n=0.3 * load_n),
                                    _paper_reference(waveform, T, A, 113.0, np.arange(240) * g.cycle_s / 239)):
        assert np.max(np.abs(np.array(p.feet_mm_per_cycle) - feet)) <= 1e-12 * max(1.0, np.abs(feet).max())
        assert p.net_mm_per_cycle == pytest.approx(feet.mean(), rel=1e-12, abs=1e-12)
        assert p.pa_mw == pytest.approx(0.3 * load_n * travel / g.cycle_s, rel=1e-12)
        assert (p.va_mm_s, p.pa_mw) == (q.va_mm_s, q.pa_mw)


def test_the_balance_is_eq_3_for_equal_feet():
    rng = np.random.default_rng(3)
    d = rng.normal(size=(20000, 2)) * rng.integers(0, 2, size=(20000, 2))  # zeros included
    d[:50, 1] = -d[:50, 0]                                                   # |dL1| = |dL2|
    u, resting = friction.balance(friction.relative_velocities(d), 1.0, 1.0)
    v = u[:, None] + friction.relative_velocities(d)
    assert np.allclose(v, feet_steps(d[:, 0], d[:, 1]), rtol=0, atol=1e-14)
    assert np.all(v[np.arange(len(d)), resting] == 0)
    assert np.all(v[np.arange(len(d)), classify(d[:, 0], d[:, 1]) - 1] == 0)   # Eq. 3's static foot rests


def test_the_balance_holds_for_any_feet():
    rng = np.random.default_rng(5)
    c = np.concatenate([np.zeros((5000, 1)), rng.normal(size=(5000, 4))], axis=1)
    fw, bw = rng.uniform(0.1, 2, size=(5000, 5)), rng.uniform(0.1, 2, size=(5000, 5))
    u, k = friction.balance(c, fw, bw)
    v = u[:, None] + c
    rows = np.arange(5000)
    assert np.all(k >= 0) and np.all(v[rows, k] == 0)
    others = np.where(v > 0, -fw, np.where(v < 0, bw, 0.0)).sum(axis=1)     # force of the sliding feet
    held = -others                                                            # the resting foot's force
    assert np.all(held >= -fw[rows, k] - 1e-12) and np.all(held <= bw[rows, k] + 1e-12)


def _brute_force(rob, waveform, T, A, phases, steps=200000):
    """Sampled: every small step the massless balance of the increments (no breakpoints)."""
    t = np.linspace(0, cycle_of(waveform, T), steps + 1)
    L = shape_at(waveform, T, A, 113.0, t[:, None] - np.asarray(phases)[None, :])[0]
    d = np.diff(friction.relative_velocities(L), axis=0)
    fw, bw = rob.kinetic_n()
    u, _ = friction.balance(d, fw, bw)
    moves = u[:, None] + d
    return moves.sum(axis=0), np.where(moves > 0, moves * fw, -moves * bw).sum()


@pytest.mark.parametrize("waveform", ["cosine-line", "cosine"])
@pytest.mark.parametrize("feet,phases", [
    ([(0.5, 0.3, 0.3), (2.0, 0.3, 0.3), (0.8, 0.3, 0.3)], [0.0, 3.1]),            # unequal loads
    ([(1.0, 0.2, 0.5), (1.0, 0.3, 0.3), (1.0, 0.2, 0.5)], [0.0, 2.5]),            # directional head and tail
    ([(0.7, 0.1, 0.4), (1.3, 0.25, 0.2), (0.9, 0.3, 0.35), (1.1, 0.2, 0.6)], [0.0, 2.5, 6.1]),   # four feet
    ([(1.0, 0.3, 0.3), (0.6, 0.2, 0.4), (1.0, 0.1, 0.7), (0.4, 0.3, 0.3), (1.0, 0.2, 0.2)], [0.0, 1.0, 7.0, 4.0]),
])
def test_exact_chain_matches_brute_force(waveform, feet, phases):
    rob = robot(*feet)
    disp, va, pa, back = predict_chain(rob, waveform, 10.0, 29.0, 113.0, phases)
    bf_disp, bf_work = _brute_force(rob, waveform, 10.0, 29.0, phases)
    assert np.allclose(disp, bf_disp, rtol=1e-5, atol=1e-4)
    assert pa * cycle_of(waveform, 10.0) == pytest.approx(bf_work, rel=1e-5)
    assert np.allclose(disp, disp.mean())       # every foot moves the same over a cycle
    assert np.all(back >= 0)


def test_predict_chain_vectorises_over_any_leading_shape():
    rob = robot((0.7, 0.1, 0.4), (1.3, 0.25, 0.2), (0.9, 0.3, 0.35), (1.1, 0.2, 0.6))
    phases = np.random.default_rng(1).uniform(0, 15, size=(4, 3, 3))
    disp, va, pa, back = predict_chain(rob, "cosine-line", 10.0, 29.0, 113.0, phases)
    assert disp.shape == (4, 3, 4) and va.shape == pa.shape == (4, 3)
    one = predict_chain(rob, "cosine-line", 10.0, 29.0, 113.0, phases[2, 1])
    assert np.array_equal(one[0], disp[2, 1]) and one[1] == va[2, 1]
    with pytest.raises(UsageError, match="4 feet need 3 phases, not 2"):
        predict_chain(rob, "cosine", 10.0, 29.0, 113.0, [0.0, 1.0])


def test_directional_friction_makes_pure_cosine_move():
    ratchet = robot(*[(1.0, 0.2, 0.5)] * 3)     # backward friction above twice forward: no foot slides back
    preds = sweep(Gait("cosine", 10.0), 36, robot=ratchet)
    va = np.array([p.va_mm_s for p in preds])
    assert np.all(va > 0)
    assert va[0] == pytest.approx(4 * 29 / 10, rel=1e-12)  # phi = 0: each foot 4A forward per cycle
    for p in preds:   # nothing slides backward: net = every foot's travel, Pa = forward friction * travel
        assert p.pa_mw == pytest.approx(0.2 * 3 * p.net_mm_per_cycle / 10, rel=1e-12)
    mirrored = sweep(Gait("cosine", 10.0), 36, robot=robot(*[(1.0, 0.5, 0.2)] * 3))
    assert np.allclose([p.va_mm_s for p in mirrored], -va, atol=1e-12)
    isotropic = sweep(Gait("cosine", 10.0), 36, robot=robot(*[(1.0, 0.3, 0.3)] * 3))
    assert max(abs(p.va_mm_s) for p in isotropic) < 1e-9


def test_a_directional_tail_and_head_move_pure_cosine_too():
    rob = robot((1.0, 0.2, 0.5), (1.0, 0.3, 0.3), (1.0, 0.2, 0.5))
    va = [p.va_mm_s for p in sweep(Gait("cosine", 10.0), 12, robot=rob)]
    assert max(va) > 0.5 and min(va) >= -1e-12


def test_equal_loads_scale_only_pa():
    g = Gait("cosine-line", 10.0, phase_s=3.3)
    a = predict(g, robot=robot((0.5, 0.3, 0.6), (1.5, 0.3, 0.4), (1.0, 0.2, 0.6)))
    b = predict(g, robot=robot((1.0, 0.3, 0.6), (3.0, 0.3, 0.4), (2.0, 0.2, 0.6)))
    assert a.feet_mm_per_cycle == b.feet_mm_per_cycle and b.pa_mw == pytest.approx(2 * a.pa_mw, rel=1e-12)


def test_a_heavy_middle_foot_anchors_it():
    # Middle foot heavier than tail and head together: it never slides; the gait is then a pure
    # inchworm of the tail and head, which come back every cycle: no net motion.
    anchored = robot((1.0, 0.3, 0.3), (2.5, 0.3, 0.3), (1.0, 0.3, 0.3))
    for p in sweep(Gait("cosine-line", 10.0), 24, robot=anchored):
        assert abs(p.va_mm_s) < 1e-12


def test_friction_n_with_a_robot_is_refused():
    with pytest.raises(UsageError, match="the robot file gives each foot's friction: leave --friction-n out."):
        predict(Gait("cosine"), 2.0, robot(*[(1.0, 0.3, 0.3)] * 3))
    with pytest.raises(UsageError, match="a gait drives 3 feet, not the 4 of test"):
        predict(Gait("cosine"), robot=robot(*[(1.0, 0.3, 0.3)] * 4))


def test_breakpoints_lie_in_the_cycle_and_are_sorted():
    t = chain.breakpoints("cosine-line", 10.0, np.array([[0.0, 3.0], [0.0, 14.9]]))
    assert np.all(np.diff(t, axis=1) >= 0) and t.min() == 0.0 and t.max() == 15.0


@pytest.mark.parametrize("T,A", [(10.0, 29.0), (4.0, 12.0)])
def test_ratchet_closed_forms_for_pure_cosine(T, A):
    # No foot slides backward (mu_backward > 2 mu_forward on equal feet): foot 1 moves at
    # max(0, -dL1, -(dL1 + dL2)). At phi = 0 that is 2 (A w sin)+: 4A a cycle; at phi = T/2, dL1 + dL2 = 0:
    # (A w sin)+, 2A a cycle.
    ratchet = robot(*[(0.98, 0.16, 0.4)] * 3)
    assert predict(Gait("cosine", T, amplitude_mm=A, phase_s=0.0), robot=ratchet).va_mm_s == pytest.approx(
        4 * A / T, rel=1e-12)
    assert predict(Gait("cosine", T, amplitude_mm=A, phase_s=T / 2), robot=ratchet).va_mm_s == pytest.approx(
        2 * A / T, rel=1e-12)


def test_equal_feet_ignore_directional_friction_up_to_twice():
    # Three equal feet: one foot against two decides, so mu_backward < 2 mu_forward changes only Pa.
    g = Gait("cosine-line", 10.0)
    for p, q in zip(sweep(g, 24, robot=robot(*[(1.0, 0.2, 0.39)] * 3)), sweep(g, 24)):
        assert p.feet_mm_per_cycle == pytest.approx(q.feet_mm_per_cycle, abs=1e-12)
