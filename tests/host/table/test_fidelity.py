"""The table plays a gait from knots within knot_table.TOLERANCE_US, or the host says in one sentence how
many samples the gait would need (and never smooths it silently)."""
import numpy as np
import pytest

from snailctl.errors import UsageError
from snailctl.gait import gaitfile
from snailctl.gait.knots import KnotGait
from snailctl.gait.schedule import Gait
from snailctl.table import build, calibration, fidelity as knot_table, player
from snailctl.wire.defs import TICKS_PER_US

CAL = calibration.DEFAULT


def played_us(table, t_over_cycle):
    """The firmware player's pulse (us, rounded to a tick as it emits it) at cycle fractions."""
    n = len(table.ch0)
    pos = (np.asarray(t_over_cycle) * n * (1 << 24)).astype(np.int64)
    return np.array([[player.pulse_at(s, int(p)) for s in (table.ch0, table.ch1)] for p in pos]) / TICKS_PER_US


def exact_us(gait, t):
    L1, L2 = gait.lengths(t)
    return np.column_stack([CAL.mm_to_us(0, L1), CAL.mm_to_us(1, L2)])


def test_a_gait_with_its_corners_on_the_samples_is_played_to_the_tick():
    t = np.array([0, 40, 80]) * (0.96 / 120)
    gait = KnotGait(tuple(t), (81.0, 145.0, 81.0), (145.0, 81.0, 81.0), 0.96)
    table = build.build_table(gait, CAL)
    fractions = np.linspace(0, 1, 2001)[:-1]
    miss = np.abs(played_us(table, fractions) - exact_us(gait, fractions * gait.cycle_s)).max()
    assert miss <= (0.5 + 1 / 16) / TICKS_PER_US + 1e-9   # the samples' and the pulse's rounding, nothing more
    assert knot_table.check_fidelity(gait, CAL, table) <= 1 / 16


@pytest.mark.parametrize("gait", [Gait("cosine-line", 10.0, phase_s=5.0), Gait("cosine", 0.5, 5.0, 113.0, 0.1)])
def test_an_exported_gait_is_played_within_the_tolerance(gait):
    knots = gaitfile.export(gait)
    table = build.build_table(knots, CAL)
    fractions = np.linspace(0, 1, 5001)[:-1]
    miss = np.abs(played_us(table, fractions) - exact_us(knots, fractions * knots.cycle_s)).max()
    assert miss <= knot_table.TOLERANCE_US + 0.5 / TICKS_PER_US


def test_a_gait_too_sharp_for_the_table_is_refused_with_the_samples_it_needs():
    gait = KnotGait((0.0, 0.33, 0.66), (80.0, 80.0, 140.0), (140.0, 80.0, 80.0), 1.0, source="sharp.toml")
    with pytest.raises(UsageError) as e:
        build.build_table(gait, CAL)
    text = str(e.value)
    assert text.startswith("the gait in sharp.toml needs about 1920 samples per channel to be played within 1 us, "
                           "but the table holds 120 (with them it would miss by ")
    assert text.endswith("us): put its corners at multiples of the cycle / 120 (0.008333 s) or round them off.")
    # the number is the fewest (of 120 x 2^k) that would do
    assert knot_table.miss_us(gait, CAL, knot_table._ideal_samples(gait, CAL, 1920)) <= knot_table.TOLERANCE_US
    assert knot_table.miss_us(gait, CAL, knot_table._ideal_samples(gait, CAL, 960)) > knot_table.TOLERANCE_US


def test_a_file_gait_leaving_the_limits_or_too_fast_is_refused():
    wide = KnotGait((0.0, 0.5), (70.0, 140.0), (100.0, 100.0), 1.0, source="wide.toml")
    with pytest.raises(UsageError, match=r"the tail servo would need 640 us at L1 = 70 mm \(t = 0.00 s\), "
                                         r"160 us below its 800 us limit."):
        build.build_table(wide, CAL)
    fast = KnotGait((0.0, 0.125), (80.0, 140.0), (100.0, 100.0), 1.0, source="fast.toml")
    with pytest.raises(UsageError, match=r"the tail servo would have to move L1 at 480 mm/s in fast.toml, faster "
                                         r"than its 200 mm/s limit \(max_mm_s in the calibration\): use a cycle of "
                                         r"at least 2.4 s, or --ignore-speed-limit to try it anyway."):
        build.make_plan(fast, CAL)
    assert build.make_plan(fast.with_cycle(2.4), CAL).table is not None
