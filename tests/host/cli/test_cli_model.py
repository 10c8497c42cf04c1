"""Tests for predict and sweep beyond the paper: --robot, --model dynamic, --over period, and dry runs
through the dynamic model (snailsim://?robot=FILE)."""
import json

import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from snailctl.gait.schedule import Gait
from snailctl.model import quasistatic as model
from snailctl.model.robot import load

ROBOT = "".join("[[foot]]\nmass_kg = 0.1\nmu_forward = 0.2\nmu_backward = 0.5\n" for _ in range(3))
SLIPPY = "".join("[[foot]]\nmass_kg = 0.1\nmu_forward = 0.08\nmu_backward = 0.08\nmu_static_forward = 0.1\n"
                 "mu_static_backward = 0.1\n" for _ in range(3))


def invoke(*args, env=None):
    return CliRunner().invoke(cli, list(args), env=env)


@pytest.fixture
def robot_file(tmp_path):
    path = tmp_path / "directional.toml"
    path.write_text(ROBOT)
    return str(path)


@pytest.fixture
def slippy_file(tmp_path):
    path = tmp_path / "slippy.toml"
    path.write_text(SLIPPY)
    return str(path)


def test_directional_robot_moves_pure_cosine(robot_file):
    out = invoke("predict", "--waveform", "cosine", "--phase", "T/4", "--robot", robot_file, "--json")
    assert out.exit_code == 0, out.output
    d = json.loads(out.stdout)
    exact = model.predict(Gait("cosine", phase_s=2.5), robot=load(robot_file))
    assert d["model"] == "quasi-static" and d["va_mm_s"] == exact.va_mm_s and d["va_mm_s"] > 5
    text = invoke("predict", "--waveform", "cosine", "--phase", "T/4", env={"SNAILCTL_ROBOT": robot_file}).stdout
    assert text.splitlines()[0] == f"model: quasi-static, robot {robot_file}"
    assert f"mW (friction from {robot_file})" in text
    paper = invoke("predict", "--waveform", "cosine", "--phase", "T/4").stdout
    assert "net displacement: 0.00 mm per cycle" in paper and not paper.startswith("model:")


def test_sweep_gives_the_phase_curve_for_a_robot(robot_file):
    rows = json.loads(invoke("sweep", "--points", "9", "--waveform", "cosine", "--robot", robot_file,
                             "--json").stdout)["points"]
    exact = model.sweep(Gait("cosine"), 9, robot=load(robot_file))
    assert [r["va_mm_s"] for r in rows] == [p.va_mm_s for p in exact] and min(r["va_mm_s"] for r in rows) > 5


def test_predict_dynamic_shows_slip(slippy_file):
    out = invoke("predict", "--model", "dynamic", "--period", "1", "--robot", slippy_file, "--json")
    d = json.loads(out.stdout)
    assert d["model"] == "dynamic" and len(d["slip_mm_per_cycle"]) == 3
    assert d["net_mm_per_cycle"] < 58.0 - 0.5 and max(d["slip_mm_per_cycle"]) > 0.5
    text = invoke("predict", "--model", "dynamic", "--period", "1", "--robot", slippy_file, "--jitter-us", "4").stdout
    lines = text.splitlines()
    assert lines[0] == f"model: dynamic, robot {slippy_file}, servos 200 mm/s, jitter +-0.2 mm, backlash 0 mm"
    assert lines[-1].startswith("slid backward:") and lines[-1].endswith("mm per cycle (tail, middle, head)")


def test_sweep_over_period(slippy_file):
    out = invoke("sweep", "--over", "period", "--periods", "0.92,1,3", "--model", "dynamic", "--robot", slippy_file,
                 "--json")   # within the servos' 200 mm/s (182/T mm/s): shorter periods are speed-limited too
    doc = json.loads(out.stdout)
    assert doc["over"] == "period" and doc["model"] == "dynamic"
    rows = doc["points"]
    assert [r["period_s"] for r in rows] == [0.92, 1.0, 3.0] and [r["phase_s"] for r in rows] == [0.46, 0.5, 1.5]
    ratio = [r["va_mm_s"] / (4 * 29 / (3 * r["period_s"])) for r in rows]
    assert ratio[0] < ratio[1] < ratio[2] and ratio[2] == pytest.approx(1.0, abs=1e-6)
    text = invoke("sweep", "--over", "period", "--periods", "2,4", "--phase", "3T/4").stdout.splitlines()
    assert text[0] == "model: quasi-static, the paper's robot"
    assert text[1] == "cosine-line, A = 29 mm, B = 113 mm, phi = 3T/4"
    assert text[3].split() == ["2.000", "1.500", "0.00", "0.000", "66.01", "-"]


@pytest.mark.parametrize("args,sentence", [
    (["predict", "--jitter-us", "2"], "--jitter-us belongs to the dynamic model: add --model dynamic."),
    (["sweep", "--backlash-mm", "1"], "--backlash-mm belongs to the dynamic model: add --model dynamic."),
    (["predict", "--model", "dynamic", "--servo-speed", "0"], "the servo speed must be a number above 0, not 0.0 (--servo-speed)."),
    (["predict", "--model", "dynamic", "--jitter-us", "-1"], "the jitter must be from 0 to 1000 us, not -1.0 (--jitter-us)."),
    (["predict", "--model", "dynamic", "--backlash-mm", "nan"], "the backlash must be a number from 0 to 1000, not nan (--backlash-mm)."),
    (["predict", "--robot", "/nonexistent.toml"],
     "cannot read the robot file /nonexistent.toml: No such file or directory."),
    (["sweep", "--periods", "1,2"], "--periods belongs to sweep --over period."),
    (["sweep", "--over", "period", "--periods", "1,x"],
     "the periods must be numbers of seconds separated by commas, not '1,x' (--periods)."),
    (["sweep", "--over", "period", "--periods", "1,-2"],
     "the periods must be 1 to 1000 finite numbers of seconds above 0, not '1,-2' (--periods)."),
    (["sweep", "--phase", "T/2"], "this command goes through every phase: leave --phase out."),
    (["predict", "--model", "elastic"], "Invalid value for '--model': 'elastic' is not one of 'quasi-static', 'dynamic'."),
])
def test_bad_model_input_exits_2_with_one_sentence(args, sentence):
    result = invoke(*args)
    assert result.exit_code == 2 and result.stderr.strip().splitlines()[-1].endswith(sentence), result.stderr


def test_friction_n_with_a_robot_exits_2(robot_file):
    result = invoke("predict", "--robot", robot_file, "--friction-n", "2")
    assert result.exit_code == 2
    assert result.stderr == "Error: the robot file gives each foot's friction: leave --friction-n out.\n"


def test_bad_robot_file_exits_2(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(SLIPPY.replace("mu_static_forward = 0.1", "mu_static_forward = 0.05", 1))
    result = invoke("predict", "--robot", str(path))
    assert result.exit_code == 2 and result.stderr == (
        f"Error: {path}: foot 1 mu_static_forward (0.05) must not be below mu_forward (0.08).\n")


def test_dry_run_through_the_dynamic_model_shows_slip(slippy_file):
    def run(url):
        result = invoke("run", "--phase", "T/2", "--period", "1", "--cycles", "2", "--json", "--port", url)
        assert result.exit_code == 0, result.output
        return json.loads(result.stdout)
    ideal, slipping = run("snailsim://"), run(f"snailsim://?robot={slippy_file}")
    assert ideal["simulated_mm"] == pytest.approx(116.0, abs=0.5)
    assert slipping["simulated_mm"] < ideal["simulated_mm"] - 2
    bad = invoke("run", "--phase", "T/2", "--port", "snailsim://?robot=/nonexistent.toml")
    assert bad.exit_code == 2 and bad.stderr == ("Error: cannot open snailsim://?robot=/nonexistent.toml: cannot "
                                                "read the robot file /nonexistent.toml: No such file or directory.\n")
