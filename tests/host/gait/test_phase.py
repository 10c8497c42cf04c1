"""Tests for snailctl.gait.phase: the accepted phase forms, the rejected ones, and wrapping by Gait."""
import pytest

from snailctl.errors import UsageError
from snailctl.gait.phase import parse_phase, read_seconds
from snailctl.gait.schedule import Gait


@pytest.mark.parametrize("text,seconds", [
    ("T/2", 5.0), ("3T/4", 7.5), ("0.5T", 5.0), ("T", 10.0), ("0", 0.0), ("1.25*T", 12.5),
    ("2.5s", 2.5), ("2.5", 2.5), (" 3 T / 4 ", 7.5), ("t/2", 5.0), ("3*T/4", 7.5), (".5T", 5.0),
    ("2.5 s", 2.5), ("2500ms", 2.5), ("2.5ms", 0.0025), ("-T/4", -2.5), ("+T/4", 2.5), ("1e-1s", 0.1), ("0T", 0.0), ("5T/4", 12.5), ("\tT\n", 10.0),
])
def test_accepted_forms(text, seconds):
    assert parse_phase(text, 10.0) == pytest.approx(seconds)


def test_period_scales_t_but_not_seconds():
    assert parse_phase("3T/4", 3.7) == pytest.approx(2.775)
    assert parse_phase("2.5", 3.7) == 2.5


@pytest.mark.parametrize("text", ["T/0", "abc", "-", "1e999", "3T/", "nan", "inf", "-inf", "", " ", "T*2",
                                  "T/1e999", "1e999T", "2.5 ks", "T/2/2", "0x10", "1,5", "TT", "3/4"])
def test_rejected_forms_name_the_accepted_ones(text):
    with pytest.raises(UsageError) as e:
        parse_phase(text, 10.0)
    message = str(e.value)
    assert repr(text) in message and "T/2" in message and "2.5s" in message and message.endswith(".")


@pytest.mark.parametrize("text,seconds", [("10", 10.0), ("10s", 10.0), ("10 s", 10.0), ("500ms", 0.5), ("-2", -2.0),
                                          ("1e999", float("inf"))])
def test_a_time_reads_with_or_without_its_unit(text, seconds):
    assert read_seconds(text) == seconds


@pytest.mark.parametrize("text", ["abc", "10 min", "nan", "T/2", ""])
def test_other_text_is_not_a_time(text):
    assert read_seconds(text) is None


def test_not_a_string_is_a_usage_error():
    with pytest.raises(UsageError):
        parse_phase(None, 10.0)


@pytest.mark.parametrize("text,waveform,wrapped", [
    ("-T/4", "cosine-line", 12.5), ("2T", "cosine-line", 5.0), ("3T/2", "cosine-line", 0.0),
    ("-T/4", "cosine", 7.5), ("5T/4", "cosine", 2.5)])
def test_gait_wraps_parsed_phases_modulo_the_cycle(text, waveform, wrapped):
    assert Gait(waveform, 10.0, phase_s=parse_phase(text, 10.0)).phase_s == pytest.approx(wrapped)
