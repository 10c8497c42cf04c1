"""The lab notebook: experiments, trials and tracked trajectories in one SQLite file (standard library only).

Default file: $XDG_DATA_HOME/snailctl/notebook.sqlite (~/.local/share when unset); --notebook FILE or
$SNAILCTL_NOTEBOOK for another. The file is marked as a notebook (PRAGMA application_id) and its
schema is versioned (PRAGMA user_version): opening an older notebook runs the migrations after its
version, each in the same transaction as its version bump; a newer or a foreign file is refused with
one sentence. Every write is one transaction: a trial is recorded whole or not at all, so a crash or a
power cut mid-experiment loses at most the trial in progress.
"""
import json
import math
import os
import pathlib
import sqlite3
import time
from dataclasses import dataclass

from snailctl.errors import UsageError
from snailctl.textfile import check_path

ENV_VAR = "SNAILCTL_NOTEBOOK"
APPLICATION_ID = 0x534E4C42   # "SNLB"
TRIAL_KEYS = ("trial_id", "waveform", "period_s", "phase_s", "cycles", "predicted_mm", "device_mm", "measured_mm")

# MIGRATIONS[k] takes a notebook from user_version k to k + 1.
MIGRATIONS = (
    """
    CREATE TABLE experiments (
        id INTEGER PRIMARY KEY, name TEXT NOT NULL, protocol_json TEXT NOT NULL,
        calibration_json TEXT NOT NULL, trials_planned INTEGER NOT NULL, port TEXT NOT NULL,
        firmware_build TEXT, protocol_version INTEGER, host_version TEXT NOT NULL,
        state TEXT NOT NULL CHECK (state IN ('running', 'interrupted', 'done')),
        started_at TEXT NOT NULL, finished_at TEXT);
    CREATE TABLE trials (
        id INTEGER PRIMARY KEY, experiment_id INTEGER NOT NULL REFERENCES experiments(id),
        idx INTEGER NOT NULL, waveform TEXT NOT NULL, period_s REAL NOT NULL, phase_s REAL NOT NULL,
        phase_label TEXT NOT NULL, cycles INTEGER NOT NULL, gait_json TEXT NOT NULL,
        predicted_mm REAL NOT NULL, predicted_va_mm_s REAL NOT NULL, predicted_pa_mw REAL NOT NULL,
        predicted_feet_json TEXT NOT NULL, device_mm REAL, device_kind TEXT, device_feet_json TEXT,
        measured_mm REAL, run_json TEXT NOT NULL, calibration_json TEXT NOT NULL, port TEXT NOT NULL,
        firmware_build TEXT, protocol_version INTEGER, host_version TEXT NOT NULL,
        started_at TEXT NOT NULL, finished_at TEXT NOT NULL, UNIQUE (experiment_id, idx));
    """,
    """
    ALTER TABLE trials ADD COLUMN measured_source TEXT;
    UPDATE trials SET measured_source = 'manual' WHERE measured_mm IS NOT NULL;
    CREATE TABLE trajectories (
        id INTEGER PRIMARY KEY, trial_id INTEGER NOT NULL REFERENCES trials(id), source_name TEXT NOT NULL,
        source_text TEXT NOT NULL, columns_json TEXT NOT NULL, imported_at TEXT NOT NULL);
    CREATE TABLE trajectory_points (
        trajectory_id INTEGER NOT NULL REFERENCES trajectories(id), t_s REAL NOT NULL,
        x1_mm REAL, x2_mm REAL, x3_mm REAL);
    CREATE INDEX trajectory_points_by_trajectory ON trajectory_points (trajectory_id, t_s);
    """,
)
VERSION = len(MIGRATIONS)


def default_path(environ=None):
    """$SNAILCTL_NOTEBOOK, else $XDG_DATA_HOME/snailctl/notebook.sqlite (XDG's default: ~/.local/share)."""
    environ = os.environ if environ is None else environ
    if environ.get(ENV_VAR):
        return pathlib.Path(environ[ENV_VAR])
    base = environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return pathlib.Path(base) / "snailctl" / "notebook.sqlite"


def now():
    """The time as the notebook writes it: UTC, ISO 8601, to the millisecond."""
    t = time.time()
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(t)) + f".{int(t % 1 * 1000):03d}Z"


def _json_number(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


@dataclass
class Trial:
    """A recorded trial, as the notebook holds it."""

    row: dict

    def __getattr__(self, name):
        try:
            return self.row[name]
        except KeyError:
            raise AttributeError(name) from None

    @property
    def gait(self):
        return json.loads(self.row["gait_json"])

    def as_dict(self):
        """The trial in the --json schema (TRIAL_KEYS)."""
        out = {"trial_id": self.row["id"]}
        out.update({k: self.row[k] for k in TRIAL_KEYS[1:]})
        return out


class Notebook:
    """An open notebook (a context manager); every method that writes is one transaction."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        if self.path.is_dir():
            raise UsageError(f"the notebook {self.path} is a folder, not a file.")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.db = sqlite3.connect(self.path, isolation_level=None)
        except (OSError, sqlite3.Error) as e:
            raise UsageError(f"cannot open the notebook {self.path}: {e}.") from None
        self.db.row_factory = sqlite3.Row
        try:
            self._check_and_migrate()
        except sqlite3.OperationalError as e:      # locked, read-only, out of space: a notebook, but not usable
            self.db.close()
            raise UsageError(f"cannot use the notebook {self.path}: {e}.") from None
        except sqlite3.DatabaseError as e:
            self.db.close()
            raise UsageError(f"{self.path} is not a snailctl notebook ({e}).") from None
        except UsageError:
            self.db.close()
            raise
        self.db.execute("PRAGMA foreign_keys = ON")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        self.db.close()

    def _check_and_migrate(self):
        app_id = self.db.execute("PRAGMA application_id").fetchone()[0]
        version = self.db.execute("PRAGMA user_version").fetchone()[0]
        tables = self.db.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
        if app_id != APPLICATION_ID and (app_id or version or tables):
            raise UsageError(f"{self.path} is not a snailctl notebook (an SQLite file of something else).")
        if version > VERSION:
            raise UsageError(f"the notebook {self.path} has schema version {version}, newer than this snailctl's "
                             f"{VERSION}: upgrade snailctl.")
        for k in range(version, VERSION):
            self.db.execute("BEGIN IMMEDIATE")
            try:
                for statement in MIGRATIONS[k].split(";"):
                    if statement.strip():
                        self.db.execute(statement)
                self.db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                self.db.execute(f"PRAGMA user_version = {k + 1}")
                self.db.execute("COMMIT")
            except BaseException:
                self.db.execute("ROLLBACK")
                raise

    def _write(self, sql_and_args):
        """Run [(sql, args), ...] in one transaction; the last statement's lastrowid."""
        self.db.execute("BEGIN IMMEDIATE")
        try:
            last = None
            for sql, args in sql_and_args:
                last = self.db.execute(sql, args).lastrowid
            self.db.execute("COMMIT")
            return last
        except BaseException:
            self.db.execute("ROLLBACK")
            raise

    # experiments

    def add_experiment(self, protocol, calibration, trials_planned, port, board, host_version):
        """A new experiment in state 'running'; its id."""
        return self._write([(
            "INSERT INTO experiments (name, protocol_json, calibration_json, trials_planned, port, firmware_build,"
            " protocol_version, host_version, state, started_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, 'running', ?)",
            (protocol.name, json.dumps(protocol.as_dict()), json.dumps(calibration.as_dict()), trials_planned,
             port, board.get("firmware_build"), board.get("protocol_version"), host_version, now()))])

    def set_state(self, experiment_id, state):
        finished = now() if state == "done" else None
        self._write([("UPDATE experiments SET state = ?, finished_at = ? WHERE id = ?",
                      (state, finished, experiment_id))])

    def experiment(self, experiment_id):
        """The experiment's row as a dict; UsageError if there is none."""
        row = self.db.execute("SELECT * FROM experiments WHERE id = ?", (_id(experiment_id),)).fetchone()
        if row is None:
            raise UsageError(f"the notebook {self.path} has no experiment {experiment_id}.")
        return dict(row)

    def experiments(self):
        """Every experiment, with its count of recorded trials, oldest first."""
        rows = self.db.execute(
            "SELECT e.*, (SELECT count(*) FROM trials t WHERE t.experiment_id = e.id) AS trials_done "
            "FROM experiments e ORDER BY e.id").fetchall()
        return [dict(r) for r in rows]

    # trials

    def add_trial(self, experiment_id, record):
        """Record one finished trial (a dict of the trials table's columns) in one transaction; its id."""
        record = dict(record, experiment_id=experiment_id)
        columns = ", ".join(record)
        marks = ", ".join("?" for _ in record)
        try:
            return self._write([(f"INSERT INTO trials ({columns}) VALUES ({marks})",
                                 tuple(_json_number(v) for v in record.values()))])
        except sqlite3.IntegrityError as e:
            if "UNIQUE" not in str(e):
                raise
            raise UsageError(f"trial {record['idx'] + 1} of experiment {experiment_id} is already in the notebook "
                             "(is another snailctl running it?).") from None

    def trials(self, experiment_id=None):
        """The trials of one experiment (or all), in order."""
        if experiment_id is None:
            rows = self.db.execute("SELECT * FROM trials ORDER BY experiment_id, idx").fetchall()
        else:
            self.experiment(experiment_id)
            rows = self.db.execute("SELECT * FROM trials WHERE experiment_id = ? ORDER BY idx",
                                   (_id(experiment_id),)).fetchall()
        return [Trial(dict(r)) for r in rows]

    def trial(self, trial_id):
        row = self.db.execute("SELECT * FROM trials WHERE id = ?", (_id(trial_id, "trial"),)).fetchone()
        if row is None:
            raise UsageError(f"the notebook {self.path} has no trial {trial_id}.")
        return Trial(dict(row))

    def set_measured(self, trial_id, measured_mm, source):
        """The displacement a user measured for a trial (mm), and where it came from."""
        self.trial(trial_id)
        self._write([("UPDATE trials SET measured_mm = ?, measured_source = ? WHERE id = ?",
                      (measured_mm, source, _id(trial_id, "trial")))])

    # trajectories

    def add_trajectory(self, trial_id, trajectory, measured_mm):
        """Store a tracked trajectory whole (its source text and every point) and the trial's measured mm."""
        trial_id = _id(trial_id, "trial")
        self.trial(trial_id)
        self.db.execute("BEGIN IMMEDIATE")
        try:
            tid = self.db.execute(
                "INSERT INTO trajectories (trial_id, source_name, source_text, columns_json, imported_at)"
                " VALUES (?, ?, ?, ?, ?)",
                (trial_id, trajectory.source_name, trajectory.source_text, json.dumps(trajectory.columns),
                 now())).lastrowid
            self.db.executemany(
                "INSERT INTO trajectory_points (trajectory_id, t_s, x1_mm, x2_mm, x3_mm) VALUES (?, ?, ?, ?, ?)",
                [(tid, t, *(_json_number(x) for x in xs)) for t, xs in trajectory.rows()])
            self.db.execute("UPDATE trials SET measured_mm = ?, measured_source = ? WHERE id = ?",
                            (measured_mm, f"tracking:{trajectory.source_name}", trial_id))
            self.db.execute("COMMIT")
        except BaseException:
            self.db.execute("ROLLBACK")
            raise
        return tid

    def trajectory_points(self, trial_id):
        """The last imported trajectory of a trial: (t_s, x1_mm, x2_mm, x3_mm) rows (None: untracked), or []."""
        row = self.db.execute("SELECT id FROM trajectories WHERE trial_id = ? ORDER BY id DESC LIMIT 1",
                              (_id(trial_id, "trial"),)).fetchone()
        if row is None:
            return []
        return [tuple(r) for r in self.db.execute(
            "SELECT t_s, x1_mm, x2_mm, x3_mm FROM trajectory_points WHERE trajectory_id = ? ORDER BY rowid",
            (row[0],))]


def _id(value, what="experiment"):
    article = "an" if what[0] in "aeiou" else "a"
    try:
        number = None if isinstance(value, bool) else int(str(value))
    except ValueError:
        number = None
    if number is None or number < 1:
        raise UsageError(f"{article} {what} id is a whole number from 1 up, not {value!r}.", f"{what}_id")
    return number


def open_notebook(path=None, create=True):
    """The Notebook at `path`, else at default_path(); without `create`, UsageError if there is none yet."""
    path = default_path() if path is None else pathlib.Path(path)
    check_path(path, "notebook", "notebook_path")   # the bound on every path (snailctl.textfile)
    if not create and not path.exists():
        raise UsageError(f"there is no notebook {path} yet: `snailctl experiment run` starts one.")
    return Notebook(path)
