"""Video-tracking exports (Tracker, Kinovea) read into foot trajectories in mm and s, or one sentence."""
import pytest

from snailctl.errors import UsageError
from snailctl.experiment import tracking

TRACKER = """mass A
t,x1,x2,x3
0.0,1.0,8.0,15.0
0.5,1.5,8.0,15.5
1.0,2.0,,16.0
1.5,2.5,9.0,16.5
"""
KINOVEA = '''"Time (ms)";"Tail X";"Middle X";"Head X"
0;10,5;80;150
500;11;80,5;150
1000;12,5;81;152
'''
FEET = {1: "x1", 2: "x2", 3: "x3"}


def test_a_tracker_export_with_a_title_line_and_an_untracked_frame():
    traj = tracking.parse(TRACKER, "a.csv", foot_columns=FEET, unit="cm")
    assert traj.t_s == [0.0, 0.5, 1.0, 1.5]
    assert traj.x_mm == {1: [10.0, 15.0, 20.0, 25.0], 2: [80.0, 80.0, None, 90.0], 3: [150.0, 155.0, 160.0, 165.0]}
    assert traj.displacement_mm() == pytest.approx((15 + 10 + 15) / 3)
    assert list(traj.rows())[2] == (1.0, (20.0, None, 160.0))
    assert traj.source_text == TRACKER and traj.columns["foot2"] == "x2" and traj.columns["unit"] == "cm"


def test_a_kinovea_export_with_semicolons_decimal_commas_and_milliseconds():
    traj = tracking.parse(KINOVEA, "k.csv", time_column="Time (ms)", time_unit="ms",
                          foot_columns={1: "Tail X", 2: "Middle X", 3: "Head X"})
    assert traj.t_s == [0.0, 0.5, 1.0]
    assert traj.x_mm[1] == [10.5, 11.0, 12.5] and traj.x_mm[2] == [80.0, 80.5, 81.0]
    assert traj.displacement_mm() == pytest.approx((2.0 + 1.0 + 2.0) / 3)


def test_one_tracked_foot_is_enough_and_reverse_flips_the_axis():
    traj = tracking.parse(TRACKER, "a.csv", foot_columns={3: "x3"}, unit="m", reverse=True)
    assert sorted(traj.x_mm) == [3] and traj.x_mm[3][0] == -15000.0
    assert traj.displacement_mm() == pytest.approx(-1500.0)


@pytest.mark.parametrize("text, options, fragment", [
    (TRACKER, {"foot_columns": {}}, "name at least one tracked foot's column (--foot1, --foot2, --foot3)."),
    (TRACKER, {"time_column": "time"}, "a.csv has no column 'time' (choose the time column with --time)."),
    (TRACKER, {"foot_columns": {1: "y"}}, "a.csv has no column 'y' for foot 1 (its columns: t, x1, x2, x3)."),
    ("t,x1\n0,1\n0.5,abc\n", {"foot_columns": {1: "x1"}}, "a.csv, line 3: expected numbers in the time and feet"),
    ("t,x1\n0,1\n0,2\n", {"foot_columns": {1: "x1"}}, "a.csv, line 3: the time 0 s does not follow 0 s."),
    ("t,x1\n0,1\n", {"foot_columns": {1: "x1"}}, "a.csv has fewer than 2 rows of data after its header."),
    ("t,x1,x3\n0,5,1\n1,6,2\n", {"foot_columns": {1: "x1", 3: "x3"}},
     "in a.csv foot 1 starts at 5 mm, not behind foot 3 at 1 mm: positions must grow from tail to head"),
    (TRACKER, {"foot_columns": FEET, "unit": "px"}, "unknown length unit 'px': use one of mm, cm, m, in."),
])
def test_bad_exports_are_one_sentence(text, options, fragment):
    options = {"foot_columns": FEET, **options}
    with pytest.raises(UsageError) as e:
        tracking.parse(text, "a.csv", **options)
    assert fragment in str(e.value)


def test_a_foot_seen_once_has_no_displacement():
    traj = tracking.parse("t,x1,x2\n0,1,\n1,2,5\n", "a.csv", foot_columns={1: "x1", 2: "x2"})
    with pytest.raises(UsageError, match=r"foot 2 \(x2\) is tracked in fewer than 2 frames of a.csv"):
        traj.displacement_mm()


def test_the_example_in_docs_reads(tmp_path):
    from tests.support.paths import ROOT
    traj = tracking.load(ROOT / "docs/examples/tracker-fig8-half-period.csv", foot_columns=FEET, unit="cm")
    assert len(traj.t_s) == 151 and traj.t_s[-1] == 30.0
    assert 100 < traj.displacement_mm() < 116   # two cycles at phi = T/2 walk 2 * 2A = 116 mm, less the slip


def test_a_missing_or_binary_file(tmp_path):
    with pytest.raises(UsageError, match="cannot read the tracking file /nonexistent.csv"):
        tracking.load("/nonexistent.csv", foot_columns=FEET)
    (tmp_path / "b.csv").write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(UsageError, match="is not UTF-8 text"):
        tracking.load(tmp_path / "b.csv", foot_columns=FEET)
