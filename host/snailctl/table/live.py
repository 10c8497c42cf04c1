"""What a change of a playing table may be (LIVE, protocol/PROTOCOL.md): a new step, and how fast L2's delay may slew
so that no pulse moves faster from one frame to the next than the calibration's max_mm_s allows. No I/O.

The table is piecewise linear between its samples: over a phase advance of q (2^-24 sample) a channel whose samples
differ by at most m (1/8 tick) from one to the next moves at most m * q / (8 * 2^24) ticks, plus 1 for the rounding
to ticks at both ends. While the delay slews by at most `slew` a frame the head channel advances between step - slew
and step + slew a frame: the slew is the largest for which step + slew keeps the head within its servo's ticks a frame.
"""
import math

from snailctl.wire import defs as P
from snailctl.wire.defs import FRAME_S, TICKS_PER_US

ONE = 1 << P.TABLE_PHASE_FRAC_BITS


def ticks_per_frame_max(calibration, ch):
    """The most ticks channel ch's pulse may move from one frame to the next: its max_mm_s over a frame."""
    c = calibration.channel(ch)
    return math.floor(c.max_mm_s * abs(c.us_per_mm) * FRAME_S * TICKS_PER_US + 1e-9)


def sample_step_max(table, ch):
    """The largest difference between two neighbouring samples of channel ch (cyclic), in 1/8 tick."""
    s = table.ch0 if ch == 0 else table.ch1
    return max(abs(s[k] - s[k - 1]) for k in range(len(s)))


def advance_max(table, calibration, ch):
    """The largest phase advance a frame (2^-24 sample) that keeps channel ch within its ticks a frame (None: any)."""
    m = sample_step_max(table, ch)
    if m == 0:
        return None
    return (ticks_per_frame_max(calibration, ch) - 1) * P.TABLE_SAMPLE_UNITS_PER_TICK * ONE // m


def slew_max(table, calibration, step):
    """The largest slew of L2's delay a frame at `step` (the head's advance stays within advance_max); below 1
    when the servo has no room left for it at this step. At most wrap - 1 (the firmware's bound)."""
    limit = advance_max(table, calibration, 1)
    room = table.wrap - 1 if limit is None else limit - step
    return min(room, table.wrap - 1)


def delay_of(phase_s, cycle_s, table):
    """L2's delay in 2^-24 sample for a phase of phase_s seconds in a cycle of cycle_s: 0 <= delay < wrap."""
    return round(math.fmod(phase_s, cycle_s) % cycle_s / cycle_s * table.wrap) % table.wrap


def phase_of(delay, cycle_s, table):
    """The phase in seconds of a delay in 2^-24 sample."""
    return delay / table.wrap * cycle_s


def cycle_of_step(step, table):
    """The cycle in seconds the player plays at `step`."""
    return table.wrap / step * FRAME_S
