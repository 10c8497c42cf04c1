"""Writes the notebook refused, kept until it takes them: a trial that played while the notebook was busy,
read-only or full is never lost.

A kept write is one JSON line in NOTEBOOK.pending.jsonl beside the notebook (the notebook's own name with
.pending.jsonl added), or, if that cannot be written either (a full disk, a read-only folder), in the
temporary folder, named after the notebook's absolute path. Each line is written and flushed to the disk
before the run is told it is kept. The next command that opens the notebook adds every kept write to it in
one transaction, then removes the file (Notebook._take_pending); a write it already holds is skipped, so
taking a file twice adds nothing twice. Standard library only.

A line is {"op": "trial", "experiment_id", "row"} (a trials row), {"op": "state", "experiment_id",
"state", "finished_at"} (set only while the experiment is still 'running') or {"op": "measured", "trial_id",
"measured_mm", "source"} (set only while the trial has no measurement).
"""
import hashlib
import os
import pathlib
import sqlite3
import tempfile

from snailctl.errors import NotebookError, NotebookUnwritable
from snailctl.experiment import notebook_rows

SUFFIX = ".pending.jsonl"
OPS = {"trial": ("experiment_id", "row"), "state": ("experiment_id", "state", "finished_at"),
       "measured": ("trial_id", "measured_mm", "source")}


def paths(notebook_path):
    """Where the writes kept for the notebook at `notebook_path` go, in the order they are tried."""
    path = pathlib.Path(notebook_path)
    digest = hashlib.sha256(str(path.absolute()).encode("utf-8", "surrogateescape")).hexdigest()[:16]
    return [path.with_name(path.name + SUFFIX), pathlib.Path(tempfile.gettempdir()) / f"snailctl-{digest}{SUFFIX}"]


def keep(notebook_path, ops):
    """Append `ops` (dicts, as OPS says) to the first file of paths() that takes them, flushed to the disk.
    (the file, None), or (None, why none could) when no file would."""
    text = "".join(notebook_rows.dumps(op) + "\n" for op in ops)
    failures = []
    for path in paths(notebook_path):
        try:
            with open(path, "a", encoding="utf-8") as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())
            return path, None
        except OSError as e:
            failures.append(f"{path}: {e.strerror or e}")
    return None, "; ".join(failures)


def found(notebook_path):
    """The files of kept writes that exist for the notebook at `notebook_path`."""
    return [p for p in paths(notebook_path) if p.is_file()]


def read(path):
    """The kept writes in `path`, in order; ValueError naming the line for one that is not a kept write."""
    ops = []
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, start=1):
            if not line.strip():
                continue
            try:
                op = notebook_rows.loads(line)
            except ValueError as e:
                raise ValueError(f"line {number} is not JSON ({str(e).splitlines()[0]})") from None
            if not isinstance(op, dict) or op.get("op") not in OPS or not all(k in op for k in OPS[op["op"]]) \
                    or (op["op"] == "trial" and not isinstance(op["row"], dict)):
                raise ValueError(f"line {number} is not a kept write")
            ops.append(op)
    return ops


def count(ops):
    """How the kept writes read in a clause: '1 trial', '2 trials and 1 measurement', 'an experiment's end'."""
    trials = sum(op["op"] == "trial" for op in ops)
    measured = sum(op["op"] == "measured" for op in ops)
    parts = [f"{n} {word}{'' if n == 1 else 's'}" for n, word in ((trials, "trial"), (measured, "measurement")) if n]
    return " and ".join(parts) or "an experiment's end"


def _move_away(path):
    return f"move {path} away to go on without it"


def take(book):
    """Add every write kept for `book` (an open Notebook) to it, one transaction a file, then remove the file;
    [(file, the ops it added)] for the files that added anything. NotebookError (one sentence naming the file)
    for one it cannot take."""
    taken = []
    for path in found(book.path):
        try:
            ops = read(path)
        except (OSError, ValueError) as e:
            raise NotebookError(f"cannot read the writes kept for the notebook {book.path} in {path} ({e}): "
                                f"{_move_away(path)}.") from None
        try:
            added = book._transaction(lambda db, path=path, ops=ops: _apply(book, db, path, ops))
        except NotebookUnwritable as e:
            raise NotebookUnwritable(f"cannot add {count(ops)} kept in {path} to the notebook {book.path}: "
                                     f"{e.reason}.", e.reason) from None
        except sqlite3.IntegrityError as e:
            raise NotebookError(f"the trial kept in {path} does not fit the notebook {book.path} ({e}): "
                                f"{_move_away(path)}.") from None
        try:
            path.unlink()
        except OSError:
            pass      # taken again next time: what the notebook holds already is skipped
        if added:
            taken.append((path, added))
    return taken


def _apply(book, db, path, ops):
    """Make the kept writes `ops` in the transaction on `db`; those that changed the notebook."""
    added = []
    trial_columns = [c for c in book.columns["trials"] if c[0] not in ("id", "experiment_id")]
    names = {c[0] for c in trial_columns}
    for op in ops:
        if op["op"] == "trial":
            eid, row = op["experiment_id"], {"repeat": 1} | op["row"]   # kept before trials had repeats: the one
            problem = (f"the column {sorted(set(row) - names)[0]!r} is not a trial's" if set(row) - names
                       else notebook_rows.row_problem("the kept trial", trial_columns, dict.fromkeys(names) | row))
            if problem:
                raise NotebookError(f"the trial kept in {path} is not one the notebook {book.path} takes ({problem}): "
                                    f"{_move_away(path)}.")
            if db.execute("SELECT 1 FROM experiments WHERE id = ?", (eid,)).fetchone() is None:
                raise NotebookError(f"the notebook {book.path} has no experiment {eid} for the trial kept in {path}: "
                                    f"{_move_away(path)}.")
            if db.execute("SELECT 1 FROM trials WHERE experiment_id = ? AND idx = ?", (eid, row["idx"])).fetchone():
                continue
            db.execute(f"INSERT INTO trials (experiment_id, {', '.join(row)}) VALUES (?{', ?' * len(row)})",
                       (eid, *row.values()))
        elif op["op"] == "state" and op["state"] in ("interrupted", "done"):
            if not db.execute("UPDATE experiments SET state = ?, finished_at = ? WHERE id = ? AND state = 'running'",
                              (op["state"], op["finished_at"], op["experiment_id"])).rowcount:
                continue
        elif op["op"] == "measured":
            if not db.execute("UPDATE trials SET measured_mm = ?, measured_source = ? WHERE id = ? AND "
                              "measured_mm IS NULL", (op["measured_mm"], op["source"], op["trial_id"])).rowcount:
                continue
        else:
            continue
        added.append(op)
    return added
