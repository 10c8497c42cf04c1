"""The lab notebook: where it lives, its versioned schema and migrations, refusing other files, and writes
that are whole transactions."""
import json
import sqlite3

import pytest

from snailctl.errors import NotebookError, UsageError
from snailctl.experiment import notebook, protocols
from snailctl.table import calibration

PROTOCOL = protocols.BUILT_IN["fig8"]
BOARD = {"firmware_build": "deadbeef", "protocol_version": 1}


def trial_record(idx, **changes):
    record = {"idx": idx, "waveform": "cosine-line", "period_s": 10.0, "phase_s": 5.0, "phase_label": "T/2",
              "cycles": 2, "gait_json": "{}", "predicted_mm": 116.0, "predicted_va_mm_s": 3.8,
              "predicted_pa_mw": 11.6, "predicted_feet_json": "[116, 116, 116]", "device_mm": 115.8,
              "device_kind": "simulated", "device_feet_json": "[115.8, 115.8, 115.8]", "run_json": "{}",
              "calibration_json": "{}", "port": "snailsim://", "firmware_build": "deadbeef",
              "protocol_version": 1, "host_version": "0.1.0", "started_at": "t0", "finished_at": "t1"}
    record.update(changes)
    return record


def new_experiment(book):
    return book.add_experiment(PROTOCOL, calibration.DEFAULT, 3, "snailsim://", BOARD, "0.1.0")


def test_the_default_path_follows_xdg_and_the_environment_variable(tmp_path):
    assert notebook.default_path({"XDG_DATA_HOME": "/data"}) == notebook.pathlib.Path("/data/snailctl/notebook.sqlite")
    home = notebook.default_path({"HOME": str(tmp_path)})
    assert home.parts[-4:] == (".local", "share", "snailctl", "notebook.sqlite")
    chosen = notebook.default_path({"XDG_DATA_HOME": "/data", "SNAILCTL_NOTEBOOK": "/x.db"})
    assert chosen == notebook.pathlib.Path("/x.db")


def test_a_new_notebook_is_marked_and_at_the_current_version(tmp_path):
    path = tmp_path / "sub" / "nb.sqlite"
    notebook.Notebook(path).close()
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == notebook.VERSION == 6
    assert db.execute("PRAGMA application_id").fetchone()[0] == notebook.APPLICATION_ID
    tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    assert tables == {"experiments", "trials", "trajectories", "trajectory_points", "trial_videos", "live_sessions",
                      "live_frames", "live_events", "notes", "tags", "feedback_runs", "feedback_cycles"}


def at_version(path, version):
    """A notebook file as a snailctl of schema `version` left it (the migrations up to it, nothing after)."""
    db = sqlite3.connect(path)
    for k in range(version):
        db.executescript(notebook.MIGRATIONS[k])
    db.execute(f"PRAGMA application_id = {notebook.APPLICATION_ID}")
    db.execute(f"PRAGMA user_version = {version}")
    db.commit()
    return db


@pytest.mark.parametrize("version", range(notebook.VERSION))
def test_every_earlier_version_migrates_and_keeps_its_data(tmp_path, version):
    path = tmp_path / "old.sqlite"
    db = at_version(path, version)
    if version >= 1:
        db.execute("INSERT INTO experiments (name, protocol_json, calibration_json, trials_planned, port,"
                   " host_version, state, started_at) VALUES ('old', ?, '{}', 3, 'snailsim://', '0.0.9', 'done', 't')",
                   (json.dumps(PROTOCOL.as_dict()),))
        record = trial_record(0, measured_mm=57.2)
        marks = ", ".join("?" * len(record))
        db.execute(f"INSERT INTO trials (experiment_id, {', '.join(record)}) VALUES (1, {marks})",
                   tuple(record.values()))
        db.commit()
    db.close()
    with notebook.Notebook(path) as book:
        assert book.db.execute("PRAGMA user_version").fetchone()[0] == notebook.VERSION
        if version >= 1:
            (trial,) = book.trials(1)
            # version 1's measurements were all by hand; from version 2 on a trial says where its came from
            assert trial.measured_mm == 57.2 and trial.device_mm == 115.8
            assert trial.measured_source == ("manual" if version < 2 else None)
            assert book.videos(trial.id) == []
            assert book.trajectory_points(trial.id) == []
            # migration 3 (issue 19): an older trial is its condition's one repeat, with no notes or tags
            assert trial.repeat == 1 and trial.as_dict()["order"] == 1
            assert book.notes(1) == {} and book.tags(1) == {}
        assert new_experiment(book) == (2 if version >= 1 else 1)


def test_a_failed_migration_leaves_the_file_at_its_version(tmp_path, monkeypatch):
    path = tmp_path / "old.sqlite"
    at_version(path, 1).close()
    monkeypatch.setattr(notebook, "MIGRATIONS", (notebook.MIGRATIONS[0], notebook.MIGRATIONS[1] + "; BROKEN SQL",
                                                 *notebook.MIGRATIONS[2:]))
    with pytest.raises(NotebookError):
        notebook.Notebook(path)
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == 1
    assert "trajectories" not in {r[0] for r in db.execute("SELECT name FROM sqlite_master")}


def test_a_text_file_is_refused_in_one_sentence(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("shopping list: gears, rack, two servos\n" * 20)
    with pytest.raises(UsageError) as e:
        notebook.Notebook(path)
    assert str(e.value) == f"{path} is not a snailctl notebook (file is not a database)."
    assert path.read_text().startswith("shopping list")


def test_another_programs_sqlite_file_is_refused(tmp_path):
    path = tmp_path / "other.sqlite"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE birds (name TEXT)")
    db.commit()
    db.close()
    with pytest.raises(UsageError, match=r"is not a snailctl notebook \(an SQLite file of something else\)\.$"):
        notebook.Notebook(path)


def test_a_newer_notebook_is_refused(tmp_path):
    path = tmp_path / "new.sqlite"
    at_version(path, notebook.VERSION).execute(f"PRAGMA user_version = {notebook.VERSION + 1}")
    with pytest.raises(UsageError, match=f"has schema version {notebook.VERSION + 1}, newer than this snailctl's"):
        notebook.Notebook(path)


def test_a_folder_is_refused(tmp_path):
    with pytest.raises(UsageError, match="is a folder, not a file"):
        notebook.Notebook(tmp_path)


def test_a_trial_is_written_whole_or_not_at_all(tmp_path):
    with notebook.Notebook(tmp_path / "nb.sqlite") as book:
        eid = new_experiment(book)
        book.add_trial(eid, trial_record(0))
        with pytest.raises(UsageError, match=r"^trial 1 of experiment 1 is already in the notebook \(is another"):
            book.add_trial(eid, trial_record(0, device_mm=1.0))  # the same trial twice: refused, nothing half-written
        with pytest.raises(sqlite3.IntegrityError):            # a NOT NULL column missing
            book.add_trial(eid, trial_record(1, predicted_mm=None))
        assert [(t.idx, t.device_mm) for t in book.trials(eid)] == [(0, 115.8)]
        assert not book.db.in_transaction


def test_ids_and_missing_records_are_one_sentence(tmp_path):
    with notebook.Notebook(tmp_path / "nb.sqlite") as book:
        with pytest.raises(UsageError, match=r"^the notebook .* has no experiment 7\.$"):
            book.experiment(7)
        with pytest.raises(UsageError, match=r"^a trial id is a whole number from 1 to 9223372036854775807, "
                                             r"not 'x'\.$"):
            book.trial("x")
        with pytest.raises(UsageError, match=r"^an experiment id is a whole number from 1 to 9223372036854775807, "
                                             r"not '0'\.$"):
            book.experiment("0")

