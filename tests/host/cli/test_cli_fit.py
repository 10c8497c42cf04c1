"""snailctl fit: the report, the files it writes, and bad input as one sentence and exit 2."""
import sys

import pytest
from click.testing import CliRunner

from snailctl import textfile
from snailctl.cli import cli, fit_commands, parse
from snailctl.experiment import fit_params
from snailctl.model import robot as robots
from snailctl.table import calibration as calib
from tests.host.cli.test_cli_bad_input import one_line_error
from tests.support import stubs
from tests.support.paths import ROOT

pytestmark = pytest.mark.xdist_group("cli-fit")   # one notebook of trials for the module

PROTOCOL = ('name = "short"\nwaveform = "cosine-line"\nperiods_s = [1]\nphases = ["T/4", "T/2", "3T/4", "T"]\n'
            'cycles = 1\n')
SLIPPERY = "slippery"


def invoke(*args, env):
    return CliRunner().invoke(cli, [str(a) for a in args], env=env)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A notebook: experiment 1, four short trials on snailsim://, the first three measured by hand."""
    where = tmp_path_factory.mktemp("fit")
    env = {"SNAILCTL_NOTEBOOK": str(where / "nb.sqlite"), "SNAILCTL_PORT": None, "SNAILCTL_ROBOT": None}
    (where / "short.toml").write_text(PROTOCOL)
    assert invoke("experiment", "run", where / "short.toml", "--port", "snailsim://", env=env).exit_code == 0
    for trial, mm in ((1, "16.5"), (2, "57.2"), (3, "0.4")):
        assert invoke("experiment", "measure", trial, "--mm", mm, env=env).exit_code == 0
    return where, env


def test_the_report_and_the_files(lab, tmp_path, monkeypatch):
    stubs.fit_without_optimising(monkeypatch)   # how the fit is reported and written, not where it ends
    _, env = lab
    out_robot, out_cal = tmp_path / "fitted.toml", tmp_path / "fitted-calibration.toml"
    done = invoke("fit", "1", "--params", "backlash_mm,foot2.mu_backward", "--robot", SLIPPERY, "-o", out_robot,
                  "--calibration-out", out_cal, env=env)
    assert done.exit_code == 0, done.output
    # (the stub's Jacobian of ones is not the model's: the report says the two Jacobians disagree)
    lines = [line for line in done.stdout.splitlines() if not line.startswith("the model is far from linear")]
    assert lines[0].startswith("experiment 1: 3 measured trials (3 measurements), 1 left out without a measurement;")
    assert lines[1].split() == ["parameter", "start", "fitted", "uncertainty", "95", "%", "interval"]
    assert lines[2].split()[:2] == ["backlash_mm", "0"] and lines[3].split()[:2] == ["foot2.mu_backward", "0.08"]
    assert lines[4].startswith("residual RMS: ") and lines[4].endswith(" mm after")
    assert lines[5:] == [f"calibration written to {out_cal}", f"robot file written to {out_robot}"]
    fitted = robots.load(str(out_robot))
    mu = float(lines[3].split()[2])
    assert [f.mu_backward for f in fitted.feet] == [0.08, pytest.approx(mu, rel=1e-5), 0.08]
    assert [f.mu_static_backward for f in fitted.feet] == [0.1, max(0.1, fitted.feet[1].mu_backward), 0.1]
    assert [f.mass_kg for f in fitted.feet] == [0.1] * 3
    cal = calib.load(str(out_cal))
    backlash = float(lines[2].split()[2])
    assert [c.backlash_mm for c in cal.channels] == [pytest.approx(backlash, rel=1e-5)] * 2
    assert [c.us_per_mm for c in cal.channels] == [20.0, -20.0] and [c.max_mm_s for c in cal.channels] == [200.0] * 2


def test_without_files_it_prints_the_robot_file_and_the_calibration_keys(lab, monkeypatch):
    stubs.fit_without_optimising(monkeypatch)
    _, env = lab
    done = invoke("fit", "1", "--params", "jitter_us", env=env)
    assert done.exit_code == 0, done.output
    text = done.stdout
    assert "\nin the robot file's [servos]: jitter_us = " in text
    assert "(or in the calibration: --calibration-out FILE)" in text
    robot_text = text[text.index("# Fitted by `snailctl fit 1 --params jitter_us`"):]
    printed = robots.from_dict(textfile.toml().loads(robot_text))
    assert printed.feet == robots.Robot.paper().feet and set(printed.servos) == {"jitter_us"}


def test_the_cli_default_is_the_cores():
    assert parse.names(fit_commands.DEFAULT_PARAMS) == fit_params.DEFAULT_PARAMS


@pytest.mark.parametrize("args, sentence", [
    (["--params", "mu_sideways"], "unknown parameter 'mu_sideways': use robot keys (mass_kg, mu_forward, "
     "mu_backward, load_n, mu_static_forward, mu_static_backward, each also as foot1.KEY ... foot3.KEY) or servo "
     "keys (max_mm_s, jitter_us, backlash_mm) (--params)."),
    (["--params", "foot4.mass_kg"], "unknown parameter 'foot4.mass_kg': footN.KEY takes N from 1 to 3 and a robot "
     "key (mass_kg, mu_forward, mu_backward, load_n, mu_static_forward, mu_static_backward) (--params)."),
    (["--params", "foot1.jitter_us"], "unknown parameter 'foot1.jitter_us': footN.KEY takes N from 1 to 3"),
    (["--params", "mu_backward,foot2.mu_backward"], "'foot2.mu_backward' and 'mu_backward' set the same value: "
     "name it once (--params)."),
    (["--params", ","], "name at least one parameter to fit (--params mu_backward,jitter_us,...)."),
    (["--params", "mu_forward,mu_backward,backlash_mm"], "experiment 1 has 3 measurements (3 measured trials), "
     "too few to fit 3 parameters: it takes at least 4"),
    (["--model", "quasi-static"], "Invalid value for '--model': 'quasi-static' is not 'dynamic'."),
    (["--bootstrap", "-1"], "the bootstrap takes 0 to 1000 refits, not -1 (--bootstrap)."),
    (["--seed", "abc"], "Invalid value for '--seed': 'abc' is not a valid integer."),
    (["--robot", "missing.toml"], "cannot read the robot file missing.toml: No such file or directory."),
    (["-o", "/nonexistent/fitted.toml"], "cannot write the robot file /nonexistent/fitted.toml: No such file or "
     "directory."),
])
def test_bad_input_is_one_sentence_and_exit_2(lab, args, sentence, monkeypatch):
    stubs.fit_without_optimising(monkeypatch)   # -o is checked only once the fit is done
    _, env = lab
    one_line_error(invoke("fit", "1", "--params", "backlash_mm", *args, env=env), 2, sentence)


@pytest.mark.parametrize("experiment, env_extra, sentence", [
    ("9", {}, "has no experiment 9."),
    ("x", {}, "an experiment id is a whole number from 1 to 9223372036854775807, not 'x'."),
    ("1", {"SNAILCTL_NOTEBOOK": "/nonexistent/nb.sqlite"},
     "there is no notebook /nonexistent/nb.sqlite yet: `snailctl experiment run` starts one."),
])
def test_a_missing_experiment_or_notebook_is_one_sentence(lab, experiment, env_extra, sentence):
    _, env = lab
    one_line_error(invoke("fit", experiment, env=dict(env, **env_extra)), 2, sentence)


def test_without_scipy_it_says_how_to_get_it(lab, monkeypatch):
    _, env = lab
    monkeypatch.setitem(sys.modules, "scipy.optimize", None)
    one_line_error(invoke("fit", "1", "--params", "backlash_mm", env=env), 2,
                   "snailctl fit needs scipy: pip install 'snailctl[fit]' (`make venv` installs it).")


def test_a_fitted_servo_key_lands_in_the_robot_file_that_predict_then_uses(lab, tmp_path, monkeypatch):
    """Issue 19, defect 6: `fit --params backlash_mm -o FILE` wrote the start robot unchanged."""
    stubs.fit_without_optimising(monkeypatch)
    _, env = lab
    out = tmp_path / "fitted-robot.toml"
    done = invoke("fit", "1", "--params", "backlash_mm", "--robot", SLIPPERY, "-o", out, "--json", env=env)
    assert done.exit_code == 0, done.output
    import json
    report = json.loads(done.stdout)
    (backlash,) = [p["value"] for p in report["parameters"]]
    fitted = robots.load(str(out))
    assert fitted.servos == {"backlash_mm": pytest.approx(backlash, rel=1e-12)} == report["robot"]["servos"]
    assert fitted.feet == robots.load(SLIPPERY).feet
    from snailctl.model import predictions
    assert predictions.physics(str(out), model_name="dynamic").servos.backlash_mm == pytest.approx(backlash)
    assert predictions.physics(str(out), model_name="dynamic", backlash_mm=0.25).servos.backlash_mm == 0.25


def test_fit_offers_only_the_model_it_can_fit():
    """Issue 19, defect 9: `--model quasi-static` was offered and always refused."""
    done = CliRunner().invoke(cli, ["fit", "--help"])
    assert done.exit_code == 0 and "[dynamic]" in done.output.replace("\n", " ") and "quasi-static]" not in done.output


@pytest.mark.parametrize("interrupt, code, words", [(KeyboardInterrupt, 130, "Ctrl-C"),
                                                    (lambda: __import__("snailctl.errors").errors.Terminated(15),
                                                     143, "SIGTERM")])
def test_ctrl_c_keeps_and_writes_the_best_so_far(lab, tmp_path, monkeypatch, interrupt, code, words):
    from snailctl.experiment import fit
    _, env = lab
    real, calls = fit.model_residuals, []

    def stopping(*args):
        calls.append(None)
        if len(calls) == 4:
            raise interrupt()
        return real(*args)
    monkeypatch.setattr(fit, "model_residuals", stopping)
    out = tmp_path / "fitted.toml"
    done = invoke("fit", "1", "--params", "backlash_mm", "-o", out, env=env)
    assert done.exit_code == code, done.output
    assert f"stopped by {words} after 3 evaluations: the best values so far kept and written to {out}, without " \
           "uncertainties." in done.stderr
    assert "not computed" in done.stdout and "backlash_mm" in robots.load(str(out)).servos
