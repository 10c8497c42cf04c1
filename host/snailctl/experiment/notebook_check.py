"""`snailctl notebook check`: the whole file looked at, every problem listed, nothing changed.

PRAGMA integrity_check (SQLite's own verdict on every page and index), the schema version and the tables
and columns it promises, every row's values against their columns (notebook_rows: types, finite numbers,
strict JSON, the gaits, protocols, calibrations and feet the commands decode), PRAGMA foreign_key_check,
and the writes kept beside the notebook that the next command to open it will take in.
"""
import sqlite3
from dataclasses import dataclass

from snailctl.errors import UsageError
from snailctl.experiment import notebook_rows, notebook_sqlite, pending
from snailctl.experiment.notebook import APPLICATION_ID, MIGRATIONS, VERSION

PROBLEMS_MAX = 50
# How a row is named in a problem, per table (its columns as a dict, with `_n`: its place in its trajectory).
_WHERE = {"experiments": lambda r: f"experiment {r['id']}", "trials": lambda r: f"trial {r['id']}",
          "trajectories": lambda r: f"trajectory {r['id']}", "notes": lambda r: f"note {r['id']}",
          "tags": lambda r: f"tag {r['id']}", "trial_videos": lambda r: f"trial {r['trial_id']}'s video {r['id']}",
          "trajectory_points": lambda r: f"trial {r['_trial']}'s tracked point {r['_n']}" if r["_trial"] is not None
          else f"trajectory {r['trajectory_id']}'s point {r['_n']}",
          "live_sessions": lambda r: f"live session {r['id']}",
          "live_frames": lambda r: f"live session {r['session_id']}'s frame {r['_n']}",
          "live_events": lambda r: f"live session {r['session_id']}'s command {r['_n']}",
          "feedback_runs": lambda r: f"feedback run {r['id']}",
          "feedback_cycles": lambda r: f"feedback run {r['run_id']}'s cycle {r['_n']}"}
_SELECT = {"trajectory_points": "SELECT p.*, (SELECT trial_id FROM trajectories t WHERE t.id = p.trajectory_id) "
                                "AS _trial FROM trajectory_points p ORDER BY p.trajectory_id, p.rowid"}
COUNTED = ("experiments", "trials", "trajectories")


@dataclass
class Report:
    """What `notebook check` found: ok when `problems` is empty."""

    path: str
    integrity_check: list      # PRAGMA integrity_check's lines (["ok"])
    schema_version: int
    counts: dict               # experiments, trials, trajectories -> rows (None: no such table)
    problems: list             # clauses, each naming what is wrong
    kept: list                 # [(file, what it holds, pending.count's clause)]

    @property
    def ok(self):
        return not self.problems

    def as_dict(self):
        return {"notebook": self.path, "ok": self.ok, "integrity_check": self.integrity_check,
                "schema_version": self.schema_version, **self.counts, "problems": self.problems,
                "kept": [{"file": str(f), "writes": n} for f, n, _ in self.kept]}


def _rows_problems(db, table, columns):
    """Every problem of the rows of `table` (its columns [(name, declared, notnull)])."""
    problems = []
    decoded = [c[0] for c in columns if c[0] in notebook_rows.DECODERS]
    places = {}
    try:
        for r in db.execute(_SELECT.get(table, f"SELECT * FROM {table}")):
            row = dict(r)
            key = row.get("trajectory_id", row.get("session_id", row.get("run_id")))   # its place in its parent
            row["_n"] = places[key] = places.get(key, 0) + 1
            where = _WHERE[table](row)
            problem = notebook_rows.row_problem(where, columns, row)
            if problem is None:
                problem = next((p for p in (notebook_rows.decode(where, c, row[c])[1] for c in decoded) if p), None)
            if problem:
                problems.append(problem)
    except sqlite3.Error as e:
        problems.append(f"its table {table} cannot be read to the end ({e})")
    return problems


def check(book):
    """The Report of the notebook `book` (a Notebook opened with checks=False)."""
    db, path = book.db, book.path
    try:
        app_id = db.execute("PRAGMA application_id").fetchone()[0]
        version = db.execute("PRAGMA user_version").fetchone()[0]
        tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    except sqlite3.Error as e:
        error = notebook_sqlite.error(path, db, e, "read", book.busy_timeout_s)
        if isinstance(error, UsageError) or notebook_sqlite.kind(e) != "damaged":
            raise error from None
        return Report(str(path), notebook_sqlite.verdict(db), None, dict.fromkeys(COUNTED),
                      [f"its schema cannot be read ({e})"], [])
    if app_id != APPLICATION_ID and (app_id or version or tables):
        raise UsageError(f"{path} is not a snailctl notebook (an SQLite file of something else).")
    integrity = notebook_sqlite.verdict(db)
    problems = [] if integrity == ["ok"] else [notebook_sqlite.summary([line]) for line in integrity]
    if 0 <= version <= VERSION:
        expected = notebook_sqlite.expected_columns(MIGRATIONS[:version])
        later = sorted(tables & (set(book.columns) - set(expected)))
        if later:
            problems.append(f"its schema version (PRAGMA user_version) is {version}, but it holds the table "
                            f"{later[0]} of a later version")
            expected = book.columns
    else:
        expected = book.columns
        problems.append(f"its schema version (PRAGMA user_version) is {version}, which "
                        f"{'no snailctl writes' if version < 0 else 'is newer than this snailctl'} (this one knows "
                        f"0 to {VERSION})")
    missing = notebook_sqlite.schema_problems(db, expected)
    problems += missing
    for table, columns in expected.items():
        if not any(p.startswith((f"it has no table {table}", f"its table {table} ")) for p in missing):
            problems += _rows_problems(db, table, columns)
    try:
        problems += [f"its table {r[0]} row {r[1]} refers to a row of {r[2]} that is not there"
                     for r in db.execute("PRAGMA foreign_key_check")]
    except sqlite3.Error as e:
        problems.append(f"PRAGMA foreign_key_check cannot run ({e})")
    counts = {}
    for table in COUNTED:
        try:
            counts[table] = db.execute(f"SELECT count(*) FROM {table}").fetchone()[0] if table in tables else None
        except sqlite3.Error:
            counts[table] = None
    kept = []
    for file in pending.found(path):
        try:
            ops = pending.read(file)
            kept.append((file, len(ops), pending.count(ops)))
        except (OSError, ValueError) as e:
            problems.append(f"the writes kept in {file} cannot be read ({e})")
    if len(problems) > PROBLEMS_MAX:
        problems = problems[:PROBLEMS_MAX] + [f"and {len(problems) - PROBLEMS_MAX} more problems"]
    return Report(str(path), integrity, version, counts, problems, kept)
