"""Foot trajectories from a video-tracking export (Tracker, Kinovea): a CSV with a time column and one
position column per tracked foot.

The header is the first row that holds the time column's name (Tracker writes the track's name on a
line before it); rows after it are numbers, a blank cell is a frame where that foot was not tracked.
Commas, semicolons or tabs separate the cells; with semicolons or tabs a decimal comma is read too
(Kinovea in a European locale). Units are options; positions must grow from the tail (foot 1) to
the head (foot 3), as the robot's forward direction (--reverse flips a video filmed the other way).
from_video() takes the feet snailctl tracked itself from a video (snailctl.video.track) the same way.
"""
import csv
import io
import itertools
import math
from dataclasses import dataclass

from snailctl.errors import UsageError
from snailctl.textfile import csv_error, read_text

LENGTH_UNITS_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4}
TIME_UNITS_S = {"s": 1.0, "ms": 0.001}
FILE_BYTES_MAX = 16 * 1024 * 1024   # read no more: 100,000 rows of a dozen columns
ROWS_MAX = 100_000                  # rows read, the header's included: 55 min at 30 frames/s, 7 min at 240
CELL_CHARS_MAX = csv.field_size_limit()   # Python's csv limit (131,072): a cell of a number is a few characters


@dataclass
class Trajectory:
    """Tracked feet over time: t in s, x[foot] in mm (None where a frame lacks that foot)."""

    source_name: str
    source_text: str
    columns: dict
    t_s: list
    x_mm: dict                 # foot number (1, 2, 3) -> list as long as t_s

    def rows(self):
        """(t_s, (x1, x2, x3)) per frame, None for a foot not tracked."""
        feet = [self.x_mm.get(f) for f in (1, 2, 3)]
        for i, t in enumerate(self.t_s):
            yield t, tuple(None if xs is None else xs[i] for xs in feet)

    def displacement_mm(self):
        """The robot's displacement: the mean, over the tracked feet, of each foot's last minus first position."""
        moved = []
        for foot, xs in sorted(self.x_mm.items()):
            seen = [x for x in xs if x is not None]
            if len(seen) < 2:
                raise UsageError(f"foot {foot} ({self.columns[f'foot{foot}']}) is tracked in fewer than 2 frames "
                                 f"of {self.source_name}.")
            moved.append(seen[-1] - seen[0])
            if not math.isfinite(moved[-1]):
                raise UsageError(f"foot {foot} of {self.source_name} moves from {seen[0]:g} mm to {seen[-1]:g} mm, "
                                 "more mm than a number holds.")
        return sum(x / len(moved) for x in moved)


def _number(cell, decimal_comma):
    text = cell.strip()
    if decimal_comma:
        text = text.replace(",", ".")
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


def _dialect(text):
    first = "\n".join(text.splitlines()[:20])
    counts = {d: first.count(d) for d in (";", "\t")}
    for d in (";", "\t"):
        if counts[d] and counts[d] >= max(counts.values()):
            return d, True
    return ",", False


def parse(text, source_name, time_column="t", foot_columns=None, unit="mm", time_unit="s", reverse=False):
    """The Trajectory in a tracking CSV's text; UsageError (one sentence) for anything it cannot read."""
    foot_columns = {f: c for f, c in (foot_columns or {}).items() if c}
    if not foot_columns:
        raise UsageError("name at least one tracked foot's column (--foot1, --foot2, --foot3).")
    if unit not in LENGTH_UNITS_MM:
        raise UsageError(f"unknown length unit {unit!r}: use one of {', '.join(LENGTH_UNITS_MM)}.", "unit")
    if time_unit not in TIME_UNITS_S:
        raise UsageError(f"unknown time unit {time_unit!r}: use one of {', '.join(TIME_UNITS_S)}.", "time_unit")
    delimiter, decimal_comma = _dialect(text)
    rows = _rows(text, delimiter, source_name)
    header_at = next((i for i, r in enumerate(rows) if time_column in (c.strip() for c in r)), None)
    if header_at is None:
        raise UsageError(f"{source_name} has no column {time_column!r} (choose the time column with --time).")
    header = [c.strip() for c in rows[header_at]]
    index = {}
    for foot, column in sorted(foot_columns.items()):
        if column not in header:
            raise UsageError(f"{source_name} has no column {column!r} for foot {foot} (its columns: "
                             f"{', '.join(h for h in header if h)}).")
        index[foot] = header.index(column)
    t_col = header.index(time_column)
    scale, t_scale = LENGTH_UNITS_MM[unit] * (-1.0 if reverse else 1.0), TIME_UNITS_S[time_unit]
    t_s, x_mm = [], {f: [] for f in index}
    for line, row in enumerate(rows[header_at + 1:], start=header_at + 2):
        if not any(c.strip() for c in row):
            continue
        try:
            t = _number(row[t_col], decimal_comma) * t_scale
            xs = {f: (_number(row[i], decimal_comma) * scale if i < len(row) and row[i].strip() else None)
                  for f, i in index.items()}
        except (ValueError, IndexError):
            raise UsageError(f"{source_name}, line {line}: expected numbers in the time and feet columns.") from None
        _check_converted(source_name, line, row, index, xs, unit)
        if t_s and t <= t_s[-1]:
            raise UsageError(f"{source_name}, line {line}: the time {t:g} s does not follow {t_s[-1]:g} s.")
        t_s.append(t)
        for f, x in xs.items():
            x_mm[f].append(x)
    if len(t_s) < 2:
        raise UsageError(f"{source_name} has fewer than 2 rows of data after its header.")
    _check_order(source_name, x_mm)
    columns = {"time": time_column, "time_unit": time_unit, "unit": unit, "reverse": bool(reverse),
               **{f"foot{f}": c for f, c in foot_columns.items()}}
    return Trajectory(source_name, text, columns, t_s, x_mm)


def _rows(text, delimiter, source_name):
    """The CSV rows of `text`, at most ROWS_MAX of them with cells of at most CELL_CHARS_MAX characters; else
    UsageError (one sentence: the row, or the bound)."""
    reader = csv.reader(io.StringIO(text), delimiter=delimiter)
    try:
        rows = list(itertools.islice(reader, ROWS_MAX + 1))
    except csv.Error as e:   # a cell over csv's field limit, a NUL byte, ...
        raise UsageError(csv_error(source_name, reader.line_num, e)) from None
    if len(rows) > ROWS_MAX:
        raise UsageError(f"{source_name} has more than {ROWS_MAX} rows: a tracking file is at most {ROWS_MAX} "
                         "(55 min at 30 frames/s).")
    return rows


def _check_converted(source_name, line, row, index, xs, unit):
    """Positions stay finite once in mm: 1e306 m is a number, 1e309 mm is not."""
    for foot, x in xs.items():
        if x is not None and not math.isfinite(x):
            raise UsageError(f"{source_name}, line {line}: foot {foot}'s position {row[index[foot]].strip()} {unit} "
                             "is more mm than a number holds.")


def _check_order(source_name, x_mm):
    """Feet tracked together in the first frame must lie tail to head (x1 < x2 < x3)."""
    first = {f: next((x for x in xs if x is not None), None) for f, xs in x_mm.items()}
    known = [(f, x) for f, x in sorted(first.items()) if x is not None]
    for (fa, xa), (fb, xb) in zip(known, known[1:]):
        if not xa < xb:
            raise UsageError(f"in {source_name} foot {fa} starts at {xa:g} mm, not behind foot {fb} at {xb:g} mm: "
                             "positions must grow from tail to head (--reverse flips them).")


def load(path, **options):
    """The Trajectory in the tracking CSV file at `path` (options as for parse()): at most FILE_BYTES_MAX bytes of
    UTF-8 (a byte-order mark allowed), read as it is (csv takes its own line ends)."""
    text = read_text(path, "tracking file", FILE_BYTES_MAX, UsageError)
    return parse(text.removeprefix("\ufeff"), str(path), **options)


def from_video(tracked, text):
    """The Trajectory of feet tracked from a video (snailctl.video.track.Tracked), its source text `text` (the
    Tracker export of it, track.tracker_text): what the notebook stores of it, as of a tracking CSV."""
    x_mm = {f: [None if row[f - 1] is None else float(row[f - 1]) for row in tracked.feet_mm] for f in (1, 2, 3)}
    return Trajectory(tracked.source_name, text, tracked.columns(), list(tracked.t_s), x_mm)
