"""What SQLite's errors mean for a notebook, in one sentence each, and the checks of its file: PRAGMA
integrity_check's verdict and the tables and columns its schema version promises. Standard library only.

An error is one of: busy (another connection held the lock past the busy timeout), read-only (the file,
or its folder, where SQLite writes its journal), full (the disk, or a page limit), an I/O error, not a
database at all, or damage (anything else SQLite reports about the file's contents).
"""
import functools
import os
import sqlite3

from snailctl.errors import NotebookDamaged, NotebookUnwritable, UsageError

CHECK_HINT = "`snailctl notebook check` lists every problem"


def kind(error):
    """'busy', 'readonly', 'full', 'io', 'notadb' or 'damaged', for an sqlite3.Error."""
    name = getattr(error, "sqlite_errorname", "") or ""     # Python 3.11+; the message below otherwise
    text = str(error).lower()
    if name.startswith(("SQLITE_BUSY", "SQLITE_LOCKED")) or "database is locked" in text:
        return "busy"
    if name.startswith("SQLITE_READONLY") or "readonly database" in text:
        return "readonly"
    if name.startswith("SQLITE_FULL") or "disk is full" in text:
        return "full"
    if name.startswith(("SQLITE_IOERR", "SQLITE_CANTOPEN", "SQLITE_PERM", "SQLITE_NOLFS")) or "disk i/o" in text:
        return "io"
    if name.startswith("SQLITE_NOTADB") or "file is not a database" in text:
        return "notadb"
    return "damaged"


def _writable(path):
    try:
        return os.access(path, os.W_OK, effective_ids=os.access in os.supports_effective_ids)
    except OSError:
        return True


def reason(error, path, busy_timeout_s):
    """Why the notebook at `path` cannot be used now, as a clause, for a busy, read-only, full or I/O error."""
    what = kind(error)
    if what == "busy":
        return f"another program has held it locked for over {busy_timeout_s:g} s"
    if what == "readonly":
        folder = os.path.dirname(os.path.abspath(path))
        if "DIRECTORY" in (getattr(error, "sqlite_errorname", "") or "") or (_writable(path) and not _writable(folder)):
            return f"its folder {folder} is read-only (SQLite writes a journal file beside the notebook)"
        if not _writable(path):
            return "the file is read-only"
        return f"it is read-only ({error})"
    if what == "full":
        return f"the disk is full ({error})"
    return f"the disk reports an error ({error})"


CANNOT_RUN = "cannot run: "


def verdict(db, limit=100):
    """PRAGMA integrity_check's lines (['ok'] for a whole file); a check that cannot run is one line, 'cannot run:
    <SQLite's error>' (a page so damaged that SQLite stops reading it)."""
    try:
        return [" ".join(str(r[0]).split()) for r in db.execute(f"PRAGMA integrity_check({int(limit)})")] or ["ok"]
    except sqlite3.Error as e:
        return [f"{CANNOT_RUN}{e}"]


def summary(lines):
    """The verdict in a clause: 'PRAGMA integrity_check: <its first line>, and N more'."""
    if lines[0].startswith(CANNOT_RUN):
        return f"PRAGMA integrity_check cannot run ({lines[0][len(CANNOT_RUN):]})"
    first = lines[0] if len(lines[0]) <= 160 else lines[0][:157] + "..."
    more = len(lines) - 1
    return f"PRAGMA integrity_check: {first}" + (f", and {more} more" if more else "")


def damaged(path, problem):
    """The one sentence of a damaged notebook, naming the file and what is wrong."""
    return NotebookDamaged(f"the notebook {path} is damaged: {problem}; {CHECK_HINT}.",
                           reason=f"it is damaged ({problem})")


def error(path, db, e, doing, busy_timeout_s, what=""):
    """The SnailError for an sqlite3.Error met while `doing` ('read', 'write to', 'update') the notebook (and
    `what`, said after its name): one sentence."""
    found = kind(e)
    if found == "notadb":
        return UsageError(f"{path} is not a snailctl notebook ({e}).")
    if found == "damaged":
        return damaged(path, f"{e} ({summary(verdict(db, 5))})")
    why = reason(e, path, busy_timeout_s)
    return NotebookUnwritable(f"cannot {doing} the notebook {path}{what}: {why}.", reason=why)


@functools.lru_cache(maxsize=4)
def expected_columns(migrations):
    """{table: ((column, declared type, not null), ...)} of a notebook that ran `migrations`: built in memory."""
    db = sqlite3.connect(":memory:")
    try:
        for statement in ";".join(migrations).split(";"):
            if statement.strip():
                db.execute(statement)
        tables = [r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY rowid")]
        return {t: tuple((c[1], c[2].upper(), bool(c[3]) or c[5] > 0) for c in db.execute(f"PRAGMA table_info({t})"))
                for t in tables}
    finally:
        db.close()


def schema_problems(db, expected):
    """What the file lacks of the tables and columns `expected` promises: clauses, [] if nothing."""
    found = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    problems = []
    for table, columns in expected.items():
        if table not in found:
            problems.append(f"it has no table {table}")
            continue
        have = {c[1] for c in db.execute(f"PRAGMA table_info({table})")}
        problems += [f"its table {table} has no column {c[0]}" for c in columns if c[0] not in have]
    return problems
