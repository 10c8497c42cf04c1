"""Motion from measured pulses: pulse widths back through the calibration into L1, L2, then the model."""
import numpy as np

from snailctl.model import quasistatic as model
from snailctl.table import build
from snailctl.wire.defs import FRAME_S, TICKS_PER_US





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
