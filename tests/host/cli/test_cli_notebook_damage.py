"""A damaged notebook is one sentence naming the file and what is wrong, exit 1, from every command that reads
what is damaged: a page overwritten, a table dropped, a negative schema version, hand-edited values. And
`notebook check` lists every problem (or says ok)."""
import json
import re
import sqlite3

import jsonschema
import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from tests.host.cli.test_json import SCHEMAS
from tests.support.paths import ROOT

SIM = "snailsim://"
EXAMPLE_CSV = ROOT / "docs/examples/tracker-fig8-half-period.csv"
HINT = "; `snailctl notebook check` lists every problem."


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture
def nb(tmp_path):
    """Experiment 1 (fig8): trial 1 tracked, trial 2 measured by hand, trial 3 missing (state interrupted)."""
    path = tmp_path / "nb.sqlite"
    assert invoke("experiment", "run", "fig8", "--port", SIM, "--notebook", path).exit_code == 0
    assert invoke("experiment", "track", "1", EXAMPLE_CSV, "--foot1", "x1", "--foot2", "x2", "--foot3", "x3",
                  "--unit", "cm", "--notebook", path).exit_code == 0
    assert invoke("experiment", "measure", "2", "--mm", "57.2", "--notebook", path).exit_code == 0
    db = sqlite3.connect(path)
    db.execute("DELETE FROM trials WHERE idx = 2")
    db.execute("UPDATE experiments SET state = 'interrupted'")
    db.commit()
    db.close()
    return path


def sql(path, *statements):
    db = sqlite3.connect(path)
    for statement in statements:
        db.execute(statement)
    db.commit()
    db.close()


def overwrite_page(path, table):
    """The root page of `table` overwritten with bytes that are no B-tree page."""
    db = sqlite3.connect(path)
    root, size = db.execute("SELECT rootpage FROM sqlite_master WHERE name = ?", (table,)).fetchone()[0], \
        db.execute("PRAGMA page_size").fetchone()[0]
    db.close()
    with open(path, "r+b") as f:
        f.seek((root - 1) * size)
        f.write(bytes(range(256)) * (size // 256))


def commands(tmp_path):
    out = tmp_path / "figure.png"
    return {
        "list": ["notebook", "list"], "show": ["notebook", "show", "1"], "export": ["notebook", "export", "--format",
                                                                                    "json"],
        "run": ["experiment", "run", "fig7", "--port", SIM], "resume": ["experiment", "run", "--resume", "1", "--port",
                                                                      SIM],
        "measure": ["experiment", "measure", "1", "--mm", "2"],
        "track": ["experiment", "track", "2", EXAMPLE_CSV, "--foot1", "x1", "--unit", "cm"],
        "plot sweep": ["plot", "sweep", "1", "-o", out], "plot trajectory": ["plot", "trajectory", "1", "-o", out],
        "fit": ["fit", "1", "--params", "mu_forward"],
    }


EVERY = ["list", "show", "export", "run", "resume", "measure", "track", "plot sweep", "plot trajectory", "fit"]
# (list counts the trials through their index: a page of the table itself it never reads)
READERS_OF_TRIAL_1 = ["show", "export", "resume", "plot sweep", "plot trajectory", "fit"]
# (how the file is damaged, the commands that must refuse it, what the sentence says is wrong: a regex)
DAMAGE = [
    ("page", lambda p: overwrite_page(p, "trials"), EVERY[1:], r"database disk image is malformed \(PRAGMA "
                                                                r"integrity_check.+\)|PRAGMA quick_check.+"),
    ("table", lambda p: sql(p, "DROP TABLE trajectory_points"), EVERY, r"it has no table trajectory_points"),
    ("column", lambda p: sql(p, "ALTER TABLE trials DROP COLUMN measured_source"), EVERY,
     r"its table trials has no column measured_source"),
    ("version", lambda p: sql(p, "PRAGMA user_version = -1"), EVERY,
     r"its schema version \(PRAGMA user_version\) is -1, which no snailctl writes \(this one knows 0 to 6\)"),
    ("version 0", lambda p: sql(p, "PRAGMA user_version = 0"), EVERY,
     r"its schema version \(PRAGMA user_version\) is 0, but it holds the table experiments of a later version"),
    ("gait not JSON", lambda p: sql(p, "UPDATE trials SET gait_json = '{\"waveform\": \"cosine-line\", ' WHERE id = 1"),
     READERS_OF_TRIAL_1, r"trial 1's gait_json is not JSON \(Expecting property name enclosed in double quotes: .+\)"),
    ("gait not a gait", lambda p: sql(p, "UPDATE trials SET gait_json = '{\"waveform\": \"sine\"}'"),
     ["plot sweep", "plot trajectory", "fit"], r"trial 1's gait_json is not a gait \(unknown waveform 'sine'.+\)"),
    ("run NaN", lambda p: sql(p, "UPDATE trials SET run_json = '{\"duration_s\": NaN}' WHERE id = 1"),
     READERS_OF_TRIAL_1, r"trial 1's run_json is not JSON \(NaN is not a number JSON allows\)"),
    ("feet not feet", lambda p: sql(p, "UPDATE trials SET device_feet_json = '\"five\"' WHERE id = 1"),
     ["plot trajectory", "plot sweep"], r"trial 1's device_feet_json is not three feet \(not a list of three numbers "
                                        r"of mm\)"),
    ("protocol not a protocol", lambda p: sql(p, "UPDATE experiments SET protocol_json = '[1, 2]'"), ["resume"],
     r"experiment 1's protocol_json is not a protocol \(not a JSON object\)"),
    ("calibration Infinity", lambda p: sql(p, "UPDATE experiments SET calibration_json = '{\"channels\": Infinity}'"),
     ["list", "show", "export", "resume", "plot sweep", "fit"],
     r"experiment 1's calibration_json is not JSON \(Infinity is not a number JSON allows\)"),
    ("number as text", lambda p: sql(p, "UPDATE trials SET predicted_mm = 'lots' WHERE id = 1"), READERS_OF_TRIAL_1,
     r"trial 1's predicted_mm is 'lots', not a number"),
    ("infinite measurement", lambda p: sql(p, "UPDATE trials SET measured_mm = 1e999 WHERE id = 1"), READERS_OF_TRIAL_1,
     r"trial 1's measured_mm is inf, not a finite number"),
    ("point not finite", lambda p: sql(p, "UPDATE trajectory_points SET x1_mm = -1e999 WHERE rowid = 3"),
     ["plot trajectory", "fit"], r"trial 1's tracked point 3's x1_mm is -inf, not a finite number"),
]
CASES = [(name, damage, command, what) for name, damage, refusers, what in DAMAGE for command in refusers]


@pytest.mark.parametrize("name, damage, command, what", CASES, ids=[f"{c[0]}-{c[2]}" for c in CASES])
def test_a_damaged_notebook_is_one_sentence_and_exit_1(nb, tmp_path, name, damage, command, what):
    damage(nb)
    result = invoke(*commands(tmp_path)[command], "--notebook", nb)
    assert result.exit_code == 1, result.output
    assert "Traceback" not in result.output and isinstance(result.exception, SystemExit)
    lines = [line for line in result.stderr.splitlines() if not line.startswith("trial ")]   # run's progress
    assert len(lines) == 1, result.stderr
    prefix = f"Error: the notebook {nb} is damaged: "
    assert lines[0].startswith(prefix) and lines[0].endswith(HINT), lines[0]
    assert re.fullmatch(what, lines[0][len(prefix):-len(HINT)]), lines[0]


def test_a_damaged_notebook_under_json_is_a_json_error(nb):
    sql(nb, "PRAGMA user_version = -1")
    result = invoke("experiment", "run", "fig7", "--port", SIM, "--notebook", nb, "--json")
    assert result.exit_code == 1 and json.loads(result.stdout) == {
        "error": f"the notebook {nb} is damaged: its schema version (PRAGMA user_version) is -1, which no snailctl "
                 f"writes (this one knows 0 to 6){HINT}", "exit_code": 1}


def test_notebook_check_says_ok(nb):
    result = invoke("notebook", "check", "--notebook", nb)
    assert result.exit_code == 0 and result.stdout == (f"{nb}: ok (PRAGMA integrity_check: ok; schema version 6; "
                                                       "1 experiment, 2 trials, 1 trajectory)\n")
    out = json.loads(invoke("notebook", "check", "--notebook", nb, "--json").stdout)
    jsonschema.validate(out, SCHEMAS["check"])
    assert out == {"notebook": str(nb), "ok": True, "integrity_check": ["ok"], "schema_version": 6, "experiments": 1,
                   "trials": 2, "trajectories": 1, "problems": [], "kept": []}


@pytest.mark.parametrize("name, damage, what", [(d[0], d[1], d[3]) for d in DAMAGE], ids=[d[0] for d in DAMAGE])
def test_notebook_check_lists_what_is_wrong(nb, name, damage, what):
    damage(nb)
    result = invoke("notebook", "check", "--notebook", nb)
    assert result.exit_code == 1 and "Traceback" not in result.output
    head, *problems = result.stdout.splitlines()
    assert head.startswith(f"{nb}: damaged, {len(problems)} problem") and problems
    found = [p.strip() for p in problems]
    if name == "page":
        assert found[0].startswith("PRAGMA integrity_check: ") or "malformed" in found[0]
    else:
        assert any(re.fullmatch(what, p) for p in found), found
    out = json.loads(invoke("notebook", "check", "--notebook", nb, "--json").stdout)
    jsonschema.validate(out, SCHEMAS["check"])
    assert out["ok"] is False and out["problems"] == found


def test_notebook_check_names_the_writes_kept_beside_the_notebook(nb):
    kept = nb.with_name("nb.sqlite.pending.jsonl")
    kept.write_text('{"op": "state", "experiment_id": 1, "state": "interrupted", "finished_at": null}\n')
    result = invoke("notebook", "check", "--notebook", nb)
    assert result.exit_code == 0 and result.stdout.splitlines()[1] == (
        f"an experiment's end kept in {kept}, which the next snailctl command to open the notebook adds to it")
    assert kept.exists()     # check changes nothing


def test_notebook_check_of_a_file_that_is_no_notebook_is_refused(tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("not a notebook\n" * 100)
    result = invoke("notebook", "check", "--notebook", text)
    assert result.exit_code == 2
    assert result.stderr == f"Error: {text} is not a snailctl notebook (file is not a database).\n"
    missing = invoke("notebook", "check", "--notebook", tmp_path / "none.sqlite")
    assert missing.exit_code == 2 and not (tmp_path / "none.sqlite").exists()
