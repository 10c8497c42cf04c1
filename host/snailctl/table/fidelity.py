"""How well a waveform table plays a gait from knots, and the one sentence when it cannot.

The player joins a table's samples by straight lines (snailctl.table.player). For a KnotGait that line
must stay within TOLERANCE_US of the gait's own pulses at every instant of the cycle; the pulse the
firmware emits is then rounded to a tick (0.5 us) as for every gait. Both the table's line and a
linear gait are polylines, so their largest difference is at one of their corners: it is computed
there, exactly (a cubic gait on its dense polyline, snailctl.gait.knots.CUBIC_SUBSTEPS per interval).
A gait that needs more samples than the table holds is refused with the number it would need.
"""
import numpy as np

from snailctl.errors import UsageError
from snailctl.table.sampling import exact_ticks, knots
from snailctl.wire import defs as P
from snailctl.wire.defs import TICKS_PER_US

TOLERANCE_US = 1.0
SAMPLES_SEARCH_MAX = P.TABLE_SAMPLES_MAX * 2**12


def _exact_ticks(gait, calibration, t):
    return np.stack(exact_ticks(gait, calibration, t), -1)


def _played_ticks(samples, cycle_s, t):
    """(len(t), 2) the table's line in ticks (before rounding to a tick) at times t, samples (N, 2) in 1/8 tick."""
    n = len(samples)
    pos = np.mod(t, cycle_s) / cycle_s * n
    i = np.minimum(np.floor(pos).astype(np.int64), n - 1)
    f = (pos - i)[:, None]
    return (samples[i] * (1 - f) + samples[(i + 1) % n] * f) / P.TABLE_SAMPLE_UNITS_PER_TICK


def miss_us(gait, calibration, samples):
    """The largest |table line - gait| in us over the cycle for `samples` (N, 2) in 1/8 tick."""
    samples = np.asarray(samples, dtype=float)
    corners, _ = gait.polyline()
    t = np.union1d(corners[:-1], np.arange(len(samples)) * (gait.cycle_s / len(samples)))
    return float(np.abs(_played_ticks(samples, gait.cycle_s, t) - _exact_ticks(gait, calibration, t)).max()
                 / TICKS_PER_US)


def _ideal_samples(gait, calibration, n):
    t = np.arange(n) * (gait.cycle_s / n)
    exact = _exact_ticks(gait, calibration, t)
    corrected = gait.interpolation == "cubic"
    return np.column_stack([np.rint(P.TABLE_SAMPLE_UNITS_PER_TICK * exact[:, c]) if not corrected
                            else np.array(knots(exact[:, c])) for c in (0, 1)])


def samples_needed(gait, calibration):
    """The fewest samples (the table's samples_max times a power of two) that would play the gait within
    TOLERANCE_US, or None."""
    n = P.TABLE_SAMPLES_MAX
    while n <= SAMPLES_SEARCH_MAX:
        if miss_us(gait, calibration, _ideal_samples(gait, calibration, n)) <= TOLERANCE_US:
            return n
        n *= 2
    return None


def check_fidelity(gait, calibration, table):
    """UsageError (one sentence) unless `table` plays `gait` within TOLERANCE_US."""
    samples = np.column_stack([table.ch0, table.ch1])
    miss = miss_us(gait, calibration, samples)
    if miss <= TOLERANCE_US:
        return miss
    needed = samples_needed(gait, calibration)
    need = f"about {needed}" if needed else f"more than {SAMPLES_SEARCH_MAX}"
    raise UsageError(
        f"the gait in {gait.source} needs {need} samples per channel to be played within {TOLERANCE_US:g} us, "
        f"but the table holds {len(samples)} (with them it would miss by {miss:.1f} us): put its corners at "
        f"multiples of the cycle / {len(samples)} ({gait.cycle_s / len(samples):.4g} s) or round them off.")
