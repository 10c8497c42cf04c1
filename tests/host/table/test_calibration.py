"""Tests for snailctl.table.calibration: defaults, the mm <-> us map, and loading and validating TOML files."""
import numpy as np
import pytest

from snailctl.errors import CalibrationError, UsageError
from snailctl.table import calibration

GOOD = """
[tail]
pin = 9
mm0 = 110.0
us0 = 1450
us_per_mm = 18.5
min_us = 700
max_us = 2300
[head]
mm0 = 115.0
us0 = 1550.0
us_per_mm = -21.0
min_us = 750.0
max_us = 2250.0
"""


def test_defaults_and_exact_json_shape():
    assert calibration.DEFAULT.as_dict() == {"channels": [
        {"pin": 9, "name": "tail", "mm0": 113.0, "us0": 1500.0, "us_per_mm": 20.0, "min_us": 800.0, "max_us": 2200.0,
         "max_mm_s": 200.0, "jitter_us": 0.0, "backlash_mm": 0.0},
        {"pin": 10, "name": "head", "mm0": 113.0, "us0": 1500.0, "us_per_mm": -20.0, "min_us": 800.0, "max_us": 2200.0,
         "max_mm_s": 200.0, "jitter_us": 0.0, "backlash_mm": 0.0},
    ]}


def test_mm_to_us_and_back_numpy():
    cal = calibration.DEFAULT
    mm = np.array([84.0, 113.0, 142.0])
    assert np.array_equal(cal.mm_to_us(0, mm), [920.0, 1500.0, 2080.0])
    assert np.array_equal(cal.mm_to_us("head", mm), [2080.0, 1500.0, 920.0])
    assert np.allclose(cal.us_to_mm(1, cal.mm_to_us(1, mm)), mm)
    assert float(cal.us_to_mm("tail", 2080)) == 142.0
    assert cal.channel("head") is cal.channels[1] and cal.channel(0).pin == 9


def _write(tmp_path, text, name="cal.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_load_a_file(tmp_path):
    cal = calibration.load(_write(tmp_path, GOOD))
    tail, head = cal.channels
    assert (tail.pin, tail.name, tail.mm0, tail.us0, tail.us_per_mm, tail.min_us, tail.max_us) == \
        (9, "tail", 110.0, 1450.0, 18.5, 700.0, 2300.0)
    assert (head.pin, head.name, head.us_per_mm) == (10, "head", -21.0)
    assert isinstance(tail.us0, float)


def test_a_path_or_the_default_and_no_environment_in_the_core(tmp_path, monkeypatch):
    monkeypatch.setenv("SNAILCTL_CALIBRATION", str(_write(tmp_path, GOOD)))   # the CLI's business, not load()'s
    assert calibration.load() is calibration.DEFAULT
    assert calibration.load(_write(tmp_path, GOOD.replace("110.0", "111.0"), "b.toml")).channels[0].mm0 == 111.0


def test_the_speed_limit_is_optional_and_checked(tmp_path):
    cal = calibration.load(_write(tmp_path, GOOD.replace("max_us = 2300\n", "max_us = 2300\nmax_mm_s = 80\n")))
    assert (cal.channels[0].max_mm_s, cal.channels[1].max_mm_s) == (80.0, calibration.DEFAULT_MAX_MM_S)


@pytest.mark.parametrize("text,words", [
    ("[tail\nmm0 = 1", "not valid TOML"),
    (GOOD.replace("us0 = 1450\n", ""), "missing the key 'us0'"),
    (GOOD.replace("[head]", "[nose]"), "unknown table [nose]"),
    (GOOD.split("[head]")[0], "the [head] table is missing"),
    (GOOD.replace("mm0 = 110.0", 'mm0 = "110"'), "tail.mm0 must be a finite number"),
    (GOOD.replace("mm0 = 110.0", "mm0 = true"), "tail.mm0 must be a finite number"),
    (GOOD.replace("mm0 = 110.0", "mm0 = nan"), "tail.mm0 must be a finite number"),
    (GOOD.replace("min_us = 700", "min_us = 2300"), "min_us < max_us"),
    (GOOD.replace("min_us = 700", "min_us = 2400"), "min_us < max_us"),
    (GOOD.replace("min_us = 700", "min_us = 499"), "500 <= min_us"),
    (GOOD.replace("max_us = 2250.0", "max_us = 2500.5"), "max_us <= 2500"),
    (GOOD.replace("us_per_mm = -21.0", "us_per_mm = 1e-9"), "head.us_per_mm must be 0.1 to 1000 us/mm in size"),
    (GOOD.replace("us0 = 1450", "us0 = 2400"), "tail.us0 (2400 us, the home pulse) must lie within its limits 700..2300"),
    (GOOD.replace("mm0 = 110.0", "mm0 = true"), "tail.mm0 must be a finite number, not true."),
    (GOOD.replace("mm0 = 110.0", "mm0 = " + "9" * 400), "tail.mm0 must be a finite number, not an integer too large."),
    (GOOD.replace("us_per_mm = 18.5", "us_per_mm = 1e308"), "tail.us_per_mm must be 0.1 to 1000 us/mm in size"),
    (GOOD.replace("max_us = 2300", "max_us = 2300\nmax_mm_s = 0"), "tail.max_mm_s must be above 0"),
    (GOOD.replace("max_us = 2300", "max_us = 2300\nmax_mm_s = -5"), "tail.max_mm_s must be above 0"),
    (GOOD.replace("us_per_mm = -21.0", "us_per_mm = 0"), "head.us_per_mm must be 0.1 to 1000 us/mm in size (either sign), not 0."),
    (GOOD.replace("pin = 9", "pin = 10"), "pin 9, not 10"),
    (GOOD.replace("pin = 9", "gain = 9"), "unknown key 'gain'"),
    ("tail = 3\n[head]\nmm0 = 1", "[tail] must be a table"),
])
def test_bad_files_are_calibration_errors(tmp_path, text, words):
    path = _write(tmp_path, text)
    with pytest.raises(CalibrationError) as e:
        calibration.load(path)
    assert words in str(e.value) and str(path) in str(e.value)
    assert isinstance(e.value, UsageError)


def test_missing_file(tmp_path):
    with pytest.raises(CalibrationError, match="cannot read the calibration file"):
        calibration.load(tmp_path / "nope.toml")


def test_a_file_that_is_not_utf8_is_one_sentence(tmp_path):
    path = tmp_path / "b.toml"
    path.write_bytes(b"\xff\xfe")
    with pytest.raises(CalibrationError) as e:
        calibration.load(path)
    assert str(e.value) == f"the calibration file {path} is not UTF-8 text (byte 0)."


def test_an_endless_file_is_read_only_up_to_its_cap(tmp_path):
    with pytest.raises(CalibrationError) as e:
        calibration.load("/dev/zero")
    assert str(e.value) == "the calibration file /dev/zero is over 64 KiB: is it the right file?"


def test_the_dynamic_models_servos_come_from_the_calibration(tmp_path):
    from snailctl.model import predictions
    text = GOOD.replace("max_us = 2300\n", "max_us = 2300\nmax_mm_s = 120\njitter_us = 3\nbacklash_mm = 0.4\n")
    cal = calibration.load(_write(tmp_path, text))
    servos = predictions.servos_for("dynamic", cal)
    assert (servos.speed_mm_s, servos.backlash_mm) == (120.0, 0.4)
    assert servos.jitter_mm == pytest.approx(3 / ((18.5 + 21.0) / 2))
    assert predictions.servos_for("dynamic", cal, speed_mm_s=50.0).speed_mm_s == 50.0


@pytest.mark.parametrize("line, words", [("jitter_us = -1", "tail.jitter_us must be from 0 to 1000 us"),
                                         ("backlash_mm = 200", "tail.backlash_mm must be from 0 to 100 mm")])
def test_bad_servo_imperfections(tmp_path, line, words):
    with pytest.raises(CalibrationError) as e:
        calibration.load(_write(tmp_path, GOOD.replace("max_us = 2300\n", f"max_us = 2300\n{line}\n")))
    assert words in str(e.value)
