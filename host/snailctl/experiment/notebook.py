"""The lab notebook: experiments, trials and tracked trajectories in one SQLite file (standard library only).

Default file: $XDG_DATA_HOME/snailctl/notebook.sqlite (~/.local/share when unset); --notebook FILE or
$SNAILCTL_NOTEBOOK for another. The file is marked as a notebook (PRAGMA application_id) and its
schema is versioned (PRAGMA user_version): opening an older notebook runs the migrations after its
version, each in the same transaction as its version bump; a newer or a foreign file is refused with
one sentence. Every write is one transaction: a trial is recorded whole or not at all, so a crash or a
power cut mid-experiment loses at most the trial in progress.

Another connection's lock is waited for up to BUSY_TIMEOUT_S (SQLite's busy timeout), then refused in one
sentence (NotebookUnwritable), as a read-only file or folder and a full disk are; a write the runner could
not make is kept beside the notebook (snailctl.experiment.pending) and taken in when the notebook is next
opened. Every value is checked as it leaves the file (notebook_rows) and the file's tables as it opens
(notebook_sqlite): a damaged notebook is one sentence naming the file and what is wrong (NotebookDamaged).
"""
import functools
import json
import math
import os
import pathlib
import sqlite3
import time
from dataclasses import dataclass, field

from snailctl.errors import UsageError
from snailctl.experiment import notebook_rows, notebook_sqlite, pending
from snailctl.experiment.notebook_sqlite import damaged
from snailctl.textfile import check_path

ENV_VAR = "SNAILCTL_NOTEBOOK"
BUSY_TIMEOUT_S = 10.0         # how long a lock another connection holds is waited for, per statement
ID_MAX = 2 ** 63 - 1          # SQLite's largest INTEGER: every experiment and trial id is from 1 to this
APPLICATION_ID = 0x534E4C42   # "SNLB"
TRIAL_KEYS = ("trial_id", "waveform", "period_s", "phase_s", "cycles", "predicted_mm", "device_mm", "measured_mm")
MEASURED_SOURCES = ("hand", "tracked", "tracked-video", "none")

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
    # The videos a camera filmed of trials (snailctl.video): the file beside the notebook and its SHA-256.
    """
    CREATE TABLE trial_videos (
        id INTEGER PRIMARY KEY, trial_id INTEGER NOT NULL REFERENCES trials(id), path TEXT NOT NULL,
        sha256 TEXT NOT NULL, camera TEXT NOT NULL, frames INTEGER NOT NULL, fps REAL NOT NULL,
        trajectory_id INTEGER REFERENCES trajectories(id), recorded_at TEXT NOT NULL);
    """,
    """
    CREATE TABLE live_sessions (
        id INTEGER PRIMARY KEY, kind TEXT NOT NULL CHECK (kind IN ('serve', 'drive')), port TEXT NOT NULL,
        gait_json TEXT NOT NULL, calibration_json TEXT NOT NULL, firmware_build TEXT, protocol_version INTEGER,
        host_version TEXT NOT NULL, frames INTEGER NOT NULL, frames_dropped INTEGER NOT NULL,
        started_at TEXT NOT NULL, finished_at TEXT);
    CREATE TABLE live_frames (
        session_id INTEGER NOT NULL REFERENCES live_sessions(id), board_time_s REAL NOT NULL, state TEXT NOT NULL,
        tail_us REAL, head_us REAL, x1_mm REAL, x2_mm REAL, x3_mm REAL, phase_s REAL, period_s REAL,
        va_mm_s REAL);
    CREATE INDEX live_frames_by_session ON live_frames (session_id, board_time_s);
    CREATE TABLE live_events (
        session_id INTEGER NOT NULL REFERENCES live_sessions(id), board_time_s REAL NOT NULL, method TEXT NOT NULL,
        params_json TEXT NOT NULL, outcome_json TEXT NOT NULL);
    """,
)
# Issue 19, its own step: a trial's repeat of its condition (idx is its place in the order played, as it always
# was), and the lab's notes and tags on an experiment or one of its trials (trial_id null: the experiment's).
LAB_DAY = """
    ALTER TABLE trials ADD COLUMN repeat INTEGER NOT NULL DEFAULT 1;
    CREATE TABLE notes (
        id INTEGER PRIMARY KEY, experiment_id INTEGER NOT NULL REFERENCES experiments(id),
        trial_id INTEGER REFERENCES trials(id), text TEXT NOT NULL, written_at TEXT NOT NULL);
    CREATE TABLE tags (
        id INTEGER PRIMARY KEY, experiment_id INTEGER NOT NULL REFERENCES experiments(id),
        trial_id INTEGER REFERENCES trials(id), tag TEXT NOT NULL, tagged_at TEXT NOT NULL);
    """
# Issue 22: a run with slip feedback (`snailctl run --feedback`): the request the board was given, its final sums,
# and every cycle its detector evaluated (the period it played and the slip it estimated).
FEEDBACK = """
    CREATE TABLE feedback_runs (
        id INTEGER PRIMARY KEY, port TEXT NOT NULL, gait_json TEXT NOT NULL, calibration_json TEXT NOT NULL,
        request_json TEXT NOT NULL, firmware_build TEXT, host_version TEXT NOT NULL, cycles INTEGER NOT NULL,
        slip_events INTEGER, slip_mm REAL, period_s REAL, started_at TEXT NOT NULL, finished_at TEXT);
    CREATE TABLE feedback_cycles (
        run_id INTEGER NOT NULL REFERENCES feedback_runs(id), cycle INTEGER NOT NULL, board_time_s REAL,
        period_s REAL NOT NULL, slip_mm REAL NOT NULL, event INTEGER NOT NULL);
    CREATE INDEX feedback_cycles_by_run ON feedback_cycles (run_id, cycle);
    """
MIGRATIONS = MIGRATIONS + (LAB_DAY, FEEDBACK)
VERSION = len(MIGRATIONS)
NOTE_CHARS_MAX = 10_000       # a note: a paragraph or a few, not a file
TAG_CHARS_MAX = 64            # a tag: a word or two
TAGS_MAX = 100                # tags on one experiment or trial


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


def check_measured(measured_mm):
    """A measured displacement in mm, as the notebook takes it: a finite number (UsageError otherwise)."""
    if isinstance(measured_mm, bool) or not isinstance(measured_mm, (int, float)) or not math.isfinite(measured_mm):
        raise UsageError(f"the measured displacement must be a finite number of mm, not {measured_mm}.")
    return float(measured_mm)


@dataclass
class Trial:
    """A recorded trial, as the notebook holds it (every value checked as it was read)."""

    row: dict
    notebook_path: str = field(default=None, repr=False)

    def __getattr__(self, name):
        try:
            return self.row[name]
        except KeyError:
            raise AttributeError(name) from None

    def decoded(self, column):
        """A `_json` column decoded (gait_json: the Gait or KnotGait; the feet: a list; ...); NotebookDamaged
        naming the trial and the column if the stored text is not what snailctl wrote."""
        value, problem = notebook_rows.decode(f"trial {self.row['id']}", column, self.row[column])
        if problem:
            raise damaged(self.notebook_path, problem)
        return value

    @property
    def gait(self):
        return json.loads(self.row["gait_json"])

    def as_dict(self):
        """The trial in the --json schema (TRIAL_KEYS): `order` its place in the order played (from 1), `repeat`
        its repeat of its condition, `phase_T` the phase over T (the paper's axes)."""
        out = {"trial_id": self.row["id"], "repeat": self.row.get("repeat", 1), "order": self.row["idx"] + 1}
        out.update({k: self.row[k] for k in TRIAL_KEYS[1:]})
        out["phase_T"] = self.row["phase_s"] / self.row["period_s"]
        return out


class Notebook:
    """An open notebook (a context manager); every method that writes is one transaction.

    Opening checks the file (a notebook, its schema version, the tables and columns that version has),
    migrates an older one, then takes in the writes kept beside it (`taken`: [(file, ops)]); with
    checks=False it only connects (`snailctl notebook check` looks at the rest itself)."""

    def __init__(self, path, checks=True):
        self.path = pathlib.Path(path)
        self.busy_timeout_s = BUSY_TIMEOUT_S
        self.taken = []
        if self.path.is_dir():
            raise UsageError(f"the notebook {self.path} is a folder, not a file.")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.db = sqlite3.connect(self.path, isolation_level=None, timeout=self.busy_timeout_s)
        except (OSError, sqlite3.Error) as e:
            raise UsageError(f"cannot open the notebook {self.path}: {e}.") from None
        self.db.row_factory = sqlite3.Row
        if not checks:
            return
        try:
            self._check_and_migrate()
            problems = notebook_sqlite.schema_problems(self.db, self.columns)
            if problems:
                raise damaged(self.path, problems[0])
            self.db.execute("PRAGMA foreign_keys = ON")
            self.taken = pending.take(self)
        except sqlite3.Error as e:
            error = self._error(e, "read")
            self.db.close()
            raise error from None
        except BaseException:
            self.db.close()
            raise

    @functools.cached_property
    def columns(self):
        """{table: ((column, declared type, not null), ...)} of a notebook at this snailctl's schema version."""
        return notebook_sqlite.expected_columns(MIGRATIONS)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        self.db.close()

    def _error(self, e, doing, what=""):
        return notebook_sqlite.error(self.path, self.db, e, doing, self.busy_timeout_s, what)

    def _check_and_migrate(self):
        app_id = self.db.execute("PRAGMA application_id").fetchone()[0]
        version = self.db.execute("PRAGMA user_version").fetchone()[0]
        tables = {r[0] for r in self.db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if app_id != APPLICATION_ID and (app_id or version or tables):
            raise UsageError(f"{self.path} is not a snailctl notebook (an SQLite file of something else).")
        if version < 0:
            raise damaged(self.path, f"its schema version (PRAGMA user_version) is {version}, which no snailctl "
                                     f"writes (this one knows 0 to {VERSION})")
        if version > VERSION:
            raise UsageError(f"the notebook {self.path} has schema version {version}, newer than this snailctl's "
                             f"{VERSION}: upgrade snailctl.")
        if version < VERSION:
            later = sorted(tables & (set(self.columns) - set(notebook_sqlite.expected_columns(MIGRATIONS[:version]))))
            if later:
                raise damaged(self.path, f"its schema version (PRAGMA user_version) is {version}, but it holds the "
                                         f"table {later[0]} of a later version")
        for k in range(version, VERSION):
            def migrate(db, k=k):
                for statement in MIGRATIONS[k].split(";"):
                    if statement.strip():
                        db.execute(statement)
                db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                db.execute(f"PRAGMA user_version = {k + 1}")
            self._transaction(migrate, "update", f" from schema version {k} to {k + 1}")

    def _transaction(self, work, doing="write to", what=""):
        """work(db) in one transaction (BEGIN IMMEDIATE: the lock is waited for first); its result. An SQLite
        error becomes the notebook's sentence (an IntegrityError stays one), and nothing of it is kept."""
        try:
            self.db.execute("BEGIN IMMEDIATE")
            result = work(self.db)
            self.db.execute("COMMIT")
            return result
        except sqlite3.IntegrityError:
            self._rollback()
            raise
        except sqlite3.Error as e:
            self._rollback()
            raise self._error(e, doing, what) from None
        except BaseException:
            self._rollback()
            raise

    def _rollback(self):
        """Undo the transaction in progress, if SQLite has not already (it has after a full disk)."""
        if self.db.in_transaction:
            try:
                self.db.execute("ROLLBACK")
            except sqlite3.Error:
                pass

    def _write(self, sql_and_args):
        """Run [(sql, args), ...] in one transaction; the last statement's lastrowid."""
        def work(db):
            last = None
            for sql, args in sql_and_args:
                last = db.execute(sql, args).lastrowid
            return last
        return self._transaction(work)

    def _rows(self, sql, args=()):
        """The rows of a query, as dicts; an SQLite error is the notebook's sentence."""
        try:
            return [dict(r) for r in self.db.execute(sql, args).fetchall()]
        except sqlite3.Error as e:
            raise self._error(e, "read") from None

    def _checked(self, table, row, where):
        problem = notebook_rows.row_problem(where, self.columns[table], row)
        if problem:
            raise damaged(self.path, problem)
        return row

    def check_writable(self):
        """Refuse now what would refuse a trial's write later: damage (PRAGMA quick_check), a lock held past the
        busy timeout, a read-only file or folder. Nothing is written."""
        lines = [" ".join(str(r["quick_check"]).split()) for r in self._rows("PRAGMA quick_check(5)")]
        if lines != ["ok"]:
            raise damaged(self.path, notebook_sqlite.summary(lines).replace("integrity_check", "quick_check"))

        def probe(db):   # the header rewritten as it is: the journal is created, then rolled back
            db.execute(f"PRAGMA user_version = {VERSION}")
            raise _ProbeDone
        try:
            self._transaction(probe)
        except _ProbeDone:
            pass

    # writes the notebook refused, kept beside it

    def keep(self, ops):
        """Keep writes the notebook refused (pending.OPS) until it is next opened: (the file, None), or (None,
        why no file took them)."""
        return pending.keep(self.path, ops)

    # experiments

    def add_experiment(self, protocol, calibration, trials_planned, port, board, host_version):
        """A new experiment in state 'running'; its id."""
        return self._write([(
            "INSERT INTO experiments (name, protocol_json, calibration_json, trials_planned, port, firmware_build,"
            " protocol_version, host_version, state, started_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, 'running', ?)",
            (protocol.name, notebook_rows.dumps(protocol.as_dict()), notebook_rows.dumps(calibration.as_dict()),
             trials_planned, port, board.get("firmware_build"), board.get("protocol_version"), host_version, now()))])

    def set_state(self, experiment_id, state):
        finished = now() if state == "done" else None
        self._write([("UPDATE experiments SET state = ?, finished_at = ? WHERE id = ?",
                      (state, finished, experiment_id))])

    def experiment(self, experiment_id):
        """The experiment's row as a dict; UsageError if there is none."""
        eid = _id(experiment_id)
        rows = self._rows("SELECT * FROM experiments WHERE id = ?", (eid,))
        if not rows:
            raise UsageError(f"the notebook {self.path} has no experiment {experiment_id}.")
        return self._checked("experiments", rows[0], f"experiment {eid}")

    def decoded(self, experiment_row, column):
        """An experiment's `_json` column decoded (protocol_json: the Protocol, calibration_json: the
        Calibration); NotebookDamaged naming the experiment and the column if it is not what snailctl wrote."""
        value, problem = notebook_rows.decode(f"experiment {experiment_row['id']}", column, experiment_row[column])
        if problem:
            raise damaged(self.path, problem)
        return value

    def experiments(self):
        """Every experiment, with its count of recorded trials, oldest first."""
        rows = self._rows(
            "SELECT e.*, (SELECT count(*) FROM trials t WHERE t.experiment_id = e.id) AS trials_done "
            "FROM experiments e ORDER BY e.id")
        return [self._checked("experiments", r, f"experiment {r['id']}") for r in rows]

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

    def _trial(self, row):
        return Trial(self._checked("trials", row, f"trial {row['id']}"), str(self.path))

    def trials(self, experiment_id=None):
        """The trials of one experiment (or all), in order."""
        if experiment_id is None:
            rows = self._rows("SELECT * FROM trials ORDER BY experiment_id, idx")
        else:
            self.experiment(experiment_id)
            rows = self._rows("SELECT * FROM trials WHERE experiment_id = ? ORDER BY idx", (_id(experiment_id),))
        return [self._trial(r) for r in rows]

    def trial(self, trial_id):
        rows = self._rows("SELECT * FROM trials WHERE id = ?", (_id(trial_id, "trial"),))
        if not rows:
            raise UsageError(f"the notebook {self.path} has no trial {trial_id}.")
        return self._trial(rows[0])

    def _replacing(self, db, trial_id):
        """The measurement a write is about to replace ({measured_mm, measured_source}, or None); UsageError if
        there is no such trial. Read inside the write's transaction, without the row's other checks."""
        row = db.execute("SELECT measured_mm, measured_source FROM trials WHERE id = ?", (trial_id,)).fetchone()
        if row is None:
            raise UsageError(f"the notebook {self.path} has no trial {trial_id}.")
        if row["measured_mm"] is None:
            return None
        return {"measured_mm": row["measured_mm"], "measured_source": row["measured_source"]}

    def set_measured(self, trial_id, measured_mm, source):
        """The displacement a user measured for a trial (mm), and where it came from: (the trial's id, the
        measurement it replaced ({measured_mm, measured_source}) or None)."""
        tid, measured_mm = _id(trial_id, "trial"), check_measured(measured_mm)

        def work(db):
            replaced = self._replacing(db, tid)
            db.execute("UPDATE trials SET measured_mm = ?, measured_source = ? WHERE id = ?",
                       (measured_mm, source, tid))
            return tid, replaced
        return self._transaction(work)

    # trajectories

    def add_trajectory(self, trial_id, trajectory, measured_mm, replace=False):
        """Store a tracked trajectory whole (its source text and every point) and the trial's measured mm: (the
        trial's id, the trajectory's id, the measurement it replaced or None). A measurement entered by hand is
        replaced only with `replace`: UsageError naming it otherwise, and nothing is written."""
        tid, measured_mm = _id(trial_id, "trial"), check_measured(measured_mm)

        def work(db):
            replaced = self._replacing(db, tid)
            if replaced is not None and not replace and measured_kind(replaced["measured_source"]) == "hand":
                raise UsageError(
                    f"trial {tid} has a displacement entered by hand, {replaced['measured_mm']:+.2f} mm: the tracked "
                    f"{measured_mm:+.2f} mm would replace it; --replace replaces it (nothing was imported).",
                    "replace")
            trajectory_id = db.execute(
                "INSERT INTO trajectories (trial_id, source_name, source_text, columns_json, imported_at)"
                " VALUES (?, ?, ?, ?, ?)",
                (tid, trajectory.source_name, trajectory.source_text, notebook_rows.dumps(trajectory.columns),
                 now())).lastrowid
            db.executemany(
                "INSERT INTO trajectory_points (trajectory_id, t_s, x1_mm, x2_mm, x3_mm) VALUES (?, ?, ?, ?, ?)",
                [(trajectory_id, t, *(_json_number(x) for x in xs)) for t, xs in trajectory.rows()])
            db.execute("UPDATE trials SET measured_mm = ?, measured_source = ? WHERE id = ?",
                       (measured_mm, f"tracking:{trajectory.source_name}", tid))
            return tid, trajectory_id, replaced
        return self._transaction(work)

    # videos (snailctl.video)

    VIDEO_SOURCE = "tracked-video"     # measured_source of a displacement tracked from a video

    def videos_folder(self):
        """Where the videos of this notebook's trials go: NOTEBOOK.videos/ beside it."""
        return self.path.with_name(self.path.stem + ".videos")

    def add_video_trajectory(self, trial_id, trajectory, measured_mm, video=None, replace=False):
        """Store the trajectory tracked from a video, the trial's measured mm (source "tracked-video") and, when
        a camera filmed it (`video`: {path (relative to the notebook's folder), sha256, camera, frames, fps}), the
        video's record, in one transaction: (the trial's id, the trajectory's id, the measurement it replaced)."""
        tid, measured_mm = _id(trial_id, "trial"), check_measured(measured_mm)

        def work(db):
            replaced = self._replacing(db, tid)
            if replaced is not None and not replace and measured_kind(replaced["measured_source"]) == "hand":
                raise UsageError(
                    f"trial {tid} has a displacement entered by hand, {replaced['measured_mm']:+.2f} mm: the tracked "
                    f"{measured_mm:+.2f} mm would replace it; --replace replaces it (nothing was imported).",
                    "replace")
            trajectory_id = self._insert_trajectory(db, tid, trajectory)
            db.execute("UPDATE trials SET measured_mm = ?, measured_source = ? WHERE id = ?",
                       (measured_mm, self.VIDEO_SOURCE, tid))
            if video is not None:
                db.execute("INSERT INTO trial_videos (trial_id, path, sha256, camera, frames, fps, trajectory_id,"
                           " recorded_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                           (tid, str(video["path"]), video["sha256"], video["camera"], int(video["frames"]),
                            float(video["fps"]), trajectory_id, now()))
            return tid, trajectory_id, replaced
        return self._transaction(work)

    def _insert_trajectory(self, db, tid, trajectory):
        trajectory_id = db.execute(
            "INSERT INTO trajectories (trial_id, source_name, source_text, columns_json, imported_at)"
            " VALUES (?, ?, ?, ?, ?)",
            (tid, trajectory.source_name, trajectory.source_text, notebook_rows.dumps(trajectory.columns),
             now())).lastrowid
        db.executemany(
            "INSERT INTO trajectory_points (trajectory_id, t_s, x1_mm, x2_mm, x3_mm) VALUES (?, ?, ?, ?, ?)",
            [(trajectory_id, t, *(_json_number(x) for x in xs)) for t, xs in trajectory.rows()])
        return trajectory_id

    def videos(self, trial_id):
        """The videos filmed of a trial, oldest first: rows {id, trial_id, path, sha256, camera, frames, fps,
        trajectory_id, recorded_at}."""
        tid = _id(trial_id, "trial")
        rows = self._rows("SELECT * FROM trial_videos WHERE trial_id = ? ORDER BY id", (tid,))
        return [self._checked("trial_videos", r, f"trial {tid}'s video {r['id']}") for r in rows]

    def trajectory_points(self, trial_id):
        """The last imported trajectory of a trial: (t_s, x1_mm, x2_mm, x3_mm) rows (None: untracked), or []."""
        tid = _id(trial_id, "trial")
        rows = self._rows("SELECT id FROM trajectories WHERE trial_id = ? ORDER BY id DESC LIMIT 1", (tid,))
        if not rows:
            return []
        columns = [c for c in self.columns["trajectory_points"] if c[0] != "trajectory_id"]
        points = self._rows("SELECT t_s, x1_mm, x2_mm, x3_mm FROM trajectory_points WHERE trajectory_id = ? "
                            "ORDER BY rowid", (rows[0]["id"],))
        for n, point in enumerate(points, start=1):
            problem = notebook_rows.row_problem(f"trial {tid}'s tracked point {n}", columns, point)
            if problem:
                raise damaged(self.path, problem)
        return [(p["t_s"], p["x1_mm"], p["x2_mm"], p["x3_mm"]) for p in points]


    # notes, tags, deleting

    def _target(self, db, experiment_id, trial_id):
        """(experiment id, trial id or None) of a note's or tag's target, read inside the write's transaction."""
        if trial_id is not None:
            row = db.execute("SELECT experiment_id FROM trials WHERE id = ?", (trial_id,)).fetchone()
            if row is None:
                raise UsageError(f"the notebook {self.path} has no trial {trial_id}.")
            return row["experiment_id"], trial_id
        if db.execute("SELECT 1 FROM experiments WHERE id = ?", (experiment_id,)).fetchone() is None:
            raise UsageError(f"the notebook {self.path} has no experiment {experiment_id}.")
        return experiment_id, None

    def add_note(self, target_id, text, trial=False):
        """A note on experiment `target_id` (or on trial `target_id`): its (experiment id, trial id or None)."""
        tid = _id(target_id, "trial" if trial else "experiment")
        text = check_text(text, "note", NOTE_CHARS_MAX)

        def work(db):
            eid, trial_id = self._target(db, None if trial else tid, tid if trial else None)
            db.execute("INSERT INTO notes (experiment_id, trial_id, text, written_at) VALUES (?, ?, ?, ?)",
                       (eid, trial_id, text, now()))
            return eid, trial_id
        return self._transaction(work)

    def set_tag(self, target_id, tag, trial=False, remove=False):
        """Tag experiment `target_id` (or trial `target_id`), or remove the tag: (experiment id, trial id or None,
        whether anything changed)."""
        tid = _id(target_id, "trial" if trial else "experiment")
        tag = check_tag(tag)

        def work(db):
            eid, trial_id = self._target(db, None if trial else tid, tid if trial else None)
            same = "experiment_id = ? AND trial_id IS ? AND tag = ?"
            there = db.execute(f"SELECT count(*) FROM tags WHERE {same}", (eid, trial_id, tag)).fetchone()[0]
            if remove:
                db.execute(f"DELETE FROM tags WHERE {same}", (eid, trial_id, tag))
                return eid, trial_id, bool(there)
            if there:
                return eid, trial_id, False
            held = db.execute("SELECT count(*) FROM tags WHERE experiment_id = ? AND trial_id IS ?",
                              (eid, trial_id)).fetchone()[0]
            if held >= TAGS_MAX:
                raise UsageError(f"{'trial' if trial else 'experiment'} {tid} has {held} tags already: at most "
                                 f"{TAGS_MAX}.")
            db.execute("INSERT INTO tags (experiment_id, trial_id, tag, tagged_at) VALUES (?, ?, ?, ?)",
                       (eid, trial_id, tag, now()))
            return eid, trial_id, True
        return self._transaction(work)

    def notes(self, experiment_id):
        """{trial id or None (the experiment's): [note texts, oldest first]} of one experiment."""
        out = {}
        rows = self._rows("SELECT * FROM notes WHERE experiment_id = ? ORDER BY id", (_id(experiment_id),))
        for r in rows:
            self._checked("notes", r, f"note {r['id']}")
            out.setdefault(r["trial_id"], []).append(r["text"])
        return out

    def tags(self, experiment_id):
        """{trial id or None (the experiment's): [tags, sorted]} of one experiment."""
        out = {}
        rows = self._rows("SELECT * FROM tags WHERE experiment_id = ? ORDER BY tag", (_id(experiment_id),))
        for r in rows:
            self._checked("tags", r, f"tag {r['id']}")
            out.setdefault(r["trial_id"], []).append(r["tag"])
        return out

    def delete_experiment(self, experiment_id):
        """Delete an experiment whole (its trials, their trajectories, its notes and tags) in one transaction:
        {what: rows deleted}."""
        eid = _id(experiment_id)

        def work(db):
            if db.execute("SELECT 1 FROM experiments WHERE id = ?", (eid,)).fetchone() is None:
                raise UsageError(f"the notebook {self.path} has no experiment {experiment_id}.")
            trials = "SELECT id FROM trials WHERE experiment_id = ?"
            trajectories = f"SELECT id FROM trajectories WHERE trial_id IN ({trials})"
            counts = {}
            for table, where in (("trajectory_points", f"trajectory_id IN ({trajectories})"),
                                 ("trajectories", f"trial_id IN ({trials})"), ("notes", "experiment_id = ?"),
                                 ("tags", "experiment_id = ?"), ("trials", "experiment_id = ?"),
                                 ("experiments", "id = ?")):
                counts[table] = db.execute(f"DELETE FROM {table} WHERE {where}", (eid,)).rowcount
            return counts
        return self._transaction(work)


def check_text(text, what, chars_max):
    """A note's text: not blank, at most `chars_max` characters, no NUL (UsageError naming `what`)."""
    if not isinstance(text, str) or not text.strip():
        raise UsageError(f"a {what} needs some text.", what)
    if len(text) > chars_max:
        raise UsageError(f"a {what} is at most {chars_max} characters, not {len(text)}.", what)
    if "\0" in text:
        raise UsageError(f"a {what} holds no NUL character.", what)
    return text.strip()


def check_tag(tag):
    """A tag: 1 to TAG_CHARS_MAX characters of letters, digits and `-_.:/`, no space (UsageError otherwise)."""
    text = tag if isinstance(tag, str) else ""
    if not 1 <= len(text) <= TAG_CHARS_MAX or not all(c.isalnum() or c in "-_.:/" for c in text):
        raise UsageError(f"a tag is 1 to {TAG_CHARS_MAX} letters, digits or -_.:/ (no space), not "
                         f"{_shown(tag)}.", "tag")
    return text


def measured_kind(source):
    """A trial's measured_source as the export says it: hand (entered, or at the prompt), tracked (a tracking
    CSV), tracked-video (snailctl's own video tracking) or none."""
    if source is None:
        return "none"
    if source.startswith("tracking:"):
        return "tracked"
    if source.startswith(("tracked-video", "video")):   # the video helper's source (snailctl.video)
        return "tracked-video"
    return "hand"


class _ProbeDone(Exception):
    """check_writable's probe got as far as a write: undo it."""


def _shown(value):
    text = repr(value if isinstance(value, str) else str(value))
    return text if len(text) <= 40 else f"{text[:30]}...' ({len(str(value))} characters)"


def _id(value, what="experiment"):
    article = "an" if what[0] in "aeiou" else "a"
    text = "" if isinstance(value, bool) else str(value).strip()
    digits = text.lstrip("0")
    number = int(text) if text.isascii() and text.isdigit() and len(digits) <= len(str(ID_MAX)) else None
    if number is None or not 1 <= number <= ID_MAX:
        raise UsageError(f"{article} {what} id is a whole number from 1 to {ID_MAX}, not {_shown(value)}.",
                         f"{what}_id")
    return number


def open_notebook(path=None, create=True, checks=True):
    """The Notebook at `path`, else at default_path(); without `create`, UsageError if there is none yet."""
    path = default_path() if path is None else pathlib.Path(path)
    check_path(path, "notebook", "notebook_path")   # the bound on every path (snailctl.textfile)
    if not create and not path.exists():
        raise UsageError(f"there is no notebook {path} yet: `snailctl experiment run` starts one.")
    return Notebook(path, checks=checks)
