"""Tests for snailctl.gait.schedule: Table I of the paper, wrapping, rates and validation."""
import math

import numpy as np
import pytest

from snailctl.errors import UsageError
from snailctl.gait.schedule import Gait


def test_defaults_are_the_papers():
    g = Gait("cosine-line")
    assert (g.period_s, g.amplitude_mm, g.offset_mm, g.phase_s, g.cycle_s) == (10.0, 29.0, 113.0, 5.0, 15.0)
    assert Gait("cosine").cycle_s == 10.0
    assert Gait.make("cosine", period_s=4.0).phase_s == 2.0


@pytest.mark.parametrize("T", [2.0, 3.7, 10.0])
def test_cosine_line_l1_is_table_one(T):
    g = Gait("cosine-line", T, phase_s=0.3 * T)
    t = np.linspace(0, 1.5 * T, 301, endpoint=False)
    L1, _ = g.lengths(t)
    expected = np.where(t < T, 29 * np.cos(2 * np.pi * t / T) + 113, 142.0)
    assert np.allclose(L1, expected, rtol=0, atol=1e-12)


def test_cosine_line_l2_starts_at_phi_and_wraps():
    # phi = 5T/4 at T = 10: L2's cosine runs over [12.5, 15) and wraps onto [0, 7.5); the line is [7.5, 12.5).
    g = Gait("cosine-line", 10.0, phase_s=12.5)
    cases = {12.5: 142.0, 0.0: 113.0, 2.5: 84.0, 7.5: 142.0, 10.0: 142.0, 12.4999: 142.0,
             14.0: 29 * math.cos(2 * math.pi * 1.5 / 10) + 113, 5.0: 29 * math.cos(2 * math.pi * 7.5 / 10) + 113}
    for t, L2 in cases.items():
        assert g.lengths(t)[1] == pytest.approx(L2, abs=1e-9), t


def test_cosine_line_l2_without_wrap():
    g = Gait("cosine-line", 10.0, phase_s=2.0)
    t = np.linspace(0, 15, 151, endpoint=False)
    in_cosine = (t >= 2.0) & (t < 12.0)
    expected = np.where(in_cosine, 29 * np.cos(2 * np.pi * (t - 2.0) / 10) + 113, 142.0)
    assert np.allclose(g.lengths(t)[1], expected, atol=1e-12)


def test_pure_cosine_is_table_one():
    g = Gait("cosine", 5.0, phase_s=1.25)
    t = np.linspace(-3, 12, 77)
    L1, L2 = g.lengths(t)
    assert np.allclose(L1, 29 * np.cos(2 * np.pi * t / 5) + 113, atol=1e-12)
    assert np.allclose(L2, 29 * np.cos(2 * np.pi * (t - 1.25) / 5) + 113, atol=1e-12)


@pytest.mark.parametrize("waveform", ["cosine-line", "cosine"])
def test_periodic_continuous_and_rates_are_derivatives(waveform):
    g = Gait(waveform, 4.0, phase_s=1.7)
    t = np.linspace(0, 3 * g.cycle_s, 2001)
    for a, b in zip(g.lengths(t), g.lengths(t + g.cycle_s)):
        assert np.allclose(a, b, atol=1e-9)
    h = 1e-6
    for L_plus, L_minus, rate in zip(g.lengths(t + h), g.lengths(t - h), g.rates(t)):
        assert np.allclose((L_plus - L_minus) / (2 * h), rate, atol=1e-4)
    fine = np.linspace(0, g.cycle_s, 100001)
    for L in g.lengths(fine):
        assert np.max(np.abs(np.diff(L))) < 1e-2  # no jump anywhere


def test_any_shape():
    g = Gait("cosine-line")
    t = np.arange(12.0).reshape(3, 4)
    L1, L2 = g.lengths(t)
    r1, r2 = g.rates(t)
    assert L1.shape == L2.shape == r1.shape == r2.shape == (3, 4)
    assert float(g.lengths(0.0)[0]) == 142.0


@pytest.mark.parametrize("phase_s,wrapped", [(-2.5, 12.5), (15.0, 0.0), (20.0, 5.0), (-15.0, 0.0), (7.5, 7.5)])
def test_phase_wraps_modulo_the_cycle(phase_s, wrapped):
    assert Gait("cosine-line", 10.0, phase_s=phase_s).phase_s == pytest.approx(wrapped)


def test_pure_cosine_phase_wraps_modulo_t():
    assert Gait("cosine", 10.0, phase_s=12.5).phase_s == pytest.approx(2.5)


@pytest.mark.parametrize("kwargs", [
    dict(waveform="square"), dict(period_s=0), dict(period_s=-1), dict(period_s=float("inf")),
    dict(period_s=float("nan")), dict(period_s="ten"), dict(period_s=True), dict(amplitude_mm=-1),
    dict(amplitude_mm=float("nan")), dict(offset_mm=20.0, amplitude_mm=29.0), dict(phase_s=float("inf")),
    dict(phase_s=None, period_s=None),
])
def test_bad_values_are_usage_errors(kwargs):
    kwargs = {"waveform": "cosine-line", **kwargs}
    with pytest.raises(UsageError) as e:
        Gait(**kwargs)
    assert str(e.value).endswith(".")
