"""snailctl experiment, notebook and plot on the command line: the --json schema, exit codes and sentences,
nothing sent for bad input, the prompt, the notebook's default place, the exports."""
import csv
import io
import json
import sqlite3

import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from snailctl.experiment import notebook
from tests.support.cli import subcommands
from tests.support.paths import ROOT

SIM = "snailsim://"
JSON_KEYS = ["trial_id", "repeat", "order", "waveform", "period_s", "phase_s", "cycles", "predicted_mm", "device_mm",
             "measured_mm", "phase_T"]
EXAMPLE_CSV = ROOT / "docs/examples/tracker-fig8-half-period.csv"


def invoke(*args, env=None, input=None):
    return CliRunner().invoke(cli, [str(a) for a in args], env=env, input=input)


@pytest.fixture
def nb(tmp_path):
    return tmp_path / "nb.sqlite"


def run_json(nb, *args):
    result = invoke("experiment", "run", *args, "--port", SIM, "--notebook", nb, "--json")
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_fig9_cosine_line_fills_the_notebook_in_the_json_schema(nb):
    out = run_json(nb, "fig9-cosine-line")
    assert list(out) == ["experiment_id", "trials"] and out["experiment_id"] == 1 and len(out["trials"]) == 26
    for k, t in enumerate(out["trials"]):
        assert list(t) == JSON_KEYS and t["trial_id"] == k + 1 and t["measured_mm"] is None
        assert (t["waveform"], t["period_s"], t["cycles"]) == ("cosine-line", 10.0 if k < 13 else 5.0, 2)
        assert t["phase_s"] == (k % 13) * t["period_s"] / 8 and t["phase_T"] == (k % 13) / 8
        assert (t["order"], t["repeat"]) == (k + 1, 1)
        assert abs(t["device_mm"] - t["predicted_mm"]) < 1.0
    with notebook.Notebook(nb) as book:
        assert [t.as_dict() for t in book.trials(1)] == out["trials"]


def test_the_text_summary_and_the_progress_line(nb):
    result = invoke("experiment", "run", "fig7", "--port", SIM, "--notebook", nb)
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[0] == "experiment 1: Fig. 7: pure cosine foot trajectories (done, 2 of 2 trials)"
    assert lines[3].split()[:5] == ["1", "cosine", "10", "T/4", "2"] and lines[-1] == f"notebook: {nb}"
    assert "trial 1/2: cosine, T = 10 s, phi = T/4, 2 cycles:   0%, 42 s left (board time)" in result.stderr
    assert "trial 2/2: cosine, T = 10 s, phi = 3T/4, 2 cycles" in result.stderr


def write(tmp_path, text, name="p.toml"):
    (tmp_path / name).write_text(text)
    return tmp_path / name


@pytest.mark.parametrize("args, sentence", [
    (["fig10"], "unknown protocol 'fig10': use one of fig7, fig8, fig9-cosine, fig9-cosine-line or a .toml file."),
    ([], "give a PROTOCOL (fig7, fig8, fig9-cosine, fig9-cosine-line or a .toml file), or --resume ID, not both."),
    (["fig7", "--resume", "1"], "give a PROTOCOL (fig7, fig8, fig9-cosine, fig9-cosine-line or a .toml file), "
                                "or --resume ID, not both."),
    (["TOML:waveform = 'cosine'\nperiods_s = [10]\nphases = 3\ncycles = 2.5"],
     "{toml}: cycles must be a whole number from 1 to 1000, not 2.5."),
    (["TOML:waveform = 'cosine-line'\nperiods_s = [10, 5]\nphases = ['T/2', 'x']"],
     "{toml}: cannot read the phase 'x': write it like T/2, 3T/4, 0.5T, 1.25*T, T, or a time like 2.5s, 2.5 or 500ms."),
    (["TOML:waveform = 'cosine-line'\nperiods_s = [10, 5]\nphases = 13\noffset_mm = 150"],
     "trial 1 (cosine-line, T = 10 s, phi = 0): the tail servo would need 2820 us at L1 = 179 mm (t = 0.00 s), "
     "620 us above its 2200 us limit."),
    (["fig8", "--calibration", "/nonexistent.toml"], "cannot read the calibration file /nonexistent.toml"),
    (["fig8", "--measure", "maybe"], "Invalid value for '--measure': 'maybe' is not "
                                     "one of 'auto', 'always', 'never'."),
])
def test_bad_input_is_one_sentence_exit_2_and_nothing_sent(tmp_path, nb, sims, args, sentence):
    toml = tmp_path / "p.toml"
    args = [str(write(tmp_path, a[5:])) if a.startswith("TOML:") else a for a in args]
    result = invoke("experiment", "run", *args, "--port", SIM, "--notebook", nb)
    assert result.exit_code == 2
    assert result.stderr.startswith("Error: " + sentence.format(toml=toml).split("{")[0]), result.stderr
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.output
    assert sims() == [] and not nb.exists()


def test_a_file_that_is_not_a_notebook_is_refused_before_any_board_is_opened(tmp_path, sims):
    text = write(tmp_path, "not a notebook\n" * 100, "notes.txt")
    for args in (["experiment", "run", "fig7", "--port", SIM], ["notebook", "list"], ["plot", "sweep", "1", "-o",
                                                                                      tmp_path / "f.png"]):
        result = invoke(*args, "--notebook", text)
        assert result.exit_code == 2
        assert result.stderr == f"Error: {text} is not a snailctl notebook (file is not a database).\n"
    assert sims() == [] and text.read_text().startswith("not a notebook")


def test_a_bad_port_url_records_no_experiment(nb, sims):
    result = invoke("experiment", "run", "fig7", "--port", "snailsim://?speed=fast", "--notebook", nb)
    assert result.exit_code == 2 and result.stderr.startswith("Error: ")
    with notebook.Notebook(nb) as book:
        assert book.experiments() == []


def test_the_notebook_defaults_to_xdg_data_home_and_follows_snailctl_notebook(tmp_path):
    env = {"XDG_DATA_HOME": str(tmp_path / "data"), "SNAILCTL_NOTEBOOK": None}
    assert invoke("experiment", "run", "fig7", "--port", SIM, env=env).exit_code == 0
    assert (tmp_path / "data/snailctl/notebook.sqlite").exists()
    env = {"SNAILCTL_NOTEBOOK": str(tmp_path / "other.sqlite")}
    assert invoke("experiment", "run", "fig7", "--port", SIM, env=env).exit_code == 0
    listed = invoke("notebook", "list", "--json", env=env)
    assert [e["name"] for e in json.loads(listed.stdout)] == ["Fig. 7: pure cosine foot trajectories"]


def test_the_prompt_after_each_trial_records_or_skips(nb):
    result = invoke("experiment", "run", "fig7", "--port", SIM, "--notebook", nb, "--measure", "always", "--json",
                    input="abc\n57.2\n\n")
    assert result.exit_code == 0, result.output
    assert "'abc' is not a finite number of mm" in result.stderr
    assert [t["measured_mm"] for t in json.loads(result.stdout)["trials"]] == [57.2, None]


def test_measure_and_track_record_the_displacement_and_the_whole_trajectory(nb):
    run_json(nb, "fig8")
    result = invoke("experiment", "measure", "2", "--mm", "-0.4", "--notebook", nb)
    assert result.exit_code == 0 and result.stdout == "trial 2: measured -0.40 mm\n"
    result = invoke("experiment", "track", "1", EXAMPLE_CSV, "--foot1", "x1", "--foot2", "x2", "--foot3", "x3",
                    "--unit", "cm", "--notebook", nb)
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("trial 1: 151 frames of feet 1, 2, 3 imported, measured +")
    with notebook.Notebook(nb) as book:
        t1, t2, _ = book.trials(1)
        assert (t2.measured_mm, t2.measured_source) == (-0.4, "manual")
        assert t1.measured_source == f"tracking:{EXAMPLE_CSV}"
        stored = book.db.execute("SELECT source_text FROM trajectories WHERE trial_id = 1").fetchone()[0]
        assert stored == EXAMPLE_CSV.read_text()
        points = book.trajectory_points(1)
        rows = list(csv.reader(io.StringIO(EXAMPLE_CSV.read_text())))[2:]
        assert points == [(float(r[0]), *(10 * float(x) for x in r[1:])) for r in rows]
        moved = [10 * (float(rows[-1][f]) - float(rows[0][f])) for f in (1, 2, 3)]
        assert t1.measured_mm == pytest.approx(sum(moved) / 3)


@pytest.mark.parametrize("args, sentence", [
    (["measure", "9", "--mm", "1"], "the notebook {nb} has no trial 9."),
    (["measure", "1", "--mm", "nan"], "the measured displacement must be a finite number of mm, not nan."),
    (["measure", "x", "--mm", "1"], "a trial id is a whole number from 1 to 9223372036854775807, not 'x'."),
    (["track", "1", "/nonexistent.csv", "--foot1", "x1"], "cannot read the tracking file /nonexistent.csv: "
                                                          "No such file or directory."),
    (["track", "1", str(EXAMPLE_CSV)], "name at least one tracked foot's column (--foot1, --foot2, --foot3)."),
    (["run", "--resume", "1", "--port", SIM], "experiment 1 is complete: there is nothing to resume."),
    (["run", "--resume", "5", "--port", SIM], "the notebook {nb} has no experiment 5."),
    (["run", "--resume", "1", "--calibration", "c.toml"], "--resume goes on with the experiment's own calibration: "
                                                          "leave --calibration out."),
])
def test_measure_track_and_resume_bad_input(nb, args, sentence):
    run_json(nb, "fig7")
    result = invoke("experiment", *args, "--notebook", nb)
    assert result.exit_code == 2 and result.stderr == f"Error: {sentence.format(nb=nb)}\n"


def test_notebook_list_show_and_export(nb):
    first, second = run_json(nb, "fig7"), run_json(nb, "fig8")
    invoke("experiment", "measure", "3", "--mm", "55", "--notebook", nb)
    second["trials"][0]["measured_mm"] = 55.0
    listed = invoke("notebook", "list", "--notebook", nb)
    assert listed.exit_code == 0 and len(listed.stdout.splitlines()) == 3 and "2/2" in listed.stdout
    shown = invoke("notebook", "show", "2", "--notebook", nb)
    assert shown.stdout.startswith("experiment 2: Fig. 8: cosine-line foot trajectories (done, 3 of 3 trials)")
    # the tidy export: a row a trial, the run's own numbers under the export's names
    renamed = {"trial_id": "trial"}
    one = json.loads(invoke("notebook", "export", "2", "--format", "json", "--notebook", nb).stdout)
    assert [{renamed.get(k, k): r[renamed.get(k, k)] for k in JSON_KEYS} for r in one] == \
        [{renamed.get(k, k): v for k, v in t.items()} for t in second["trials"]]
    assert [r["measured_source"] for r in one] == ["hand", "none", "none"]
    every = json.loads(invoke("notebook", "export", "--format", "json", "--notebook", nb).stdout)
    assert [r["experiment"] for r in every] == [1, 1, 2, 2, 2]
    table = invoke("notebook", "export", "--format", "csv", "--notebook", nb).stdout
    rows = list(csv.DictReader(io.StringIO(table)))
    assert len(rows) == 5 and table.splitlines()[0].startswith("experiment,experiment_name,trial,repeat,order,")
    flat = [dict(t, experiment=e["experiment_id"]) for e in (first, second) for t in e["trials"]]
    for row, want in zip(rows, flat):
        for key, value in want.items():
            key = renamed.get(key, key)
            assert (row[key] == "" if value is None else type(value)(row[key]) == value), key
    notebook.Notebook(nb.with_name("empty.sqlite")).close()
    empty = invoke("notebook", "list", "--notebook", nb.with_name("empty.sqlite"))
    assert empty.stdout == "the notebook holds no experiments yet\n"


@pytest.mark.parametrize("args", [["notebook", "list"], ["notebook", "show", "1"], ["notebook", "export"],
                                  ["experiment", "measure", "1", "--mm", "2"], ["experiment", "run", "--resume", "1"],
                                  ["plot", "sweep", "1", "-o", "f.png"], ["plot", "trajectory", "1", "-o", "f.png"],
                                  ["experiment", "track", "1", str(EXAMPLE_CSV), "--foot1", "x1"]])
def test_reading_a_notebook_that_does_not_exist_creates_none(tmp_path, args):
    missing = tmp_path / "typo.sqlite"
    result = invoke(*args, "--notebook", missing)
    assert result.exit_code == 2
    assert result.stderr == f"Error: there is no notebook {missing} yet: `snailctl experiment run` starts one.\n"
    assert not missing.exists()


def test_every_new_subcommand_has_help_with_an_example():
    for group in ("experiment", "notebook", "plot"):
        names = sorted(subcommands(cli)[group].commands)
        for name in [None] + names:
            result = invoke(group, *([name] if name else []), "--help")
            assert result.exit_code == 0 and "Example:" in result.stdout, (group, name)
            assert f"snailctl {group} {name or ''}".strip() in result.stdout.split("Example:")[1], (group, name)


def test_a_killed_notebook_file_still_opens_with_sqlite_itself(nb):
    run_json(nb, "fig7")
    db = sqlite3.connect(nb)
    assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    assert db.execute("SELECT count(*) FROM trials").fetchone()[0] == 2
