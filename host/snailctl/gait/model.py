"""The quasi-static friction model of the paper (section II.B): feet motion, Va and Pa, computed exactly.

No inertia, equal loads and friction on the three feet, at least one foot static. With
dL1 = v2 - v1 and dL2 = v3 - v2, the static foot is chosen by Eq. 3's classification:
sign(dL1) * sign(dL2) >= 0 (zeros included): v2 = 0; else |dL1| < |dL2|: v1 = 0; else v3 = 0.
The velocities are then linear in (dL1, dL2), and the model is continuous across the class
boundaries. predict() integrates it analytically: between consecutive breakpoints (segment
boundaries, zeros of dL1, dL2 and dL1 +- dL2, which include the solutions of |dL1| = |dL2|) the class
and the sign of every foot velocity are constant, so each foot's displacement and its absolute
value are linear combinations of the length increments L(b) - L(a).
Va = Dnet / cycle (Dnet = the robot's, i.e. the feet's mean, net displacement over a cycle) and
Pa = fk * (sum of |x_i| travelled) / cycle, in N * mm/s = mW.
"""
import math
from dataclasses import dataclass

import numpy as np

from snailctl.errors import UsageError
from snailctl.gait.schedule import cycle_of, shape_at

# Foot velocities (v1, v2, v3) as coefficients of (dL1, dL2) for each static foot.
_V2_STATIC = np.array([[-1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
_V1_STATIC = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
_V3_STATIC = np.array([[-1.0, -1.0], [0.0, -1.0], [0.0, 0.0]])


@dataclass(frozen=True)
class Prediction:
    """The model's outcome for one gait: motion per cycle, mean velocity Va and mean power Pa."""

    phase_s: float
    period_s: float
    cycle_s: float
    net_mm_per_cycle: float
    va_mm_s: float
    pa_mw: float
    feet_mm_per_cycle: tuple

    def as_dict(self):
        """JSON-ready: floats and a list of the three feet's displacement per cycle."""
        return {
            "phase_s": float(self.phase_s), "period_s": float(self.period_s),
            "cycle_s": float(self.cycle_s), "net_mm_per_cycle": float(self.net_mm_per_cycle),
            "va_mm_s": float(self.va_mm_s), "pa_mw": float(self.pa_mw),
            "feet_mm_per_cycle": [float(x) for x in self.feet_mm_per_cycle],
        }


def classify(d1, d2):
    """Per element: 1, 2 or 3, the static foot for length rates (or steps) d1, d2 (Eq. 3)."""
    d1, d2 = np.asarray(d1, dtype=float), np.asarray(d2, dtype=float)
    same = np.sign(d1) * np.sign(d2) >= 0
    return np.where(same, 2, np.where(np.abs(d1) < np.abs(d2), 1, 3))


def _coefficients(static_foot):
    """(..., 3, 2) velocity coefficients for an array of static-foot numbers."""
    s = static_foot[..., None, None]
    return np.where(s == 2, _V2_STATIC, np.where(s == 1, _V1_STATIC, _V3_STATIC))


def feet_steps(d1, d2):
    """(..., 3) foot displacements for length increments d1, d2 taken as one quasi-static step."""
    d1, d2 = np.asarray(d1, dtype=float), np.asarray(d2, dtype=float)
    c = _coefficients(classify(d1, d2))
    return c[..., 0] * d1[..., None] + c[..., 1] * d2[..., None]


def feet_from_lengths(L1, L2):
    """Foot positions (x1, x2, x3) in mm for sampled lengths: x2 = 0, x1 = -L1[0], x3 = L2[0] at first."""
    L1, L2 = np.asarray(L1, dtype=float), np.asarray(L2, dtype=float)
    steps = feet_steps(np.diff(L1), np.diff(L2))
    start = np.array([-L1[0], 0.0, L2[0]])
    x = np.vstack([start, start + np.cumsum(steps, axis=0)])
    return x[:, 0], x[:, 1], x[:, 2]


def _breakpoints(period_s, cycle_s, phase_s):
    """(P, W) sorted times in [0, cycle] splitting each phase's cycle into constant-class pieces."""
    phase = np.asarray(phase_s, dtype=float)[:, None]
    quarter, half = period_s / 4, period_s / 2
    k_quarter = np.arange(8)[None, :]
    k_half = np.arange(4)[None, :]
    fixed = np.array([0.0, period_s, cycle_s])[None, :] + 0 * phase
    families = [
        fixed,
        half * k_half + 0 * phase,                      # zeros of dL1 (and L1's kinks)
        np.mod(phase, half) + half * k_half,            # zeros of dL2 and L2's kinks
        np.mod(phase / 2, quarter) + quarter * k_quarter,  # zeros of dL1 +- dL2
    ]
    points = np.clip(np.concatenate(families, axis=1), 0.0, cycle_s)
    return np.sort(points, axis=1)


def _integrate(waveform, period_s, amplitude_mm, offset_mm, phase_s):
    """(feet displacement (P, 3), total distance travelled by all feet (P,)) over one cycle."""
    shape = lambda t: shape_at(waveform, period_s, amplitude_mm, offset_mm, t)  # noqa: E731
    phase = np.asarray(phase_s, dtype=float)
    cycle_s = cycle_of(waveform, period_s)
    t = _breakpoints(period_s, cycle_s, phase)
    L1, L2 = shape(t)[0], shape(t - phase[:, None])[0]
    mid = (t[:, :-1] + t[:, 1:]) / 2
    r1, r2 = shape(mid)[1], shape(mid - phase[:, None])[1]
    c = _coefficients(classify(r1, r2))
    steps = c[..., 0] * np.diff(L1, axis=1)[..., None] + c[..., 1] * np.diff(L2, axis=1)[..., None]
    return steps.sum(axis=1), np.abs(steps).sum(axis=(1, 2))


SWEEP_POINTS_MAX = 100_000


def check_friction(friction_n):
    """The kinetic friction on each moving foot in N: a finite force above 0 (UsageError otherwise)."""
    if isinstance(friction_n, bool) or not isinstance(friction_n, (int, float, np.floating)) \
            or not 0 < friction_n < math.inf:
        shown = f"{friction_n:g} N" if isinstance(friction_n, (int, float)) else repr(friction_n)
        raise UsageError(f"the friction must be a finite force above 0 N, not {shown}.", "friction_n")
    return float(friction_n)


def check_points(points):
    """The number of sweep phases: a whole number from 1 to SWEEP_POINTS_MAX (UsageError otherwise)."""
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or not 1 <= points <= SWEEP_POINTS_MAX:
        raise UsageError(f"the number of points must be from 1 to {SWEEP_POINTS_MAX}, not {points!r}.", "points")
    return int(points)


def _predictions(gait, phases_s, friction_n):
    friction_n = check_friction(friction_n)
    feet, travel = _integrate(gait.waveform, gait.period_s, gait.amplitude_mm, gait.offset_mm, phases_s)
    cycle_s = gait.cycle_s
    out = []
    for phase, f, d in zip(np.asarray(phases_s, dtype=float), feet, travel):
        net = float(f.mean())
        out.append(Prediction(
            phase_s=float(phase), period_s=gait.period_s, cycle_s=cycle_s, net_mm_per_cycle=net,
            va_mm_s=net / cycle_s, pa_mw=float(friction_n * d / cycle_s),
            feet_mm_per_cycle=tuple(float(x) for x in f)))
    return out


def predict(gait, friction_n=1.0):
    """The exact Prediction for `gait` with kinetic friction friction_n (N) on each moving foot."""
    return _predictions(gait, [gait.phase_s], friction_n)[0]


def sweep(gait, points, friction_n=1.0):
    """Predictions at `points` equidistant phases k * cycle / points, computed in one numpy pass."""
    points = check_points(points)
    phases_s = np.arange(points) * (gait.cycle_s / points)
    return _predictions(gait, phases_s, friction_n)
