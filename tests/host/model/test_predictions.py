"""Tests for snailctl.model.predictions: the model, robot and servos behind predict and sweep."""
import dataclasses

import pytest

from snailctl.errors import UsageError
from snailctl.gait.schedule import Gait
from snailctl.model import quasistatic as model, predictions

GAIT = Gait("cosine-line", 10.0)


def test_the_default_is_the_papers_model():
    phys = predictions.physics()
    assert phys.is_papers and phys.model_name == "quasi-static"
    preds = predictions.sweep_phases(GAIT, 13, phys)
    assert [p.va_mm_s for p in preds] == [p.va_mm_s for p in model.sweep(GAIT, 13)]


def test_a_period_sweep_predicts_each_gait(monkeypatch):
    gaits = [Gait("cosine-line", p, phase_s=p / 2) for p in predictions.check_periods([2, 4])]
    preds = predictions.sweep_periods(gaits)
    assert preds[1].va_mm_s == pytest.approx(4 * 29 / 12)
    # that the dynamic model predicts them (tests/host/model/test_dynamic.py: what it predicts)
    from snailctl.model import dynamic
    monkeypatch.setattr(dynamic, "predict",
                        lambda gait, *args, **kwargs: dataclasses.replace(model.predict(gait), model="dynamic"))
    gaits = [Gait("cosine-line", p) for p in predictions.DEFAULT_PERIODS_S]
    preds = predictions.sweep_periods(gaits, predictions.physics(model_name="dynamic"))
    assert [p.period_s for p in gaits] == [0.5, 1, 2, 5, 10] and {p.model for p in preds} == {"dynamic"}


@pytest.mark.parametrize("periods", [[], [0.5, -1], [float("inf")], [1.0] * (predictions.PERIODS_MAX + 1), ["2"]])
def test_the_periods_are_checked_with_their_field(periods):
    with pytest.raises(UsageError, match="^the periods must be 1 to 1000 finite numbers of seconds above 0") as e:
        predictions.check_periods(periods)
    assert e.value.field == "periods"
