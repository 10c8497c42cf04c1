"""What the host tells FEEDBACK for a table, from the quasi-static model (which needs no friction values):
the tail phase window in which the body moves, and how far it moves over it. The tests' and bench/'s own
derivation, from the table the board plays (snailctl.table.player's pulses) and snailctl.model.quasistatic."""
import numpy as np

from snailctl.model import quasistatic
from snailctl.table.player import SHIFT
from snailctl.wire.defs import TABLE_PHASE_FRAC_BITS

POINTS = 8192   # phases over the cycle


def body_path_mm(table, calibration, points=POINTS):
    """The quasi-static body (foot 2) position over one cycle of the table at `points` + 1 tail phases
    (the cycle closed), starting at 0."""
    wrap = table.samples << TABLE_PHASE_FRAC_BITS
    pos = np.arange(points + 1, dtype=np.int64) * wrap // points
    pos[-1] = 0
    lengths = [calibration.us_to_mm(ch, _pulses(samples, pos) / 2) for ch, samples in enumerate((table.ch0, table.ch1))]
    _, x2, _ = quasistatic.feet_from_lengths(*lengths)
    return np.asarray(x2) - x2[0]


def _pulses(samples, pos):
    """The player's interpolation in ticks, not rounded: at this many phases whole ticks would move the two channels
    in turn, and Eq. 3 moves the body only while both move (as a deadband's lumps do)."""
    s = np.asarray(samples, dtype=np.int64)
    i = pos >> TABLE_PHASE_FRAC_BITS
    f = (pos >> 8) & 0xFFFF
    j = np.where(i + 1 < len(s), i + 1, 0)
    return (s[i] * (65536 - f) + s[j] * f) / float(1 << SHIFT)


def window(table, calibration, points=POINTS):
    """(window_start, window_end, travel_um) in FEEDBACK's units: the complement of the longest circular run
    of phases over which the quasi-static body rests."""
    x2 = body_path_mm(table, calibration, points)
    moving = np.abs(np.diff(x2)) > 1e-9
    if not moving.any():
        raise ValueError("the body does not move in this table")
    rest = ~moving
    # the longest circular run of rest steps
    doubled = np.concatenate([rest, rest])
    best_len, best_end, run = 0, 0, 0
    for i, r in enumerate(doubled):
        run = run + 1 if r else 0
        if run > best_len and run <= points:
            best_len, best_end = run, i
    first_moving = (best_end + 1) % points           # the step after the rest
    last_moving = (best_end - best_len) % points     # the step before it
    start = first_moving * 65536 // points
    end = ((last_moving + 1) * 65536 // points) % 65536
    return start, end, int(round(1000 * x2[-1]))
