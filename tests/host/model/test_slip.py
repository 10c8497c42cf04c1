"""The body's window and travel (what the slip detector is told) against the paper's closed form, and the fastest
period without slip against a plain scan of the same dynamic model.

The paper (section III): cosine-line, each length L = B + A cos(2 pi t / T) for T, then held at A + B for T / 2;
the cycle is 1.5 T. At phase T/2 the head's cosine starts when the tail's is half done. With three equal feet only
one foot can slide against the two others: while one length moves alone its outer foot slides and the body rests;
while both move (tail in [T/2, T], head in [0, T/2] of its own) L1 + L2 = 2B stays constant, so feet 1 and 3 hold and
the body slides by the tail's stroke, 2A forward (the mean speed 4A/3T of the paper, times the cycle 1.5 T). At phase
T the two strokes overlap in [0, T/2] of the cycle instead, and the body travels -2A.
"""
import pytest

from snailctl.errors import UsageError
from snailctl.gait.schedule import Gait
from snailctl.model import slip
from snailctl.model import robot as robots
from snailctl.table import build
from snailctl.table import calibration as calib
from snailctl.wire import defs as P

A, B = 29.0, 113.0
FRAME_OF_CYCLE = 1 / slip.WINDOW_POINTS
SAMPLES = P.TABLE_SAMPLES_MAX    # a table's samples a cycle (build_table's default)


def _table(period_s, phase_s, waveform="cosine-line"):
    gait = Gait(waveform, period_s, A, B, phase_s)
    return build.make_plan(gait, calib.DEFAULT, 1, ignore_speed_limit=True).table


@pytest.mark.parametrize("robot", [None, "slippery"])
def test_forward_window_is_the_middle_third_and_travel_two_amplitudes(robot):
    w = slip.body_window(_table(10.0, 5.0), calib.DEFAULT, None if robot is None else robots.load(robot))
    # the table's samples are 1/SAMPLES of a cycle apart; the window's edges are where the strokes meet
    assert w.start == pytest.approx(1 / 3, abs=2 / SAMPLES)
    assert w.end == pytest.approx(2 / 3, abs=2 / SAMPLES)
    assert w.travel_mm == pytest.approx(2 * A, abs=0.1)   # the table's linear samples cut the cosine's ends
    assert w.rest_fraction == pytest.approx(2 / 3, abs=3 / SAMPLES)


def test_backward_window_is_the_first_third_and_travel_minus_two_amplitudes():
    w = slip.body_window(_table(10.0, 10.0), calib.DEFAULT, None)
    assert w.start == pytest.approx(0.0, abs=2 / SAMPLES) or w.start == pytest.approx(1.0, abs=2 / SAMPLES)
    assert w.end == pytest.approx(1 / 3, abs=2 / SAMPLES)
    assert w.travel_mm == pytest.approx(-2 * A, abs=0.1)


def test_the_window_does_not_depend_on_the_period():
    """Quasi-static: the window is a fraction of the cycle, whatever the period."""
    slow = slip.body_window(_table(10.0, 5.0), calib.DEFAULT, None)
    fast = slip.body_window(_table(1.0, 0.5), calib.DEFAULT, None)
    assert (slow.start, slow.end) == pytest.approx((fast.start, fast.end), abs=FRAME_OF_CYCLE)
    assert slow.travel_mm == pytest.approx(fast.travel_mm, abs=0.05)


def test_a_gait_that_walks_nowhere_is_refused():
    """Pure cosine at phase 0: both lengths move together, the body never moves (the paper: it goes nowhere)."""
    with pytest.raises(UsageError, match="does not move"):
        slip.body_window(_table(10.0, 0.0, "cosine"), calib.DEFAULT, None)


def test_played_slip_is_zero_when_slow_and_grows_when_inertia_wins():
    rob = robots.load("slippery")
    (slow, travel), (fast, _) = slip.played_slips([Gait("cosine-line", T, A, B, T / 2) for T in (3.0, 1.0)],
                                                  calib.DEFAULT, rob)
    assert travel == pytest.approx(2 * A, abs=0.2)   # the massless robot on the played pulses: Eq. 3's 2A
    assert abs(slow) < 0.01
    assert fast > 2.0


def test_fastest_without_slip_finds_the_onset_of_a_known_slip_curve(monkeypatch):
    """The search against a slip curve whose onset is known in closed form: 0 above T0, growing linearly below it."""
    T0 = 1.2437

    def curve(gaits, calibration, robot):
        return [(max(0.0, 20.0 * (T0 - g.period_s)), 58.0) for g in gaits]
    monkeypatch.setattr(slip, "played_slips", curve)
    found = slip.fastest_without_slip(Gait("cosine-line", 1.5, A, B, 0.75), None, 0.6, 3.0)
    onset = T0 - slip.SLIP_THRESHOLD_MM / 20.0
    fine_step = (3.0 / 0.6) ** (1 / (slip.GRID_POINTS - 1) ** 2)    # the second grid's ratio between neighbours
    # the chord of a convex curve crosses the threshold after it: at the onset or within one step of the fine grid
    assert onset <= found <= onset * fine_step


def test_fastest_without_slip_refuses_a_gait_that_always_slips():
    rob = robots.load("slippery")
    with pytest.raises(UsageError, match="slips"):
        slip.fastest_without_slip(Gait("cosine-line", 0.9, A, B, 0.45), rob, 0.85, 0.95, grid=2)
