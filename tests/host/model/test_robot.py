"""Tests for snailctl.model.robot: robot files, their defaults, and one sentence for each bad value."""
import re

import pytest

from snailctl.errors import UsageError
from snailctl.model import robot

FOOT = 'mass_kg = 0.1\nmu_forward = 0.3\nmu_backward = 0.4\n'


def write(tmp_path, text):
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return str(path)


def three(extra=("", "", "")):
    return "".join(f"[[foot]]\n{FOOT}{e}\n" for e in extra)


def test_defaults_load_and_static(tmp_path):
    r = robot.load(write(tmp_path, three(("load_n = 2.0\n", "mu_static_forward = 0.5\n", ""))))
    tail, middle, head = r.feet
    assert tail.load_n == 2.0 and middle.load_n == pytest.approx(0.981) and head.mass_kg == 0.1
    assert (middle.mu_static_forward, middle.mu_static_backward) == (0.5, 0.4)
    assert (tail.mu_static_forward, tail.mu_static_backward) == (0.3, 0.4)
    forward, backward = r.kinetic_n()
    assert forward[0] == pytest.approx(0.6) and backward[2] == pytest.approx(0.981 * 0.4)
    assert r.static_n()[0][1] == pytest.approx(0.981 * 0.5)
    assert r.source.endswith("robot.toml") and r.as_dict()["feet"][0]["load_n"] == 2.0


def test_without_a_file_the_model_is_the_papers(monkeypatch, tmp_path):
    monkeypatch.setenv("SNAILCTL_ROBOT", write(tmp_path, three()))   # the CLI's business, not load()'s
    assert robot.load() is None
    assert len(robot.load(write(tmp_path, three())).feet) == 3
    paper = robot.Robot.paper(0.5)
    assert paper.kinetic_n()[0].tolist() == [0.5] * 3 and paper.masses_kg.tolist() == [0.0] * 3


@pytest.mark.parametrize("text,sentence", [
    (three().replace("mass_kg = 0.1", "mass_kg = -0.1", 1), "foot 1 mass_kg must be a finite number from 0 to 1e6, not -0.1."),
    (three().replace("mu_forward = 0.3", "mu_forward = nan", 1), "foot 1 mu_forward must be a finite number from 0 to 1e6, not nan."),
    ("".join(f"[[foot]]\n{FOOT.replace('0.4', b)}" for b in ("0.4", "-0.4", "0.4")), "foot 2 mu_backward must be a finite number from 0 to 1e6, not -0.4."),
    (three(("", "", "load_n = inf\n")), "foot 3 load_n must be a finite number from 0 to 1e6, not inf."),
    (three(("", "", "load_n = true\n")), "foot 3 load_n must be a finite number from 0 to 1e6, not True."),
    (three(("", "mu_static_backward = 0.35\n", "")), "foot 2 mu_static_backward (0.35) must not be below mu_backward (0.4)."),
    (three(("mu_static_forward = 0.2\n", "", "")), "foot 1 mu_static_forward (0.2) must not be below mu_forward (0.3)."),
    (three(("", "")), "the robot needs 3 [[foot]] tables, tail first, not 2."),
    (three(("", "", "", "")), "the robot needs 3 [[foot]] tables, tail first, not 4."),
    ("", "the robot needs 3 [[foot]] tables, tail first, not 0."),
    (three(("mu = 1\n", "", "")), "foot 1 has an unknown key 'mu' (keys: mass_kg, mu_forward, mu_backward, load_n, "
     "mu_static_forward, mu_static_backward)."),
    (three().replace("mu_forward = 0.3\n", "", 1), "foot 1 is missing the key 'mu_forward'."),
    ("foot = 3\n", "the feet must be [[foot]] tables, tail first."),
    ("[servo]\nspeed = 1\n", "unknown key 'servo' (a robot file has [[foot]] tables and a [servos] table)."),
    (three().replace("mu_forward = 0.3", "mu_forward = 0"), "some foot needs a load and friction in each direction, "
     "or nothing holds the robot."),
])
def test_bad_values_get_one_sentence(tmp_path, text, sentence):
    path = write(tmp_path, text)
    with pytest.raises(UsageError) as e:
        robot.load(path)
    assert str(e.value) == f"{path}: {sentence}"


@pytest.mark.parametrize("content,sentence", [
    (b"\xff\xfe", r"is not UTF-8 text \(byte 0\)\."), (b"[[foot]\n", "is not valid TOML"),
    (b"x" * 70000, "is over 64 KiB: is it the right file")])
def test_unreadable_files(tmp_path, content, sentence):
    path = tmp_path / "r.toml"
    path.write_bytes(content)
    with pytest.raises(UsageError, match=sentence):
        robot.load(str(path))
    with pytest.raises(UsageError, match="cannot read the robot file /nonexistent/r.toml: No such file or directory."):
        robot.load("/nonexistent/r.toml")


def test_any_number_of_feet_through_the_api():
    r = robot.from_dict({"foot": [{"mass_kg": 0.1, "mu_forward": 0.3, "mu_backward": 0.3}] * 5}, feet=None)
    assert len(r.feet) == 5
    with pytest.raises(UsageError, match="needs 2 or more"):
        robot.from_dict({"foot": [{"mass_kg": 0.1, "mu_forward": 0.3, "mu_backward": 0.3}]}, feet=None)


def test_a_servos_table_gives_the_dynamic_models_servos_and_is_bounded_as_a_calibration(tmp_path):
    from snailctl.model import predictions
    from snailctl.table import calibration as calib
    assert {k: v[1] for k, v in robot.SERVO_BOUNDS.items()} == {
        "max_mm_s": calib.MAX_MM_S_MAX, "jitter_us": calib.JITTER_US_MAX, "backlash_mm": calib.BACKLASH_MM_MAX}
    path = write(tmp_path, three() + "[servos]\nbacklash_mm = 0.7\nmax_mm_s = 150\n")
    r = robot.load(path)
    assert r.servos == {"backlash_mm": 0.7, "max_mm_s": 150.0}
    servos = predictions.physics(path, model_name="dynamic").servos
    assert servos.backlash_mm == 0.7 and servos.speed_mm_s == 150.0 and servos.jitter_mm == 0.0
    assert predictions.physics(path, model_name="dynamic", speed_mm_s=120.0).servos.speed_mm_s == 120.0
    for text, sentence in (("backlash_mm = -1", "servos.backlash_mm must be a finite number from 0 to 100, not -1"),
                           ("max_mm_s = 0", "servos.max_mm_s must be a finite number above 0 and at most 100000"),
                           ("speed = 3", "[servos] has an unknown key 'speed'")):
        with pytest.raises(UsageError, match=re.escape(sentence)):
            robot.load(write(tmp_path, three() + f"[servos]\n{text}\n"))
