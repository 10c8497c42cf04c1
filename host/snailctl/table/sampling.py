"""The table's samples: the exact pulses a gait asks for at uniform phases, and their pre-corrected knots.

Samples: f_k = 8 * exact_ticks(t_k) (1/8 tick), t_k = k * cycle / N; each knot is pre-corrected
by a sixteenth of the cyclic second difference, s_k = round(f_k - (f_{k-1} - 2 f_k + f_{k+1}) / 16),
which centres the linear interpolation's error (f'' h^2 / 8 at mid-interval) around zero.
"""
import numpy as np

from snailctl.wire import defs as P
from snailctl.wire.defs import TICKS_PER_US


def exact_ticks(gait, calibration, t):
    """(ticks0, ticks1): the exact (float) pulses in ticks the schedule asks for at times t (s)."""
    L1, L2 = gait.lengths(t)
    return (TICKS_PER_US * calibration.mm_to_us(0, L1), TICKS_PER_US * calibration.mm_to_us(1, L2))


def knots(exact, corrected=True):
    """Table samples (1/8 tick) for exact pulses in ticks at uniform phases: pre-corrected (unless a polyline
    with its knots where it is: `corrected` False), rounded, in range."""
    f = P.TABLE_SAMPLE_UNITS_PER_TICK * np.asarray(exact, dtype=float)
    s = np.rint(f - (np.roll(f, 1) - 2 * f + np.roll(f, -1)) / 16 if corrected else f)
    return tuple(int(v) for v in np.clip(s, 0, P.TABLE_SAMPLE_MAX))
