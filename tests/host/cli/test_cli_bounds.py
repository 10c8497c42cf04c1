"""Every input has a stated bound (docs/reliability.md, "Bounds"): out of it, one sentence and exit 2 (or, for what
the machine cannot do, exit 1), never a traceback, a hang or NaN. One test a class of input that once escaped."""
import errno
import json
import math
import os

import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from snailctl.simboard import eeprom as sim_eeprom
from snailctl.wire import defs as P
from tests.host.cli.test_cli_bad_input import one_line_error
from tests.support import stubs
from tests.support.paths import ROOT

SIM = "snailsim://"
PATH_BYTES_MAX = 4095   # snailctl.textfile's: Linux's PATH_MAX less its NUL
FASTEST = ROOT / "docs" / "gaits" / "fastest.csv"


def invoke(*args, env=None, input=None):
    return CliRunner().invoke(cli, [str(a) for a in args], input=input,
                              env=dict({"SNAILCTL_PORT": None, "SNAILCTL_NOTEBOOK": None, **(env or {})}))


def strict_json(text):
    """The JSON document in `text`, refusing NaN and Infinity (json.loads would take them)."""
    def refuse(constant):
        raise ValueError(f"{constant} in the JSON output")
    return json.loads(text, parse_constant=refuse)


# A path of 5,000 characters, in a folder that exists: the operating system's "File name too long" once escaped.
LONG = "a" * 5000


@pytest.mark.parametrize("args, option", [
    (["experiment", "run", "fig7", "--port", SIM, "--notebook", "{tmp}/" + LONG], "--notebook"),
    (["notebook", "list", "--notebook", "{tmp}/" + LONG], "--notebook"),
    (["status", "--port", f"{SIM}?eeprom={{tmp}}/{LONG}"], None),
    (["predict", "--calibration", "{tmp}/" + LONG + ".toml"], "--calibration"),
    (["predict", "--robot", "{tmp}/" + LONG + ".toml"], "--robot"),
    (["predict", "--gait", "{tmp}/" + LONG + ".csv"], "--gait"),
    (["gait", "export", "-o", "{tmp}/" + LONG + ".csv"], "--output"),
    (["optimize", "-o", "{tmp}/" + LONG + ".toml"], "--output"),
    (["plot", "polar", "-o", "{tmp}/" + LONG + ".png"], "--output"),
    (["flash", "--port", SIM, "--hex", "{tmp}/" + LONG + ".hex"], "--hex"),
    (["experiment", "run", "{tmp}/" + LONG + ".toml", "--port", SIM], None),
    (["status", "--port", "/dev/" + LONG], "--port"),
], ids=["notebook-run", "notebook-list", "eeprom", "calibration", "robot", "gait", "export-o", "optimize-o",
        "plot-o", "hex", "protocol", "port"])
def test_a_path_too_long_for_any_file_is_one_sentence(sims, tmp_path, args, option):
    result = invoke(*(a.replace("{tmp}", str(tmp_path)) for a in args))
    one_line_error(result, 2, f"bytes long: a path is at most {PATH_BYTES_MAX} bytes")
    assert len(result.stderr) < 700   # the path is shown shortened (a URL up to 300 characters)
    if option:
        assert result.stderr.rstrip().endswith(f"({option}).")
    assert sims() == []


def test_a_name_too_long_within_a_short_enough_path(tmp_path):
    one_line_error(invoke("predict", "--gait", tmp_path / ("b" * 300 + ".csv")), 2,
                   "has a name of 304 bytes: a file's or folder's name is at most 255 bytes (--gait).")


def test_a_csv_cell_over_the_csv_limit(tmp_path):
    gait = tmp_path / "g.csv"
    gait.write_text("t_s,L1_mm,L2_mm\n0,100,100\n0.5," + "1" * 200_000 + ",100\n1,100,100\n")
    one_line_error(invoke("predict", "--gait", gait), 2, "g.csv, line 3: a cell is over 131072 characters, csv's limit.")
    tracked = tmp_path / "t.csv"
    tracked.write_text("t,x1\n0,1\n0.1," + "2" * 200_000 + "\n")
    one_line_error(invoke("experiment", "track", "1", tracked, "--foot1", "x1", "--notebook", tmp_path / "nb"), 2,
                   "t.csv, line 3: a cell is over 131072 characters, csv's limit.")


def test_a_tracking_file_is_capped_in_size_and_rows(tmp_path):
    from snailctl.experiment import tracking
    big = tmp_path / "big.csv"
    with open(big, "w") as f:
        f.write("t,x1\n")
        f.write("0.0,1.0\n" * (tracking.FILE_BYTES_MAX // 8 + 1))
    one_line_error(invoke("experiment", "track", "1", big, "--foot1", "x1", "--notebook", tmp_path / "nb"), 2,
                   "the tracking file ")
    with pytest.raises(Exception, match="is over 16 MiB: is it the right file?"):
        tracking.load(big, foot_columns={1: "x1"})
    rows = "t,x1\n" + "".join(f"{k * 0.001},{k * 0.01}\n" for k in range(tracking.ROWS_MAX))
    with pytest.raises(Exception, match="has more than 100000 rows: a tracking file is at most 100000"):
        tracking.parse(rows, "rows.csv", foot_columns={1: "x1"})
    assert len(tracking.parse(rows[:-20], "rows.csv", foot_columns={1: "x1"}).t_s) < tracking.ROWS_MAX


# The example gait file's polyline: its table's samples (the protocol's capacity), each cut into 64 segments.
SEGMENTS = 64 * P.TABLE_SAMPLES_MAX


def test_a_protocol_is_read_as_capped_utf8_and_its_lists_are_bounded(sims, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b'waveform = "cosine"\nperiods_s = [10]\nphases = ["\xff"]\n')
    one_line_error(invoke("experiment", "run", bad, "--port", SIM, "--notebook", tmp_path / "nb"), 2,
                   "is not UTF-8 text (byte 48).")
    for text, fragment in [
            ('waveform = "cosine"\nperiods_s = [10]\nphases = [' + '"T/2",' * 100_000 + ']\n',
             "phases lists 100000 phases: at most 1000."),
            ('waveform = "cosine"\nperiods_s = [' + "10," * 100_000 + ']\nphases = 3\n',
             "periods_s lists 100000 periods: at most 100."),
            ('waveform = "cosine"\nperiods_s = [' + "10," * 50 + ']\nphases = 100\n',
             "50 periods times 100 phases is 5000 trials: a protocol has at most 1000."),
            ('waveform = "cosine"\nperiods_s = [1e-320]\nphases = 3\n', "the period must be from 0.04 s to 1310.7 s"),
            (f'gait = "{ROOT / "docs" / "gaits" / "cosine-line-half-period.toml"}"\nphases = 300\n',
             f"300 trials of a gait of {SEGMENTS} segments (its polyline) are {300 * SEGMENTS} segments to plan: at most "
             f"2000000, so at most {2_000_000 // SEGMENTS} trials."),
            ('waveform = "cosine"\nperiods_s = [10]\nphases = 3\nx = ' + "[" * 2000 + "]" * 2000 + "\n",
             "nests arrays or tables too deeply: at most 100 levels."),
            ('waveform = "cosine"\nperiods_s = [10]\nphases = 3\n' + "#" * (1024 * 1024) + "\n", "is over 1 MiB")]:
        bad.write_text(text)
        one_line_error(invoke("experiment", "run", bad, "--port", SIM, "--notebook", tmp_path / "nb"), 2, fragment)
    assert sims() == []


def test_sweeps_are_bounded(sims):
    one_line_error(invoke("sweep", "--points", "1001"), 2, "the number of points must be from 1 to 1000, not 1001 (--points).")
    one_line_error(invoke("sweep", "--points", "1000", "--gait", ROOT / "docs" / "gaits" / "cosine-line-half-period.toml"),
                   2, "segments to integrate: at most 1000000, so at most 130 points (--points).")
    one_line_error(invoke("sweep", "--over", "period", "--periods", "10,1e-320"), 2,
                   "the period must be from 0.02667 s to 873.8 s, not 1e-320 s: the board plays a cycle (3T/2, the "
                   "cosine-line cycle) of 2 to 65535 frames of 20 ms (--periods).")


def _cubic(tmp_path, times):
    path = tmp_path / "cubic.toml"
    path.write_text(f'cycle_s = 2\ninterpolation = "cubic"\nt_s = {times}\nL1_mm = [100, 140, 100]\n'
                    "L2_mm = [100, 100, 140]\n")
    return path


@pytest.mark.parametrize("times", ["[0, 5e-324, 1]", "[0, 0.5, 0.5000000000000001]", "[0, 1, 1.999]"])
def test_knots_closer_than_the_board_resolves(sims, tmp_path, times):
    gait = _cubic(tmp_path, times)
    for args in (["predict", "--json"], ["run", "--dry-run"]):
        result = invoke(*args, "--gait", gait, "--ignore-speed-limit")
        if "--json" in args:
            assert result.exit_code == 2 and "NaN" not in result.stdout, result.output
            assert "knots are at least 0.01667 s apart" in strict_json(result.stdout)["error"]
        else:
            one_line_error(result, 2, "knots are at least 0.01667 s apart (a 20 ms frame, or for a cycle under 2.4 s a "
                                      "120th of it: what the board resolves).")
    assert sims() == []


def test_knots_a_frame_apart_are_played(tmp_path):
    result = invoke("predict", "--gait", _cubic(tmp_path, "[0, 0.0167, 1]"), "--ignore-speed-limit", "--json")
    assert result.exit_code == 0 and all(math.isfinite(x) for x in strict_json(result.stdout)["feet_mm_per_cycle"])


@pytest.mark.parametrize("friction", ["1e308", "1e7", "1e-7", "5e-324"])
@pytest.mark.parametrize("command", [["predict", "--json"], ["sweep", "--json"], ["optimize", "-o", "{tmp}/o.toml"],
                                     ["plot", "polar", "-o", "{tmp}/p.png"]], ids=lambda c: c[0])
def test_friction_is_bounded(tmp_path, command, friction):
    result = invoke(*(a.replace("{tmp}", str(tmp_path)) for a in command), "--friction-n", friction)
    if "--json" in command:
        assert result.exit_code == 2 and strict_json(result.stdout)["error"].startswith(
            "the friction must be a force from 1e-06 N to 1e+06 N, not ")
    else:
        one_line_error(result, 2, "the friction must be a force from 1e-06 N to 1e+06 N, not ")


def test_the_largest_friction_gives_finite_figures():
    one_newton = strict_json(invoke("predict", "--json").stdout)["pa_mw"]
    assert strict_json(invoke("predict", "--friction-n", "1e6", "--json").stdout)["pa_mw"] == pytest.approx(1e6 * one_newton)


@pytest.mark.parametrize("command", [["plot", "polar", "-o", "{tmp}/p.png"], ["predict", "--json"],
                                     ["run", "--dry-run", "--ignore-speed-limit"], ["gait", "export", "-o", "{tmp}/g.csv"],
                                     ["plot", "schedule", "-o", "{tmp}/s.png"]], ids=lambda c: c[0] + "-" + c[1])
@pytest.mark.parametrize("period", ["1e-320", "0.02", "874", "1e6"])
def test_periods_are_bounded_by_what_the_board_plays(sims, tmp_path, command, period):
    result = invoke(*(a.replace("{tmp}", str(tmp_path)) for a in command), "--period", period)
    fragment = "the period must be from 0.02667 s to 873.8 s, not "
    if "--json" in command:
        assert result.exit_code == 2 and strict_json(result.stdout)["error"].startswith(fragment)
    else:
        one_line_error(result, 2, fragment)
    assert sims() == []


def test_fit_takes_an_experiment_that_played_a_gait_file(tmp_path, monkeypatch):
    stubs.fit_without_optimising(monkeypatch)
    env = {"SNAILCTL_NOTEBOOK": str(tmp_path / "nb.sqlite")}
    protocol = tmp_path / "designed.toml"
    protocol.write_text(f'gait = "{FASTEST}"\nphases = ["0", "T/3"]\ncycles = 1\n')
    assert invoke("experiment", "run", protocol, "--port", SIM, env=env).exit_code == 0
    for trial, mm in ((1, "60"), (2, "1")):
        assert invoke("experiment", "measure", trial, "--mm", mm, env=env).exit_code == 0
    result = invoke("fit", "1", "--params", "mu_backward", "--json", env=env)
    assert result.exit_code == 0, result.output
    out = strict_json(result.stdout)
    assert out["trials_used"] == [1, 2] and out["measurements"] == 2 and math.isfinite(out["rms_before_mm"])


def test_fit_checks_its_output_paths_before_it_fits(tmp_path):
    one_line_error(invoke("fit", "1", "-o", tmp_path / ("c" * 300), "--notebook", tmp_path / "none.sqlite"), 2,
                   "a file's or folder's name is at most 255 bytes (--output).")


class _Os:
    """The os module with some of its functions replaced, for one module under test."""

    def __init__(self, **replaced):
        self.__dict__.update(replaced)

    def __getattr__(self, name):
        return getattr(os, name)


def test_an_eeprom_image_in_a_folder_that_cannot_be_written(sims, tmp_path, monkeypatch):
    """A read-only file system: the image exists, but the new image is written beside it: refused at open."""
    image = tmp_path / "e.bin"
    image.write_bytes(bytes([0xFF]) * P.EEPROM_SIZE)
    import snailctl.urlhandler as handlers
    monkeypatch.setattr(handlers, "os", _Os(access=lambda path, mode: False))
    one_line_error(invoke("status", "--port", f"{SIM}?eeprom={image}"), 2, f"the folder {tmp_path} is not writable.")


@pytest.mark.parametrize("command", [["status"], ["run", "--phase", "T/2"], ["forget"]], ids=lambda c: c[0])
def test_an_eeprom_image_on_a_full_disk(tmp_path, monkeypatch, command):
    """The disk fills while the board runs: the image cannot be saved at close. One sentence, exit 1, no stray file,
    the old image kept."""
    image = tmp_path / "e.bin"
    image.write_bytes(bytes([0xFF]) * P.EEPROM_SIZE)

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(sim_eeprom, "os", _Os(fsync=full))
    result = invoke(*command, "--port", f"{SIM}?eeprom={image}")
    assert result.exit_code == 1 and isinstance(result.exception, SystemExit), result.output
    assert result.stderr.splitlines()[-1] == (f"Error: the simulated board could not keep its EEPROM in {image}: No "
                                              "space left on device (the image there is the one from before this "
                                              "command).")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e.bin"] and image.read_bytes() == b"\xff" * P.EEPROM_SIZE


def test_a_dry_run_is_bounded_in_frames(sims):
    one_line_error(invoke("run", "--dry-run", "--cycles", "4294967295"), 2,
                   "frames: a run on a virtual board (snailsim://) plays at most 1000000, each simulated and kept: use "
                   "fewer cycles (--cycles).")
    assert sims() == []


@pytest.mark.parametrize("args, fragment", [
    (["predict", "--model", "dynamic", "--seed", "-1"], "the seed must be a whole number from 0 to 4294967295, not -1 (--seed)."),
    (["predict", "--model", "dynamic", "--servo-speed", "1e300"],
     "the servo speed must be a number from 0.001 to 100000 mm/s, not 1e+300 (--servo-speed)."),
    (["optimize", "--max-accel", "1e-300"], "the acceleration limit must be a number from 0.01 to 1e+07 mm/s^2"),
    (["predict", "--phase", "T" * 101], "(101 characters: a phase is at most 100)"),
])
def test_the_other_numbers_are_bounded(args, fragment):
    one_line_error(invoke(*args), 2, fragment)


# Found by the hypothesis sweep (tests/host/cli/test_cli_sweep.py).
@pytest.mark.parametrize("option", ["boot_ms=1e308", "speed=1e308", "deadband_us=1e308", "seed=99999999999999999999999",
                                    "drop=nan", "realtime=2"])
def test_every_snailsim_option_is_bounded(sims, option):
    one_line_error(invoke("status", "--port", f"{SIM}?{option}"), 2, f"snailsim:// option {option.split('=')[0]} must "
                                                                      "be a number from 0 to ")
    assert sims() == []


def test_a_file_name_that_is_not_utf8_is_written_back_as_given(tmp_path):
    out = tmp_path / "\udcff.csv"   # the byte 0xff, as Python reads it from the command line
    result = invoke("gait", "export", "-o", out)
    assert result.exit_code == 0, result.output
    assert result.stdout_bytes.startswith(b"wrote gait file " + bytes(tmp_path) + b"/\xff.csv: ")


def test_the_measure_prompt_at_the_end_of_its_input_leaves_the_trials_unmeasured(tmp_path):
    """stdin ends (< /dev/null, a pipe): not Ctrl-C (exit 130, "stopped by Ctrl-C"), but no more prompts."""
    result = invoke("experiment", "run", "fig7", "--port", SIM, "--measure", "always", "--notebook", tmp_path / "nb",
                    "--json")
    assert result.exit_code == 0, result.output
    assert [t["measured_mm"] for t in strict_json(result.stdout)["trials"]] == [None, None]
    assert result.stderr.count("measured displacement of trial") == 1 and "no more input" in result.stderr


def test_the_measure_prompt_takes_finite_numbers_only(tmp_path):
    """As `experiment measure --mm` does: inf would reach the notebook and its JSON export as Infinity."""
    result = invoke("experiment", "run", "fig7", "--port", SIM, "--measure", "always", "--notebook", tmp_path / "nb",
                    "--json", input="inf\nnan\n1e999\n57.2\n\n")
    assert result.exit_code == 0, result.output
    assert result.stderr.count("is not a finite number of mm") == 3
    assert [t["measured_mm"] for t in strict_json(result.stdout)["trials"]] == [57.2, None]
