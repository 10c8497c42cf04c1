"""Motion from what a board did: the model's prediction over the frames it played, its simulated feet, and
its measured pulses back through the calibration into L1, L2, then the model."""
from dataclasses import dataclass

import numpy as np

from snailctl.model import quasistatic as model
from snailctl.table import build
from snailctl.wire.defs import FRAME_S, TICKS_PER_US


@dataclass(frozen=True)
class Motion:
    """A run's motion in mm: the model's over the frames played, and what the board showed of it (the
    simulated feet on snailsim://, the pulses measured on an emulated board's pins), None where it showed none."""

    predicted_mm: float
    predicted_mm_s: float
    simulated_mm: float = None
    simulated_feet_mm: tuple = None
    measured_mm: float = None
    measured_feet_mm: tuple = None

    def as_dict(self):
        out = {"predicted_mm": self.predicted_mm, "predicted_mm_s": self.predicted_mm_s}
        if self.simulated_mm is not None:
            out.update(simulated_mm=self.simulated_mm, simulated_feet_mm=list(self.simulated_feet_mm))
        if self.measured_mm is not None:
            out.update(measured_mm=self.measured_mm, measured_feet_mm=list(self.measured_feet_mm))
        return out


def run_motion(plan, record):
    """The Motion of a run of `plan` (snailctl.table.build.Plan) from what the board did: `record` is any
    object with these fields (snailctl.board.session.RunRecord is one; model/ imports no board code):

    cycles_done, frame_in_cycle   the whole cycles played, and the frames of the next a stop cut short;
    feet_mm    a simulated robot's feet, ((x1, x2, x3) when playback began or None, (x1, x2, x3) at the end),
               or None: the simulated motion is theirs;
    pulses     the (tail, head) ticks of every frame from START on, or None: where no feet are simulated the
               measured motion is theirs from the end of the ramp, through the plan's calibration and the model."""
    pred = model.predict(plan.gait)
    out = {"predicted_mm": predicted_displacement_mm(plan.gait, record.cycles_done, record.frame_in_cycle),
           "predicted_mm_s": pred.va_mm_s}
    if record.feet_mm is not None:
        start, end = record.feet_mm
        if start is not None:
            moved = tuple(float(b - a) for a, b in zip(start, end))
            out.update(simulated_feet_mm=moved, simulated_mm=sum(moved) / 3)
    elif record.pulses is not None:
        first = playback_start(record.pulses, plan.table)
        if first is not None:
            out["measured_mm"], out["measured_feet_mm"] = displacement_mm(record.pulses[first:], plan.calibration)
    return Motion(**out)


def lengths_mm(ticks, calibration):
    """(L1, L2) in mm for an (N, 2) array of pulses in ticks."""
    ticks = np.asarray(ticks, dtype=float).reshape(-1, 2)
    return (calibration.us_to_mm(0, ticks[:, 0] / TICKS_PER_US),
            calibration.us_to_mm(1, ticks[:, 1] / TICKS_PER_US))


def displacement_mm(ticks, calibration):
    """(the robot's net displacement, the three feet's) in mm over a series of per-frame pulses."""
    x = model.feet_from_lengths(*lengths_mm(ticks, calibration))
    feet = tuple(float(xi[-1] - xi[0]) for xi in x)
    return sum(feet) / 3, feet


def playback_start(ticks, table):
    """The index of the first frame of playback in pulses measured from START: where the ramp reached
    the table's first setpoint (None if it never did)."""
    first = build.first_setpoint(table)
    hits = np.flatnonzero(np.all(np.asarray(ticks).reshape(-1, 2) == first, axis=1))
    return int(hits[0]) if hits.size else None


def predicted_displacement_mm(gait, cycles, frames=0):
    """The model's net displacement in mm after `cycles` whole cycles and `frames` more 20 ms frames of the
    next one, from phase 0 (the whole cycles exactly, the part cycle from the schedule sampled a frame apart,
    as the board plays it)."""
    whole = model.predict(gait).net_mm_per_cycle * cycles
    if frames < 1:
        return whole
    L1, L2 = gait.lengths(np.arange(int(frames) + 1) * FRAME_S)
    return whole + sum(float(x[-1] - x[0]) for x in model.feet_from_lengths(L1, L2)) / 3
