"""Tidy exports of the notebook, for pandas or R: one row a trial (TRIAL_COLUMNS), or one row a tracked point of a
foot (TRAJECTORY_COLUMNS, long format), as CSV, JSON (a list of row objects) or Parquet (pyarrow, the `parquet`
extra, imported only here and only for Parquet). `pandas.read_csv(f)`, `pandas.read_json(f)` and
`pandas.read_parquet(f)` each read an export in one call; a value that does not apply is empty (CSV) or null.

The columns are flat and named with their units: `phase_T` is the phase over T (the paper's axes: 0.5 at T/2),
`order` the trial's place in the order its experiment played (from 1), `repeat` its repeat of its condition,
`measured_source` hand (entered, or at the prompt), tracked (a tracking CSV), tracked-video or none; `notes` and
`tags` are the trial's own and its experiment's, notes joined by " | " (the experiment's first), tags by ",".
"""
import csv
import io
import json

from snailctl.errors import UsageError
from snailctl.experiment import notebook_rows
from snailctl.experiment.notebook import measured_kind

FORMATS = ("csv", "json", "parquet")
# (column, Arrow type): the one list of the columns, their order and their types.
TRIAL_COLUMNS = (
    ("experiment", "int64"), ("experiment_name", "string"), ("trial", "int64"), ("repeat", "int64"),
    ("order", "int64"), ("waveform", "string"), ("period_s", "float64"), ("phase_s", "float64"),
    ("phase_T", "float64"), ("cycle_s", "float64"), ("cycles", "int64"), ("predicted_mm", "float64"),
    ("predicted_va_mm_s", "float64"), ("device_mm", "float64"), ("measured_mm", "float64"),
    ("measured_source", "string"), ("port", "string"), ("firmware_build", "string"), ("started_at", "string"),
    ("notes", "string"), ("tags", "string"))
TRAJECTORY_COLUMNS = (("experiment", "int64"), ("trial", "int64"), ("t_s", "float64"), ("foot", "int64"),
                      ("x_mm", "float64"))


def _cycle_s(trial):
    return trial.decoded("gait_json").cycle_s   # a Gait or a KnotGait (NotebookDamaged if it is not one)


def trial_rows(book, experiment_ids):
    """The export's rows of the trials of `experiment_ids`, each experiment's in the order it played them."""
    rows = []
    for eid in experiment_ids:
        experiment = book.experiment(eid)
        notes, tags = book.notes(eid), book.tags(eid)
        for t in book.trials(eid):
            r = t.row
            cycle_s = _cycle_s(t)
            rows.append({
                "experiment": experiment["id"], "experiment_name": experiment["name"], "trial": r["id"],
                "repeat": r.get("repeat", 1), "order": r["idx"] + 1, "waveform": r["waveform"],
                "period_s": r["period_s"], "phase_s": r["phase_s"], "phase_T": r["phase_s"] / r["period_s"],
                "cycle_s": float(cycle_s), "cycles": r["cycles"],
                "predicted_mm": r["predicted_mm"], "predicted_va_mm_s": r["predicted_va_mm_s"],
                "device_mm": r["device_mm"], "measured_mm": r["measured_mm"],
                "measured_source": measured_kind(r.get("measured_source") if r["measured_mm"] is not None else None),
                "port": r["port"], "firmware_build": r["firmware_build"], "started_at": r["started_at"],
                "notes": " | ".join(notes.get(None, []) + notes.get(r["id"], [])) or None,
                "tags": ",".join(sorted(set(tags.get(None, []) + tags.get(r["id"], [])))) or None,
            })
    return rows


def trajectory_rows(book, experiment_ids):
    """The export's rows of the tracked trajectories of `experiment_ids`: a row a foot a frame (long format)."""
    rows = []
    for eid in experiment_ids:
        for t in book.trials(eid):
            for t_s, *xs in book.trajectory_points(t.id):
                rows += [{"experiment": t.row["experiment_id"], "trial": t.id, "t_s": t_s, "foot": foot, "x_mm": x}
                         for foot, x in enumerate(xs, start=1) if x is not None]
    return rows


def check(fmt, output_path):
    """The format and output, before the notebook is read: Parquet is binary, written to a file only."""
    if fmt not in FORMATS:
        raise UsageError(f"the format must be one of {', '.join(FORMATS)}, not {fmt!r}.", "fmt")
    if fmt == "parquet" and output_path is None:
        raise UsageError("Parquet is binary: give the file to write with -o FILE.", "output_path")
    if fmt == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise UsageError("Parquet needs pyarrow: pip install 'snailctl[parquet]'.") from None


def text(rows, columns, fmt):
    """CSV (a header of the columns, empty for a null) or JSON (a list of row objects) of `rows`."""
    names = [c for c, _ in columns]
    if fmt == "json":
        rows = [{k: notebook_rows.finite_or_none(r[k]) for k in names} for r in rows]
        return json.dumps(rows, allow_nan=False) + "\n"
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(names)
    for r in rows:
        writer.writerow(["" if r[k] is None else r[k] for k in names])
    return out.getvalue()


def write_parquet(rows, columns, path):
    """A Parquet file of `rows`, each column its Arrow type (a column of nulls keeps its type)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    schema = pa.schema([(name, getattr(pa, kind)()) for name, kind in columns])
    table = pa.Table.from_pylist([{k: notebook_rows.finite_or_none(r[k]) for k, _ in columns} for r in rows],
                                 schema=schema)
    pq.write_table(table, path)
