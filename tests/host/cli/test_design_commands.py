"""snailctl gait export and optimize from the command line: what they write and print, and their bad input
(exit 2, one sentence, nothing written)."""
import json

import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from snailctl.gait import gaitfile
from snailctl.gait.schedule import Gait
from snailctl.table import build, calibration


def invoke(*args, env=None):
    return CliRunner().invoke(cli, [str(a) for a in args], env=dict({"SNAILCTL_PORT": None}, **(env or {})))


def test_export_writes_the_built_in_gait_and_run_plays_its_table(tmp_path):
    path = tmp_path / "c.csv"
    result = invoke("gait", "export", "--waveform", "cosine-line", "--phase", "3T/4", "--period", "8", "-o", path)
    assert result.exit_code == 0 and result.stdout == f"wrote gait file {path}: 120 knots, cubic, cycle 12 s\n"
    built_in = build.build_table(Gait("cosine-line", 8.0, phase_s=6.0), calibration.DEFAULT)
    assert build.build_table(gaitfile.load(path), calibration.DEFAULT).to_bytes() == built_in.to_bytes()
    run = json.loads(invoke("run", "--dry-run", "--gait", path, "--json").stdout)
    assert run["table_crc32"] == f"{built_in.crc32:08x}" and run["gait"]["gait_file"] == str(path)


def test_optimize_prints_both_gaits_and_writes_the_file(tmp_path):
    path = tmp_path / "fast.toml"
    result = invoke("optimize", "-o", path)
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[0] == ("objective: speed; quasi-static model, the paper's robot; limits (tail, head): "
                        "78.05-147.95 mm, 78.05-147.95 mm, 200, 200 mm/s")
    assert lines[2].split() == ["optimised", "gait", "66.667", "200.00", "3.0000"]
    assert lines[3].split() == ["cosine-line,", "phi", "=", "0.5", "T", "42.441", "127.32", "3.0000"]
    assert lines[4].split() == ["ratio", "1.571", "1.571", "1.0000"]
    assert lines[-1] == f"wrote gait file {path}: 3 knots, linear, cycle 0.6 s"
    assert gaitfile.load(path).cycle_s == 0.6   # 30 frames, a divisor of the table's 120 samples


def test_optimize_json_gives_both_gaits_numbers(tmp_path):
    out = json.loads(invoke("optimize", "--objective", "efficiency", "-o", tmp_path / "e.csv", "--json").stdout)
    assert out["energy_mj_per_mm"] == pytest.approx(3.0) and out["baseline"]["energy_mj_per_mm"] == pytest.approx(3.0)
    assert out["va_mm_s"] == pytest.approx(out["baseline"]["va_mm_s"]) and out["ratio"]["energy"] == pytest.approx(1.0)
    assert out["gait_file"] == str(tmp_path / "e.csv") and out["energy_bound_mj_per_mm"] == 3.0


@pytest.mark.parametrize("args, sentence", [
    (["optimize", "--speed", "3"], "Error: --speed is the speed of --objective efficiency: leave it out for speed."),
    (["optimize", "--objective", "efficiency", "--speed", "80"],
     "Error: no gait within the servos' limits walks forward at 80 mm/s: the fastest walks at 66.67 mm/s "
     "(give --speed above 0 and at most that)."),
    (["optimize", "--max-accel", "-1"], "Error: the acceleration limit must be a number from 0.01 to 1e+07 mm/s^2, not -1.0 (--max-accel)."),
    (["optimize", "--objective", "fast"], "Error: Invalid value for '--objective': 'fast' is not one of 'speed', 'efficiency'."),
    (["optimize", "--robot", "nope.toml"], "Error: cannot read the robot file nope.toml: No such file or directory."),
    (["optimize", "-o", "gait.json"], "Error: a gait file is .toml or .csv, not gait.json."),
    (["gait", "export", "-o", "gait.txt"], "Error: a gait file is .toml or .csv, not gait.txt."),
    (["gait", "export", "--period", "0", "-o", "g.toml"], "Error: the period must be above 0 s, not 0 s (--period)."),
    (["gait", "export"], "Error: Missing option '--output' / '-o'."),
])
def test_bad_input_is_one_sentence_and_exit_2(args, sentence, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = invoke(*args)
    assert result.exit_code == 2 and result.stdout == "" and result.stderr == sentence + "\n"
    assert list(tmp_path.iterdir()) == []


def test_export_refuses_a_gait_file(tmp_path):
    source = tmp_path / "a.csv"
    assert invoke("gait", "export", "-o", source).exit_code == 0
    result = invoke("gait", "export", "--gait", source, "-o", tmp_path / "b.csv")
    assert result.exit_code == 2 and result.stderr == "Error: only a built-in gait (--waveform) can be exported.\n"


def test_the_environment_gives_the_options(tmp_path):
    result = invoke("optimize", "--json", env={"SNAILCTL_OBJECTIVE": "efficiency", "SNAILCTL_SPEED": "10",
                                               "SNAILCTL_OUTPUT": str(tmp_path / "env.toml")})
    out = json.loads(result.stdout)
    assert out["objective"] == "efficiency" and out["va_mm_s"] == pytest.approx(10.0)
    assert out["gait_file"] == str(tmp_path / "env.toml")


def test_save_predict_and_sweep_take_a_gait_file():
    from tests.support.paths import ROOT
    path = ROOT / "docs" / "gaits" / "fastest.csv"
    saved = json.loads(invoke("save", "--gait", path, "--autorun", "--port", "snailsim://", "--json").stdout)
    assert saved["gait"]["gait_file"] == str(path) and saved["autorun"] is True
    pred = json.loads(invoke("predict", "--gait", path, "--json").stdout)
    assert pred["net_mm_per_cycle"] == pytest.approx(40.0) and pred["gait"]["waveform"] == "file"
    sweep = json.loads(invoke("sweep", "--gait", path, "--points", "4", "--json").stdout)
    assert [round(p["net_mm_per_cycle"], 9) for p in sweep["points"]] == [40.0, 0.0, -40.0, 40.0]
    periods = json.loads(invoke("sweep", "--gait", path, "--over", "period", "--periods", "0.96,1.92", "--json").stdout)
    assert [p["va_mm_s"] for p in periods["points"]] == pytest.approx([40 / 0.96, 40 / 1.92])   # its 40 mm a cycle
    too_fast = invoke("sweep", "--gait", path, "--over", "period", "--periods", "0.5")
    assert too_fast.exit_code == 2 and "faster than its 200 mm/s limit" in too_fast.stderr


def test_the_commands_choices_are_the_cores():
    from snailctl.cli import design_commands
    from snailctl.design import search
    from snailctl.model import predictions
    assert design_commands.OBJECTIVES == search.OBJECTIVES and design_commands.MODELS == predictions.MODELS


def test_only_optimize_loads_scipy(tmp_path):
    import subprocess
    import sys
    code = ("import sys\nfrom snailctl.cli import cli\n"
            f"for args in (['predict', '--gait', {str(tmp_path / 'c.csv')!r}], ['run', '--dry-run']):\n"
            "    try:\n        cli.main(args, prog_name='snailctl')\n    except SystemExit:\n        pass\n"
            "print('scipy' in sys.modules)")
    assert invoke("gait", "export", "-o", tmp_path / "c.csv").exit_code == 0
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.stdout.splitlines()[-1] == "False", done.stderr
