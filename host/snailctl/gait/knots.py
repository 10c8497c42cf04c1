"""A gait given by knots: L1 and L2 in mm at times over one cycle, joined linearly or by a cubic.

The knots t_0 = 0 < t_1 < ... < t_{n-1} < cycle_s repeat every cycle (the lengths at cycle_s are the
first knot's). Between knots the lengths are:
  linear   straight lines (the default): a polyline, exactly what the model integrates;
  cubic    the cubic Hermite through the knots with three-point slopes
           m_k = (h_{k-1} d_k + h_k d_{k-1}) / (h_{k-1} + h_k), d_k = (y_{k+1} - y_k) / h_k (exact for
           quadratics, C1, local); the model, limits and speed use it sampled CUBIC_SUBSTEPS per interval.
A KnotGait has the same face as snailctl.gait.schedule.Gait where a command needs one (cycle_s,
period_s = cycle_s, phase_s = 0, lengths(t), rates(t)); `waveform` is "file".
"""
import math
from dataclasses import dataclass

import numpy as np

from snailctl.errors import UsageError
from snailctl.gait.schedule import LENGTH_MAX_MM, PERIOD_MAX_S
from snailctl.wire.defs import FRAME_S

INTERPOLATIONS = ("linear", "cubic")
KNOTS_MAX = 100_000
CUBIC_SUBSTEPS = 64
KNOT_MERGE = 1e-9   # knots of a delayed gait closer than this fraction of the cycle are one knot
WAVEFORM = "file"


def _column(name, values, where):
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise UsageError(f"{where}: {name} must be numbers.") from None
    if array.ndim != 1:
        raise UsageError(f"{where}: {name} must be a list of numbers.")
    if not np.all(np.isfinite(array)):
        raise UsageError(f"{where}: {name} must be finite numbers.")
    return array


@dataclass(frozen=True, eq=False)
class KnotGait:
    """Knots (times_s, l1_mm, l2_mm) over one cycle of cycle_s seconds, and how they are joined."""

    times_s: tuple
    l1_mm: tuple
    l2_mm: tuple
    cycle_s: float
    interpolation: str = "linear"
    source: str = "knots"

    def __post_init__(self):
        where = self.source
        if self.interpolation not in INTERPOLATIONS:
            raise UsageError(f"{where}: the interpolation must be {' or '.join(INTERPOLATIONS)}, "
                             f"not {self.interpolation!r}.")
        if isinstance(self.cycle_s, bool) or not isinstance(self.cycle_s, (int, float, np.floating)) \
                or not 0 < self.cycle_s <= PERIOD_MAX_S:
            raise UsageError(f"{where}: the cycle must be above 0 s and at most {PERIOD_MAX_S:g} s, "
                             f"not {self.cycle_s!r}.")
        t = _column("the times", self.times_s, where)
        l1, l2 = _column("L1", self.l1_mm, where), _column("L2", self.l2_mm, where)
        if not 2 <= len(t) <= KNOTS_MAX:
            raise UsageError(f"{where}: a gait needs 2 to {KNOTS_MAX} knots, not {len(t)}.")
        if len(l1) != len(t) or len(l2) != len(t):
            raise UsageError(f"{where}: every knot needs a time, L1 and L2 ({len(t)} times, {len(l1)} L1, "
                             f"{len(l2)} L2).")
        if t[0] != 0:
            raise UsageError(f"{where}: the first knot must be at 0 s, not {t[0]:g} s.")
        if np.any(np.diff(t) <= 0) or t[-1] >= self.cycle_s:
            raise UsageError(f"{where}: the knots' times must increase from 0 s and stay below the cycle "
                             f"({float(self.cycle_s):g} s).")
        for name, L in (("L1", l1), ("L2", l2)):
            bad = np.flatnonzero((L <= 0) | (L > LENGTH_MAX_MM))
            if bad.size:
                raise UsageError(f"{where}: {name} must lie above 0 mm and at most {LENGTH_MAX_MM:g} mm, "
                                 f"not {L[bad[0]]:g} mm at {t[bad[0]]:g} s.")
        object.__setattr__(self, "cycle_s", float(self.cycle_s))
        for name, array in (("times_s", t), ("l1_mm", l1), ("l2_mm", l2)):
            object.__setattr__(self, name, tuple(array.tolist()))

    waveform = WAVEFORM
    phase_s = 0.0
    amplitude_mm = None
    offset_mm = None

    @property
    def period_s(self):
        return self.cycle_s

    def _closed(self):
        """Times with the cycle's end, and (n + 1, 2) lengths with the first knot's repeated there."""
        t = np.append(np.array(self.times_s), self.cycle_s)
        L = np.column_stack([self.l1_mm, self.l2_mm])
        return t, np.vstack([L, L[:1]])

    def _slopes(self):
        """(n + 1, 2) cubic Hermite slopes at the closed knots (periodic three-point rule)."""
        t, L = self._closed()
        h = np.diff(t)
        d = np.diff(L, axis=0) / h[:, None]
        h_prev, d_prev = np.roll(h, 1), np.roll(d, 1, axis=0)
        m = (h_prev[:, None] * d + h[:, None] * d_prev) / (h_prev + h)[:, None]
        return np.vstack([m, m[:1]])

    def lengths(self, t):
        """(L1, L2) in mm at times t in seconds (numpy, any shape, wrapped modulo the cycle)."""
        t = np.asarray(t, dtype=float)
        knots_t, L = self._closed()
        u = np.mod(t, self.cycle_s)
        i = np.clip(np.searchsorted(knots_t, u, side="right") - 1, 0, len(knots_t) - 2)
        h = knots_t[i + 1] - knots_t[i]
        s = (u - knots_t[i]) / h
        y0, y1 = L[i], L[i + 1]
        if self.interpolation == "linear":
            out = [y0[..., c] + s * (y1[..., c] - y0[..., c]) for c in (0, 1)]
            return out[0], out[1]
        m = self._slopes()
        m0, m1 = m[i], m[i + 1]
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        out = [h00 * y0[..., c] + h10 * h * m0[..., c] + h01 * y1[..., c] + h11 * h * m1[..., c] for c in (0, 1)]
        return out[0], out[1]

    def rates(self, t):
        """(dL1/dt, dL2/dt) in mm/s at times t (the polyline's slope; at a knot, the slope after it)."""
        times, L = self.polyline()
        u = np.mod(np.asarray(t, dtype=float), self.cycle_s)
        i = np.clip(np.searchsorted(times, u, side="right") - 1, 0, len(times) - 2)
        slope = np.diff(L, axis=0) / np.diff(times)[:, None]
        return slope[i, 0], slope[i, 1]

    def polyline(self):
        """(times (W + 1,), lengths (W + 1, 2)) over [0, cycle_s]: the knots (linear) or the cubic sampled
        CUBIC_SUBSTEPS times per interval, closed (the last row is the first)."""
        t, L = self._closed()
        if self.interpolation == "linear":
            return t, L
        frac = np.arange(CUBIC_SUBSTEPS) / CUBIC_SUBSTEPS
        dense = (t[:-1, None] + np.diff(t)[:, None] * frac).ravel()
        dense = np.append(dense, self.cycle_s)
        L1, L2 = self.lengths(dense[:-1])
        return dense, np.vstack([np.column_stack([L1, L2]), L[:1]])

    def extremes(self):
        """Per channel, ((largest L, its time), (smallest L, its time)) over the cycle."""
        t, L = self.polyline()
        return tuple(((float(L[:, c].max()), float(t[np.argmax(L[:, c])])),
                      (float(L[:, c].min()), float(t[np.argmin(L[:, c])]))) for c in (0, 1))

    def fastest_rates_mm_s(self):
        """(tail, head): the fastest |dL/dt| over the cycle, mm/s."""
        t, L = self.polyline()
        slope = np.abs(np.diff(L, axis=0)) / np.diff(t)[:, None]
        return float(slope[:, 0].max()), float(slope[:, 1].max())

    def fastest_acceleration_mm_s2(self, step_s=FRAME_S):
        """(tail, head): the largest |L(t + h) - 2 L(t) + L(t - h)| / h^2 over the cycle, h = step_s (the 20 ms
        frame at which the servos are commanded), mm/s^2. For a polyline it peaks at a knot or a step beside
        one, where it is computed (a cubic gait on its dense polyline)."""
        t, _ = self.polyline()
        grid = np.concatenate([t, t + step_s, t - step_s])
        ahead, here, behind = (np.stack(self.lengths(grid + d), -1) for d in (step_s, 0.0, -step_s))
        second = np.abs(ahead - 2 * here + behind).max(axis=0) / step_s**2
        return float(second[0]), float(second[1])

    def shifted(self, delay_s):
        """The gait with L2 delayed by a further delay_s seconds (a linear gait stays exact; a cubic one is
        taken as its polyline)."""
        t, L = self.polyline()
        knots = np.unique(np.mod(np.concatenate([t[:-1], t[:-1] + delay_s]), self.cycle_s))
        knots = knots[np.concatenate([[True], np.diff(knots) > KNOT_MERGE * self.cycle_s])]   # one knot, not two
        if self.cycle_s - knots[-1] <= KNOT_MERGE * self.cycle_s:
            knots = knots[:-1]
        poly = KnotGait(tuple(t[:-1]), tuple(L[:-1, 0]), tuple(L[:-1, 1]), self.cycle_s, "linear", self.source)
        L1, _ = poly.lengths(knots)
        _, L2 = poly.lengths(knots - delay_s)
        return KnotGait(tuple(knots), tuple(L1), tuple(L2), self.cycle_s, "linear", self.source)

    def with_cycle(self, cycle_s):
        """The same knots played over a cycle of cycle_s seconds (times scaled)."""
        if isinstance(cycle_s, bool) or not isinstance(cycle_s, (int, float)) or not 0 < cycle_s < math.inf:
            raise UsageError(f"the cycle must be a number of seconds above 0, not {cycle_s!r}.", "cycle_s")
        scale = cycle_s / self.cycle_s
        return KnotGait(tuple(np.array(self.times_s) * scale), self.l1_mm, self.l2_mm, cycle_s,
                        self.interpolation, self.source)

    def as_dict(self):
        """JSON-ready: the knots, the cycle, the interpolation and where they came from."""
        return {"cycle_s": self.cycle_s, "interpolation": self.interpolation, "source": self.source,
                "t_s": list(self.times_s), "L1_mm": list(self.l1_mm), "L2_mm": list(self.l2_mm)}
