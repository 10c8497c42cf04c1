"""Tests for the snailctl command line: exit codes, exact error sentences, help, dry runs end to end."""
import json

import click
import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from snailctl.gait.schedule import Gait
from snailctl.model import quasistatic as model
from snailctl.table import calibration
from snailctl.urlhandler.protocol_snailsim import Serial as SnailsimSerial
from snailctl.wire.codec import FrameDecoder
from snailctl.wire.defs import Msg, State
from tests.support.cli import subcommands
from tests.support.paths import ROOT

PHASE_FORMS = "write it like T/2, 3T/4, 0.5T, 1.25*T, T, or a time like 2.5s, 2.5 or 500ms"


def invoke(*args, env=None):
    return CliRunner().invoke(cli, list(args), env=env)


def nothing_sent(sims):
    return all(s.received_bytes() == b"" for s in sims())


@pytest.mark.parametrize("args,message", [
    (["--phase", "T/0"], f"cannot read the phase 'T/0' (division by zero): {PHASE_FORMS} (--phase)."),
    (["--phase", "abc"], f"cannot read the phase 'abc': {PHASE_FORMS} (--phase)."),
    (["--phase", "3T/"], f"cannot read the phase '3T/': {PHASE_FORMS} (--phase)."),
    (["--period", "0"], "the period must be above 0 s, not 0 s (--period)."),
    (["--period", "-2"], "the period must be above 0 s, not -2 s (--period)."),
    (["--period", "abc"], "the period must be a number, not 'abc' (--period)."),
    (["--waveform", "sine"], "Invalid value for '--waveform': 'sine' is not one of 'cosine-line', 'cosine'."),
    (["--amplitude", "40"],
     "the tail servo would need 2300 us at L1 = 153 mm (t = 0.00 s), 100 us above its 2200 us limit."),
    (["--cycles", "0"], "the number of cycles must be a whole number from 1 to 4294967295, not 0 (--cycles)."),
    (["--cycles", "-1"], "the number of cycles must be a whole number from 1 to 4294967295, not -1 (--cycles)."),
    (["--cycles", "two"], "Invalid value for '--cycles': 'two' is not a valid integer."),
])
def test_bad_run_input_exits_2_and_sends_nothing(sims, args, message):
    result = invoke("run", *args, "--dry-run")
    assert result.exit_code == 2, result.output
    assert result.stderr.strip().splitlines()[-1] == f"Error: {message}"
    assert result.stdout == ""
    assert nothing_sent(sims)


@pytest.fixture
def cal_file(tmp_path):
    def write(text):
        path = tmp_path / "cal.toml"
        path.write_text(text)
        return str(path)
    return write


GOOD_HEAD = "[head]\nmm0 = 113\nus0 = 1500\nus_per_mm = -20\nmin_us = 800\nmax_us = 2200\n"


@pytest.mark.parametrize("text,message", [
    ("this is [not toml", "is not valid TOML"),
    ("[tail]\nmm0 = 113\nus0 = 1500\nus_per_mm = 20\nmin_us = 800\n" + GOOD_HEAD,
     "[tail] is missing the key 'max_us'."),
    ("[tail]\nmm0 = 113\nus0 = 1500\nus_per_mm = 'fast'\nmin_us = 800\nmax_us = 2200\n" + GOOD_HEAD,
     "tail.us_per_mm must be a finite number, not \"fast\"."),
])
def test_bad_calibration_file_exits_2_and_sends_nothing(sims, cal_file, text, message):
    path = cal_file(text)
    result = invoke("run", "--dry-run", "--calibration", path)
    assert result.exit_code == 2
    line = result.stderr.strip().splitlines()[-1]
    assert line.startswith(f"Error: {path}") or line.startswith("Error: the calibration file")
    assert message in line
    assert nothing_sent(sims)
    assert invoke("calibration", "--calibration", path).exit_code == 2


def test_nonexistent_port_exits_1():
    result = invoke("run", "--port", "/dev/ttyNOPE0")
    assert result.exit_code == 1
    assert result.stderr == ("Error: there is no serial port /dev/ttyNOPE0: is the board plugged in? "
                             "(`snailctl ports` lists them).\n")
    assert result.stdout == ""
    assert isinstance(result.exception, SystemExit)      # no traceback


def test_lost_board_exits_1(sims):
    result = invoke("status", "--port", "snailsim://?boot_ms=9000")
    assert result.exit_code == 1
    assert result.stderr == ("Error: no answer from a board on snailsim://?boot_ms=9000 within 3 s: "
                             "is it an UNO running snailfw (`snailctl flash`)?\n")


def _commands():
    return cli.list_commands(None)


def test_every_command_has_help_with_an_example():
    assert set(_commands()) >= {"run", "save", "forget", "predict", "sweep", "ports", "info", "status", "stop", "release", "calibration"}
    for name in [None] + _commands():
        args = ([name] if name else []) + ["--help"]
        result = invoke(*args)
        assert result.exit_code == 0, name
        assert "Example:" in result.stdout, f"{name} --help has no example"
        assert f"snailctl {name or ''}".strip() in result.stdout.split("Example:")[1], name


def run_json(*args):
    result = invoke("run", "--dry-run", "--json", *args)
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_dry_run_cosine_line_half_period_walks_forward_2a():
    out = run_json("--phase", "T/2")
    pred = model.predict(Gait("cosine-line", phase_s=5.0))
    assert out["cycles"] == 1 and out["duration_s"] == pytest.approx(15.0, abs=0.02)
    assert out["predicted_mm"] == pytest.approx(58.0)
    assert out["simulated_mm"] == pytest.approx(pred.net_mm_per_cycle, rel=0.01)
    assert out["link"]["frames"] > 0 and out["link"]["retransmits"] == 0


def test_a_dry_run_of_two_cycles_walks_exactly_two_cycles():
    out = run_json("--phase", "T/2", "--cycles", "2")   # the cosine-line at phi = T/2 walks 2A = 58 mm a cycle
    assert out["cycles"] == 2 and abs(out["simulated_mm"] - 2 * 2 * 29.0) < 0.01
    lumpy = run_json("--phase", "T/2", "--cycles", "2", "--port", "snailsim://?deadband_us=2")
    assert 114.0 < lumpy["simulated_mm"] < out["simulated_mm"] - 0.1      # a servo deadband walks less (114.3 mm)


def test_dry_run_cosine_line_full_period_walks_backward():
    out = run_json("--phase", "T", "--cycles", "2")
    assert out["cycles"] == 2
    assert out["simulated_mm"] == pytest.approx(-2 * 58.0, rel=0.01)
    assert out["simulated_mm"] == pytest.approx(out["predicted_mm"], rel=0.01)


@pytest.mark.parametrize("args", [
    ["--phase", "3T/4"], ["--waveform", "cosine", "--phase", "T/4"], ["--waveform", "cosine", "--phase", "T/2"],
    ["--waveform", "cosine", "--phase", "3T/4", "--period", "6"], ["--waveform", "cosine", "--phase", "0.1T"],
])
def test_dry_runs_that_stay_put(args):
    out = run_json(*args)
    assert abs(out["simulated_mm"]) < 0.5 and abs(out["predicted_mm"]) < 1e-9


def test_dry_run_text_summary_and_env_fallback():
    result = invoke("run", "--period", "4", env={"SNAILCTL_PORT": "snailsim://", "SNAILCTL_CYCLES": "2"})
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[0] == "played 2 cycles (12.00 s) on snailsim://"
    assert lines[2] == "predicted: +116.00 mm (+9.667 mm/s)"
    assert lines[3].startswith("simulated: +11") and lines[-1].startswith("link: ")


def test_fault_injected_dry_run_completes_with_retransmits():
    result = invoke("run", "--json", "--port", "snailsim://?seed=1&drop=0.01&corrupt=0.01")
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert out["cycles"] == 1 and out["simulated_mm"] == pytest.approx(58.0, rel=0.01)
    assert out["link"]["retransmits"] > 0 and out["link"]["board"]["duplicates"] > 0


def test_ctrl_c_sends_stop_and_the_servos_hold(sims, monkeypatch):
    sleep = SnailsimSerial.sleep
    calls = []

    def interrupted_sleep(self, seconds):
        calls.append(seconds)
        if len(calls) == 4:
            raise KeyboardInterrupt
        sleep(self, seconds)
    monkeypatch.setattr(SnailsimSerial, "sleep", interrupted_sleep)
    result = invoke("run", "--dry-run")
    assert result.exit_code == 130
    assert result.stdout.startswith("stopped by Ctrl-C after 0 cycles")
    assert "the servos hold their last position" in result.stdout
    (sim,) = sims()
    assert sim.board.player.state == State.HOLD
    requests = [f.msg for f in FrameDecoder().feed(sim.received_bytes())]
    assert requests[-2:] == [Msg.STOP, Msg.STATUS]


def test_predict_json_and_text():
    result = invoke("predict", "--phase", "T/2", "--json")
    assert result.exit_code == 0
    out = json.loads(result.stdout)
    assert set(out) == {"gait", "model", "friction_n", "phase_s", "phase_T", "net_mm_per_cycle", "va_mm_s",
                        "pa_mw", "feet_mm_per_cycle", "slip_mm_per_cycle"}
    assert out["net_mm_per_cycle"] == pytest.approx(58.0) and out["gait"]["cycle_s"] == 15.0
    assert out["gait"] == {"waveform": "cosine-line", "period_s": 10.0, "phase_s": 5.0, "amplitude_mm": 29.0,
                           "offset_mm": 113.0, "cycle_s": 15.0, "gait_file": None}
    text = invoke("predict", "--phase", "3T/4", "--friction-n", "2").stdout
    assert "net displacement: 0.00 mm per cycle" in text and "kinetic friction 2 N" in text
    bad = invoke("predict", "--friction-n", "-1")
    assert bad.exit_code == 2 and bad.stderr == "Error: the friction must be a force from 1e-06 N to 1e+06 N, not -1 N (--friction-n).\n"


def test_sweep_json_and_table():
    out = json.loads(invoke("sweep", "--points", "7", "--json").stdout)
    assert out["gait"]["period_s"] == 10.0 and "phase_s" not in out["gait"]
    points = out["points"]   # 7 phases over the 15 s cycle, both ends: steps of T/4
    assert len(points) == 7 and [p["phase_s"] for p in points] == pytest.approx([0, 2.5, 5, 7.5, 10, 12.5, 15])
    assert [p["phase_T"] for p in points] == pytest.approx([0, 0.25, 0.5, 0.75, 1, 1.25, 1.5])
    assert points[2]["net_mm_per_cycle"] == pytest.approx(58.0)
    text = invoke("sweep", "--points", "4", "--waveform", "cosine").stdout.splitlines()
    assert text[1].split() == ["phase_s", "phase/T", "net_mm", "va_mm_s", "pa_mw"] and len(text) == 6
    assert invoke("sweep", "--points", "0").exit_code == 2


def test_calibration_command(cal_file):
    out = json.loads(invoke("calibration", "--json").stdout)
    assert out == {"source": "built-in defaults", **calibration.DEFAULT.as_dict()}
    assert [c["pin"] for c in out["channels"]] == [9, 10]
    path = cal_file(GOOD_HEAD.replace("head", "tail").replace("-20", "25") + GOOD_HEAD)
    out = json.loads(invoke("calibration", "--json", env={"SNAILCTL_CALIBRATION": path}).stdout)
    assert out["channels"][0]["us_per_mm"] == 25.0


def test_board_commands_on_the_simulator():
    info = json.loads(invoke("info", "--port", "snailsim://", "--json").stdout)
    assert info["proto_version"] == 1 and info["table_capacity"] == 120
    status = invoke("status", "--port", "snailsim://")
    assert status.exit_code == 0 and "IDLE" in status.stdout
    stop = json.loads(invoke("stop", "--port", "snailsim://", "--json").stdout)
    assert stop["state"] == "IDLE" and stop["boot"] == "NONE" and stop["tail_pulse_us"] is None
    release = json.loads(invoke("release", "--port", "snailsim://", "--json").stdout)
    assert (release["state"], release["tail_pulse_us"]) == ("IDLE", None)
    assert invoke("ports").exit_code == 0
    assert json.loads(invoke("ports", "--json").stdout) is not None


def test_click_usage_errors_exit_2():
    assert invoke("run", "--nope").exit_code == 2
    assert invoke("frobnicate").exit_code == 2
    assert isinstance(cli, click.Group)


def test_version_names_the_host_and_the_wire_protocol():
    from snailctl import __version__
    from snailctl.wire.defs import VERSION
    done = CliRunner().invoke(cli, ["--version"])
    assert done.exit_code == 0 and done.output == f"snailctl {__version__} (wire protocol v{VERSION})\n"


def test_help_and_version_load_neither_numpy_nor_pyserial():
    """The core is imported by each command when it runs: every command's --help, and --version, start with click
    alone, none of numpy, scipy, pyserial or matplotlib (bench/startup.py measures the start-up)."""
    code = ("import sys\nfrom snailctl.cli import cli\nfrom tests.support.cli import leaf_commands\n"
            "for args in [['--help'], ['--version']] + [[*path, '--help'] for path, _ in leaf_commands(cli)]:\n"
            "    try:\n        cli.main(args, prog_name='snailctl')\n    except SystemExit:\n        pass\n"
            "print(sorted(m for m in ('numpy', 'scipy', 'serial', 'matplotlib') if m in sys.modules))")
    import subprocess
    import sys
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert done.stdout.splitlines()[-1] == "[]", done.stderr


def test_the_top_help_lists_every_command_without_importing_one():
    """The lazy group's help lines are each command's own, and its --help is click's for the loaded commands."""
    from snailctl.cli import app
    code = ("import sys\nfrom snailctl.cli import main\nsys.argv = ['snailctl', '--help']\ntry:\n    main()\n"
            "except SystemExit:\n    pass\nprint(sorted(m for m in sys.modules if m.startswith('snailctl.')))")
    import subprocess
    import sys
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert done.stdout.splitlines()[-1] == "['snailctl.cli', 'snailctl.cli.app', 'snailctl.errors']", done.stderr
    loaded = subcommands(cli)
    assert sorted(loaded) == sorted(app.COMMANDS)
    for name, command in loaded.items():
        assert app.COMMANDS[name][2] == command.help.split("\n\n")[0].strip(), name
    eager = click.Group(name=cli.name, commands=loaded, params=cli.params, help=cli.help, context_settings=app.CONTEXT)
    assert invoke("--help").stdout == CliRunner().invoke(eager, ["--help"]).stdout


def test_the_cli_default_port_is_the_core_auto():
    from snailctl.board import ports
    from snailctl.cli import options
    assert options.AUTO_PORT == ports.AUTO


def test_the_model_commands_constants_are_the_cores():
    from snailctl.cli import model_commands, parse
    from snailctl.model import predictions
    assert model_commands.MODELS == predictions.MODELS
    assert parse.seconds_list(model_commands.DEFAULT_PERIODS, "periods", "periods") == predictions.DEFAULT_PERIODS_S


def test_run_notes_a_board_build_other_than_the_shipped_one(monkeypatch):
    from snailctl.board import flash
    shipped = flash.packaged()
    if shipped is None:   # the checkout's `make firmware` puts it there; `make test` builds it first
        pytest.fail("no packaged snailfw.hex: run `make firmware`")
    assert "note:" not in invoke("run", "--dry-run", "--period", "2").stdout   # snailsim://: build 0, no build
    from snailctl.urlhandler import protocol_snailsim
    original = protocol_snailsim.SimBoard

    def board_of_another_build(*args, **kwargs):
        return original(*args, **dict(kwargs, build_id=0x12345678))
    monkeypatch.setattr(protocol_snailsim, "SimBoard", board_of_another_build)
    result = invoke("run", "--dry-run", "--period", "2")
    assert result.exit_code == 0
    assert result.stdout.splitlines()[-1] == (f"note: the board runs snailfw build 12345678, this snailctl ships build "
                                              f"{shipped.build_id:08x}: `snailctl flash` puts it on the board")
