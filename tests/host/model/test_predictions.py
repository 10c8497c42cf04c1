"""Tests for snailctl.model.predictions: the model, robot and servos behind predict and sweep."""
import dataclasses

import pytest

from snailctl.errors import UsageError
from snailctl.model import quasistatic as model, predictions

ARGS = dict(waveform="cosine-line", period_s="10", phase_text=None, amplitude_mm="29", offset_mm="113")


def test_the_default_is_the_papers_model():
    phys = predictions.physics()
    assert phys.is_papers and phys.model_name == "quasi-static"
    gait, preds = predictions.sweep_phases(ARGS, 13, phys)
    assert [p.va_mm_s for p in preds] == [p.va_mm_s for p in model.sweep(gait, 13)]


def test_periods_take_the_phase_relative_to_each_period_or_as_a_time(monkeypatch):
    gaits, preds = predictions.sweep_periods(ARGS, "2,4")
    assert [g.phase_s for g in gaits] == [1.0, 2.0] and preds[1].va_mm_s == pytest.approx(4 * 29 / 12)
    gaits, _ = predictions.sweep_periods(dict(ARGS, phase_text="1.5s"), "2,4")
    assert [g.phase_s for g in gaits] == [1.5, 1.5]
    # which periods, and that the dynamic model predicts them (tests/host/model/test_dynamic.py: what it predicts)
    monkeypatch.setattr(predictions.dynamic, "predict",
                        lambda gait, *args, **kwargs: dataclasses.replace(model.predict(gait), model="dynamic"))
    gaits, preds = predictions.sweep_periods(ARGS, None, predictions.physics(model_name="dynamic"))
    assert [g.period_s for g in gaits] == [0.5, 1, 2, 5, 10] and {p.model for p in preds} == {"dynamic"}


def test_sweeping_phases_refuses_a_phase_and_periods():
    with pytest.raises(UsageError, match="leave --phase out"):
        predictions.sweep_phases(dict(ARGS, phase_text="T/2"), 4)
    with pytest.raises(UsageError, match="--periods belongs to sweep --over period."):
        predictions.sweep_phases(ARGS, 4, periods_text="1,2")
