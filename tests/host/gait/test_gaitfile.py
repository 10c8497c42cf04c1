"""Gait files: the knots read from TOML and CSV, bad files refused with one sentence, and a built-in gait
exported and read back builds the very same table, byte for byte."""
import numpy as np
import pytest

from snailctl.errors import UsageError
from snailctl.gait import gaitfile
from snailctl.gait.knots import KnotGait
from snailctl.gait.schedule import Gait
from snailctl.model import quasistatic as model
from snailctl.table import build, calibration

CAL = calibration.DEFAULT
GAITS = [Gait("cosine-line", 10.0, phase_s=5.0), Gait("cosine-line", 10.0, phase_s=7.5),
         Gait("cosine-line", 5.0, phase_s=5.0), Gait("cosine-line", 0.92, 34.0, 113.0, 0.46),
         Gait("cosine", 10.0, phase_s=2.5), Gait("cosine", 3.0, 20.0, 100.0, 0.4), Gait("cosine", 0.5, 5.0, 113.0, 0.0)]


@pytest.mark.parametrize("fmt", gaitfile.FORMATS)
@pytest.mark.parametrize("gait", GAITS, ids=lambda g: f"{g.waveform}-T{g.period_s:g}-phi{g.phase_s:g}")
def test_an_exported_gait_read_back_builds_the_same_table_bytes(gait, fmt, tmp_path):
    path = tmp_path / f"gait.{fmt}"
    written = gaitfile.save(gaitfile.export(gait), path)
    read = gaitfile.load(path)
    assert read.times_s == written.times_s and read.l1_mm == written.l1_mm and read.l2_mm == written.l2_mm
    built_in, from_file = build.build_table(gait, CAL), build.build_table(read, CAL)
    assert from_file.to_bytes() == built_in.to_bytes()
    assert from_file.crc32 == built_in.crc32


def test_the_exported_gait_walks_as_the_built_in_one():
    for gait in GAITS:
        exact, knots = model.predict(gait), model.predict(gaitfile.export(gait))
        assert knots.net_mm_per_cycle == pytest.approx(exact.net_mm_per_cycle, abs=0.002 * 2 * gait.amplitude_mm)
        assert knots.pa_mw == pytest.approx(exact.pa_mw, rel=2e-3)


def test_toml_and_csv_give_the_same_gait():
    toml = 'cycle_s = 0.96\nt_s = [0, 0.32, 0.64]\nL1_mm = [81, 145, 81]\nL2_mm = [145, 81, 81]\n'
    csv = "# a comment\nt_s,L1_mm,L2_mm\n0,81,145\n0.32,145,81\n0.64,81,81\n0.96,81,145\n"
    a, b = gaitfile.parse(toml, "toml", "a.toml"), gaitfile.parse(csv, "csv", "b.csv")
    assert (a.times_s, a.l1_mm, a.l2_mm, a.cycle_s, a.interpolation) == \
        (b.times_s, b.l1_mm, b.l2_mm, b.cycle_s, b.interpolation) == \
        ((0.0, 0.32, 0.64), (81.0, 145.0, 81.0), (145.0, 81.0, 81.0), 0.96, "linear")
    cubic = gaitfile.parse("# interpolation = cubic\n" + csv, "csv", "c.csv")
    assert cubic.interpolation == "cubic"


BAD_TOML = [
    ("cycle_s = 1\nt_s = [0, 0.5]\nL1_mm = [80, 90]\n", "g.toml: L2_mm is missing."),
    ("cycle_s = 1\nt_s = [0, 0.5]\nL1_mm = [80, 90]\nL2_mm = [80]\n",
     "g.toml: every knot needs a time, L1 and L2 (2 times, 2 L1, 1 L2)."),
    ("cycle_s = 1\nt_s = [0.1, 0.5]\nL1_mm = [80, 90]\nL2_mm = [80, 90]\n", "g.toml: the first knot must be at 0 s"),
    ("cycle_s = 1\nt_s = [0, 0.5, 0.4]\nL1_mm = [80, 90, 80]\nL2_mm = [80, 90, 80]\n",
     "g.toml: the knots' times must increase from 0 s and stay below the cycle (1 s)."),
    ("cycle_s = 1\nt_s = [0, 1]\nL1_mm = [80, 90]\nL2_mm = [80, 90]\n", "stay below the cycle (1 s)."),
    ("cycle_s = 0\nt_s = [0, 0.5]\nL1_mm = [80, 90]\nL2_mm = [80, 90]\n", "g.toml: the cycle must be from 0.04 s to 1310.7 s"),
    ("cycle_s = 1\nt_s = [0, 0.5]\nL1_mm = [80, -90]\nL2_mm = [80, 90]\n",
     "g.toml: L1 must lie above 0 mm and at most 10000 mm, not -90 mm at 0.5 s."),
    ("cycle_s = 1\nt_s = [0, 0.5]\nL1_mm = [80, 'x']\nL2_mm = [80, 90]\n", "g.toml: L1 must be numbers."),
    ("cycle_s = 1\nt_s = [0, 0.5]\nL1_mm = [80, nan]\nL2_mm = [80, 90]\n", "g.toml: L1 must be finite numbers."),
    ("cycle_s = 1\nt_s = [0]\nL1_mm = [80]\nL2_mm = [80]\n", "g.toml: a gait needs 2 to 10000 knots, not 1."),
    ("cycle_s = 1\ninterpolation = 'spline'\nt_s = [0, 0.5]\nL1_mm = [80, 90]\nL2_mm = [80, 90]\n",
     "g.toml: the interpolation must be linear or cubic, not 'spline'."),
    ("cycle_s = 1\nphase = 2\nt_s = [0, 0.5]\nL1_mm = [80, 90]\nL2_mm = [80, 90]\n", "g.toml: unknown key 'phase'"),
    ("cycle_s = [1\n", "g.toml is not valid TOML"),
]
BAD_CSV = [
    ("t,L1,L2\n0,80,80\n0.5,90,90\n1,80,80\n", "g.csv: the header must be t_s,L1_mm,L2_mm, not t,L1,L2."),
    ("t_s,L1_mm,L2_mm\n0,80,80\n0.5,90\n1,80,80\n", "g.csv, line 3: a row has 3 numbers (t_s, L1_mm, L2_mm), not 2."),
    ("t_s,L1_mm,L2_mm\n0,80,80\n0.5,9O,90\n1,80,80\n", "g.csv, line 3: '9O' is not a number."),
    ("t_s,L1_mm,L2_mm\n0,80,80\n0.5,90,90\n1,80,81\n", "g.csv: the last row (t_s = 1, the cycle's end) must repeat"),
    ("t_s,L1_mm,L2_mm\n0,80,80\n1,80,80\n", "g.csv: a gait CSV needs its header and at least 3 rows"),
]


@pytest.mark.parametrize("text, sentence", BAD_TOML + BAD_CSV)
def test_a_bad_gait_file_is_one_sentence(text, sentence):
    fmt = "csv" if sentence.startswith("g.csv") else "toml"
    with pytest.raises(UsageError) as e:
        gaitfile.parse(text, fmt, f"g.{fmt}")
    assert sentence in str(e.value) and str(e.value).endswith(".") and "\n" not in str(e.value)


def test_loading_refuses_missing_binary_and_unknown_files(tmp_path):
    with pytest.raises(UsageError, match="cannot read the gait file .*nope.toml: No such file or directory."):
        gaitfile.load(tmp_path / "nope.toml")
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(UsageError, match=r"is not UTF-8 text \(byte \d+\)\."):
        gaitfile.load(tmp_path / "bin.csv")
    with pytest.raises(UsageError, match="a gait file is .toml or .csv, not .*gait.json."):
        gaitfile.load(tmp_path / "gait.json")


def test_only_a_built_in_gait_is_exported():
    knots = KnotGait((0.0, 0.5), (80.0, 90.0), (80.0, 90.0), 1.0)
    with pytest.raises(UsageError, match="only a built-in gait"):
        gaitfile.export(knots)


def test_a_gait_from_json_is_the_gait_stored():
    knots = KnotGait((0.0, 0.5), (80.0, 90.0), (85.0, 95.0), 1.0, "cubic", "x.toml")
    from dataclasses import asdict
    back = gaitfile.from_json(asdict(knots))
    assert back.as_dict() == knots.as_dict()
    assert gaitfile.from_json(asdict(GAITS[0])) == GAITS[0]
    assert np.array_equal(back.lengths([0.25])[0], knots.lengths([0.25])[0])
