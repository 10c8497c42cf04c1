"""Every command's --json output against its schema in docs/json.md (the page is the contract), and errors as JSON."""
import json
import re

import jsonschema
import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from tests.support import stubs, videos
from tests.support.cli import leaf_commands, subcommands
from tests.support.boards import EmulatedUno
from tests.support.paths import ROOT

DOC = ROOT / "docs" / "json.md"


def schemas():
    """{name: schema} of the ```json <name> blocks of docs/json.md, with {"$ref": name} resolved."""
    blocks = dict(re.findall(r"```json (\w+)\n(.*?)```", DOC.read_text(), flags=re.S))
    parsed = {name: json.loads(text) for name, text in blocks.items()}

    def resolve(node):
        if isinstance(node, dict):
            if set(node) == {"$ref"}:
                return resolve(parsed[node["$ref"]])
            return {k: resolve(v) for k, v in node.items()}
        if isinstance(node, list):
            return [resolve(v) for v in node]
        return node
    return {name: resolve(schema) for name, schema in parsed.items()}


def _values(case):
    """(schema, args) of a COMMANDS entry, marked (pytest.param) or not."""
    return tuple(case.values) if hasattr(case, "marks") else case


SCHEMAS = schemas()
AVR = pytest.mark.avr   # the firmware in simavr, an emulated UNO: `make firmware harness`
COMMANDS = [
    ("predict", ["predict", "--phase", "3T/4"]),
    ("predict", ["predict", "--waveform", "cosine", "--period", "4s"]),
    ("sweep", ["sweep", "--points", "5"]),
    ("sweep", ["sweep", "--over", "period", "--periods", "2,5"]),
    ("sweep", ["sweep", "--gait", "docs/gaits/fastest.csv", "--points", "3"]),
    ("predict", ["predict", "--model", "dynamic", "--period", "2", "--robot", "slippery"]),
    ("run", ["run", "--dry-run", "--period", "2"]),
    pytest.param("run", ["run", "--port", "avrsim://build/firmware/snailfw.elf", "--period", "1"], marks=AVR),
    ("save", ["save", "--port", "snailsim://", "--autorun", "--cycles", "3"]),
    ("status", ["status", "--port", "snailsim://"]),
    ("status", ["stop", "--port", "snailsim://"]),
    ("status", ["forget", "--port", "snailsim://"]),
    ("status", ["release", "--port", "snailsim://"]),
    ("info", ["info", "--port", "snailsim://"]),
    ("calibration", ["calibration"]),
    ("calibrate", ["calibrate", "--port", "snailsim://", "--commands", "docs/examples/calibrate-session.txt"]),
    ("ports", ["ports"]),
    ("experiment", ["experiment", "run", "fig7", "--port", "snailsim://"]),
    ("notebook", ["notebook", "list"]),
    ("sessions", ["notebook", "sessions"]),
    ("run", ["run", "--port", "snailsim://?robot=slippery&imu=1", "--period", "2", "--cycles", "3", "--feedback",
             "slip"]),
    ("feedback_runs", ["notebook", "feedback"]),
    ("feedback_run", ["notebook", "feedback", "1"]),
    ("save", ["save", "--port", "snailsim://?robot=slippery&imu=1", "--autorun", "--feedback", "slip"]),
    ("check", ["notebook", "check"]),
    ("measured", ["experiment", "measure", "1", "--mm", "57.2"]),
    ("measured", ["experiment", "track", "1", "docs/examples/tracker-fig8-half-period.csv", "--foot1", "x1", "--unit",
                  "cm"]),
    pytest.param("flash", ["flash", "--port", "<emulated UNO>"], marks=AVR),
    ("fit", ["fit", "1", "--params", "backlash_mm,jitter_us"]),
    ("optimize", ["optimize", "--objective", "speed"]),
    ("optimize", ["optimize", "--objective", "efficiency", "--speed", "20", "--robot", "anchored"]),
    ("predict", ["predict", "--gait", "docs/gaits/fastest.csv"]),
    ("run", ["run", "--dry-run", "--gait", "docs/gaits/fastest.csv"]),
    ("robots", ["robots"]),
    ("protocols", ["experiment", "list"]),
    ("protocol_show", ["experiment", "show", "fig8"]),
    ("notebook_show", ["notebook", "show", "1"]),
    ("note", ["notebook", "note", "1", "new rubber feet"]),
    ("tag", ["notebook", "tag", "1", "pilot"]),
    ("delete", ["notebook", "delete", "1", "--yes"]),
    ("gait_export", ["gait", "export", "--phase", "T/2"]),
    ("plot", ["plot", "schedule", "--phase", "T/2"]),
    ("plot", ["plot", "polar"]),
    ("plot", ["plot", "trajectory", "1"]),
    ("plot", ["plot", "sweep", "1"]),
    ("drive_state", ["drive", "--port", "snailsim://"]),
    ("track", ["track", "<small video>"]),
    ("measured", ["experiment", "track", "1", "<small video>"]),
    ("experiment", ["experiment", "run", "fig7", "--port", "snailsim://", "--camera",
                    "snailsim://?fps=2&width=640&height=64"]),
]
DRIVE_LINES = "phase T/2\nwait 2s\nspeed -1mm/s\nperiod 8s\nwait 1\nstop\nrelease\n"
SHORT_PROTOCOL = ('name = "short"\nwaveform = "cosine-line"\nperiods_s = [1]\nphases = ["T/4", "T/2", "3T/4"]\n'
                  'cycles = 1\n')


def measured_experiment(tmp_path, env):
    """Experiment 1: three short trials on snailsim://, each measured by hand."""
    (tmp_path / "short.toml").write_text(SHORT_PROTOCOL)
    assert invoke(["experiment", "run", str(tmp_path / "short.toml"), "--port", "snailsim://"], env).exit_code == 0
    for trial, mm in ((1, "16.5"), (2, "57.2"), (3, "0.4")):
        done = CliRunner().invoke(cli, ["experiment", "measure", str(trial), "--mm", mm], env=env)
        assert done.exit_code == 0, done.output


def invoke(args, env=None, input=None):
    return CliRunner().invoke(cli, [*args, "--json"], env=dict({"SNAILCTL_PORT": None}, **(env or {})), input=input)


@pytest.mark.parametrize("schema, args", COMMANDS, ids=lambda v: " ".join(v) if isinstance(v, list) else v)
def test_the_output_follows_its_schema(schema, args, monkeypatch, tmp_path):
    monkeypatch.chdir(ROOT)
    notebook = tmp_path / "notebook.sqlite"
    if args[0] == "notebook" or args[:2] in (["experiment", "measure"], ["experiment", "track"], ["plot", "trajectory"],
                                             ["plot", "sweep"]):   # an experiment
        assert invoke(["experiment", "run", "fig7", "--port", "snailsim://"], {"SNAILCTL_NOTEBOOK": str(notebook)}).exit_code == 0
    if args[:2] == ["notebook", "feedback"]:   # a run with slip feedback
        assert invoke(["run", "--port", "snailsim://?robot=slippery&imu=1", "--period", "2", "--cycles", "3",
                       "--feedback", "slip"], {"SNAILCTL_NOTEBOOK": str(notebook)}).exit_code == 0
    if args[0] == "fit":        # the report's shape, not where the fit ends: it stops at its start
        measured_experiment(tmp_path, {"SNAILCTL_NOTEBOOK": str(notebook)})
        stubs.fit_without_optimising(monkeypatch)
    if "dynamic" in args:       # the document's shape: test_cli_model and test_dynamic hold what it predicts
        stubs.quasi_static_for_dynamic(monkeypatch)
    if args[0] in ("optimize", "calibrate"):   # its file goes to the test's own folder
        args = [*args, "-o", str(tmp_path / ("gait.toml" if args[0] == "optimize" else "servos.toml"))]
    if args[0] in ("plot", "gait"):   # the figure or gait file too
        args = [*args, "-o", str(tmp_path / ("figure.png" if args[0] == "plot" else "gait.csv"))]
    if "<small video>" in args:
        args = [a if a != "<small video>" else videos.small(tmp_path / "small.mp4").path for a in args]
    if args[0] == "flash":      # an UNO with its bootloader, emulated behind a pty, from an empty flash
        with EmulatedUno() as uno:
            result = invoke([a if a != "<emulated UNO>" else uno.pty for a in args])
    elif args[0] == "drive":    # one object a line
        result = invoke(args, input=DRIVE_LINES)
        assert result.exit_code == 0, result.output
        states = [json.loads(line) for line in result.stdout.splitlines()]
        assert [s["state"] for s in states][:3] == ["IDLE", "RAMP", "RUN"] and states[-1]["state"] == "IDLE"
        for state in states:
            jsonschema.validate(state, SCHEMAS[schema])
        return
    else:
        result = invoke(args, {"SNAILCTL_NOTEBOOK": str(notebook)})
    assert result.exit_code == 0, result.output
    jsonschema.validate(json.loads(result.stdout), SCHEMAS[schema])


def _command_path(args):
    path, group = [], cli
    while hasattr(group, "commands") and args[len(path)] in subcommands(group):
        group = subcommands(group)[args[len(path)]]
        path.append(group.name)
    return " ".join(args[:len(path)])


def test_every_command_with_json_is_checked():
    commands = {" ".join(path) for path, command in leaf_commands(cli) if any(p.name == "as_json" for p in command.params)}
    assert commands == {_command_path(_values(case)[1]) for case in COMMANDS}


def test_a_run_on_the_simulated_board_fills_simulated_and_nulls_measured():
    out = json.loads(invoke(["run", "--dry-run", "--period", "2"]).stdout)
    assert out["simulated_mm"] is not None and out["measured_mm"] is None and out["faults"] == []
    assert re.fullmatch("[0-9a-f]{8}", out["table_crc32"])


@pytest.mark.parametrize("args, code, sentence", [
    (["predict", "--period", "0"], 2, "the period must be above 0 s, not 0 s (--period)."),
    (["run", "--cycles", "two"], 2, "Invalid value for '--cycles': 'two' is not a valid integer."),
    (["info", "--port", "snailsim://?boot_ms=9000"], 1,
     "no answer from a board on snailsim://?boot_ms=9000 within 3 s: is it an UNO running snailfw (`snailctl flash`)?"),
])
def test_errors_under_json_are_a_json_object_on_stdout(args, code, sentence):
    result = invoke(args)
    assert result.exit_code == code and result.stderr == ""
    out = json.loads(result.stdout)
    jsonschema.validate(out, SCHEMAS["error"])
    assert out == {"error": sentence, "exit_code": code}
