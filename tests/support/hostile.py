"""Hostile inputs for the property-based sweep of the command line (tests/host/cli/test_cli_sweep.py): hypothesis
strategies for option text (huge, tiny, NaN and inf as text, negative, empty, long, non-UTF-8, NUL) and for the
content of every file format snailctl reads (calibration, robot, gait CSV and TOML, protocol TOML, tracking CSV,
Intel hex), each a valid file of its kind mutated: a value made hostile, a key dropped or added, a table
replaced, nesting deepened, bytes cut, added or made non-UTF-8.

Files are written into `folder` (a temporary folder of the test's); a few costly ones (over a size cap) are made
once by make_big_files() and chosen by name.
"""
import json
import math

from hypothesis import strategies as st

from tests.support.paths import ROOT

# Numbers as a user might type them, or as a file might hold them: the bounds and just beyond, the floats' ends.
NUMBER_TEXT = ["0", "-0", "1", "-1", "2", "3", "0.5", "10", "1000", "1001", "65535", "1e6", "1e7", "1e-6", "1e-7",
               "1e308", "-1e308", "1.8e308", "1e999", "-1e999", "1e-320", "5e-324", "-5e-324", "nan", "NaN", "-nan",
               "inf", "-inf", "Infinity", "4294967295", "4294967296", "9223372036854775807", "18446744073709551616",
               "1" * 400, "", " ", "abc", "0x10", "1_000", "1e", "--1", "1,5", "T/2", "\udcff", "1\x00",
               "\u0661\u0662"]
PHASE_TEXT = ["T/2", "3T/4", "0", "T", "-T/4", "1.25*T", "2.5s", "500ms", "T/0", "T/1e-320", "1e308T", "1e-320T",
              "1e999", "nan", "inf", "-", "", "3T/", "T" * 101, "T/2" * 40, "9" * 400 + "T", "\udcffT", "T\x00/2"]
ID_TEXT = ["1", "2", "3", "0", "-1", "9223372036854775807", "9223372036854775808", "1" * 30, "abc", "", " 1", "1.5",
           "1e3", "\udcff"]
NAME_TEXT = ["x1", "x2", "x3", "t", "", " ", "T", "t,x1", "\udcff", "a" * 300, "x1\x00"]

NUMBERS = [0, -1, 1, 2, 3, 10, 29.0, 113.0, 800, 1500, 2200, -20, 20, 1000, 1001, 65535, 4294967295, 2**63 - 1, -2**63,
           1e6, 1e6 * 1.0001, 1e-6, 1e-7, 0.5, 1e308, -1e308, 1.7976931348623157e308, 5e-324, -5e-324, 1e-320,
           -0.0, math.nan, math.inf, -math.inf]
OTHERS = ["", "x", "T/2", "é", "\U0001F40C", [], [1], [[]], [[[1]]], {}, {"a": 1}, True, False, "nan", "1e308"]


def _floats():
    return st.floats(allow_nan=True, allow_infinity=True)


def toml_values():
    """A value a TOML file might hold in place of the one expected."""
    scalar = st.one_of(st.sampled_from(NUMBERS + OTHERS), _floats(), st.integers(-2**63, 2**63 - 1),
                       st.text(max_size=12))
    return st.one_of(scalar, st.lists(scalar, max_size=4), st.dictionaries(st.sampled_from(["a", "mm0", "t_s"]),
                                                                           scalar, max_size=2))


def _key(k):
    return k if k.replace("_", "").isalnum() and k.isascii() and k else json.dumps(k)


def _toml(value):
    """`value` as inline TOML (what tomllib reads back: nan and inf too)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)   # \uXXXX escapes: a surrogate is not TOML, a sentence
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_toml(v)}" for k, v in value.items()) + "}"
    return "[" + ", ".join(_toml(v) for v in value) + "]"


def toml_text(data):
    """A TOML document of `data`'s keys, each `key = <inline value>`."""
    return "".join(f"{_key(k)} = {_toml(v)}\n" for k, v in data.items())


def _paths(data, prefix=()):
    """Every key path into nested dicts and lists of dicts."""
    for k, v in data.items():
        yield prefix + (k,)
        if isinstance(v, dict):
            yield from _paths(v, prefix + (k,))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for i, x in enumerate(v):
                yield from _paths(x, prefix + (k, i))


def _at(data, path):
    for k in path[:-1]:
        data = data[k]
    return data


@st.composite
def mutated(draw, base):
    """A copy of the dict `base` (parsed TOML) with zero to three hostile changes."""
    data = json.loads(json.dumps(base))
    for _ in range(draw(st.integers(0, 3))):
        paths = list(_paths(data))
        how = draw(st.sampled_from(["set", "set", "set", "drop", "add", "nest", "long"]))
        if not paths or how == "add":
            (_at(data, paths[0]) if paths and draw(st.booleans()) else data)[draw(st.sampled_from(["x", "pin", "foot"]))] = \
                draw(toml_values())
            continue
        path = draw(st.sampled_from(paths))
        parent = _at(data, path)
        if how == "drop":
            del parent[path[-1]]
        elif how == "nest":
            depth = draw(st.sampled_from([2, 50, 101, 400]))
            value = 1.0
            for _ in range(depth):
                value = [value]
            parent[path[-1]] = value
        elif how == "long":
            parent[path[-1]] = [draw(st.sampled_from(NUMBERS))] * draw(st.sampled_from([0, 1, 1001, 100_001]))
        else:
            parent[path[-1]] = draw(toml_values())
    return data


@st.composite
def bytes_of(draw, text):
    """`text` as the bytes of a file, now and then damaged: cut, a non-UTF-8 byte, a NUL, a BOM, CR line ends."""
    raw = text.encode("utf-8", "surrogatepass")
    how = draw(st.sampled_from(["as is"] * 6 + ["cut", "xff", "nul", "bom", "cr", "empty", "junk"]))
    if how == "cut" and raw:
        raw = raw[:draw(st.integers(0, len(raw) - 1))]
    elif how == "xff":
        at = draw(st.integers(0, len(raw)))
        raw = raw[:at] + b"\xff\xfe" + raw[at:]
    elif how == "nul":
        at = draw(st.integers(0, len(raw)))
        raw = raw[:at] + b"\x00" + raw[at:]
    elif how == "bom":
        raw = b"\xef\xbb\xbf" + raw
    elif how == "cr":
        raw = raw.replace(b"\n", b"\r")
    elif how == "empty":
        raw = b""
    elif how == "junk":
        raw = draw(st.binary(max_size=64))
    return raw


CALIBRATION = {"tail": {"mm0": 113.0, "us0": 1500.0, "us_per_mm": 20.0, "min_us": 800.0, "max_us": 2200.0,
                        "max_mm_s": 200.0, "jitter_us": 0.0, "backlash_mm": 0.0},
               "head": {"mm0": 113.0, "us0": 1500.0, "us_per_mm": -20.0, "min_us": 800.0, "max_us": 2200.0}}
ROBOT = {"foot": [{"mass_kg": 0.1, "mu_forward": 0.08, "mu_backward": 0.08, "mu_static_forward": 0.1,
                   "mu_static_backward": 0.1}] * 3}
GAIT = {"cycle_s": 0.96, "interpolation": "linear", "t_s": [0.0, 0.32, 0.64], "L1_mm": [81.0, 145.0, 81.0],
        "L2_mm": [145.0, 81.0, 81.0]}
CUBIC = {"cycle_s": 3.0, "interpolation": "cubic", "t_s": [0.0, 0.75, 1.5, 2.25], "L1_mm": [100.0, 130.0, 100.0, 90.0],
         "L2_mm": [100.0, 90.0, 130.0, 100.0]}
PROTOCOL = {"name": "p", "waveform": "cosine", "periods_s": [2.0], "phases": ["T/4", "3T/4"], "cycles": 1}
GAIT_PROTOCOL = {"gait": "gait.csv", "phases": ["0", "T/2"], "cycles": 1}
INLINE_PROTOCOL = {"gait": GAIT, "periods_s": [0.96], "cycles": 1}


def _write(folder, name, raw):
    path = folder / name
    path.write_bytes(raw)
    return str(path)


def toml_file(folder, name, base):
    """A strategy: the path of a TOML file in `folder` holding `base` mutated."""
    return mutated(base).flatmap(lambda data: bytes_of(toml_text(data))).map(lambda raw: _write(folder, name, raw))


def _gait_csv(data):
    """A gait file's CSV for a gait dict, cells as they come (the last row closes the cycle)."""
    def cells(*values):
        return ",".join(v if isinstance(v, str) else repr(v) for v in values)
    t, l1, l2 = (data.get(k, []) for k in ("t_s", "L1_mm", "L2_mm"))
    rows = [cells(*r) for r in zip(*(x if isinstance(x, list) else [x] for x in (t, l1, l2)))]
    first = (l1[0] if isinstance(l1, list) and l1 else 0, l2[0] if isinstance(l2, list) and l2 else 0)
    return (f"# interpolation = {data.get('interpolation', 'linear')}\nt_s,L1_mm,L2_mm\n" + "\n".join(rows)
            + f"\n{cells(data.get('cycle_s', 1.0), *first)}\n")


@st.composite
def gait_csv_text(draw):
    data = draw(mutated(draw(st.sampled_from([GAIT, CUBIC]))))
    text = _gait_csv(data)
    if draw(st.booleans()):   # a cell of its own
        lines = text.splitlines()
        row = draw(st.integers(0, len(lines) - 1))
        lines[row] = lines[row] + "," + draw(st.sampled_from(NUMBER_TEXT))
        text = "\n".join(lines) + "\n"
    return text


def gait_file(folder):
    """A strategy: the path of a gait file (CSV or TOML) in `folder`, hostile."""
    toml = st.sampled_from([GAIT, CUBIC]).flatmap(mutated).map(toml_text).flatmap(bytes_of).map(
        lambda raw: _write(folder, "gait.toml", raw))
    csv = gait_csv_text().flatmap(bytes_of).map(lambda raw: _write(folder, "gait.csv", raw))
    return st.one_of(toml, csv)


@st.composite
def tracking_text(draw):
    """A tracking CSV: Tracker's title line and header, rows of three feet, hostile cells, another delimiter."""
    delimiter = draw(st.sampled_from([",", ",", ";", "\t"]))
    rows = [["t", "x1", "x2", "x3"]] + [[f"{k * 0.2:.1f}", f"{25.8 + k * 0.1:.3f}", f"{40.0 + k * 0.05:.3f}",
                                         f"{54.2 + k * 0.1:.3f}"] for k in range(draw(st.integers(0, 12)))]
    for _ in range(draw(st.integers(0, 4))):
        r = draw(st.integers(0, len(rows) - 1))
        c = draw(st.integers(0, 3))
        rows[r][c] = draw(st.sampled_from(NUMBER_TEXT + NAME_TEXT))
    title = draw(st.sampled_from(["", "feet 1-3\n", "mass A\n"]))
    return title + "\n".join(delimiter.join(r) for r in rows) + "\n"


def tracking_file(folder):
    return tracking_text().flatmap(bytes_of).map(lambda raw: _write(folder, "track.csv", raw))


HEX = (ROOT / "host" / "snailctl" / "firmware" / "snailfw.hex").read_text()


@st.composite
def hex_text(draw):
    """The packaged snailfw.hex with a line damaged, dropped, repeated or added, or cut short."""
    lines = HEX.splitlines()
    for _ in range(draw(st.integers(0, 2))):
        n = draw(st.integers(0, len(lines) - 1))
        how = draw(st.sampled_from(["flip", "drop", "repeat", "far", "type", "cut"]))
        if how == "flip":
            at = draw(st.integers(1, len(lines[n]) - 1))
            lines[n] = lines[n][:at] + draw(st.sampled_from("0F9Az:g ")) + lines[n][at + 1:]
        elif how == "drop":
            del lines[n]
        elif how == "repeat":
            lines.insert(n, lines[n])
        elif how == "far":
            lines.insert(0, ":020000040001F9")   # an extended linear address: 0x10000 on
        elif how == "type":
            lines.insert(n, ":00000007F9")
        else:
            lines = lines[:n]
        if not lines:
            break
    return "\n".join(lines) + "\n"


def hex_file(folder):
    return hex_text().flatmap(bytes_of).map(lambda raw: _write(folder, "fw.hex", raw))


def protocol_file(folder):
    """A protocol TOML in `folder` (beside a good gait.csv its `gait` may name), hostile."""
    def with_gait(raw):
        (folder / "gait.csv").write_text(_gait_csv(GAIT))
        return _write(folder, "protocol.toml", raw)
    return st.sampled_from([PROTOCOL, GAIT_PROTOCOL, INLINE_PROTOCOL]).flatmap(mutated).map(toml_text).flatmap(
        bytes_of).map(with_gait)


def special_paths(folder, big):
    """Paths that are no file of the kind: missing, a folder, a device, too long, a name too long, empty, NUL,
    non-UTF-8, and the files over a size cap (`big`: name -> path)."""
    return st.sampled_from([str(folder / "missing.toml"), str(folder), "/dev/null", "/dev/zero", "", " ",
                            str(folder / ("a" * 5000)), str(folder / ("b" * 300 + ".toml")), str(folder / "x\x00.toml"),
                            str(folder / "\udcff.toml"), str(folder / "no" / "such" / "folder.csv"), *big.values()])


def make_big_files(folder):
    """Files just over each reader's cap, made once (they cost megabytes): name -> path."""
    from snailctl.experiment import protocols, tracking
    from snailctl.gait import gaitfile
    from snailctl.table import calibration
    out = {}
    for name, size in (("big-calibration.toml", calibration.FILE_BYTES_MAX), ("big-gait.csv", gaitfile.FILE_BYTES_MAX),
                       ("big-protocol.toml", protocols.FILE_BYTES_MAX)):
        path = folder / name
        path.write_bytes(b"#" * (size + 1))
        out[name] = str(path)
    rows = folder / "rows-track.csv"
    rows.write_text("t,x1\n" + "".join(f"{k},{k}\n" for k in range(tracking.ROWS_MAX + 1)))
    out["rows-track.csv"] = str(rows)
    knots = folder / "knots-gait.toml"
    n = 100_001
    knots.write_text(f"cycle_s = 1000.0\nt_s = [{', '.join(repr(k * 0.01) for k in range(n))}]\n"
                     f"L1_mm = [{', '.join(['100.0'] * n)}]\nL2_mm = [{', '.join(['100.0'] * n)}]\n")
    out["knots-gait.toml"] = str(knots)
    return out
