"""Tests for snailctl.model.quasistatic: the paper's closed forms, sweeps, and the sampled model converging to them."""
import json

import numpy as np
import pytest

from snailctl.errors import UsageError
from snailctl.gait.schedule import Gait
from snailctl.model.quasistatic import classify, feet_from_lengths, feet_steps, predict, sweep

CASES = [(T, A, fk) for T in (2.0, 3.7, 10.0, 20.0) for A in (10.0, 29.0) for fk in (1.0, 0.35)]


def _line(T, A, phase_fraction, fk=1.0):
    return predict(Gait("cosine-line", T, amplitude_mm=A, offset_mm=113.0, phase_s=phase_fraction * T), fk)


@pytest.mark.parametrize("T,A,fk", CASES)
def test_cosine_line_matches_the_paper(T, A, fk):
    va_max, C = 4 * A / (3 * T), A * fk / T
    forward, backward = _line(T, A, 0.5, fk), _line(T, A, 1.0, fk)
    assert forward.va_mm_s == pytest.approx(va_max, rel=1e-6)
    assert backward.va_mm_s == pytest.approx(-va_max, rel=1e-6)
    for fraction in (0.0, 0.75):
        assert abs(_line(T, A, fraction, fk).va_mm_s) < 1e-9
    assert forward.pa_mw == pytest.approx(4 * C, rel=1e-6)
    assert backward.pa_mw == pytest.approx(4 * C, rel=1e-6)
    assert _line(T, A, 0.0, fk).pa_mw == pytest.approx(16 * C / 3, rel=1e-6)
    assert forward.net_mm_per_cycle == pytest.approx(2 * A, rel=1e-6)
    assert forward.cycle_s == 1.5 * T and forward.period_s == T and forward.phase_s == 0.5 * T


@pytest.mark.parametrize("T,A", [(2.0, 29.0), (10.0, 29.0), (3.7, 12.0)])
def test_pa_extremes_and_va_extremes_over_a_sweep(T, A):
    # 121 phases, both ends, include 0, T/2, 3T/4 and T exactly (multiples of cycle/120 = T/80).
    preds = sweep(Gait("cosine-line", T, amplitude_mm=A), 121)
    pa = np.array([p.pa_mw for p in preds])
    va = np.array([p.va_mm_s for p in preds])
    C = A / T
    assert pa.min() == pytest.approx(4 * C, rel=1e-6) and pa.max() == pytest.approx(16 * C / 3, rel=1e-6)
    assert set(np.flatnonzero(np.isclose(pa, pa.min(), rtol=1e-9))) == {40, 80}
    assert np.argmax(pa) == 0
    assert va.max() == pytest.approx(4 * A / (3 * T), rel=1e-6) and np.argmax(va) == 40
    assert va.min() == pytest.approx(-4 * A / (3 * T), rel=1e-6) and np.argmin(va) == 80
    assert abs(va[60]) < 1e-9


@pytest.mark.parametrize("T,A", [(2.0, 29.0), (5.0, 29.0), (10.0, 7.0)])
def test_pure_cosine_never_moves(T, A):
    for p in sweep(Gait("cosine", T, amplitude_mm=A), 97):
        assert abs(p.va_mm_s) < 1e-9 and abs(p.net_mm_per_cycle) < 1e-9
        assert p.pa_mw > 0


@pytest.mark.parametrize("waveform", ["cosine-line", "cosine"])
def test_sweep_matches_predict_point_by_point(waveform):
    g = Gait(waveform, 7.0, amplitude_mm=25.0, offset_mm=110.0)
    preds = sweep(g, 37, friction_n=0.8)
    assert len(preds) == 37
    for k, p in enumerate(preds):
        q = predict(Gait(waveform, 7.0, amplitude_mm=25.0, offset_mm=110.0, phase_s=k * g.cycle_s / 36), 0.8)
        assert p.phase_s == pytest.approx(k * g.cycle_s / 36, abs=1e-12)   # both ends: the last is the cycle
        for key in ("net_mm_per_cycle", "va_mm_s", "pa_mw"):
            assert getattr(p, key) == pytest.approx(getattr(q, key), rel=1e-12, abs=1e-12)
        assert np.allclose(p.feet_mm_per_cycle, q.feet_mm_per_cycle, atol=1e-12)


def test_every_foot_moves_the_same_over_a_cycle():
    for p in sweep(Gait("cosine-line", 10.0), 50):
        assert np.allclose(p.feet_mm_per_cycle, p.net_mm_per_cycle, atol=1e-9)


def _sampled(g, step_s, fk=1.0):
    t = np.linspace(0, g.cycle_s, int(round(g.cycle_s / step_s)) + 1)
    x = feet_from_lengths(*g.lengths(t))
    net = np.mean([xi[-1] - xi[0] for xi in x])
    return net / g.cycle_s, fk * sum(np.abs(np.diff(xi)).sum() for xi in x) / g.cycle_s


@pytest.mark.parametrize("waveform,T,fraction", [
    ("cosine-line", 10.0, 0.5), ("cosine-line", 10.0, 1.0), ("cosine-line", 3.7, 0.25),
    ("cosine-line", 5.0, 0.37), ("cosine-line", 20.0, 1.3), ("cosine", 10.0, 0.25), ("cosine", 4.0, 0.61)])
def test_sampled_model_converges_to_predict(waveform, T, fraction):
    g = Gait(waveform, T, phase_s=fraction * T)
    p = predict(g)
    va, pa = _sampled(g, 0.020)
    assert va == pytest.approx(p.va_mm_s, rel=5e-3, abs=1e-3 * 29 / T)
    assert pa == pytest.approx(p.pa_mw, rel=5e-3)
    va_fine, pa_fine = _sampled(g, g.cycle_s / 200000)
    assert va_fine == pytest.approx(p.va_mm_s, rel=1e-6, abs=1e-9)
    assert pa_fine == pytest.approx(p.pa_mw, rel=1e-6)


def test_feet_from_lengths_starts_and_keeps_the_lengths():
    g = Gait("cosine-line", 10.0, phase_s=3.3)
    L1, L2 = g.lengths(np.linspace(0, 40, 2001))
    x1, x2, x3 = feet_from_lengths(L1, L2)
    assert (x1[0], x2[0], x3[0]) == (-L1[0], 0.0, L2[0])
    assert np.allclose(x2 - x1, L1) and np.allclose(x3 - x2, L2)
    moves = np.abs(np.diff(np.vstack([x1, x2, x3]), axis=1)) > 0
    assert np.all(moves.sum(axis=0) <= 2)  # at least one static foot every step


@pytest.mark.parametrize("d1,d2,foot,steps", [
    (1.0, 2.0, 2, (-1.0, 0.0, 2.0)), (-1.0, -2.0, 2, (1.0, 0.0, -2.0)), (0.0, 3.0, 2, (0.0, 0.0, 3.0)),
    (1.0, 0.0, 2, (-1.0, 0.0, 0.0)), (1.0, -2.0, 1, (0.0, 1.0, -1.0)), (-2.0, 1.0, 3, (1.0, -1.0, 0.0)),
    (3.0, -3.0, 3, (0.0, 3.0, 0.0)), (0.0, 0.0, 2, (0.0, 0.0, 0.0))])
def test_classification_of_eq_3(d1, d2, foot, steps):
    assert classify(d1, d2) == foot
    assert tuple(feet_steps(d1, d2)) == steps


def test_zero_amplitude_is_still():
    p = predict(Gait("cosine-line", amplitude_mm=0.0))
    assert p.va_mm_s == 0 and p.pa_mw == 0


def test_as_dict_is_json_ready():
    d = predict(Gait("cosine-line")).as_dict()
    assert set(d) == {"model", "phase_s", "period_s", "cycle_s", "net_mm_per_cycle", "va_mm_s", "pa_mw", "feet_mm_per_cycle"}
    assert json.loads(json.dumps(d)) == d
    assert d["va_mm_s"] == pytest.approx(4 * 29 / 30) and len(d["feet_mm_per_cycle"]) == 3
    assert d["model"] == "quasi-static"


@pytest.mark.parametrize("friction_n", [-1.0, float("nan"), float("inf"), "1", True])
def test_bad_friction(friction_n):
    with pytest.raises(UsageError):
        predict(Gait("cosine-line"), friction_n)


@pytest.mark.parametrize("points", [0, -3, 2.5, True])
def test_bad_sweep_points(points):
    with pytest.raises(UsageError):
        sweep(Gait("cosine-line"), points)
