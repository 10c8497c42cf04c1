"""The quasi-static friction model (section II.B of the paper), for the paper's robot or a described one.

No inertia: at every instant the body takes the velocity at which the feet's friction forces balance
(snailctl.model.friction): the friction forces' weighted median, which for equal isotropic feet is
Eq. 3's classification (classify below: sign(dL1) * sign(dL2) >= 0: v2 = 0; else |dL1| < |dL2|:
v1 = 0; else v3 = 0). predict() and sweep() integrate it exactly (snailctl.model.chain: between
breakpoints the resting foot and every foot's direction are constant, so displacements are sums of
length increments), vectorised over phases; predict_chain() does the same for N feet in a chain.
Va = Dnet / cycle (Dnet the feet's mean net displacement over a cycle) and Pa = the power dissipated
by friction, sum over feet of F_i * (distance slid) / cycle (F_i = fk for the paper's robot, the
foot's kinetic force in the direction of sliding for a robot file), in N * mm/s = mW.
feet_steps() and feet_from_lengths() are Eq. 3 on sampled lengths (the simulated board's feet).
"""
import math
from dataclasses import dataclass

import numpy as np

from snailctl.errors import UsageError
from snailctl.gait.schedule import cycle_of, is_knot_gait
from snailctl.model import chain
from snailctl.model.robot import Robot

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
    model: str = "quasi-static"
    slip_mm_per_cycle: tuple = None

    def as_dict(self):
        """JSON-ready: floats, the model, the feet's displacement (and, dynamic, backward slip) per cycle."""
        extra = {} if self.slip_mm_per_cycle is None else {
            "slip_mm_per_cycle": [float(x) for x in self.slip_mm_per_cycle]}
        return {
            "model": self.model, **extra, "phase_s": float(self.phase_s), "period_s": float(self.period_s),
            "cycle_s": float(self.cycle_s), "net_mm_per_cycle": float(self.net_mm_per_cycle),
            "va_mm_s": float(self.va_mm_s), "pa_mw": float(self.pa_mw),
            "feet_mm_per_cycle": [float(x) for x in self.feet_mm_per_cycle],
        }


def classify(d1, d2):
    """Per element: 1, 2 or 3, the static foot for length rates (or steps) d1, d2 (Eq. 3)."""
    d1, d2 = np.asarray(d1, dtype=float), np.asarray(d2, dtype=float)
    same = np.sign(d1) * np.sign(d2) >= 0
    return np.where(same, 2, np.where(np.abs(d1) < np.abs(d2), 1, 3))


def feet_steps(d1, d2):
    """(..., 3) foot displacements for length increments d1, d2 taken as one quasi-static step: the static foot
    stays, the others follow the lengths (x1 = x2 - L1, x3 = x2 + L2)."""
    d1, d2 = np.asarray(d1, dtype=float), np.asarray(d2, dtype=float)
    static = classify(d1, d2)
    x2 = np.where(static == 1, d1, np.where(static == 3, -d2, 0.0))
    return np.stack([x2 - d1, x2, x2 + d2], axis=-1)


def feet_from_lengths(L1, L2):
    """Foot positions (x1, x2, x3) in mm for sampled lengths: x2 = 0, x1 = -L1[0], x3 = L2[0] at first."""
    L1, L2 = np.asarray(L1, dtype=float), np.asarray(L2, dtype=float)
    steps = feet_steps(np.diff(L1), np.diff(L2))
    start = np.array([-L1[0], 0.0, L2[0]])
    x = np.vstack([start, start + np.cumsum(steps, axis=0)])
    return x[:, 0], x[:, 1], x[:, 2]


SWEEP_POINTS_MAX = 1000        # phases of a sweep: a thousandth of the cycle, finer than any figure needs
FRICTION_RANGE_N = (1e-6, 1e6)  # a micronewton to a meganewton (a 100-tonne robot): the rest is a typo, and
                                # 1e308 N makes the power (N * mm/s) Infinity


def check_friction(friction_n):
    """The kinetic friction on each moving foot in N: within FRICTION_RANGE_N (UsageError otherwise)."""
    lo, hi = FRICTION_RANGE_N
    if isinstance(friction_n, bool) or not isinstance(friction_n, (int, float, np.floating)) \
            or not lo <= friction_n <= hi:
        shown = f"{friction_n:g} N" if isinstance(friction_n, (int, float)) else repr(friction_n)
        raise UsageError(f"the friction must be a force from {lo:g} N to {hi:g} N, not {shown}.", "friction_n")
    return float(friction_n)


def check_points(points):
    """The number of sweep phases: a whole number from 1 to SWEEP_POINTS_MAX (UsageError otherwise)."""
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or not 1 <= points <= SWEEP_POINTS_MAX:
        raise UsageError(f"the number of points must be from 1 to {SWEEP_POINTS_MAX}, not {points!r}.", "points")
    return int(points)


def robot_for(robot, friction_n):
    """The Robot to model: `robot`, else the paper's with friction_n (N, default 1) on each foot."""
    if robot is None:
        return Robot.paper(check_friction(1.0 if friction_n is None else friction_n))
    if friction_n is not None:
        raise UsageError("the robot file gives each foot's friction: leave --friction-n out.")
    if len(robot.feet) != 3:
        raise UsageError(f"a gait drives 3 feet, not the {len(robot.feet)} of {robot.source}.")
    return robot


def _knot_gait_steps(gait, phases, robot):
    """A gait from knots: its polyline, L2 delayed by each phase, integrated exactly."""
    feet, work = [], []
    for phase in phases.tolist():
        _, lengths = (gait.shifted(phase) if phase else gait).polyline()
        f, w, _ = chain.integrate_polyline(lengths[None], *robot.kinetic_n())
        feet.append(f[0])
        work.append(w[0])
    return np.array(feet).reshape(len(phases), -1), np.array(work)


def _predictions(gait, phases_s, friction_n, robot):
    robot = robot_for(robot, friction_n)
    phases = np.asarray(phases_s, dtype=float)
    if is_knot_gait(gait):
        feet, work = _knot_gait_steps(gait, phases, robot)
    else:
        feet, work, _ = chain.integrate(gait.waveform, gait.period_s, gait.amplitude_mm, gait.offset_mm,
                                        np.stack([0 * phases, phases], axis=1), *robot.kinetic_n())
    cycle_s = gait.cycle_s
    return check_finite([Prediction(phase_s=phase, period_s=gait.period_s, cycle_s=cycle_s, net_mm_per_cycle=net,
                                    va_mm_s=net / cycle_s, pa_mw=w / cycle_s, feet_mm_per_cycle=tuple(f))
                         for phase, f, w, net in zip(phases.tolist(), feet.tolist(), work.tolist(),
                                                     feet.mean(axis=1).tolist())], gait)


def check_finite(predictions, gait):
    """`predictions` if every figure in them is a finite number; else UsageError. The bounds on every input (a
    gait's lengths, cycle and knot spacing, the friction, a robot's feet) keep them so: this is the last check
    before a figure could reach a document as NaN or Infinity."""
    for p in predictions:
        figures = (p.net_mm_per_cycle, p.va_mm_s, p.pa_mw, *p.feet_mm_per_cycle, *(p.slip_mm_per_cycle or ()))
        if not all(math.isfinite(x) for x in figures):
            what = gait.source if is_knot_gait(gait) else f"the {gait.waveform} gait"
            raise UsageError(f"the model gives no finite motion for {what} at the phase {p.phase_s:g} s: "
                             "are its lengths and times what you meant?")
    return predictions


def predict(gait, friction_n=None, robot=None):
    """The exact Prediction for `gait` (a built-in Gait or a KnotGait): the paper's robot with kinetic friction
    friction_n (N, default 1) on each foot, or `robot` (a snailctl.model.robot.Robot of 3 feet; then no
    friction_n). A KnotGait is integrated as its polyline (exact for linear knots)."""
    return _predictions(gait, [gait.phase_s], friction_n, robot)[0]


SWEEP_SEGMENTS_MAX = 1_000_000   # a gait file's phase sweep: points x the segments of its polyline (a few s)


def check_sweep(gait, points):
    """The number of phases of a sweep of `gait`: check_points', and for a gait from knots (integrated phase by
    phase, each its polyline with L2 delayed) at most SWEEP_SEGMENTS_MAX segments in all; UsageError otherwise."""
    points = check_points(points)
    if is_knot_gait(gait):
        segments = len(gait.polyline()[0]) - 1
        if points * segments > SWEEP_SEGMENTS_MAX:
            raise UsageError(f"{points} phases of {gait.source}, a polyline of {segments} segments, are "
                             f"{points * segments} segments to integrate: at most {SWEEP_SEGMENTS_MAX}, so at most "
                             f"{max(1, SWEEP_SEGMENTS_MAX // segments)} points.", "points")
    return points


def sweep_phases_s(cycle_s, points):
    """`points` equidistant phases over the whole cycle, both ends included: k * cycle / (points - 1), k = 0 ..
    points - 1 (one point: phase 0). A protocol's `phases = N` means the same: 13 over 3T/2 are steps of T/8."""
    return np.zeros(1) if points == 1 else np.arange(points) * (cycle_s / (points - 1))


def sweep(gait, points, friction_n=None, robot=None):
    """Predictions at `points` equidistant phases over the cycle, both ends included (sweep_phases_s), computed in
    one numpy pass."""
    points = check_sweep(gait, points)
    phases_s = sweep_phases_s(gait.cycle_s, points)
    return _predictions(gait, phases_s, friction_n, robot)


def predict_chain(robot, waveform, period_s, amplitude_mm, offset_mm, phases_s):
    """N feet in a chain: length j plays the shape from phases_s[..., j] (N-1 of them, any leading shape);
    returns (feet displacement per cycle (..., N), Va (...), Pa (...), backward travel (..., N))."""
    phases = np.asarray(phases_s, dtype=float)
    if phases.shape[-1] != len(robot.feet) - 1:
        raise UsageError(f"{len(robot.feet)} feet need {len(robot.feet) - 1} phases, not {phases.shape[-1]}.")
    flat = phases.reshape(-1, phases.shape[-1])
    feet, work, back = chain.integrate(waveform, period_s, amplitude_mm, offset_mm, flat, *robot.kinetic_n())
    cycle_s = cycle_of(waveform, period_s)
    shape = phases.shape[:-1]
    return (feet.reshape(shape + (-1,)), feet.mean(axis=1).reshape(shape) / cycle_s,
            work.reshape(shape) / cycle_s, back.reshape(shape + (-1,)))
