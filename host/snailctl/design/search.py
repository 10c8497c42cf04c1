"""The optimiser: the fastest forward gait, or the least friction energy per mm at a given speed, within
the servos' limits, next to the best cosine-line under the same limits.

The quasi-static problem is exact: a linear programme over the rate vertices (snailctl.design.programmes)
gives the optimum of any gait; snailctl.design.construct turns it into a gait the firmware plays exactly,
for every cycle length (frames dividing the table's 144 samples) and order of its phases, and the best of
those by the exact model (snailctl.model.quasistatic) is the answer. With the dynamic model (mass, stick-slip,
the servos' own speed) the same candidates are scored by the dynamic model instead. With an acceleration
limit the phases ramp (snailctl.design.construct), L2 is also tried delayed by every frame, and the best
cosine-line itself (as knots) is a candidate: the result is the best of that family, not a proven optimum.
"""
import math
from dataclasses import dataclass

from snailctl.design import baseline, construct, programmes
from snailctl.design.rates import velocity_and_power
from snailctl.errors import UsageError, stopped_by
from snailctl.gait import gaitfile
from snailctl.gait.schedule import Gait
from snailctl.model import dynamic, quasistatic as model
from snailctl.model import predictions as model_predictions
from snailctl.wire.defs import FRAME_S

OBJECTIVES = ("speed", "efficiency")


@dataclass(frozen=True)
class Design:
    """The optimised gait and its prediction, the LP optimum behind it (mix), the best cosine-line and its
    prediction, and the lower bound on friction energy per mm (mJ/mm) of any forward gait."""

    objective: str
    gait: object
    prediction: object
    mix: object
    baseline_gait: object
    baseline_prediction: object
    energy_bound_mj_per_mm: float
    stopped_by: str = None          # "Ctrl-C" or a signal's name: the best of the candidates tried so far
    candidates: int = 0             # candidates tried


def energy(pred):
    """Friction energy per mm travelled, mJ/mm (mW / (mm/s)); None if the gait does not walk forward."""
    return pred.pa_mw / pred.va_mm_s if pred.va_mm_s > 1e-9 else None


def energy_bound(robot):
    """The least friction energy per mm of any forward gait: every foot slides forward at least as far as
    the robot walks, so the work is at least sum_i F_forward_i per mm (N = mJ/mm)."""
    forward, _ = robot.kinetic_n()
    return float(forward.sum())


def _score(objective, pred, target):
    """Larger is better, rounded so that equal gaits tie (and the longer cycle wins). Efficiency: first the
    speed up to the target (in steps of 0.1 % of it), then the least energy per mm."""
    if objective == "speed":
        return (round(pred.va_mm_s, 9),)
    e = energy(pred)
    if e is None:
        return (float("-inf"), 0.0)
    return (round(min(pred.va_mm_s, target) / target * 1000), round(-e, 9))


def _cosine_as_knots(gait, accel_mm_s2):
    """The cosine-line `gait` as a gait file would hold it (gaitfile.export: the table's samples, cubic), its
    period stretched until its acceleration at the 20 ms frames is within the limit (the cubic rounds the
    cosine's corner into the hold a little more sharply than the cosine does)."""
    period_s = gait.period_s
    for _ in range(20):
        phase_s = gait.phase_s / gait.period_s * period_s
        knots = gaitfile.export(Gait("cosine-line", period_s, gait.amplitude_mm, gait.offset_mm, phase_s),
                                source="optimize")
        worst = max(knots.fastest_acceleration_mm_s2())
        if worst <= accel_mm_s2:
            return knots
        period_s *= math.sqrt(worst / accel_mm_s2) * (1 + 1e-6)
    return None


def _delays(gait, frames, limits, exact):
    """The gait, and with an acceleration limit (and the exact model) the gait with L2 delayed by every whole
    frame: the ramps of the two lengths then need not overlap (the cosine-line's trick)."""
    if limits.accel_mm_s2 is None or not exact:
        return [gait]
    return [gait] + [gait.shifted(j * FRAME_S) for j in range(1, frames)]


def optimize(objective, robot, limits, predict, sweep, speed_mm_s=None, exact=True, progress=None):
    """The Design for `objective` ('speed' or 'efficiency' at speed_mm_s, default the best cosine-line's
    speed) on `robot` (3 feet) within `limits`; predict(gait) and sweep(gait) are the model's (`exact`: the
    quasi-static one, cheap enough to try every delay of L2 under an acceleration limit). progress(done,
    total, best) after each cycle length and order of the moves; Ctrl-C or a signal there keeps the best
    candidate so far (Design.stopped_by)."""
    if objective not in OBJECTIVES:
        raise UsageError(f"unknown objective {objective!r}: use {' or '.join(OBJECTIVES)}.", "objective")
    if objective == "speed" and speed_mm_s is not None:
        raise UsageError("--speed is the speed of --objective efficiency: leave it out for speed.")
    base_gait, base_pred = baseline.best_cosine_line(limits, objective, sweep)
    if objective == "speed":
        mix = programmes.fastest(robot, limits.speed_mm_s)
        scale_max, target = 1.0, None
    else:
        target = base_pred.va_mm_s if speed_mm_s is None else speed_mm_s
        if isinstance(target, bool) or not isinstance(target, (int, float)):
            raise UsageError(f"the speed must be a number of mm/s, not {target!r}.", "speed_mm_s")
        mix = programmes.most_efficient(robot, limits.speed_mm_s, float(target))
    if mix is None or mix.va_mm_s <= 1e-9:
        raise UsageError("no gait within these limits walks forward on this robot.")
    vertices, weights = mix.moving()
    moving_va = float(weights @ velocity_and_power(vertices, robot)[0])
    if objective == "efficiency":
        scale_max = min(1.0, mix.va_mm_s / moving_va)
    best, stopped, tried = None, None, 0
    plans = [(frames, order) for frames in construct.CYCLE_FRAMES for order in construct.orders(len(weights))]
    try:
        for k, (frames, order) in enumerate(plans):
            gait = construct.build(vertices, weights, frames, order, limits, scale_max=scale_max)
            for candidate in ([] if gait is None else _delays(gait, frames, limits, exact)):
                pred = predict(candidate)
                tried += 1
                key = (_score(objective, pred, target), frames)
                if best is None or key > best[0]:
                    best = (key, candidate, pred)
            if progress is not None:
                progress(k + 1, len(plans), None if best is None else best[2])
    except KeyboardInterrupt as e:
        if best is None:
            raise
        stopped = stopped_by(e)
    if limits.accel_mm_s2 is not None and stopped is None:   # smooth ramps may lose to the cosine's own
        cosine = _cosine_as_knots(base_gait, limits.accel_mm_s2)
        pred = None if cosine is None else predict(cosine)
        if pred is not None and (_score(objective, pred, target), 0) > best[0]:
            best = (None, cosine, pred)
    return Design(objective, best[1], best[2], mix, base_gait, base_pred, energy_bound(robot), stopped, tried)


def models(phys):
    """(robot, predict(gait), sweep(gait)) for a snailctl.model.predictions.Physics: the quasi-static model
    (exact; the baseline over baseline.PHASES phases) or the dynamic one (baseline.DYNAMIC_PHASES)."""
    robot = model.robot_for(phys.robot, phys.friction_n)
    if phys.servos is None:
        return robot, (lambda g: model.predict(g, robot=robot)), (lambda g: model.sweep(g, baseline.PHASES, robot=robot))
    return robot, (lambda g: model_predictions.predict(g, phys)), (
        lambda g: dynamic.sweep(g, baseline.DYNAMIC_PHASES, phys.robot, phys.friction_n, phys.servos))


def design(objective="speed", robot_path=None, model_name="quasi-static", calibration_path=None, friction_n=None,
           accel_mm_s2=None, speed_mm_s=None, progress=None):
    """The Design for the command line's values: the robot file (else the paper's robot), the
    model, the calibration's limits (and the acceleration limit, mm/s^2, if given), the efficiency's speed."""
    from snailctl.design.limits import from_calibration
    from snailctl.table import calibration
    phys = model_predictions.physics(robot_path, friction_n, model_name, calibration_path)
    limits = from_calibration(calibration.load(calibration_path), accel_mm_s2)
    robot, predict, sweep = models(phys)
    return optimize(objective, robot, limits, predict, sweep, speed_mm_s, phys.servos is None, progress), phys, limits
