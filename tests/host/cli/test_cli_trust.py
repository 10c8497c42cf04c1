"""What a new user trips over (issue 9's host side): servo speed, bad files and values, environment
variables, --dry-run with a port, units, interrupted runs, progress, help and logging."""
import json
import os
import re
import subprocess

import pytest
from click.testing import CliRunner

from snailctl.cli import cli, json_out, render
from tests.support import signal_at
from tests.support.cli import leaf_commands
from snailctl.gait.schedule import Gait
from snailctl.table import limits
from snailctl.urlhandler.protocol_snailsim import Serial as SnailsimSerial


def invoke(*args, env=None):
    return CliRunner().invoke(cli, [str(a) for a in args], env=dict({"SNAILCTL_PORT": None}, **(env or {})))


def error_line(result):
    lines = result.stderr.splitlines()
    assert lines and lines[-1].startswith("Error: "), result.output
    assert "Traceback" not in result.output
    return lines[-1]


# Servo speed.
def test_a_gait_too_fast_for_the_servos_is_refused_before_anything_is_sent(sims):
    result = invoke("run", "--dry-run", "--period", "0.04")
    assert result.exit_code == 2 and sims() == []
    assert error_line(result) == (
        "Error: the tail servo would have to move L1 at 4555.3 mm/s, faster than its 200 mm/s limit (max_mm_s in "
        "the calibration): use a period of at least 0.911 s or a smaller amplitude, or --ignore-speed-limit to "
        "try it anyway.")


@pytest.mark.parametrize("command", ["predict", "sweep", "save"])
def test_every_gait_command_checks_the_speed(command):
    args = [command, "--period", "0.1"] + (["--port", "snailsim://"] if command == "save" else [])
    result = invoke(*args)
    assert result.exit_code == 2 and "faster than its 200 mm/s limit" in error_line(result)


def test_the_limit_comes_from_the_calibration(tmp_path):
    path = tmp_path / "slow.toml"
    text = "".join(f"[{n}]\nmm0 = 113\nus0 = 1500\nus_per_mm = {s}20\nmin_us = 800\nmax_us = 2200\nmax_mm_s = 10\n"
                   for n, s in (("tail", ""), ("head", "-")))
    path.write_text(text)
    assert invoke("predict", "--calibration", path).exit_code == 2        # 18.2 mm/s > 10 mm/s
    assert invoke("predict", "--calibration", path, "--period", "20").exit_code == 0


def test_overriding_the_limit_shows_what_a_slow_servo_does():
    result = invoke("run", "--dry-run", "--period", "0.2", "--ignore-speed-limit", "--json")
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert out["predicted_mm"] == pytest.approx(58.0)
    assert abs(out["simulated_mm"]) < 30       # the simulated servos (0.1 s/60 degrees) cannot keep up


def test_the_fastest_rate_is_the_cosines():
    gait = Gait("cosine-line", period_s=2.0)
    t = [i * 1e-4 for i in range(30000)]
    assert max(abs(r) for r in gait.rates(t)[0]) == pytest.approx(limits.fastest_rate_mm_s(gait)[0], rel=1e-6)


# Bad files and values: one sentence, exit 2, no warnings.
GOOD = (b"[tail]\nmm0 = 113\nus0 = 1500\nus_per_mm = 20\nmin_us = 800\nmax_us = 2200\n"
        b"[head]\nmm0 = 113\nus0 = 1500\nus_per_mm = -20\nmin_us = 800\nmax_us = 2200\n")

@pytest.mark.parametrize("content, fragment", [
    (b"\xff\xfe", "is not UTF-8 text (byte 0)."),
    (GOOD.replace(b"mm0 = 113", b"mm0 = " + b"9" * 400, 1), "tail.mm0 must be a finite number, not an integer too large."),
    (b"[tail]\nmm0 = 113\nus0 = 1500\nus_per_mm = 1e308\nmin_us = 800\nmax_us = 2200\n"
     b"[head]\nmm0 = 113\nus0 = 1500\nus_per_mm = -20\nmin_us = 800\nmax_us = 2200\n",
     "tail.us_per_mm must be 0.1 to 1000 us/mm in size (either sign), not 1e+308."),
    (GOOD.replace(b"mm0 = 113", b"mm0 = true", 1), "tail.mm0 must be a finite number, not true."),
])
def test_bad_calibration_content(tmp_path, content, fragment):
    path = tmp_path / "b.toml"
    path.write_bytes(content)
    result = invoke("run", "--dry-run", "--calibration", path)
    assert result.exit_code == 2 and fragment in error_line(result)
    assert len(result.stderr.splitlines()) == 1       # no numpy warnings


def test_an_endless_calibration_file():
    result = invoke("predict", "--calibration", "/dev/zero")
    assert result.exit_code == 2 and error_line(result).endswith("is over 64 KiB: is it the right file?")


def test_huge_gait_numbers_are_short_sentences():
    result = invoke("predict", "--offset", "1e308")
    assert result.exit_code == 2 and result.stderr == "Error: the offset must be at most 10000 mm, not 1e+308 mm (--offset).\n"


def test_an_unknown_state_from_a_newer_board_is_shown_not_a_crash():
    fields = dict(state=9, faults=0x80, cycles_done=0, frame_in_cycle=0, ch0_ticks=0, ch1_ticks=0, frames_ok=1,
                  crc_errors=0, resyncs=0, duplicates=0, table_crc32=0, saved_crc32=0, autorun=0, boot=7, imu=0,
                  slip_events=0, slip_um=0, port="x")
    assert "unknown state 9" in render.status(fields)
    out = json_out.status(fields)
    assert (out["state"], out["boot"], out["faults"]) == ("UNKNOWN_9", "UNKNOWN_7", ["BIT7"])


@pytest.mark.parametrize("option, fragment", [
    ("eeprom=/nonexistent/dir/x.bin", "the folder /nonexistent/dir does not exist"),
    ("eeprom=/etc/passwd", "not the 1024 of an EEPROM image"),
])
def test_a_bad_eeprom_file_is_refused_at_open(option, fragment):
    result = invoke("run", "--dry-run", "--port", f"snailsim://?{option}")
    assert result.exit_code == 2 and fragment in error_line(result)


def test_the_eeprom_file_is_written_whole(tmp_path):
    path = tmp_path / "e.bin"
    assert invoke("save", "--port", f"snailsim://?eeprom={path}").exit_code == 0
    assert path.stat().st_size == 1024 and [p.name for p in tmp_path.iterdir()] == ["e.bin"]


# Environment variables: the option's own name, every command, named in the error.
def test_every_option_has_its_own_variable_shown_in_help():
    for path, command in leaf_commands(cli):
        name = " ".join(path)
        text = invoke(*path, "--help").stdout
        for param in command.params:
            if param.param_type_name == "option" and param.name != "help" and not param.hidden:
                assert param.envvar and param.envvar.startswith("SNAILCTL_"), (name, param.name)
                assert param.envvar in text, (name, param.envvar)


def test_a_bad_value_from_the_environment_names_the_variable(sims):
    result = invoke("run", "--dry-run", env={"SNAILCTL_PHASE": "nan"})
    assert result.exit_code == 2 and sims() == []
    assert error_line(result).endswith("(from $SNAILCTL_PHASE).")
    result = invoke("run", "--dry-run", env={"SNAILCTL_CYCLES": "x"})
    assert error_line(result) == "Error: Invalid value for '--cycles' (from $SNAILCTL_CYCLES): 'x' is not a valid integer."


def test_the_same_variable_for_every_command():
    env = {"SNAILCTL_PERIOD": "4"}
    assert json.loads(invoke("predict", "--json", env=env).stdout)["gait"]["period_s"] == 4.0
    assert json.loads(invoke("sweep", "--json", env=env).stdout)["gait"]["period_s"] == 4.0


# --dry-run and --port; units.
def test_dry_run_refuses_a_real_port_and_takes_a_snailsim_url(sims):
    result = invoke("run", "--dry-run", "--port", "/dev/ttyACM0")
    assert result.exit_code == 2 and "--dry-run runs on the simulated board, not on /dev/ttyACM0" in error_line(result)
    assert sims() == []
    out = json.loads(invoke("run", "--dry-run", "--port", "snailsim://?seed=3&drop=0.01", "--json").stdout)
    assert out["link"]["retransmits"] > 0


def test_a_port_from_the_environment_does_not_stop_a_dry_run():
    assert invoke("run", "--dry-run", "--period", "2", env={"SNAILCTL_PORT": "/dev/ttyACM0"}).exit_code == 0


@pytest.mark.parametrize("period", ["10s", "10 s", "10000ms"])
def test_times_take_units(period):
    out = json.loads(invoke("predict", "--period", period, "--phase", "5000ms", "--json").stdout)
    assert (out["gait"]["period_s"], out["gait"]["phase_s"]) == (10.0, 5.0)


# Interrupted runs.
def test_an_interrupted_run_predicts_the_frames_it_played(sims, monkeypatch):
    sleep, calls = SnailsimSerial.sleep, []

    def interrupted_sleep(self, seconds):
        calls.append(seconds)
        if len(calls) == 20:          # 10 s of board time: the ramp, then part of the first cycle
            raise KeyboardInterrupt
        sleep(self, seconds)
    monkeypatch.setattr(SnailsimSerial, "sleep", interrupted_sleep)
    result = invoke("run", "--dry-run", "--json")
    assert result.exit_code == 130
    out = json.loads(result.stdout)
    assert out["interrupted"] and out["cycles"] == 0
    assert out["predicted_mm"] != 0 and out["predicted_mm"] == pytest.approx(out["simulated_mm"], abs=1.0)


# Progress, help, typos, logging.
def test_without_a_terminal_each_phase_is_one_line():
    result = invoke("run", "--dry-run", "--cycles", "2")
    assert result.exit_code == 0
    assert result.stderr.splitlines() == ["connecting to the board", "uploading the table (10 chunks)",
                                          "ramping to the first setpoint", "playing 2 cycles (30.0 s)"]


def test_bare_snailctl_shows_the_help():
    result = invoke()
    assert result.exit_code == 0 and result.stdout.startswith("Usage: ") and "Commands:" in result.stdout
    assert result.stderr == ""


def test_a_mistyped_option_has_no_stray_full_stop():
    result = invoke("run", "--phse", "T")
    assert result.exit_code == 2
    assert error_line(result) == "Error: No such option '--phse'. (Did you mean one of: '--help', '--phase', '--speed'?)"


def test_verbose_logs_every_frame_and_retransmission():
    result = invoke("-vv", "run", "--dry-run", "--period", "2", "--port", "snailsim://?seed=3&drop=0.01")
    assert result.exit_code == 0
    log = result.stderr
    assert re.search(r"snailctl.link: -> seq \d+ IDENTIFY", log) and "<- seq" in log and "retransmitting seq" in log


def test_a_bad_log_level_is_one_sentence():
    result = invoke("predict", env={"SNAILCTL_LOG": "loud"})
    assert result.exit_code == 2
    assert error_line(result) == "Error: SNAILCTL_LOG must be one of debug, info, warning, error, not 'loud'."


def test_sigterm_stops_the_board_prints_the_summary_and_exits_143():
    argv, env = signal_at.command("SIGTERM", 1, "ramping", "run", "--json", "--port", "snailsim://")   # mid-ramp
    done = subprocess.run(argv, env=dict(os.environ, **env), capture_output=True, text=True, timeout=60)
    assert done.returncode == 143, done.stderr
    summary = json.loads(done.stdout)
    assert summary["interrupted"] and summary["terminated"]


@pytest.mark.parametrize("name, code", [("SIGINT", 130), ("SIGTERM", 143), ("SIGHUP", 129), ("SIGQUIT", 131)])
def test_every_terminating_signal_stops_the_walking_board_and_says_which(name, code):
    """A closed terminal (SIGHUP) or Ctrl-\\ (SIGQUIT) stops the robot as Ctrl-C and SIGTERM do: the run ends
    before its cycles with the servos held, and the exit code is 128 + the signal (the shell's convention)."""
    argv, env = signal_at.command(name, 1, "playing", "run", "--cycles", "3", "--port", "snailsim://")
    done = subprocess.run(argv, env=dict(os.environ, **env), capture_output=True, text=True, timeout=60)
    assert done.returncode == code, done.stderr
    lines = done.stdout.splitlines()
    by = "Ctrl-C" if name == "SIGINT" else name
    assert lines[0].startswith(f"stopped by {by} after 0 cycles") and "the servos hold their last position" in lines
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize("name, code", [("SIGTERM", 143), ("SIGHUP", 129)])
def test_a_signal_while_uploading_says_what_stopped_it(name, code):
    argv, env = signal_at.command(name, 1, "uploading", "run", "--port", "snailsim://")
    done = subprocess.run(argv, env=dict(os.environ, **env), capture_output=True, text=True, timeout=60)
    assert done.returncode == code and done.stderr.splitlines()[-1] == f"Stopped by {name}.", done.stderr
    assert "Traceback" not in done.stderr
