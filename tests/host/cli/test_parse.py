"""Tests for snailctl.cli.parse: command-line text into the core's values, errors carrying the core's field."""
import pytest

from snailctl.cli import parse
from snailctl.errors import UsageError


@pytest.mark.parametrize("text,seconds", [("10", 10.0), ("10s", 10.0), ("10 s", 10.0), ("500ms", 0.5), ("-2", -2.0),
                                          (8.0, 8.0)])
def test_times_take_their_unit(text, seconds):
    assert parse.seconds(text, "period", "period_s") == seconds


@pytest.mark.parametrize("text,sentence", [
    ("abc", "the period must be a number, not 'abc'."), ("10 min", "the period must be a number, not '10 min'."),
    ("1e999", "the period must be a finite number, not '1e999'."),
    ("nan", "the period must be a finite number, not 'nan'."),
])
def test_other_time_text_is_refused_with_the_field(text, sentence):
    with pytest.raises(UsageError) as e:
        parse.seconds(text, "period", "period_s")
    assert (str(e.value), e.value.field) == (sentence, "period_s")


def test_numbers():
    assert parse.number("29", "amplitude", "amplitude_mm") == 29.0
    for text, sentence in (("abc", "the offset must be a number, not 'abc'."),
                           ("inf", "the offset must be a finite number, not 'inf'.")):
        with pytest.raises(UsageError) as e:
            parse.number(text, "offset", "offset_mm")
        assert (str(e.value), e.value.field) == (sentence, "offset_mm")


def test_lists():
    assert parse.seconds_list("0.5, 1,2s,500ms", "periods", "periods") == (0.5, 1.0, 2.0, 0.5)
    assert parse.seconds_list("1,1e999", "periods", "periods") == (1.0, float("inf"))   # the core checks the values
    with pytest.raises(UsageError, match=r"^the periods must be numbers of seconds separated by commas, not '1,x'\.$"):
        parse.seconds_list("1,x", "periods", "periods")
    assert parse.names(" mu_backward, foot2.mass_kg ,jitter_us,") == ("mu_backward", "foot2.mass_kg", "jitter_us")
