"""What the bench shows, without I/O: one frame's state from the board's STATUS and its observer, the changes
from one state to the next, and the Va(phase) curve with its operating point.

The feet come from the simulated robot where the board simulates one (snailsim://); elsewhere (the emulated
firmware, a real board) from the pulses, through the calibration's inverse (us_to_mm) and the paper's
quasi-static model, frame by frame (ModelFeet): what the robot would do if its feet behaved as the model says.
"""
import math

from snailctl.model import quasistatic
from snailctl.simboard.servo import Feet
from snailctl.wire.defs import FRAME_S, Imu, State

CURVE_POINTS = 48          # the Va(phase) curve: points over one cycle
STATE_NAMES = {int(s): s.name for s in State}
IMU_NAMES = {int(s): s.name for s in Imu}
US_PER_TICK = 0.5


class ModelFeet:
    """The feet from the pulses a board plays (module docstring); the first pulses seen put x2 at 0."""

    def __init__(self, calibration):
        self.calibration = calibration
        self._feet = None

    def add(self, tail_us, head_us):
        """One frame's pulses (None or 0: no pulse, the servo does not move); the feet (x1, x2, x3) in mm, or None
        before any pulse."""
        if not tail_us or not head_us:
            return None if self._feet is None else self._feet.positions_mm()
        l1 = float(self.calibration.us_to_mm(0, tail_us))
        l2 = float(self.calibration.us_to_mm(1, head_us))
        if self._feet is None:
            self._feet = Feet(l1, l2)
        else:
            self._feet.add(l1, l2)
        return self._feet.positions_mm()


def lengths_mm(calibration, tail_us, head_us):
    """(L1, L2) in mm the calibration gives for the pulses, or None while the board sends none."""
    if not tail_us or not head_us:
        return None
    return [round(float(calibration.us_to_mm(0, tail_us)), 3), round(float(calibration.us_to_mm(1, head_us)), 3)]


def frame_state(status, board_time_s, pulses_us, feet_mm, feet_source, calibration):
    """The state fields of one frame (JSON-ready, finite): the board's, its pulses, the lengths and the feet."""
    tail_us, head_us = pulses_us if pulses_us is not None else (None, None)
    return {
        "board_time_s": round(float(board_time_s), 4),
        "state": STATE_NAMES.get(status["state"], str(status["state"])),
        "faults": int(status["faults"]),
        "cycles_done": int(status["cycles_done"]),
        "frame_in_cycle": int(status["frame_in_cycle"]),
        "frames_ok": int(status["frames_ok"]),
        "imu": IMU_NAMES.get(status["imu"], str(status["imu"])),
        "slip_events": int(status["slip_events"]),
        "slip_mm": status["slip_um"] / 1000,
        "pulses_us": None if tail_us is None else [float(tail_us), float(head_us)],
        "lengths_mm": lengths_mm(calibration, tail_us, head_us),
        "feet_mm": None if feet_mm is None else [round(float(x), 3) for x in feet_mm],
        "feet_source": feet_source,
    }


def status_pulses_us(status):
    """The pulses (tail, head) in us that STATUS reports, or None while the board sends none."""
    tail, head = status["ch0_ticks"] * US_PER_TICK, status["ch1_ticks"] * US_PER_TICK
    return None if not tail or not head else (tail, head)


def changes(old, new):
    """The fields of `new` that differ from `old` (a whole field when any of it changed)."""
    return {key: value for key, value in new.items() if old.get(key, object()) != value}


def va_curve(gait, points=CURVE_POINTS):
    """The model's mean speed Va at `points` phases over one cycle of `gait`: {"phase_s": [...], "va_mm_s": [...]}."""
    predictions = quasistatic.sweep(gait, points)
    return {"phase_s": [round(p.phase_s, 4) for p in predictions],
            "va_mm_s": [round(p.va_mm_s, 4) if math.isfinite(p.va_mm_s) else 0.0 for p in predictions]}


FRAMES_PER_S = round(1 / FRAME_S)
