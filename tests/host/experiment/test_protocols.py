"""The built-in protocols are the paper's section IV choices; a TOML protocol is read and checked whole."""
import pytest

from snailctl.errors import UsageError
from snailctl.experiment import protocols
from snailctl.table import calibration

CAL = calibration.DEFAULT


def labels(name):
    return [(t.gait.waveform, t.gait.period_s, t.phase_label) for t in protocols.plan(protocols.load(name), CAL)]


def test_fig7_is_pure_cosine_at_t_over_4_and_3t_over_4():
    assert labels("fig7") == [("cosine", 10.0, "T/4"), ("cosine", 10.0, "3T/4")]


def test_fig8_is_cosine_line_at_t_over_2_3t_over_4_and_t():
    assert labels("fig8") == [("cosine-line", 10.0, "T/2"), ("cosine-line", 10.0, "3T/4"), ("cosine-line", 10.0, "T")]


@pytest.mark.parametrize("name, waveform, count, cycle_in_t", [("fig9-cosine", "cosine", 9, 1.0),
                                                                ("fig9-cosine-line", "cosine-line", 13, 1.5)])
def test_fig9_is_equidistant_phases_over_the_cycle_at_10_and_5_s(name, waveform, count, cycle_in_t):
    trials = protocols.plan(protocols.load(name), CAL)
    assert len(trials) == 2 * count
    for k, t in enumerate(trials):
        period = 10.0 if k < count else 5.0
        assert t.gait.waveform == waveform and t.gait.period_s == period and t.index == k
        assert t.phase_s == pytest.approx((k % count) * period / 8, abs=1e-12)   # steps of T/8, both ends
    assert trials[count - 1].phase_s == cycle_in_t * 10.0 and trials[count - 1].gait.phase_s == 0.0


def test_a_toml_protocol_with_a_list_of_phases(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('name = "short"\nwaveform = "cosine-line"\nperiods_s = [10, 5]\n'
                    'phases = ["T/4", "3T/4", "2.5s", 1]\ncycles = 3\namplitude_mm = 20\noffset_mm = 100\n')
    trials = protocols.plan(protocols.load(str(path)), CAL)
    assert [(t.gait.period_s, t.phase_label, t.phase_s) for t in trials] == [
        (10.0, "T/4", 2.5), (10.0, "3T/4", 7.5), (10.0, "2.5s", 2.5), (10.0, "1s", 1.0),
        (5.0, "T/4", 1.25), (5.0, "3T/4", 3.75), (5.0, "2.5s", 2.5), (5.0, "1s", 1.0)]
    assert {(t.plan.cycles, t.gait.amplitude_mm, t.gait.offset_mm) for t in trials} == {(3, 20.0, 100.0)}


def test_a_protocol_round_trips_through_its_dict():
    for p in protocols.BUILT_IN.values():
        assert protocols.from_dict(p.as_dict()) == p


BAD = [
    ('waveform = "sine"\nperiods_s = [10]\nphases = 3', "waveform must be one of cosine-line, cosine, not 'sine'"),
    ('waveform = "cosine"\nphases = 3', "the key 'periods_s' is missing"),
    ('waveform = "cosine"\nperiods_s = []\nphases = 3', "periods_s must be a number or a non-empty list"),
    ('waveform = "cosine"\nperiods_s = [0]\nphases = 3', "periods_s must be a number above 0, not 0"),
    ('waveform = "cosine"\nperiods_s = [10]\nphases = 0', "phases must be a count from 1 to 1000"),
    ('waveform = "cosine"\nperiods_s = [10]\nphases = [true]', "phases must be a count or a non-empty list"),
    ('waveform = "cosine"\nperiods_s = [10]\nphases = 3\ncycles = 0', "cycles must be a whole number from 1"),
    ('waveform = "cosine"\nperiods_s = [10]\nphases = 3\nspeed = 2', "unknown key 'speed'"),
    ('waveform = "cosine"\nperiods_s = [10]\nphases = 3\noffset_mm = "x"', "offset_mm must be a number"),
    ('waveform = "cosine"\nperiods_s = [10]\nphases = ["T/0"]', "cannot read the phase 'T/0'"),
    ('waveform = "cosine"\nperiods_s = [10, 0.1]\nphases = 2', "trial 3 (cosine, T = 0.1 s, phi = 0): the tail "
                                                               "servo would have to move L1 at 1822.1 mm/s"),
    ('waveform = "cosine"\nperiods_s = [10, 0.01]\nphases = 2', "trial 3 (cosine, T = 0.01 s, phi = 0): the period "
                                                                "must be from 0.04 s to 1310.7 s, not 0.01 s"),
    ('waveform = "cosine"\nperiods_s = [10]\nphases = 2\namplitude_mm = 40',
     "trial 1 (cosine, T = 10 s, phi = 0): the tail servo would need 2300 us"),
    ("this is [not toml", "is not valid TOML"),
]


@pytest.mark.parametrize("text, fragment", BAD)
def test_a_bad_protocol_is_one_sentence(tmp_path, text, fragment):
    path = tmp_path / "p.toml"
    path.write_text(text)
    with pytest.raises(UsageError) as e:
        protocols.plan(protocols.load(str(path)), CAL)
    assert fragment in str(e.value) and str(e.value).count(". ") == 0 and str(e.value).endswith(".")


def test_an_unknown_name_or_a_missing_file():
    with pytest.raises(UsageError, match="unknown protocol 'fig10': use one of fig7, fig8, fig9-cosine"):
        protocols.load("fig10")
    with pytest.raises(UsageError, match="cannot read the protocol file /nonexistent.toml"):
        protocols.load("/nonexistent.toml")
