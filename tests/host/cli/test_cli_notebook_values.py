"""What the notebook stores is finite and what a command prints as JSON is strict: positions checked after their
unit is applied, a replaced measurement said, no NaN or Infinity printed; and every id bounded."""
import ast
import json
import sqlite3
from pathlib import Path

import jsonschema
import pytest
from click.testing import CliRunner

from snailctl.cli import cli, json_out
from snailctl.errors import SnailError
from snailctl.experiment import notebook
from tests.host.cli.test_json import SCHEMAS
from tests.support.paths import ROOT

SIM = "snailsim://"
EXAMPLE_CSV = ROOT / "docs/examples/tracker-fig8-half-period.csv"
ID_MAX = 2 ** 63 - 1


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture
def nb(tmp_path):
    path = tmp_path / "nb.sqlite"
    assert invoke("experiment", "run", "fig8", "--port", SIM, "--notebook", path).exit_code == 0
    return path


def tracker_csv(tmp_path, rows):
    path = tmp_path / "track.csv"
    path.write_text("t,x1,x2,x3\n" + "".join(",".join(str(v) for v in r) + "\n" for r in rows))
    return path


@pytest.mark.parametrize("rows, unit, sentence", [
    ([(0, 1e306, 2e306, 3e306), (1, 1.1e306, 2.1e306, 3.1e306)], "m",
     "{csv}, line 2: foot 1's position 1e+306 m is more mm than a number holds."),
    ([(0, -1.7e308, 1, 2), (1, 1.7e308, 1, 2)], "mm",
     "foot 1 of {csv} moves from -1.7e+308 mm to 1.7e+308 mm, more mm than a number holds."),
])
def test_positions_that_overflow_once_in_mm_are_refused_and_nothing_is_stored(nb, tmp_path, rows, unit, sentence):
    assert invoke("experiment", "measure", "1", "--mm", "55", "--notebook", nb).exit_code == 0
    csv = tracker_csv(tmp_path, rows)
    result = invoke("experiment", "track", "1", csv, "--foot1", "x1", "--foot2", "x2", "--foot3", "x3", "--unit", unit,
                    "--notebook", nb)
    assert result.exit_code == 2 and result.stderr == f"Error: {sentence.format(csv=csv)}\n"
    with notebook.Notebook(nb) as book:
        assert book.trial(1).measured_mm == 55.0 and book.trajectory_points(1) == []
    exported = invoke("notebook", "export", "--format", "json", "--notebook", nb)
    assert exported.exit_code == 0 and "Infinity" not in exported.stdout and "NaN" not in exported.stdout


def test_replacing_a_measurement_says_what_it_replaced(nb):
    first = invoke("experiment", "measure", "2", "--mm", "57.2", "--notebook", nb)
    assert first.exit_code == 0 and first.stdout == "trial 2: measured +57.20 mm\n"
    again = invoke("experiment", "measure", "2", "--mm", "-0.4", "--notebook", nb)
    assert again.stdout == "trial 2: measured -0.40 mm, replacing +57.20 mm (entered by hand)\n"
    kept = invoke("experiment", "track", "2", EXAMPLE_CSV, "--foot1", "x1", "--unit", "cm", "--notebook", nb)
    assert kept.exit_code == 2 and kept.stdout == ""   # a hand-entered value is never replaced silently (issue 19)
    assert kept.stderr.startswith("Error: trial 2 has a displacement entered by hand, -0.40 mm: the tracked +")
    tracked = invoke("experiment", "track", "2", EXAMPLE_CSV, "--foot1", "x1", "--unit", "cm", "--notebook", nb,
                     "--replace")
    assert tracked.stdout.startswith("trial 2: 151 frames of feet 1 imported, measured +")
    assert tracked.stdout.endswith(" mm, replacing -0.40 mm (entered by hand)\n")
    as_json = invoke("experiment", "measure", "2", "--mm", "3", "--notebook", nb, "--json")
    out = json.loads(as_json.stdout)
    jsonschema.validate(out, SCHEMAS["measured"])
    assert out["replaced"]["measured_source"] == f"tracking:{EXAMPLE_CSV}"
    assert (out["trial_id"], out["measured_mm"], out["measured_source"]) == (2, 3.0, "manual")
    fresh = json.loads(invoke("experiment", "track", "3", EXAMPLE_CSV, "--foot1", "x1", "--unit", "cm",
                              "--notebook", nb, "--json").stdout)
    jsonschema.validate(fresh, SCHEMAS["measured"])
    assert fresh["replaced"] is None and (fresh["frames"], fresh["feet"]) == (151, [1])


def test_a_measurement_stored_infinite_by_an_older_snailctl_is_refused_then_replaced(nb):
    db = sqlite3.connect(nb)
    db.execute("UPDATE trials SET measured_mm = 1e999, measured_source = 'tracking:old.csv' WHERE id = 1")
    db.commit()
    db.close()
    exported = invoke("notebook", "export", "--format", "json", "--notebook", nb)
    assert exported.exit_code == 1 and exported.stdout == "" and "Infinity" not in exported.output
    assert exported.stderr.startswith(f"Error: the notebook {nb} is damaged: trial 1's measured_mm is inf, not a "
                                      "finite number")
    replaced = invoke("experiment", "measure", "1", "--mm", "4", "--notebook", nb, "--json")
    assert json.loads(replaced.stdout)["replaced"] == {"measured_mm": None, "measured_source": "tracking:old.csv"}
    assert invoke("notebook", "export", "--format", "json", "--notebook", nb).exit_code == 0


@pytest.mark.parametrize("typed", ["nan", "inf", "-1e999"])
def test_the_prompt_takes_no_measurement_that_is_not_finite(nb, typed):
    result = CliRunner().invoke(cli, ["experiment", "run", "fig7", "--port", SIM, "--notebook", str(nb), "--measure",
                                      "always", "--json"], input=f"{typed}\n1.5\n\n")
    assert result.exit_code == 0, result.output
    assert f"'{typed}' is not a finite number of mm" in result.stderr
    assert [t["measured_mm"] for t in json.loads(result.stdout)["trials"]] == [1.5, None]


def test_the_json_writer_refuses_what_json_cannot_hold():
    assert json_out.dumps({"a": [1, 2.5, None]}) == '{"a": [1, 2.5, null]}'
    for doc, where in (({"trials": [{"measured_mm": float("inf")}]}, "trials[0].measured_mm is inf"),
                       ([1.0, float("nan")], "[1] is nan"), (float("-inf"), "value is -inf")):
        with pytest.raises(SnailError) as e:
            json_out.dumps(doc)
        assert str(e.value) == (f"the JSON output's {where}, not a finite number, which JSON cannot hold: nothing is "
                                "printed.")
        assert e.value.exit_code == 1


def test_every_command_prints_its_json_through_the_one_writer():
    for path in sorted(Path(json_out.__file__).parent.glob("*.py")):
        if path.name in ("json_out.py", "app.py"):   # the writer itself; the error handler's {"error": sentence}
            continue
        calls = [n for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, ast.Attribute)
                 and n.attr == "dumps" and isinstance(n.value, ast.Name) and n.value.id == "json"]
        assert not calls, f"{path.name} prints JSON with json.dumps, not json_out.dumps"


@pytest.mark.parametrize("args, what", [
    (["notebook", "show", "{id}"], "an experiment"), (["notebook", "export", "{id}"], "an experiment"),
    (["experiment", "measure", "{id}", "--mm", "1"], "a trial"),
    (["experiment", "track", "{id}", str(EXAMPLE_CSV), "--foot1", "x1", "--unit", "cm"], "a trial"),
    (["experiment", "run", "--resume", "{id}", "--port", SIM], "an experiment (--resume)"),
    (["plot", "trajectory", "{id}", "-o", "t.png"], "a trial"),
    (["plot", "sweep", "{id}", "-o", "s.png"], "an experiment"),
    (["fit", "{id}"], "an experiment"),
])
@pytest.mark.parametrize("number", [2 ** 63, 2 ** 64 + 5, 0, "1e3"])
def test_every_id_is_from_1_to_2_63_minus_1(nb, tmp_path, monkeypatch, args, what, number):
    monkeypatch.chdir(tmp_path)
    result = invoke(*[a.format(id=number) for a in args], "--notebook", nb)
    assert result.exit_code == 2, result.output
    what, _, option = what.partition(" (")        # an id from an option is named with it
    assert result.stderr == (f"Error: {what} id is a whole number from 1 to {ID_MAX}, not '{number}'"
                             f"{f' ({option}' if option else ''}.\n")


def test_the_largest_id_is_looked_up_and_a_huge_one_is_shown_short(nb):
    result = invoke("notebook", "show", str(ID_MAX), "--notebook", nb)
    assert result.exit_code == 2 and result.stderr == f"Error: the notebook {nb} has no experiment {ID_MAX}.\n"
    huge = invoke("notebook", "show", "9" * 5000, "--notebook", nb)
    assert huge.exit_code == 2 and huge.stderr == (f"Error: an experiment id is a whole number from 1 to {ID_MAX}, "
                                                   f"not '{'9' * 29}...' (5000 characters).\n")
