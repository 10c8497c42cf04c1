"""A property-based sweep of the whole command line: every command, every option and argument, every file format,
with hostile values (tests/support/hostile.py), run in-process with click's CliRunner. Whatever the input:

- the exit code is 0, 1 or 2, and a failure says `Error: <sentence>` (on stdout as JSON with --json);
- no exception escapes but SystemExit: no traceback;
- no JSON document holds NaN or Infinity (parsed with a parse_constant that refuses them).

The same examples on every machine (derandomize, no example database); the only port is snailsim://, every file is
in a temporary folder, nothing touches the network. Skipped: what needs avrdude or the AVR build (flash writes
nothing: its port is always snailsim://, which it refuses after checking the hex file; no avrsim:// URL is
generated). Costs kept down, not paths: the dynamic model takes at most SWEEP_STEPS_MAX steps (a longer cycle is
its own refusal, one sentence), the fit stops at its start and serve where it would begin serving
(tests/support/stubs.py), the optimiser tries two cycle
lengths, and valid inputs that are merely long (a protocol of 1000 trials, 1000 points of the dynamic model)
are not generated: their bounds are docs/reliability.md's. Examples and time: EXAMPLES below, about 60 s in all.
"""
import json
import os
import shutil
import tempfile
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from snailctl.cli import cli
from tests.support import hostile, stubs, videos
from tests.support.cli import leaf_commands
from tests.support.paths import ROOT

SWEEP_STEPS_MAX = 6000   # the dynamic model's steps (a cycle of up to 4 s at its 2 ms step, with its warm-up)
EXAMPLES = {   # examples per command: about 60 s in all, in one process on the 2-core machine
    "calibrate": 30, "calibration": 80, "predict": 150, "sweep": 60, "gait export": 90, "optimize": 20, "plot polar": 12,
    "plot schedule": 15, "plot sweep": 10, "plot trajectory": 10, "notebook list": 40, "notebook show": 40, "notebook check": 30,
    "notebook export": 50, "experiment measure": 60, "experiment track": 90, "experiment run": 60, "fit": 40,
    "run": 80, "save": 50, "status": 30, "info": 15, "stop": 15, "release": 15, "forget": 20, "ports": 2, "flash": 100,
    "robots": 2, "experiment list": 2, "experiment show": 20, "notebook note": 20, "notebook tag": 20,
    "notebook delete": 15,
    "drive": 40, "track": 40, "serve": 30, "notebook sessions": 10, "notebook export-session": 40,
    "notebook feedback": 15,
}
COMMANDS = {" ".join(path): command for path, command in leaf_commands(cli)}
# To look further than the suite does: SWEEP_SCALE=10 multiplies the examples, SWEEP_EXPLORE=1 draws new ones each run.
SCALE = int(os.environ.get("SWEEP_SCALE", "1"))
EXPLORE = os.environ.get("SWEEP_EXPLORE") == "1"


def test_the_sweep_covers_every_command():
    assert sorted(EXAMPLES) == sorted(COMMANDS)


def strict_json(text):
    def refuse(constant):
        raise AssertionError(f"{constant} in a JSON document: {text[:200]}")
    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A notebook to copy for each example: experiment 1 (cosine-line, two trials, one measured, one tracked) and
    experiment 2 (a gait file's, measured); the files over a size cap, made once."""
    where = tmp_path_factory.mktemp("sweep-lab")
    run = CliRunner()
    env = {"SNAILCTL_NOTEBOOK": str(where / "nb.sqlite"), "SNAILCTL_PORT": None}
    (where / "builtin.toml").write_text('waveform = "cosine-line"\nperiods_s = [1]\nphases = ["T/2", "T"]\ncycles = 1\n')
    (where / "file.toml").write_text(f'gait = "{ROOT / "docs" / "gaits" / "fastest.csv"}"\nphases = ["0"]\ncycles = 1\n')
    for protocol in ("builtin.toml", "file.toml"):
        assert run.invoke(cli, ["experiment", "run", str(where / protocol), "--port", "snailsim://"], env=env).exit_code == 0
    for args in (["experiment", "measure", "1", "--mm", "20"], ["experiment", "measure", "3", "--mm", "60"],
                 ["experiment", "track", "2", str(ROOT / "docs/examples/tracker-fig8-half-period.csv"),
                  "--foot1", "x1", "--foot2", "x2", "--foot3", "x3", "--unit", "cm"]):
        assert run.invoke(cli, args, env=env).exit_code == 0
    big = where / "big"
    big.mkdir()
    files = hostile.make_big_files(big)
    files["small.mp4"] = videos.small(big / "small.mp4").path
    return where / "nb.sqlite", files


@pytest.fixture
def cheap(monkeypatch):
    """The long computations cut short where it changes no path: see the module's docstring."""
    from snailctl.design import construct
    from snailctl.model import dynamic
    monkeypatch.setattr(dynamic, "STEPS_MAX", SWEEP_STEPS_MAX)
    monkeypatch.setattr(construct, "CYCLE_FRAMES", (48, 72))
    stubs.fit_without_optimising(monkeypatch)
    stubs.serve_without_serving(monkeypatch)
    monkeypatch.setenv("MPLBACKEND", "Agg")


def _text(pool):
    return st.one_of(st.sampled_from(pool), st.text(max_size=8))


GOOD_NUMBERS = ["1", "2", "0.5", "10", "29", "113", "3", "0.1"]


def _number():
    return st.one_of(st.sampled_from(GOOD_NUMBERS), st.sampled_from(hostile.NUMBER_TEXT), st.floats().map(repr),
                     st.integers(-2**70, 2**70).map(str))


GOOD = {"period_s": "1", "phase_text": "T/2", "amplitude_mm": "29", "offset_mm": "113", "cycles": "1", "points": "12",
        "friction_n": "1", "speed_mm_s": "20", "accel_mm_s2": "3000", "jitter_us": "2", "backlash_mm": "0.5",
        "seed": "0", "measured_mm": "12.5", "time_column": "t", "foot1": "x1", "foot2": "x2", "foot3": "x3",
        "trial_id": "1", "experiment_id": "1", "resume_id": "1", "params_text": "mu_backward", "periods_text": "1,2",
        "port_url": "snailsim://", "bootstrap": "0", "step_us": "10", "text": "new rubber feet", "tag": "pilot",
        "target_id": "1"}
GOOD_SPEEDS = {"speed_mm_s": {"predict": "200", "sweep": "200"}}   # --speed is the optimiser's, --servo-speed the model's
GOOD_FILES = {   # (folder, command) -> the files of the kind it takes
    "calibration_path": lambda folder, command: [_good(folder, "cal.toml", hostile.toml_text(hostile.CALIBRATION))],
    "robot_path": lambda folder, command: ["slippery",
                                           "anchored"],
    "gait_path": lambda folder, command: [str(ROOT / "docs" / "gaits" / "fastest.csv"),
                                          str(ROOT / "docs" / "gaits" / "cosine-line-half-period.toml")],
    "hex_path": lambda folder, command: [str(ROOT / "host" / "snailctl" / "firmware" / "snailfw.hex")],
    "csv_path": lambda folder, command: [str(ROOT / "docs" / "examples" / "tracker-fig8-half-period.csv")],
    "protocol": lambda folder, command: ["fig7", _good(folder, "p.toml", hostile.toml_text(hostile.PROTOCOL))],
    "notebook_path": lambda folder, command: [str(folder / "nb.sqlite")],
    "output_path": lambda folder, command: [str(folder / n) for n in (
        ("f.png", "f.svg") if command.startswith("plot") else ("o.toml", "o.csv"))],
    "calibration_out": lambda folder, command: [str(folder / "c.toml")],
    "commands_path": lambda folder, command: [str(ROOT / "docs" / "examples" / "calibrate-session.txt")],
}


def _good(folder, name, text):
    path = folder / name
    path.write_text(text)
    return str(path)


USUALLY_GIVEN = {"plot": ("output_path",), "experiment track": ("foot1",), "experiment run": ("protocol",),
                 "flash": ("hex_path",), "fit": ("notebook_path",)}
DYNAMIC_ONLY = ("speed_mm_s", "jitter_us", "backlash_mm", "seed")   # of predict and sweep (their jitter_us)
GAIT_KEYS = ("waveform", "period_s", "phase_text", "amplitude_mm", "offset_mm")


def _port(folder, big):
    eeprom = folder / "e.bin"
    return st.sampled_from([
        "snailsim://", "snailsim://", "snailsim://?drop=0.2&seed=3", "snailsim://?corrupt=0.5", f"snailsim://?eeprom={eeprom}",
        f"snailsim://?eeprom={folder}", f"snailsim://?eeprom={folder / ('a' * 5000)}", "snailsim://?eeprom=",
        "snailsim://?boot_ms=1e308", "snailsim://?boot_ms=9000", "snailsim://?speed=1e308", "snailsim://?speed=nan",
        "snailsim://?seed=-1", "snailsim://?seed=99999999999999999999999", "snailsim://?deadband_us=1e308",
        "snailsim://?drop=1", "snailsim://?bogus=1", "snailsim://?test_hooks=1", f"snailsim://?robot={big['big-calibration.toml']}",
        f"snailsim://?calibration={folder / 'missing.toml'}", "snailsim://?" + "x" * 20000, "", " ",
        str(folder / "ttyNOPE0"), str(folder), "/dev/null", "foo://bar", "\udcff", "snailsim://\x00",
        str(folder / ("a" * 5000)), "auto"])


def _values(name, folder, big, command):
    """The strategy of one parameter's text (None: left out) by what it is."""
    special = hostile.special_paths(folder, big)
    files = {
        "calibration_path": st.one_of(hostile.toml_file(folder, "cal.toml", hostile.CALIBRATION), special),
        "robot_path": st.one_of(hostile.toml_file(folder, "robot.toml", hostile.ROBOT), special),
        "gait_path": st.one_of(hostile.gait_file(folder), special, st.sampled_from(
            [str(ROOT / "docs" / "gaits" / "fastest.csv"), str(ROOT / "docs" / "gaits" / "cosine-line-half-period.toml"),
             big["knots-gait.toml"], big["big-gait.csv"]])),
        "hex_path": st.one_of(hostile.hex_file(folder), special),
        "csv_path": st.one_of(hostile.tracking_file(folder), special, st.just(big["rows-track.csv"])),
        "protocol": st.one_of(hostile.protocol_file(folder), special, st.sampled_from(
            ["fig7", "fig8", "fig10", "FIG7", "", big["big-protocol.toml"]])),
    }
    if name in files:
        return files[name]
    if name in ("output_path", "calibration_out"):
        return st.one_of(st.sampled_from(["out.toml", "out.csv", "out.png", "out.svg", "out.pdf", "out.txt", "out",
                                          ".toml"]).map(lambda n: str(folder / n)), special)
    if name == "notebook_path":
        return st.one_of(st.just(str(folder / "nb.sqlite")), st.just(str(folder / "nb.sqlite")), special)
    if name == "port_url":
        return st.just("snailsim://") if command == "flash" else _port(folder, big)
    if name in ("text", "tag"):
        return _text(hostile.NAME_TEXT + ["", " ", "a" * 20000, "two words", "\x00"])
    if name in ("trial_id", "experiment_id", "resume_id", "target_id"):
        return _text(hostile.ID_TEXT)
    if name == "phase_text":
        return _text(hostile.PHASE_TEXT + hostile.NUMBER_TEXT)
    if name == "periods_text":
        return st.one_of(st.lists(st.sampled_from(["1", "2s", "500ms", "10"] + hostile.NUMBER_TEXT), min_size=1,
                                  max_size=4).map(",".join), st.sampled_from(["1," * 1001, ",", "1,,2"]))
    if name == "params_text":
        return st.lists(st.sampled_from(["mu_forward", "mu_backward", "foot2.mass_kg", "foot9.mass_kg", "max_mm_s",
                                         "jitter_us", "backlash_mm", "load_n", "bogus", "", " ", "\udcff"]),
                        max_size=4).map(",".join)
    if name in ("time_column", "foot1", "foot2", "foot3"):
        return _text(hostile.NAME_TEXT)
    if name == "video_path":
        return st.one_of(special, st.sampled_from([big["small.mp4"], big["rows-track.csv"]]))
    if name in ("feet_text", "fiducials"):
        return _text(["red,green,blue", "red,red,blue", "red,green", "yellow", "blue", "pink", "red,green,blue,cyan",
                      ""] + hostile.NAME_TEXT)
    if name == "camera_spec":   # the cheapest camera that films, and cameras refused
        return _text(["snailsim://?fps=1&width=640&height=64", "snailsim://?noise=1e308", "snailsim://?codec=H264",
                      "snailsim://?bogus=1", "snailsim://host", "0", "http://camera", ""])
    return _number()


def _excluded(name, command_name, gait_file, robot_file, dynamic, resume):
    """Whether the option `name` is left out, a valid one given, for the choices drawn: a gait file or not, a robot
    file or not, the dynamic model or not, an experiment resumed or not."""
    if name in GAIT_KEYS:
        return gait_file
    if name == "robot_path":
        return not robot_file
    if name == "friction_n":
        return robot_file
    if name in DYNAMIC_ONLY and command_name in ("predict", "sweep"):
        return not dynamic
    if command_name == "experiment run" and name in ("protocol", "calibration_path"):
        return resume
    return False


def _invocation(data, command_name, folder, big):
    """(argv, environment, stdin) drawn for one command: each parameter left out, given good or given hostile, on
    the command line or in its SNAILCTL_* variable; lines for a prompt."""
    command = COMMANDS[command_name]
    env = {}
    argv = list(data.draw(st.sampled_from([[], [], ["-v"], ["-vv"]]), label="verbosity")) + command_name.split()
    names = [p.name for p in command.params]
    gait_file = "gait_path" in names and data.draw(st.booleans(), label="a gait file")
    robot_file = "robot_path" in names and "friction_n" in names and data.draw(st.booleans(), label="a robot file")
    dynamic = "jitter_us" in names and data.draw(st.booleans(), label="the dynamic model") or command_name == "fit"
    resume = "resume_id" in names and data.draw(st.sampled_from([False, False, True]), label="resume")
    for param in command.params:
        if param.name == "show" or getattr(param, "hidden", False):
            continue   # a window; an option that is only there to be refused
        usual = param.name in USUALLY_GIVEN.get(command_name.split()[0], ()) + USUALLY_GIVEN.get(command_name, ())
        ways = ["good", "good", "hostile"] if usual else ["leave out"] * 3 + ["good"] * 2 + ["hostile"]
        how = data.draw(st.sampled_from(ways), label=param.name)
        if param.name == "gait_path" or param.name == "resume_id" and command_name == "experiment run":
            wanted = gait_file if param.name == "gait_path" else resume
            if not wanted:
                continue
            how = "hostile" if how == "hostile" else "good"
        elif how != "hostile" and _excluded(param.name, command_name, gait_file, robot_file, dynamic, resume):
            continue   # options that exclude each other: one of them, or a hostile mix
        elif param.name == "model_name" and how != "hostile":
            argv += ["--model", "dynamic" if dynamic else "quasi-static"]
            continue
        if how == "leave out" and not param.required:
            continue
        opt = None if param.param_type_name == "argument" else max(param.opts, key=len)
        if getattr(param, "is_flag", False):
            argv.append(opt if data.draw(st.booleans()) or not param.secondary_opts else param.secondary_opts[0])
            continue
        choices = getattr(param.type, "choices", None)
        good = GOOD_SPEEDS.get(param.name, {}).get(command_name, GOOD.get(param.name))
        if how == "good" and param.name in GOOD_FILES:
            value = data.draw(st.sampled_from(GOOD_FILES[param.name](folder, command_name)), label=param.name)
        elif how == "good" and good is not None:
            value = good
        elif choices and how == "good":
            value = data.draw(st.sampled_from(list(choices)), label=param.name)
        elif choices:
            value = data.draw(st.one_of(st.sampled_from(list(choices)), st.sampled_from(list(choices)),
                                        _text(["", "none", "\udcff"])), label=param.name)
        else:
            value = data.draw(_values(param.name, folder, big, command_name), label=param.name)
        if opt is not None and param.envvar and "\x00" not in value and data.draw(
                st.sampled_from([False, False, False, True]), label=f"{param.name} from ${param.envvar}"):
            env[param.envvar] = value   # every option also reads its variable
        else:
            argv += [value] if opt is None else [opt, value]
    if command_name == "flash":
        argv += ["--port", "snailsim://"]
        env.pop("SNAILCTL_PORT", None)
    answers = data.draw(st.lists(st.sampled_from(hostile.NUMBER_TEXT + ["12.5", ""]), max_size=3), label="stdin")
    return argv, env, "".join(f"{a}\n" for a in answers).encode("utf-8", "surrogateescape")


@pytest.mark.parametrize("command_name", sorted(EXAMPLES))
def test_hostile_input_exits_0_1_or_2_in_one_sentence_and_never_prints_nan(command_name, lab, cheap, tmp_path):
    notebook, big = lab

    @settings(max_examples=EXAMPLES[command_name] * SCALE, deadline=None, derandomize=not EXPLORE, database=None,
              suppress_health_check=list(HealthCheck))
    @given(st.data())
    def sweep(data):
        folder = Path(tempfile.mkdtemp(dir=tmp_path))
        try:
            shutil.copy(notebook, folder / "nb.sqlite")
            argv, given, stdin = _invocation(data, command_name, folder, big)
            env = {name: None for name in os.environ if name.startswith("SNAILCTL_")}
            env.update({"SNAILCTL_NOTEBOOK": str(folder / "nb.sqlite"), "XDG_DATA_HOME": str(folder), "COLUMNS": "100"},
                       **given)
            with _cwd(folder):
                result = CliRunner().invoke(cli, argv, env=env, input=stdin)
            _check(argv, result, given)
            if os.environ.get("SWEEP_LOG"):   # one line an example: the command, its exit code, its argv
                with open(os.environ["SWEEP_LOG"], "a") as log:
                    log.write(json.dumps([command_name, result.exit_code, [a[:60] for a in argv],
                                          (result.stderr or result.stdout)[-160:]]) + "\n")
        finally:
            shutil.rmtree(folder, ignore_errors=True)

    sweep()


class _cwd:
    """Run in `folder` (optimize writes its default file to the current folder)."""

    def __init__(self, folder):
        self.folder = folder

    def __enter__(self):
        self.old = os.getcwd()
        os.chdir(self.folder)

    def __exit__(self, *exc):
        os.chdir(self.old)


def _check(argv, result, env):
    shown = [a[:80] for a in argv] + [f"{k}={v[:80]}" for k, v in env.items()]
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        import traceback
        raise AssertionError(f"{shown}: {''.join(traceback.format_exception(result.exception))}")
    assert result.exit_code in (0, 1, 2), (shown, result.exit_code, result.output[-500:])
    as_json = "--json" in argv or env.get("SNAILCTL_JSON", "").lower() in ("1", "true", "yes")
    if "drive" in argv[:2] and as_json:   # one object a line; refused lines on stderr
        lines = [strict_json(line) for line in result.stdout.splitlines()]
        if result.exit_code:
            refused = result.stderr.strip().splitlines()[-1:] if result.stderr.strip() else []
            assert (lines and set(lines[-1]) == {"error", "exit_code"}) or (
                refused and refused[0].startswith("Error: ")), (shown, result.output[-500:])
        assert "Traceback" not in result.output, (shown, result.output[-1000:])
        return
    if as_json and result.stdout.strip():
        document = strict_json(result.stdout)
        if result.exit_code:
            assert set(document) == {"error", "exit_code"} and document["exit_code"] == result.exit_code, shown
    elif "json" in argv + [env.get("SNAILCTL_FORMAT", "")] and result.exit_code == 0:
        strict_json(result.stdout)
    if result.exit_code and not (as_json and result.stdout.strip()):
        last = result.stderr.strip().splitlines()[-1] if result.stderr.strip() else ""
        assert last.startswith("Error: ") and "\n" not in last, (shown, result.stderr[-500:])
    assert "Traceback" not in result.output, (shown, result.output[-1000:])
