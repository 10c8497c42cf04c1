"""Gait files: a KnotGait from CSV or TOML text and back, and any built-in gait as knots (load reads a
file; the rest is text in, text out).

TOML:
    cycle_s = 1.02                 # the cycle, s
    interpolation = "linear"       # or "cubic" (snailctl.gait.knots); optional, default linear
    t_s = [0.0, 0.34, 0.68]        # knot times in [0, cycle_s), from 0, increasing
    L1_mm = [78.0, 78.0, 146.0]    # tail length at each knot, mm
    L2_mm = [146.0, 78.0, 78.0]    # head length at each knot, mm

CSV: a header `t_s,L1_mm,L2_mm` and one row a knot; the last row, at t_s = the cycle, repeats the first
row's lengths and so gives the cycle. Lines starting with # are comments, but for one that states the
interpolation: `# interpolation = cubic`.

A built-in gait is exported as its table's own samples (TABLE_SAMPLES_MAX knots at k * cycle / TABLE_SAMPLES_MAX,
cubic), written with Python's shortest round-trip floats: read back, it builds the very same table.
"""
import csv
import io
import re

import numpy as np

from snailctl.errors import UsageError
from snailctl.gait.knots import KnotGait
from snailctl.gait.schedule import Gait
from snailctl.textfile import read_text, toml
from snailctl.wire import defs as P

FORMATS = ("toml", "csv")
FILE_BYTES_MAX = 8 * 1024 * 1024
TOML_KEYS = ("cycle_s", "interpolation", "t_s", "L1_mm", "L2_mm")
CSV_HEADER = ("t_s", "L1_mm", "L2_mm")
_INTERPOLATION_COMMENT = re.compile(r"#\s*interpolation\s*[=:]\s*(\S+)\s*$")


def format_of(path):
    """'toml' or 'csv' from a file name's extension; UsageError otherwise."""
    name = str(path).lower()
    for fmt in FORMATS:
        if name.endswith("." + fmt):
            return fmt
    raise UsageError(f"a gait file is .toml or .csv, not {path}.")


def load(path):
    """The KnotGait in the gait file at `path` (.toml or .csv); UsageError with one sentence if it cannot."""
    fmt = format_of(path)
    text = read_text(path, "gait file", FILE_BYTES_MAX, UsageError)
    return parse(text, fmt, str(path))


def from_json(stored):
    """The gait of a notebook's gait_json: a built-in Gait's fields, or a KnotGait's."""
    if "times_s" in stored:
        return KnotGait(**stored)
    return Gait(**stored)


def save(gait, path):
    """Write `gait` (a KnotGait) to `path` in the format of its extension; UsageError if it cannot. Returns
    the gait as read back from there (its source the path)."""
    text = to_text(gait, format_of(path))
    try:
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
    except OSError as e:
        raise UsageError(f"cannot write the gait file {path}: {e.strerror or e}.") from None
    return parse(text, format_of(path), str(path))


def parse(text, fmt, source):
    """The KnotGait in `text` (fmt 'toml' or 'csv'); UsageError naming `source` if it is not a gait."""
    return _parse_toml(text, source) if fmt == "toml" else _parse_csv(text, source)


def _parse_toml(text, source):
    try:
        data = toml().loads(text)
    except toml().TOMLDecodeError as e:
        raise UsageError(f"{source} is not valid TOML: {e}.") from None
    return parse_dict(data, source)


def parse_dict(data, source):
    """The KnotGait of a gait file's keys (parsed TOML, or a protocol's inline table)."""
    unknown = sorted(set(data) - set(TOML_KEYS))
    if unknown:
        raise UsageError(f"{source}: unknown key {unknown[0]!r}: a gait file has {', '.join(TOML_KEYS)}.")
    missing = [k for k in ("cycle_s", "t_s", "L1_mm", "L2_mm") if k not in data]
    if missing:
        raise UsageError(f"{source}: {missing[0]} is missing.")
    return KnotGait(data["t_s"], data["L1_mm"], data["L2_mm"], data["cycle_s"],
                    data.get("interpolation", "linear"), source)


def _number(cell, source, line):
    try:
        return float(cell)
    except ValueError:
        raise UsageError(f"{source}, line {line}: {cell.strip()!r} is not a number.") from None


def _parse_csv(text, source):
    interpolation, rows, header = "linear", [], None
    for line, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            match = _INTERPOLATION_COMMENT.match(stripped)
            if match:
                interpolation = match[1]
            continue
        cells = next(csv.reader([stripped]))
        if header is None:
            header = tuple(c.strip() for c in cells)
            if header != CSV_HEADER:
                raise UsageError(f"{source}: the header must be {','.join(CSV_HEADER)}, not {stripped}.")
            continue
        if len(cells) != 3:
            raise UsageError(f"{source}, line {line}: a row has 3 numbers (t_s, L1_mm, L2_mm), not {len(cells)}.")
        rows.append([_number(c, source, line) for c in cells])
    if header is None or len(rows) < 3:
        raise UsageError(f"{source}: a gait CSV needs its header and at least 3 rows (2 knots and the row "
                         "at the cycle's end).")
    *knots, end = rows
    if end[1:] != knots[0][1:]:
        raise UsageError(f"{source}: the last row (t_s = {end[0]:g}, the cycle's end) must repeat the first "
                         "row's lengths.")
    t, L1, L2 = zip(*knots)
    return KnotGait(t, L1, L2, end[0], interpolation, source)


def _floats(values):
    return ", ".join(repr(float(v)) for v in values)


def to_text(gait, fmt):
    """The text of a gait file for `gait` (a KnotGait), in fmt 'toml' or 'csv'."""
    if fmt == "toml":
        return (f"# snailctl gait: L1, L2 in mm at knots over one cycle\n"
                f"cycle_s = {float(gait.cycle_s)!r}\ninterpolation = \"{gait.interpolation}\"\n"
                f"t_s = [{_floats(gait.times_s)}]\nL1_mm = [{_floats(gait.l1_mm)}]\nL2_mm = [{_floats(gait.l2_mm)}]\n")
    out = io.StringIO()
    out.write(f"# snailctl gait: L1, L2 in mm at knots; the last row closes the cycle\n"
              f"# interpolation = {gait.interpolation}\n{','.join(CSV_HEADER)}\n")
    for row in zip(gait.times_s, gait.l1_mm, gait.l2_mm):
        out.write(",".join(repr(float(v)) for v in row) + "\n")
    out.write(f"{float(gait.cycle_s)!r},{float(gait.l1_mm[0])!r},{float(gait.l2_mm[0])!r}\n")
    return out.getvalue()


def export(gait, samples=P.TABLE_SAMPLES_MAX, source="export"):
    """A built-in gait (snailctl.gait.schedule.Gait) as the KnotGait of its table's samples: cubic knots at
    exactly the times build_table samples it, so that the file builds the same table."""
    if gait.waveform not in ("cosine-line", "cosine"):
        raise UsageError("only a built-in gait (--waveform) can be exported.")
    t = np.arange(samples) * (gait.cycle_s / samples)
    L1, L2 = gait.lengths(t)
    return KnotGait(tuple(t), tuple(L1), tuple(L2), gait.cycle_s, "cubic", source)

