"""Runs with slip feedback in the lab notebook (`snailctl run --feedback`): the FEEDBACK request, the board's final
sums and every cycle its detector evaluated, standard library only. The run's row is written before the board moves
(a notebook that cannot take it is one sentence, and nothing is sent); the cycles and the sums when it ends, in one
transaction (Ctrl-C included: what the board did until then)."""
from snailctl.errors import UsageError
from snailctl.experiment import notebook_rows
from snailctl.experiment.notebook import _id, now

RUN_KEYS = ("id", "port", "cycles", "slip_events", "slip_mm", "period_s", "started_at", "finished_at")
CYCLE_KEYS = ("cycle", "board_time_s", "period_s", "slip_mm", "event")


def start(book, port, gait, calibration, request, board_info, host_version):
    """A new feedback run's row; its id."""
    info = board_info or {}
    return book._write([(
        "INSERT INTO feedback_runs (port, gait_json, calibration_json, request_json, firmware_build, host_version, "
        "cycles, started_at) VALUES (?, ?, ?, ?, ?, ?, 0, ?)",
        (port, notebook_rows.dumps(gait), notebook_rows.dumps(calibration.as_dict()), notebook_rows.dumps(request),
         None if info.get("build_id") is None else f"{info['build_id']:08x}", host_version, now()))])


def finish(book, run_id, cycles, summary):
    """The run's cycles (board.feedback.CycleRecord dicts) and its sums (the --json `feedback` object)."""
    ops = [("INSERT INTO feedback_cycles (run_id, cycle, board_time_s, period_s, slip_mm, event) "
            "VALUES (?, ?, ?, ?, ?, ?)", (run_id, int(c["cycle"]), notebook_rows.finite_or_none(c["board_time_s"]),
                                         float(c["period_s"]), float(c["slip_mm"]), int(bool(c["event"]))))
           for c in cycles]
    s = summary or {}
    ops.append(("UPDATE feedback_runs SET cycles = ?, slip_events = ?, slip_mm = ?, period_s = ?, finished_at = ? "
                "WHERE id = ?", (len(cycles), s.get("slip_events"), notebook_rows.finite_or_none(s.get("slip_mm")),
                                 notebook_rows.finite_or_none(s.get("period_s")), now(), run_id)))
    book._write(ops)


def runs(book):
    """Every feedback run's row (RUN_KEYS), oldest first."""
    rows = book._rows("SELECT " + ", ".join(RUN_KEYS) + " FROM feedback_runs ORDER BY id")
    return [book._checked("feedback_runs", r, f"feedback run {r['id']}") for r in rows]


def run(book, run_id):
    """One run's row (with its request), and its cycles (dicts of CYCLE_KEYS); UsageError if there is none."""
    rid = _id(run_id, "feedback run")
    rows = book._rows("SELECT * FROM feedback_runs WHERE id = ?", (rid,))
    if not rows:
        raise UsageError(f"the notebook {book.path} has no feedback run {run_id}.")
    row = book._checked("feedback_runs", rows[0], f"feedback run {rid}")
    cycles = [book._checked("feedback_cycles", r, f"feedback run {rid}'s cycle")
              for r in book._rows("SELECT * FROM feedback_cycles WHERE run_id = ? ORDER BY cycle, rowid", (rid,))]
    out = {k: row[k] for k in RUN_KEYS}
    out["request"] = notebook_rows.loads(row["request_json"])
    out["gait"] = notebook_rows.loads(row["gait_json"])
    return out, [{k: c[k] if k != "event" else bool(c[k]) for k in CYCLE_KEYS} for c in cycles]
