"""The notebook loses no trial: a lock held by another connection (waited for, then refused), a full disk, a
read-only file or folder. A trial that played and could not be written is kept beside the notebook (or in
the temporary folder), the run stops before the next trial, the one sentence says where, and the next
command that opens the notebook takes it in.

The full disk is SQLite's own: PRAGMA max_page_count pinned on the run's connection at the pages the file
has, so the next page it needs fails with SQLITE_FULL exactly as a full disk does (a tiny filesystem needs
a mount, which a test cannot do unprivileged). The read-only cases are real chmods, root's override of
them switched off for the test's thread (tests/support/readonly.py)."""
import json
import sqlite3
import tempfile
import threading
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from snailctl.board import session
from snailctl.cli import cli
from snailctl.experiment import notebook
from tests.support.paths import ROOT
from tests.support.readonly import read_only, unprivileged

SIM = "snailsim://"
EXAMPLE_CSV = ROOT / "docs/examples/tracker-fig8-half-period.csv"
def goes_on(nb):
    """The end of the sentence: the command that goes on, with the port and the notebook the run had (issue 19)."""
    return ("which the next snailctl command to open the notebook adds to it, and `snailctl experiment run --resume 2 "
            f"--port snailsim:// --notebook {nb}` goes on.")


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture
def nb(tmp_path):
    """A notebook in its own folder, holding experiment 1 (fig7, two trials)."""
    path = tmp_path / "lab" / "nb.sqlite"
    assert invoke("experiment", "run", "fig7", "--port", SIM, "--notebook", path).exit_code == 0
    return path


def after_plays(monkeypatch, actions):
    """session.run counted; actions[n]() runs when the n-th trial has played (before it is written). The list
    of trials played, filled as they are."""
    played, real = [], session.run

    def run(*args, **kwargs):
        record = real(*args, **kwargs)
        played.append(len(played) + 1)
        actions.get(len(played), lambda: None)()
        return record
    monkeypatch.setattr(session, "run", run)
    return played


def kept_trials(path):
    return [json.loads(line) for line in Path(path).read_text().splitlines()]


def one_error_line(result):
    """The one `Error:` line on stderr (after the run's progress lines), without its prefix."""
    assert "Traceback" not in result.output and isinstance(result.exception, (SystemExit, type(None)))
    lines = [line for line in result.stderr.splitlines() if not line.startswith("trial ")]
    assert len(lines) == 1 and lines[0].startswith("Error: ") and result.stderr.endswith("\n"), result.output
    return lines[0][len("Error: "):]


def test_a_lock_held_past_the_busy_timeout_keeps_the_trial_and_stops_the_run(nb, monkeypatch):
    monkeypatch.setattr(notebook, "BUSY_TIMEOUT_S", 0.2, raising=False)
    holder = sqlite3.connect(nb, isolation_level=None)
    played = after_plays(monkeypatch, {2: lambda: holder.execute("BEGIN EXCLUSIVE")})
    result = invoke("experiment", "run", "fig8", "--port", SIM, "--notebook", nb, "--json")
    holder.execute("ROLLBACK")
    kept = Path(f"{nb}.pending.jsonl")
    assert result.exit_code == 1 and played == [1, 2]          # trial 3 never started
    assert json.loads(result.stdout) == {"error": f"cannot write trial 2 of experiment 2 to the notebook {nb}: another "
                                                  f"program has held it locked for over 0.2 s; it is kept in {kept}, "
                                                  + goes_on(nb), "exit_code": 1}
    assert [op["op"] for op in kept_trials(kept)] == ["trial", "state"]
    shown = invoke("notebook", "show", "2", "--notebook", nb)
    assert shown.exit_code == 0 and shown.stderr == f"note: the notebook {nb} took in 1 trial kept in {kept}.\n"
    assert shown.stdout.startswith("experiment 2: Fig. 8: cosine-line foot trajectories (interrupted, 2 of 3 trials)")
    assert not kept.exists()
    resumed = invoke("experiment", "run", "--resume", "2", "--port", SIM, "--notebook", nb, "--json")
    assert resumed.exit_code == 0 and [t["phase_s"] for t in json.loads(resumed.stdout)["trials"]] == [5.0, 7.5, 10.0]


def test_a_lock_released_within_the_busy_timeout_is_waited_for(nb, monkeypatch):
    with notebook.Notebook(nb) as book:        # the timeout the README states, SQLite's own busy timeout
        assert notebook.BUSY_TIMEOUT_S == 10 and book.db.execute("PRAGMA busy_timeout").fetchone()[0] == 10_000
    holder = sqlite3.connect(nb, isolation_level=None, check_same_thread=False)
    release = threading.Timer(0.5, lambda: holder.execute("ROLLBACK"))

    def lock():
        holder.execute("BEGIN EXCLUSIVE")
        release.start()
    after_plays(monkeypatch, {1: lock})
    started = time.monotonic()
    result = invoke("experiment", "run", "fig8", "--port", SIM, "--notebook", nb, "--json")
    release.join()
    assert result.exit_code == 0, result.output
    assert len(json.loads(result.stdout)["trials"]) == 3 and time.monotonic() - started >= 0.5
    assert not Path(f"{nb}.pending.jsonl").exists()


@pytest.mark.parametrize("lock, doing", [("EXCLUSIVE", "read"), ("IMMEDIATE", "write to")])
def test_a_notebook_locked_before_the_run_is_refused_before_the_port_opens(nb, monkeypatch, sims, lock, doing):
    monkeypatch.setattr(notebook, "BUSY_TIMEOUT_S", 0.2, raising=False)
    holder = sqlite3.connect(nb, isolation_level=None)
    holder.execute(f"BEGIN {lock}")
    try:
        for args in (["experiment", "run", "fig8", "--port", SIM], ["experiment", "measure", "1", "--mm", "2"]):
            result = invoke(*args, "--notebook", nb)
            assert result.exit_code == 1
            assert one_error_line(result) == (f"cannot {doing} the notebook {nb}: another program has held it locked "
                                              "for over 0.2 s.")
    finally:
        holder.execute("ROLLBACK")
    assert sims() == []
    with notebook.Notebook(nb) as book:
        assert len(book.experiments()) == 1 and book.trial(1).measured_mm is None


def test_a_full_disk_keeps_the_trial_and_stops_the_run(nb, monkeypatch):
    add_experiment = notebook.Notebook.add_experiment

    def then_full(self, *args):   # the file may grow no more: the next page it needs is refused as a full disk's
        experiment_id = add_experiment(self, *args)
        self.db.execute(f"PRAGMA max_page_count = {self.db.execute('PRAGMA page_count').fetchone()[0]}")
        return experiment_id
    monkeypatch.setattr(notebook.Notebook, "add_experiment", then_full)
    played = after_plays(monkeypatch, {})
    result = invoke("experiment", "run", "fig9-cosine-line", "--port", SIM, "--notebook", nb)
    kept = Path(f"{nb}.pending.jsonl")
    (trial, state) = kept_trials(kept)
    number = trial["row"]["idx"] + 1
    assert result.exit_code == 1 and played == list(range(1, number + 1))   # no trial after the refused one
    assert one_error_line(result) == (f"cannot write trial {number} of experiment 2 to the notebook {nb}: the disk is "
                                      f"full (database or disk is full); it is kept in {kept}, " + goes_on(nb))
    assert state == {"op": "state", "experiment_id": 2, "state": "interrupted", "finished_at": None}
    monkeypatch.undo()
    listed = invoke("notebook", "list", "--json", "--notebook", nb)
    assert listed.exit_code == 0
    assert json.loads(listed.stdout)[1]["trials_done"] == number and not kept.exists()
    with notebook.Notebook(nb) as book:
        assert book.experiment(2)["state"] == "interrupted"
        assert book.db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


@pytest.mark.parametrize("what", ["file", "folder"])
def test_a_read_only_notebook_is_refused_in_one_sentence_and_still_read(nb, sims, what):
    reason = "the file is read-only" if what == "file" else (f"its folder {nb.parent} is read-only (SQLite writes a "
                                                             "journal file beside the notebook)")
    sentence = f"cannot write to the notebook {nb}: {reason}."
    opened = len(sims())
    with read_only(nb if what == "file" else nb.parent):
        for args in (["experiment", "run", "fig8", "--port", SIM], ["experiment", "measure", "1", "--mm", "2"],
                     ["experiment", "track", "1", EXAMPLE_CSV, "--foot1", "x1", "--unit", "cm"]):
            result = invoke(*args, "--notebook", nb)
            assert result.exit_code == 1 and one_error_line(result) == sentence, args
        as_json = invoke("experiment", "run", "fig8", "--port", SIM, "--notebook", nb, "--json")
        assert as_json.exit_code == 1 and json.loads(as_json.stdout) == {"error": sentence, "exit_code": 1}
        shown = invoke("notebook", "show", "1", "--notebook", nb)
        assert shown.exit_code == 0 and shown.stdout.startswith("experiment 1: Fig. 7")
    assert len(sims()) == opened          # no board opened: refused before the port
    assert not Path(f"{nb}.pending.jsonl").exists()


def test_a_folder_turned_read_only_mid_run_keeps_the_trial_in_the_temporary_folder(nb, monkeypatch, tmp_path):
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    played = after_plays(monkeypatch, {1: lambda: nb.parent.chmod(0o555)})
    try:
        with unprivileged():
            result = invoke("experiment", "run", "fig8", "--port", SIM, "--notebook", nb)
    finally:
        nb.parent.chmod(0o755)
    (kept,) = (tmp_path / "tmp").iterdir()
    assert result.exit_code == 1 and played == [1]
    assert one_error_line(result) == (f"cannot write trial 1 of experiment 2 to the notebook {nb}: its folder "
                                      f"{nb.parent} is read-only (SQLite writes a journal file beside the notebook); "
                                      f"it is kept in {kept}, " + goes_on(nb))
    assert not Path(f"{nb}.pending.jsonl").exists()
    listed = invoke("notebook", "list", "--notebook", nb)
    assert listed.exit_code == 0 and listed.stderr == f"note: the notebook {nb} took in 1 trial kept in {kept}.\n"
    assert " interrupted      1/3 " in listed.stdout and not kept.exists()


def test_a_notebook_that_still_cannot_take_what_was_kept_says_so(nb, monkeypatch):
    monkeypatch.setattr(notebook, "BUSY_TIMEOUT_S", 0.2, raising=False)
    holder = sqlite3.connect(nb, isolation_level=None)
    after_plays(monkeypatch, {1: lambda: holder.execute("BEGIN IMMEDIATE")})
    assert invoke("experiment", "run", "fig8", "--port", SIM, "--notebook", nb).exit_code == 1
    kept = Path(f"{nb}.pending.jsonl")
    result = invoke("notebook", "show", "2", "--notebook", nb)
    holder.execute("ROLLBACK")
    assert result.exit_code == 1 and one_error_line(result) == (
        f"cannot add 1 trial kept in {kept} to the notebook {nb}: another program has held it locked for over 0.2 s.")
    assert kept.exists()
    assert invoke("notebook", "show", "2", "--notebook", nb).exit_code == 0 and not kept.exists()


def locked_after_writes(monkeypatch, nb, count):
    """A second connection takes the write lock once the run has written `count` trials; it, to release."""
    monkeypatch.setattr(notebook, "BUSY_TIMEOUT_S", 0.2, raising=False)
    holder, add_trial, written = sqlite3.connect(nb, isolation_level=None), notebook.Notebook.add_trial, []

    def then_locked(self, *args):
        trial_id = add_trial(self, *args)
        written.append(trial_id)
        if len(written) == count:
            holder.execute("BEGIN IMMEDIATE")
        return trial_id
    monkeypatch.setattr(notebook.Notebook, "add_trial", then_locked)
    return holder


def test_an_end_the_notebook_refuses_is_kept_and_said(nb, monkeypatch):
    holder = locked_after_writes(monkeypatch, nb, 3)
    result = invoke("experiment", "run", "fig8", "--port", SIM, "--notebook", nb)
    holder.execute("ROLLBACK")
    kept = Path(f"{nb}.pending.jsonl")
    assert result.exit_code == 1 and one_error_line(result) == (
        f"cannot mark experiment 2 done in the notebook {nb}: another program has held it locked for over 0.2 s; every "
        f"trial played is recorded, and its end is kept in {kept}, which the next snailctl command to open the "
        "notebook adds to it.")
    listed = invoke("notebook", "list", "--json", "--notebook", nb)
    assert listed.stderr == f"note: the notebook {nb} took in an experiment's end kept in {kept}.\n"
    assert [(e["state"], e["trials_done"]) for e in json.loads(listed.stdout)] == [("done", 2), ("done", 3)]


def test_a_measurement_typed_at_the_prompt_that_the_notebook_refuses_is_kept(nb, monkeypatch):
    holder = locked_after_writes(monkeypatch, nb, 1)
    result = CliRunner().invoke(cli, ["experiment", "run", "fig8", "--port", SIM, "--notebook", str(nb), "--measure",
                                      "always"], input="57.2\n")
    holder.execute("ROLLBACK")
    kept = Path(f"{nb}.pending.jsonl")
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert result.stderr.splitlines()[-1] == "Error: " + (
        f"cannot write the measured displacement of trial 3 to the notebook {nb}: another program has held it locked "
        f"for over 0.2 s; it is kept in {kept}, " + goes_on(nb))
    shown = invoke("notebook", "show", "2", "--notebook", nb)
    assert shown.stderr == f"note: the notebook {nb} took in 1 measurement kept in {kept}.\n"
    assert "+57.20" in shown.stdout.splitlines()[3] and "(interrupted, 1 of 3 trials)" in shown.stdout
