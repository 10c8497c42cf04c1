"""Issue 19's lab day: a repeated, randomised protocol, notes, tags, deleting, and the tidy export that pandas reads
in one call (CSV, JSON, Parquet; trajectories in long format)."""
import collections
import json

import pandas
import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from snailctl.experiment import protocols
from snailctl.table import calibration
from tests.support.paths import ROOT

SIM = "snailsim://"
EXAMPLE_CSV = ROOT / "docs/examples/tracker-fig8-half-period.csv"
REPEATED = ('name = "repeated"\nwaveform = "cosine-line"\nperiods_s = [1, 2]\nphases = ["T/2", "T"]\ncycles = 1\n'
            'repeats = 3\norder = "random"\nseed = 7\nblocks = "period"\n')


def invoke(*args, input=None):
    return CliRunner().invoke(cli, [str(a) for a in args], env={"SNAILCTL_PORT": None}, input=input)


def design(**keys):
    data = {"waveform": "cosine-line", "periods_s": [1, 2], "phases": ["T/2", "T", "3T/4"], "cycles": 1, **keys}
    return protocols.from_dict(data)


def conditions_of(trials):
    return [(t.gait.period_s, t.phase_label) for t in trials]


def test_repeats_play_every_condition_that_many_times():
    trials = protocols.plan(design(repeats=3), calibration.DEFAULT)
    assert len(trials) == 18 and [t.index for t in trials] == list(range(18))
    assert set(collections.Counter(conditions_of(trials)).values()) == {3}
    # listed: the whole design once, then again (repeat outer)
    assert conditions_of(trials[:6]) == conditions_of(trials[6:12]) == conditions_of(trials[12:])
    assert [t.repeat for t in trials] == [1] * 6 + [2] * 6 + [3] * 6


def test_a_random_order_is_a_permutation_fixed_by_its_seed():
    listed = conditions_of(protocols.plan(design(repeats=3), calibration.DEFAULT))
    one = protocols.plan(design(repeats=3, order="random", seed=7), calibration.DEFAULT)
    assert sorted(conditions_of(one)) == sorted(listed) and conditions_of(one) != listed
    assert conditions_of(protocols.plan(design(repeats=3, order="random", seed=7), calibration.DEFAULT)) == \
        conditions_of(one)
    assert conditions_of(protocols.plan(design(repeats=3, order="random", seed=8), calibration.DEFAULT)) != \
        conditions_of(one)
    for condition in set(listed):   # each condition's repeats numbered 1, 2, 3 in the order they play
        assert [t.repeat for t in one if (t.gait.period_s, t.phase_label) == condition] == [1, 2, 3]


def test_blocks_by_period_keep_each_periods_trials_together_shuffled_within():
    trials = protocols.plan(design(repeats=2, order="random", seed=3, blocks="period"), calibration.DEFAULT)
    periods = [t.gait.period_s for t in trials]
    assert periods == [1.0] * 6 + [2.0] * 6
    assert conditions_of(trials[:6]) != conditions_of(protocols.plan(design(repeats=2, blocks="period"),
                                                                      calibration.DEFAULT)[:6])


def test_a_random_order_without_a_seed_draws_one_and_keeps_it():
    drawn = design(order="random")
    assert isinstance(drawn.seed, int) and 0 <= drawn.seed <= protocols.SEED_MAX
    again = protocols.from_dict(drawn.as_dict())   # the notebook's copy: --resume plays the same order
    assert again.seed == drawn.seed
    assert conditions_of(protocols.plan(again, calibration.DEFAULT)) == \
        conditions_of(protocols.plan(drawn, calibration.DEFAULT))


@pytest.mark.parametrize("keys, sentence", [
    ({"repeats": 0}, "repeats must be a whole number from 1 to 100, not 0"),
    ({"repeats": 2.5}, "repeats must be a whole number from 1 to 100, not 2.5"),
    ({"order": "shuffled"}, "order must be one of listed, random, not 'shuffled'"),
    ({"order": "random", "seed": -1}, "seed must be a whole number from 0 to 4294967295, not -1"),
    ({"seed": 3}, 'seed shuffles the trials of order = "random": leave it out, or give the order'),
    ({"blocks": "phase"}, "blocks must be one of none, period, not 'phase'"),
    ({"repeats": 100, "phases": 13}, "2 periods times 13 phases times 100 repeats is 2600 trials: a protocol has at "
                                     "most 1000"),
])
def test_a_bad_design_is_one_sentence(keys, sentence):
    with pytest.raises(Exception) as e:
        design(**keys)
    assert str(e.value) == f"protocol: {sentence}."


def test_the_notebook_records_the_order_played_and_the_repeat(tmp_path):
    (tmp_path / "p.toml").write_text(REPEATED)
    out = json.loads(invoke("experiment", "run", tmp_path / "p.toml", "--port", SIM, "--notebook", tmp_path / "nb",
                            "--json").stdout)
    planned = protocols.plan(protocols.load(str(tmp_path / "p.toml")), calibration.DEFAULT)
    assert [(t["order"], t["repeat"], t["period_s"], t["phase_s"]) for t in out["trials"]] == \
        [(p.index + 1, p.repeat, p.gait.period_s, p.phase_s) for p in planned]
    shown = invoke("experiment", "show", tmp_path / "p.toml")
    assert shown.stdout.splitlines()[1] == ("cosine-line, T = 1, 2 s, 2 phases, 1 cycles a trial, 3 repeats, random "
                                            "order (seed 7), blocks by period: 12 trials")


def test_experiment_list_and_show_the_built_in_protocols():
    listed = json.loads(invoke("experiment", "list", "--json").stdout)
    assert [(p["name"], p["trials_planned"]) for p in listed] == [("fig7", 2), ("fig8", 3), ("fig9-cosine", 18),
                                                                  ("fig9-cosine-line", 26)]
    shown = json.loads(invoke("experiment", "show", "fig8", "--json").stdout)
    assert [(t["phase"], t["phase_T"], t["predicted_mm"]) for t in shown["trials"]] == \
        [("T/2", 0.5, pytest.approx(116.0)), ("3T/4", 0.75, pytest.approx(0.0, abs=1e-9)), ("T", 1.0, pytest.approx(-116.0))]
    assert invoke("experiment", "show", "fig10").exit_code == 2


@pytest.fixture
def lab(tmp_path):
    """Experiment 1 (the repeated protocol) and 2 (fig8, trial 13 measured by hand, 14 tracked), notes and tags."""
    nb = tmp_path / "nb.sqlite"
    (tmp_path / "p.toml").write_text(REPEATED)
    for args in (["experiment", "run", tmp_path / "p.toml", "--port", SIM], ["experiment", "run", "fig8", "--port", SIM],
                 ["experiment", "measure", "13", "--mm", "57.2"],
                 ["experiment", "track", "14", EXAMPLE_CSV, "--foot1", "x1", "--foot3", "x3", "--unit", "cm"],
                 ["notebook", "note", "1", "new rubber feet"], ["notebook", "note", "3", "--trial", "tail stalled"],
                 ["notebook", "tag", "1", "pilot"], ["notebook", "tag", "3", "--trial", "outlier"]):
        result = invoke(*args, "--notebook", nb)
        assert result.exit_code == 0, result.output
    return nb


def test_notes_and_tags_are_shown(lab):
    shown = json.loads(invoke("notebook", "show", "1", "--notebook", lab, "--json").stdout)
    assert (shown["notes"], shown["tags"]) == (["new rubber feet"], ["pilot"])
    assert (shown["trials"][2]["notes"], shown["trials"][2]["tags"]) == (["tail stalled"], ["outlier"])
    text = invoke("notebook", "show", "1", "--notebook", lab).stdout.splitlines()
    assert text[2:4] == ["tags: pilot", "note: new rubber feet"]
    assert "        note: tail stalled" in text and "        tags: outlier" in text
    again = invoke("notebook", "tag", "1", "pilot", "--notebook", lab)
    assert again.stdout == "experiment 1: tags pilot (unchanged)\n"
    removed = invoke("notebook", "tag", "1", "pilot", "--remove", "--notebook", lab)
    assert removed.stdout == "experiment 1: tags none\n"


@pytest.mark.parametrize("args, sentence", [
    (["notebook", "note", "1", "  "], "a note needs some text."),
    (["notebook", "note", "9", "x"], "the notebook {nb} has no experiment 9."),
    (["notebook", "note", "99", "--trial", "x"], "the notebook {nb} has no trial 99."),
    (["notebook", "tag", "1", "two words"], "a tag is 1 to 64 letters, digits or -_.:/ (no space), not 'two words'."),
    (["notebook", "export", "--format", "parquet"], "Parquet is binary: give the file to write with -o FILE."),
])
def test_bad_notes_tags_and_exports_are_one_sentence(lab, args, sentence):
    result = invoke(*args, "--notebook", lab)
    assert result.exit_code == 2 and result.stderr == f"Error: {sentence.format(nb=lab)}\n"


def test_delete_asks_and_deletes_the_experiment_whole(lab):
    kept = invoke("notebook", "delete", "2", "--notebook", lab, input="n\n")
    assert kept.exit_code == 0 and "nothing deleted" in kept.stderr
    unanswered = invoke("notebook", "delete", "2", "--notebook", lab, input="")
    assert unanswered.exit_code == 2 and unanswered.stderr.endswith(
        "Error: no answer to the question: nothing deleted (--yes deletes without asking).\n")
    assert len(json.loads(invoke("notebook", "list", "--notebook", lab, "--json").stdout)) == 2
    deleted = invoke("notebook", "delete", "2", "--notebook", lab, input="y\n")
    assert deleted.exit_code == 0 and deleted.stdout == ("deleted experiment 2 (3 trials, 1 trajectories, 0 notes, "
                                                         "0 tags)\n")
    out = json.loads(invoke("notebook", "delete", "1", "--yes", "--json", "--notebook", lab).stdout)
    assert out["deleted"] == {"trajectory_points": 0, "trajectories": 0, "notes": 2, "tags": 2, "trials": 12,
                              "experiments": 1}
    assert invoke("notebook", "check", "--notebook", lab).exit_code == 0   # nothing left dangling
    assert invoke("notebook", "list", "--notebook", lab).stdout == "the notebook holds no experiments yet\n"


COLUMNS = ["experiment", "experiment_name", "trial", "repeat", "order", "waveform", "period_s", "phase_s", "phase_T",
           "cycle_s", "cycles", "predicted_mm", "predicted_va_mm_s", "device_mm", "measured_mm", "measured_source",
           "port", "firmware_build", "started_at", "notes", "tags"]


def check_frame(frame):
    """The export of the `lab` notebook as pandas reads it: a row a trial, the values the runs recorded."""
    assert list(frame.columns) == COLUMNS and len(frame) == 15
    assert list(frame["experiment"]) == [1] * 12 + [2] * 3 and list(frame["trial"]) == list(range(1, 16))
    assert list(frame["order"]) == list(range(1, 13)) + [1, 2, 3]
    assert sorted(frame["repeat"][:12]) == [1] * 4 + [2] * 4 + [3] * 4
    fig8 = frame[frame["experiment"] == 2]
    assert list(fig8["phase_T"]) == [0.5, 0.75, 1.0] and list(fig8["cycle_s"]) == [15.0] * 3
    assert list(fig8["predicted_mm"]) == pytest.approx([116.0, 0.0, -116.0], abs=1e-9)
    assert list(fig8["measured_source"]) == ["hand", "tracked", "none"]
    assert fig8["measured_mm"].iloc[0] == 57.2 and pandas.isna(fig8["measured_mm"].iloc[2])
    assert frame["notes"].iloc[2] == "new rubber feet | tail stalled" and frame["tags"].iloc[2] == "outlier,pilot"
    assert pandas.isna(fig8["notes"].iloc[0]) and set(frame["port"]) == {SIM}
    assert (frame["predicted_va_mm_s"] * frame["cycle_s"] * frame["cycles"]).round(9).tolist() == \
        frame["predicted_mm"].round(9).tolist()   # Va is the displacement over the time played


@pytest.mark.parametrize("fmt, read", [("csv", pandas.read_csv), ("json", pandas.read_json),
                                       ("parquet", pandas.read_parquet)])
def test_the_export_is_read_by_pandas_in_one_call(lab, tmp_path, fmt, read):
    path = tmp_path / f"trials.{fmt}"
    result = invoke("notebook", "export", "--format", fmt, "-o", path, "--notebook", lab)
    assert result.exit_code == 0 and result.stderr == f"wrote 15 trials to {path}\n"
    check_frame(read(path))


def test_the_export_to_stdout_is_the_file_and_one_experiment_is_its_rows(lab, tmp_path):
    import io
    printed = invoke("notebook", "export", "--notebook", lab).stdout
    check_frame(pandas.read_csv(io.StringIO(printed)))
    one = pandas.read_csv(io.StringIO(invoke("notebook", "export", "2", "--notebook", lab).stdout))
    assert list(one["trial"]) == [13, 14, 15]


def test_trajectories_export_in_long_format(lab, tmp_path):
    path = tmp_path / "feet.parquet"
    assert invoke("notebook", "export", "2", "--trajectories", "--format", "parquet", "-o", path,
                  "--notebook", lab).exit_code == 0
    feet = pandas.read_parquet(path)
    assert list(feet.columns) == ["experiment", "trial", "t_s", "foot", "x_mm"]
    assert len(feet) == 2 * 151 and set(feet["foot"]) == {1, 3} and set(feet["trial"]) == {14}
    import csv
    with open(EXAMPLE_CSV) as f:   # the example's own first row, in cm (after its line of description)
        next(f)
        first = next(r for r in csv.DictReader(f))
    start = feet[feet["t_s"] == feet["t_s"].min()].set_index("foot")["x_mm"]
    assert start[1] == pytest.approx(float(first["x1"]) * 10) and start[3] == pytest.approx(float(first["x3"]) * 10)


@pytest.mark.parametrize("source, kind", [(None, "none"), ("manual", "hand"), ("prompt", "hand"),
                                          ("tracking:feet.csv", "tracked"), ("tracked-video", "tracked-video")])
def test_the_exports_measured_source_says_how_it_was_measured(source, kind):
    from snailctl.experiment.notebook import measured_kind
    assert measured_kind(source) == kind


def test_a_resumed_random_experiment_plays_the_rest_in_the_same_order(tmp_path):
    from snailctl.experiment import notebook
    protocol, nb = tmp_path / "p.toml", tmp_path / "nb"
    protocol.write_text(REPEATED.replace("seed = 7\n", ""))   # the seed drawn, and kept with the experiment
    first = json.loads(invoke("experiment", "run", protocol, "--port", SIM, "--notebook", nb, "--json").stdout)
    played = [(t["order"], t["repeat"], t["period_s"], t["phase_s"]) for t in first["trials"]]
    with notebook.Notebook(nb) as book:   # as Ctrl-C after trial 5 leaves it
        book.db.execute("DELETE FROM trials WHERE idx >= 5")
        book.db.execute("UPDATE experiments SET state = 'interrupted'")
    assert invoke("experiment", "run", "--resume", "1", "--notebook", nb).exit_code == 0
    shown = json.loads(invoke("notebook", "show", "1", "--json", "--notebook", nb).stdout)["trials"]
    assert [(t["order"], t["repeat"], t["period_s"], t["phase_s"]) for t in shown] == played
