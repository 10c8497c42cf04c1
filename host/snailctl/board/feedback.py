"""Slip feedback for a run: the FEEDBACK request a plan needs (made and checked before a port opens), and what the
board's detector and controller did, cycle by cycle, as the host polled it. No printing.

The board does the work (protocol/PROTOCOL.md, "Slip detection and feedback"): each cycle it integrates its
accelerometer over the window in which the quasi-static model says the body moves, compares the body's measured
travel with the predicted one, and in mode adapt changes the phase step. The host only tells it the window, the
travel, the thresholds and the step range: the fastest step is the one at which the table still keeps each servo
within its calibrated max_mm_s (snailctl.table.live.advance_max), so the feedback never outruns the servos.
"""
import math
from dataclasses import dataclass, field

from snailctl.errors import UsageError
from snailctl.gait.schedule import is_knot_gait
from snailctl.model import slip
from snailctl.table import live as table_live
from snailctl.wire import defs as P
from snailctl.wire import table as wire_table
from snailctl.wire.defs import FRAME_S

MODES = {"slip": P.FB_MODE_ADAPT, "detect": P.FB_MODE_DETECT}
# The controller's two numbers, from 40-cycle runs over five floors x 8 noise seeds (bench/feedback_vs_open_loop.py,
# docs/feedback.md): when the walk does not slip it speeds up by GAIN_PER_MM x TARGET_MM a cycle (0.3 %), while the
# estimate's noise (0.8-1.2 mm a cycle) random-walks it by GAIN_PER_MM x that; a larger target lets the walk slip
# more (the estimate sees two thirds of the slip), a smaller one or a smaller gain leaves it short of the knee in
# 40 cycles.
TARGET_MM = 0.15          # the slip a cycle the controller aims at: a quarter percent of the cosine-line's 58 mm
EVENT_MM = 3.0            # a cycle short by more than this counts as a slip event: about 3 sigma of the noise
GAIN_PER_MM = 0.02        # the step's relative change a cycle per mm of slip error (2 % a mm)
SLOWEST_FRACTION = 4      # the controller never slows below a quarter of the plan's speed
MM_MAX = 16.0             # --slip-target / --slip-event at most (the controller's error clamp)


@dataclass(frozen=True)
class FeedbackPlan:
    """The FEEDBACK request's fields for a plan, and what they came from."""

    mode: int
    window: slip.BodyWindow
    fields: dict = field(hash=False)

    @property
    def adapts(self):
        return self.mode == P.FB_MODE_ADAPT


def _mm(name, field_name, value, low):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not low <= value <= MM_MAX:
        raise UsageError(f"the {name} must be a number of mm from {low:g} to {MM_MAX:g}, not {value!r}.", field_name)
    return float(value)


def make(the_plan, robot=None, mode="slip", target_mm=TARGET_MM, event_mm=EVENT_MM):
    """The FeedbackPlan for `the_plan` (its table and calibration) with the body's window predicted on `robot` (the
    host's idea of the robot: only which feet hold matters; None: the paper's); UsageError for a mode, threshold or
    gait it cannot serve."""
    if mode not in MODES:
        raise UsageError(f"the feedback must be one of {', '.join(MODES)}, not {mode!r}.", "feedback")
    target = _mm("slip target", "target_mm", target_mm, 0.0)
    event = _mm("slip event threshold", "event_mm", event_mm, 0.001)
    table, calibration = the_plan.table, the_plan.calibration
    window = slip.body_window(table, calibration, robot)
    travel_um = round(window.travel_mm * 1000)
    if not 0 < abs(travel_um) <= P.FB_TRAVEL_MAX_UM:
        raise UsageError(f"the body travels {window.travel_mm:.3f} mm a cycle in this gait, outside what the detector "
                         f"takes (0 to {P.FB_TRAVEL_MAX_UM / 1000:g} mm either way).", "feedback")
    fastest = [table_live.advance_max(table, calibration, ch) for ch in (0, 1)]
    fastest = [a for a in fastest if a is not None]
    step_max = min([wire_table.step_max(table.samples)] + fastest)
    step_max = max(step_max, table.step)       # the plan itself was checked against the speed limit
    step_min = max(wire_table.step_min(table.samples), table.step // SLOWEST_FRACTION)
    fields = dict(mode=MODES[mode], window_start=round(window.start * 65536) % 65536,
                  window_end=round(window.end * 65536) % 65536, travel_um=travel_um, event_um=round(event * 1000),
                  target_um=round(target * 1000), gain=round(GAIN_PER_MM * 65536), step_min=step_min,
                  step_max=step_max)
    if fields["window_start"] == fields["window_end"]:
        raise UsageError("the body's window in this gait is too short for the detector.", "feedback")
    return FeedbackPlan(MODES[mode], window, fields)


def cycle_per_period(gait):
    """A cycle in periods: 1.5 for cosine-line (cosine for T, hold T/2), 1 for cosine and for a gait file (its
    period is its cycle)."""
    return 1.0 if is_knot_gait(gait) else gait.cycle_s / gait.period_s


@dataclass(frozen=True)
class CycleRecord:
    """One evaluated cycle as the host read it: the board's count of cycles evaluated, the period it then played,
    the slip estimate (mm, + short) and whether it was a slip event."""

    cycle: int
    board_time_s: float
    period_s: float
    slip_mm: float
    event: bool

    def as_dict(self):
        return {"cycle": self.cycle, "board_time_s": self.board_time_s, "period_s": self.period_s,
                "slip_mm": self.slip_mm, "event": self.event}


class Watcher:
    """Reads FEEDBACK_STATUS as a run goes and keeps one CycleRecord per cycle the board evaluated (a cycle the host
    polled too late for keeps only its count: `missed`)."""

    def __init__(self, table, cycle_per_period=1.0):
        self.table, self.cycle_per_period = table, cycle_per_period   # cosine-line: a cycle is 1.5 periods
        self.cycles = []
        self.missed = 0
        self.last = None

    def cycle_s(self):
        """The cycle the board plays now (the plan's before the first poll)."""
        step = (self.last or {}).get("step") or self.table.step
        return self.table.wrap / step * FRAME_S

    def poll(self, board, board_time_s):
        """Read FEEDBACK_STATUS; a CycleRecord for a newly evaluated cycle."""
        st = board.feedback_status()
        seen = self.cycles[-1].cycle if self.cycles else 0
        if st["cycles"] > seen:
            self.missed += st["cycles"] - seen - 1
            prev_events = self.last["slip_events"] if self.last else 0
            self.cycles.append(CycleRecord(
                cycle=st["cycles"], board_time_s=board_time_s,
                period_s=self.table.wrap / max(1, st["step"]) * FRAME_S / self.cycle_per_period,
                slip_mm=st["last_slip_um"] / 1000, event=st["slip_events"] > prev_events))
        self.last = st
        return st

    def summary(self):
        """The run's feedback, as --json gives it: slip events and mm (the board's own sums) and the period played
        at the end."""
        st = self.last or {}
        return {"slip_events": st.get("slip_events", 0), "slip_mm": st.get("slip_um", 0) / 1000,
                "period_s": self.cycle_s() / self.cycle_per_period, "cycles_evaluated": st.get("cycles", 0),
                "cycles_missed": self.missed}
