"""Turn a gait and a calibration into the firmware's waveform table, and predict the pulses it plays.

The samples are snailctl.table.sampling's; step = round(N * 2^24 * frame / cycle); limits are the
calibration's, in ticks (2 per us).
"""
import math
from dataclasses import dataclass

import numpy as np

from snailctl.errors import UsageError
from snailctl.gait.schedule import Gait, is_knot_gait
from snailctl.table.limits import check_limits, check_speed
from snailctl.table.player import pulse_at, run_pulses
from snailctl.table.sampling import exact_ticks, knots
from snailctl.wire import defs as P
from snailctl.wire.defs import FRAME_S, TICKS_PER_US
from snailctl.wire.table import Table, step_max, step_min

CYCLES_MAX = 0xFFFFFFFF
ENDLESS = 0   # cycles of a saved table that plays until power-off


def _int_in(name, field, value, lo, hi):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
        raise UsageError(f"the {name} must be a whole number from {lo} to {hi}, not {value!r}.", field)
    return int(value)


def table_step(cycle_s, samples):
    """The phase step per frame for a cycle of cycle_s seconds; UsageError if the player cannot play it."""
    step = round(samples * (1 << P.TABLE_PHASE_FRAC_BITS) * FRAME_S / cycle_s)
    if not step_min(samples) <= step <= step_max(samples):
        raise UsageError(
            f"a cycle of {cycle_s:g} s cannot be played: it must last {2 * FRAME_S:g} s to "
            f"{P.TABLE_CYCLE_FRAMES_MAX * FRAME_S:g} s.")
    return step


def build_table(gait, calibration, samples=P.TABLE_SAMPLES_MAX, ramp_ticks=20):
    """The Table playing `gait` once per cycle; LimitError if it leaves the calibrated limits. A KnotGait's
    samples are its exact lengths (a cubic one's pre-corrected as a built-in gait's), and a table that would
    miss the gait by more than fidelity.TOLERANCE_US is refused (UsageError) rather than smoothed."""
    samples = _int_in("number of samples", "samples", samples, P.TABLE_SAMPLES_MIN, P.TABLE_SAMPLES_MAX)
    ramp_ticks = _int_in("ramp (ticks per frame)", "ramp_ticks", ramp_ticks, P.TABLE_RAMP_MIN, P.TABLE_RAMP_MAX)
    check_limits(gait, calibration)
    step = table_step(gait.cycle_s, samples)
    t = np.arange(samples) * (gait.cycle_s / samples)
    ticks0, ticks1 = exact_ticks(gait, calibration, t)
    corrected = not is_knot_gait(gait) or gait.interpolation == "cubic"
    lo, hi, home = [], [], []
    for c in calibration.channels:
        lo.append(math.ceil(TICKS_PER_US * c.min_us - 1e-9))
        hi.append(math.floor(TICKS_PER_US * c.max_us + 1e-9))
        home.append(min(max(round(TICKS_PER_US * c.us0), lo[-1]), hi[-1]))
    table = Table(step=step, ramp_ticks=ramp_ticks, min_ticks=tuple(lo), max_ticks=tuple(hi),
                 home_ticks=tuple(home), ch0=knots(ticks0, corrected), ch1=knots(ticks1, corrected))
    if is_knot_gait(gait):
        from snailctl.table import fidelity   # a built-in gait's table needs no such check
        fidelity.check_fidelity(gait, calibration, table)
    return table


def first_setpoint(table):
    """The (ch0, ch1) pulses of phase 0, clamped: where START ramps to."""
    return tuple(min(max(pulse_at(s, 0), table.min_ticks[ch]), table.max_ticks[ch])
                 for ch, s in enumerate((table.ch0, table.ch1)))


def ramp_frames(table, held=None):
    """The frames START spends in RAMP, from power-up (home) or from `held` pulses; at least 1."""
    start = table.home_ticks if held is None else held
    return max(1, *(-(-abs(t - s) // table.ramp_ticks) for t, s in zip(first_setpoint(table), start)))


def run_phases(table, frames):
    """The cycle fraction [0, 1) the player is at in RUN frames 0..frames-1 (exact, from its integers)."""
    return (np.arange(frames, dtype=np.int64) * table.step % table.wrap) / table.wrap


def predicted_pulses(table, frames, cycles=0, held=None):
    """(frames, 2) int array: the pulses the firmware emits in the frames after START (ramp included)."""
    out, _ = run_pulses(table, frames, cycles=cycles, held=held)
    return np.array([(0, 0) if p is None else p for p in out], dtype=np.int64).reshape(frames, 2)


def check_cycles(cycles, saved=False):
    """The number of cycles to play: a whole number from 1 to CYCLES_MAX (UsageError otherwise). For a
    saved table (`saved`), None means until power-off (ENDLESS)."""
    if saved and cycles is None:
        return ENDLESS
    if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)) or not 1 <= cycles <= CYCLES_MAX:
        hint = " (leave --cycles out to play until power-off)" if saved else ""
        raise UsageError(f"the number of cycles must be a whole number from 1 to {CYCLES_MAX}, not {cycles!r}{hint}.",
                         "cycles")
    return int(cycles)


@dataclass
class Plan:
    """A checked gait ready to upload: its table and the cycles to play (the model predicts it: snailctl.model)."""

    gait: Gait
    calibration: object
    table: Table
    cycles: int

    @property
    def frames_total(self):
        """Frames from START to the end of the last cycle, the ramp from home included."""
        return ramp_frames(self.table) + self.cycles * self.table.cycle_frames


def make_plan(gait, calibration, cycles=1, saved=False, ignore_speed_limit=False):
    """Check the cycles, the servos' speed and the pulse limits and build the table (nothing is sent). A table to save (`saved`) may have cycles=None: at power-up it plays until power-off (ENDLESS)."""
    cycles = check_cycles(cycles, saved)
    if not ignore_speed_limit:
        check_speed(gait, calibration)
    table = build_table(gait, calibration)
    return Plan(gait, calibration, table, cycles)


HOLD_CYCLE_S = 0.2         # a hold table's one cycle: the board holds its pulses after it (HOLD)


def hold_table(calibration, pulses_us, ramp_ticks=20):
    """A table that holds the servos at `pulses_us` (tail, head): both channels constant, within the calibration's
    limits (LimitError otherwise). Started from held pulses, the board ramps to it at ramp_ticks a frame (the
    same bounded speed as every run), plays one HOLD_CYCLE_S cycle and holds: a servo jogged as the board's own
    rules allow, never outside its limits nor faster than a ramp."""
    from snailctl.errors import LimitError
    samples = []
    for c, us in zip(calibration.channels, pulses_us):
        if isinstance(us, bool) or not isinstance(us, (int, float)) or not math.isfinite(us) \
                or not c.min_us <= us <= c.max_us:
            shown = f"{us:g} us" if isinstance(us, (int, float)) and not isinstance(us, bool) else repr(us)
            raise LimitError(f"the {c.name} servo's pulse must lie within its limits {c.min_us:g}..{c.max_us:g} us, "
                             f"not {shown}.", "pulse_us")
        samples.append(knots([TICKS_PER_US * us] * P.TABLE_SAMPLES_MIN, corrected=False))
    ramp_ticks = _int_in("ramp (ticks per frame)", "ramp_ticks", ramp_ticks, P.TABLE_RAMP_MIN, P.TABLE_RAMP_MAX)
    lo = tuple(math.ceil(TICKS_PER_US * c.min_us - 1e-9) for c in calibration.channels)
    hi = tuple(math.floor(TICKS_PER_US * c.max_us + 1e-9) for c in calibration.channels)
    home = tuple(min(max(round(TICKS_PER_US * c.us0), a), b) for c, a, b in zip(calibration.channels, lo, hi))
    return Table(step=table_step(HOLD_CYCLE_S, P.TABLE_SAMPLES_MIN), ramp_ticks=ramp_ticks, min_ticks=lo,
                 max_ticks=hi, home_ticks=home, ch0=samples[0], ch1=samples[1])


def hold_plan(calibration, pulses_us):
    """The Plan of hold_table (one cycle; no gait: the model has nothing to predict)."""
    return Plan(None, calibration, hold_table(calibration, pulses_us), 1)
