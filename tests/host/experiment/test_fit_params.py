"""snailctl.experiment.fit_params: names, start values, the robot for a set of values, the files written."""
import dataclasses

import pytest

from snailctl.errors import UsageError
from snailctl.experiment import fit_params
from snailctl.model import robot as robots
from snailctl.table import calibration as calib

START = ("[[foot]]\nmass_kg = 0.1\nmu_forward = 0.2\nmu_backward = 0.3\nmu_static_backward = 0.35\n"
         "[[foot]]\nmass_kg = 0.2\nload_n = 3.0\nmu_forward = 0.2\nmu_backward = 0.3\n"
         "[[foot]]\nmass_kg = 0.3\nmu_forward = 0.2\nmu_backward = 0.5\n")


@pytest.fixture
def start(tmp_path):
    path = tmp_path / "start.toml"
    path.write_text(START)
    return fit_params.start(str(path), calib.DEFAULT, seed=4)


def test_names_shared_per_foot_and_servo():
    params = fit_params.from_names(("mu_backward", "foot2.mass_kg", "jitter_us"))
    assert [(p.key, p.foot, p.kind) for p in params] == [("mu_backward", None, "robot"), ("mass_kg", 2, "robot"),
                                                         ("jitter_us", None, "servo")]
    assert fit_params.from_names(("foot1.mu_forward", "foot3.mu_forward"))[1].foot == 3
    with pytest.raises(UsageError, match="'foot2.mu_backward' and 'foot2.mu_backward' set the same value"):
        fit_params.from_names(("foot2.mu_backward", "foot2.mu_backward"))
    with pytest.raises(UsageError, match="^unknown parameter 'footx.mass_kg'"):
        fit_params.from_names(("footx.mass_kg",))


def test_start_values_come_from_the_robot_file_and_the_calibration(start):
    slow = calib.Calibration((dataclasses.replace(calib.DEFAULT.channels[0], max_mm_s=150.0, backlash_mm=0.2),
                              dataclasses.replace(calib.DEFAULT.channels[1], jitter_us=2.0)))
    values = {p.name: start.value(p) for p in fit_params.from_names(("mu_backward", "foot2.load_n", "mass_kg"))
              + fit_params.from_names(("foot3.mu_backward",))}
    assert values == {"mu_backward": pytest.approx(1.1 / 3), "foot3.mu_backward": 0.5, "foot2.load_n": 3.0,
                      "mass_kg": pytest.approx(0.2)}
    servo = dataclasses.replace(start, calibration=slow)
    assert servo.servo_values() == {"max_mm_s": 150.0, "jitter_us": 2.0, "backlash_mm": 0.2}


def test_keys_the_file_leaves_out_follow_and_a_static_one_it_gives_is_never_below_its_kinetic(start):
    params = fit_params.from_names(("mu_backward", "mass_kg", "backlash_mm", "jitter_us"))
    robot, servos = start.physics(params, [0.4, 0.5, 0.7, 3.0])
    feet = robot.feet
    assert [f.mu_backward for f in feet] == [0.4] * 3
    assert [f.mu_static_backward for f in feet] == [0.4, 0.4, 0.4]     # 0.35 given, raised; the others follow
    assert [f.load_n for f in feet] == [0.5 * 9.81, 3.0, 0.5 * 9.81]   # foot 2 gives its load
    assert (servos.backlash_mm, servos.jitter_mm, servos.seed, servos.speed_mm_s) == (0.7, 3.0 / 20.0, 4, 200.0)
    robot, _ = start.physics(params, [0.32, 0.5, 0.0, 0.0])
    assert [f.mu_static_backward for f in robot.feet] == [0.35, 0.32, 0.32]


def test_the_files_written_read_back(start, tmp_path):
    params = fit_params.from_names(("foot1.mu_forward",))
    tables = start.tables_for(params, [0.123456789012345])
    (tmp_path / "fitted.toml").write_text(fit_params.robot_toml(tables, "fitted\nby a test"))
    fitted = robots.load(str(tmp_path / "fitted.toml"))
    assert fitted.feet[0].mu_forward == 0.123456789012345 and fitted.feet[1:] == start.robot.feet[1:]
    assert "load_n" not in (tmp_path / "fitted.toml").read_text().split("[[foot]]")[1]   # left out stays out
    text = fit_params.calibration_toml(calib.DEFAULT, {"max_mm_s": 180.5, "jitter_us": 1.5, "backlash_mm": 0.25}, "x")
    (tmp_path / "cal.toml").write_text(text)
    cal = calib.load(str(tmp_path / "cal.toml"))
    assert cal == calib.Calibration(tuple(dataclasses.replace(c, max_mm_s=180.5, jitter_us=1.5, backlash_mm=0.25)
                                          for c in calib.DEFAULT.channels))


def test_the_papers_robot_is_the_start_without_a_file():
    start = fit_params.start(None, calib.DEFAULT)
    assert start.robot.feet == robots.Robot.paper().feet and start.source == "the paper's robot"
    with pytest.raises(UsageError, match="^the seed must be a whole number, not 'x'.$"):
        fit_params.start(None, calib.DEFAULT, "x")
