"""Live sessions in the lab notebook: each `snailctl serve` or `drive` session, the commands it was given and the
board's state at each 20 ms frame (the pulses, the feet, the phase and period played), standard library only.

A session is written as it goes, a batch of frames and commands in one transaction at a time, so a crash loses at
most the last batch; the session's row counts the frames kept and those dropped (a notebook too slow for the board:
the recorder's queue is bounded). Every value is checked as it leaves the file (notebook_rows), as the rest of the
notebook's.
"""
from snailctl.errors import UsageError
from snailctl.experiment import notebook_rows
from snailctl.experiment.notebook import _id, now

FRAME_KEYS = ("board_time_s", "state", "tail_us", "head_us", "x1_mm", "x2_mm", "x3_mm", "phase_s", "period_s",
              "va_mm_s")
EVENT_KEYS = ("board_time_s", "method", "params", "outcome")
SESSION_KEYS = ("id", "kind", "port", "frames", "frames_dropped", "started_at", "finished_at")


def start(book, kind, port, gait, calibration, board_info, host_version):
    """A new live session (kind 'serve' or 'drive'); its id."""
    info = board_info or {}
    return book._write([(
        "INSERT INTO live_sessions (kind, port, gait_json, calibration_json, firmware_build, protocol_version, "
        "host_version, frames, frames_dropped, started_at) VALUES (?, ?, ?, ?, ?, ?, ?, 0, 0, ?)",
        (kind, port, notebook_rows.dumps(gait), notebook_rows.dumps(calibration.as_dict()),
         None if info.get("build_id") is None else f"{info['build_id']:08x}", info.get("proto_version"),
         host_version, now()))])


def add(book, session_id, frames, events, dropped=0, finished=False):
    """Frames (dicts of FRAME_KEYS) and events (dicts of EVENT_KEYS) of a session, in one transaction."""
    ops = [("INSERT INTO live_frames (session_id, " + ", ".join(FRAME_KEYS) + ") VALUES (?" + ", ?" * len(FRAME_KEYS)
            + ")", (session_id, *(_finite(f.get(k)) for k in FRAME_KEYS))) for f in frames]
    ops += [("INSERT INTO live_events (session_id, board_time_s, method, params_json, outcome_json) "
             "VALUES (?, ?, ?, ?, ?)", (session_id, _finite(e["board_time_s"]) or 0.0, str(e["method"])[:100],
                                        notebook_rows.dumps(notebook_rows.finite_or_none(e.get("params", []))),
                                        notebook_rows.dumps(notebook_rows.finite_or_none(e.get("outcome", {})))))
            for e in events]
    ops.append(("UPDATE live_sessions SET frames = frames + ?, frames_dropped = frames_dropped + ?, finished_at = ? "
                "WHERE id = ?", (len(frames), dropped, now() if finished else None, session_id)))
    book._write(ops)


def _finite(value):
    return notebook_rows.finite_or_none(value)


def sessions(book):
    """Every live session's row (SESSION_KEYS), oldest first."""
    rows = book._rows("SELECT " + ", ".join(SESSION_KEYS) + " FROM live_sessions ORDER BY id")
    return [book._checked("live_sessions", r, f"live session {r['id']}") for r in rows]


def session(book, session_id):
    """One session's row, its frames and its events (dicts); UsageError if there is none."""
    sid = _id(session_id, "live session")
    rows = book._rows("SELECT * FROM live_sessions WHERE id = ?", (sid,))
    if not rows:
        raise UsageError(f"the notebook {book.path} has no live session {session_id}.")
    row = book._checked("live_sessions", rows[0], f"live session {sid}")
    frames = [book._checked("live_frames", r, f"live session {sid}'s frame")
              for r in book._rows("SELECT * FROM live_frames WHERE session_id = ? ORDER BY board_time_s, rowid",
                                  (sid,))]
    events = []
    for r in book._rows("SELECT * FROM live_events WHERE session_id = ? ORDER BY rowid", (sid,)):
        book._checked("live_events", r, f"live session {sid}'s command")
        events.append({"board_time_s": r["board_time_s"], "method": r["method"],
                       "params": notebook_rows.loads(r["params_json"]),
                       "outcome": notebook_rows.loads(r["outcome_json"])})
    return row, [{k: f[k] for k in FRAME_KEYS} for f in frames], events
