"""Fit robot and servo parameters to an experiment's measured trials by least squares (the fit extra: scipy).

The data: every trial of the experiment with a measurement. A tracked trial gives each tracked foot's
displacement at every frame (from its first frame, the trial's start as `plot trajectory` takes it); a
trial measured by hand (or at the prompt) its displacement over the trial. A trial without a
measurement is left out. The model: the dynamic model (snailctl.model.dynamic) played from rest on the
gait's first lengths for the trial's cycles, as the robot ran it, the trials of one gait but their
phase stepped side by side. The quasi-static model cannot be fitted: its displacements depend only on
which foot rests, a step function of the coefficients, so no gradient leads anywhere.

scipy.optimize.least_squares (trust region reflective, bounds and scales from fit_params, forward
differences of 1e-3 * max(1, |value|)) minimises the sum of squared residuals (model - measured, in mm).
Each parameter's standard uncertainty is the square root of the diagonal of s^2 (J^T J)^-1 at the
optimum, s^2 the residual variance (sum of squares / (measurements - parameters)); a parameter the
data do not move (changed by its own size, or by 1 near 0, it moves no residual by UNDETERMINED_MM) is
reported as not determined (None) and keeps its start value.
"""
import json
import math
from dataclasses import dataclass, field

import numpy as np

from snailctl.errors import UsageError
from snailctl.experiment import fit_params
from snailctl.gait import gaitfile
from snailctl.gait.schedule import Gait, cycle_of, is_knot_gait, shape_at
from snailctl.model import dynamic, predictions

DIFF_STEP = 1e-3
MAX_EVALUATIONS = 200
UNDETERMINED_MM = 1e-6
START_INSIDE = 1.0
TOLERANCE = 1e-6       # relative change of the cost and of the values that ends the fit


@dataclass
class Observation:
    """What one measured trial says: times (s from the trial's start) and, per tracked foot, the foot's
    displacement since its first tracked frame; or (times None) the displacement over the trial."""

    trial_id: int
    gait: Gait
    cycles: int
    measured_mm: float = None
    feet: dict = field(default_factory=dict)      # foot (1..3) -> (t_s array, displacement array)

    @property
    def count(self):
        return 1 if not self.feet else sum(len(t) - 1 for t, _ in self.feet.values())


def observations(book, experiment_id):
    """(Observations of the measured trials, ids of the trials left out) of an experiment."""
    found, left_out = [], []
    for trial in book.trials(experiment_id):
        trial.decoded("gait_json")              # NotebookDamaged if the stored gait is not one
        gait = gaitfile.from_json(json.loads(trial.gait_json))   # a built-in Gait, or a gait file's KnotGait
        points = book.trajectory_points(trial.id)
        obs = Observation(trial.id, gait, trial.cycles, trial.measured_mm)
        for foot in (1, 2, 3):
            rows = [(t, xs[foot - 1]) for t, *xs in points if xs[foot - 1] is not None]
            if len(rows) >= 2:
                t, x = (np.array(v, dtype=float) for v in zip(*rows))
                obs.feet[foot] = (t - points[0][0], x - x[0])
        if obs.feet or obs.measured_mm is not None:
            found.append(obs)
        else:
            left_out.append(trial.id)
    return found, left_out


def trial_motion(robot, servos, gait_key, phases_s, cycles, step_s=dynamic.DEFAULT_STEP_S):
    """The dynamic model from rest for `cycles` cycles of the gait (waveform, period_s, amplitude_mm,
    offset_mm) at each phase: (t_s (K,), foot displacements since the start (K, B, 3))."""
    waveform, period_s, amplitude_mm, offset_mm = gait_key
    phases = np.asarray(phases_s, dtype=float)
    phases = np.stack([0 * phases, phases], axis=1)
    command = lambda t: shape_at(waveform, period_s, amplitude_mm, offset_mm, t - phases)[0]  # noqa: E731
    return _motion(robot, servos, command, cycle_of(waveform, period_s), cycles, step_s)


def knot_trial_motion(robot, servos, gait, cycles, step_s=dynamic.DEFAULT_STEP_S):
    """trial_motion for a gait from knots (a KnotGait, L2's delay already in its knots): (t_s (K,), foot
    displacements since the start (K, 1, 3))."""
    def command(t):
        t = np.asarray(t, dtype=float)
        lengths = np.stack(gait.lengths(t[..., 0] if t.ndim else t), axis=-1)
        return lengths if t.ndim else lengths[None, :]
    return _motion(robot, servos, command, gait.cycle_s, cycles, step_s)


def _motion(robot, servos, command, cycle_s, cycles, step_s):
    """The dynamic model from rest on command(t) ((B, 2) lengths at a time, (K, B, 2) at times (K, 1, 1)) for
    `cycles` cycles of cycle_s: (t_s (K,), foot displacements since the start (K, B, 3))."""
    n = max(dynamic.STEPS_PER_CYCLE_MIN, round(cycle_s / step_s))
    if n * cycles > dynamic.STEPS_MAX:
        raise UsageError(f"the dynamic model would take {n * cycles} steps for {cycles} cycles of {cycle_s:g} s, "
                         f"more than {dynamic.STEPS_MAX}.")
    h = cycle_s / n
    servo = dynamic.ServoChain(servos, command(np.array(0.0)), h)
    chain = dynamic.Chain(robot, command(np.array(0.0)), h)
    start = chain.positions_mm()
    moved = np.zeros((n * cycles + 1,) + start.shape)
    for block in range(1, n * cycles + 1, dynamic.COMMAND_BLOCK):
        steps = np.arange(block, min(block + dynamic.COMMAND_BLOCK, n * cycles + 1))
        for k, target in zip(steps.tolist(), command((steps * h).reshape(-1, 1, 1))):
            chain.step(servo.follow(target, k * h))
            moved[k] = chain.positions_mm() - start
    return np.arange(n * cycles + 1) * h, moved


def _groups(found):
    """{(gait key, cycles): [observation, ...]}: the trials simulated side by side (a built-in gait's of one
    waveform, period, amplitude and offset; a gait from knots its own, keyed by its trial)."""
    groups = {}
    for obs in found:
        g = obs.gait
        key = ("trial", obs.trial_id) if is_knot_gait(g) else (g.waveform, g.period_s, g.amplitude_mm, g.offset_mm)
        groups.setdefault((key, obs.cycles), []).append(obs)
    return groups


def residuals(found, robot, servos):
    """Model minus measured, in mm: one a hand-measured trial, one a tracked frame of each tracked foot."""
    out = {}
    for (gait_key, cycles), members in _groups(found).items():
        if gait_key[0] == "trial":
            t, moved = knot_trial_motion(robot, servos, members[0].gait, cycles)
        else:
            t, moved = trial_motion(robot, servos, gait_key, [o.gait.phase_s for o in members], cycles)
        for b, obs in enumerate(members):
            if obs.feet:
                gaps = [np.interp(tf, t, moved[:, b, foot - 1]) - xf for foot, (tf, xf) in sorted(obs.feet.items())]
                out[obs.trial_id] = np.concatenate([gap - gap.mean() for gap in gaps])
            else:
                out[obs.trial_id] = np.array([moved[-1, b].mean() - obs.measured_mm])
    return np.concatenate([out[o.trial_id] for o in found])


@dataclass
class Fitted:
    """One parameter's outcome: where it started, where it ended and its standard uncertainty (None: the
    data do not determine it)."""

    param: fit_params.Param
    start: float
    value: float
    uncertainty: float

    def as_dict(self):
        p = self.param
        return {"name": p.name, "key": p.key, "kind": p.kind, "foot": p.foot, "start": self.start,
                "value": self.value, "uncertainty": self.uncertainty}


@dataclass
class Fit:
    """The outcome of fit(): the parameters, the residuals' RMS before and after (mm), what was used."""

    experiment_id: int
    fitted: list
    measurements: int
    trials_used: list
    trials_left_out: list
    rms_before_mm: float
    rms_after_mm: float
    evaluations: int
    tables: list           # the fitted robot file's [[foot]] tables
    servo_values: dict     # max_mm_s, jitter_us, backlash_mm after the fit (the calibration's keys)
    converged: bool = True  # False: stopped at MAX_EVALUATIONS

    @property
    def servo_fitted(self):
        return [f for f in self.fitted if f.param.kind == "servo"]


def _uncertainties(jac, res, values):
    """Standard uncertainties from the Jacobian at the optimum; None for a parameter that moves nothing (a
    change by its own size, or by 1 near 0, moves no residual by UNDETERMINED_MM)."""
    m, n = jac.shape
    variance = float(res @ res) / (m - n)
    determined = np.abs(jac).max(axis=0) * np.maximum(np.abs(values), 1.0) > UNDETERMINED_MM
    out = [None] * n
    if determined.any():
        j = jac[:, determined]
        cov = variance * np.linalg.pinv(j.T @ j)
        for i, sigma in zip(np.flatnonzero(determined), np.sqrt(np.maximum(np.diag(cov), 0.0))):
            out[i] = float(sigma)
    return out


def _least_squares():
    try:
        from scipy.optimize import least_squares
    except ImportError:
        raise UsageError("snailctl fit needs scipy: pip install 'snailctl[fit]' (`make venv` installs it).") from None
    return least_squares


def fit(book, experiment_id, params, start, model_name="dynamic"):
    """Fit `params` (fit_params.from_names) from `start` (fit_params.start) to the experiment's measured trials."""
    if model_name not in predictions.MODELS:
        raise UsageError(f"unknown model {model_name!r}: use one of {', '.join(predictions.MODELS)}.")
    if model_name != "dynamic":
        raise UsageError("the quasi-static model's displacements depend only on which foot rests, a step function "
                         "of the coefficients, so it cannot be fitted: use --model dynamic.")
    found, left_out = observations(book, experiment_id)
    count = sum(o.count for o in found)
    if count <= len(params):
        raise UsageError(f"experiment {book.experiment(experiment_id)['id']} has {count} measurement"
                         f"{'' if count == 1 else 's'} ({len(found)} measured trial{'' if len(found) == 1 else 's'}),"
                         f" too few to fit {len(params)} parameter{'' if len(params) == 1 else 's'}: it takes at "
                         f"least {len(params) + 1} (`snailctl experiment measure` or `experiment track`).")
    least_squares = _least_squares()
    lower, upper = (np.array(b) for b in zip(*(p.bounds for p in params)))
    x_start = np.clip([start.value(p) for p in params], lower, upper)
    # A value on a bound starts one scale inside it: the trust region's steps near a bound shrink with the
    # distance to it, and its first step is about as large as the start over the scale.
    scales = np.array([p.scale for p in params])
    x0 = np.where(x_start <= lower, lower + START_INSIDE * scales, x_start)
    x0 = np.where(x0 >= upper, upper - START_INSIDE * scales, x0)
    evaluations = [0]

    def f(x):
        evaluations[0] += 1
        return residuals(found, *start.physics(params, x))

    before = f(x_start)
    result = least_squares(f, x0, bounds=(lower, upper), method="trf", diff_step=DIFF_STEP, x_scale=scales,
                           max_nfev=MAX_EVALUATIONS, ftol=TOLERANCE, xtol=TOLERANCE)
    sigmas = _uncertainties(result.jac, result.fun, result.x)
    values = [float(v) if s is not None else float(v0) for v, v0, s in zip(result.x, x_start, sigmas)]
    after = result.fun if np.array_equal(values, result.x) else f(np.array(values))
    fitted = [Fitted(p, float(v0), v, s) for p, v0, v, s in zip(params, x_start, values, sigmas)]
    servo_values = dict(start.servo_values(), **{p.key: v for p, v in zip(params, values) if p.kind == "servo"})
    return Fit(book.experiment(experiment_id)["id"], fitted, count, [o.trial_id for o in found], left_out,
               _rms(before), _rms(after), evaluations[0], start.tables_for(params, values),
               servo_values, bool(result.status > 0))


def _rms(residual):
    return math.sqrt(float(residual @ residual) / len(residual))
