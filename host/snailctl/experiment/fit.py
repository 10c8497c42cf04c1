"""Fit robot and servo parameters to an experiment's measured trials by least squares (the fit extra: scipy).

The data: every trial of the experiment with a measurement. A tracked trial gives each tracked foot's
displacement at every frame (from its first frame, the trial's start as `plot trajectory` takes it); a
trial measured by hand (or at the prompt) its displacement over the trial. A trial without a
measurement is left out. The model: the dynamic model (snailctl.model.dynamic) played from rest on the
gait's first lengths for the trial's cycles, as the robot ran it, the trials of one gait but their
phase stepped side by side. Where the servos jitter, the model is the mean over JITTER_SEEDS realisations of
the jitter (one random stream, the fit's seed): what the labs' servos, each trembling with its own random
numbers, give on average; one realisation would stand for one lab only, and the fit would take its luck for a
parameter (backlash 0.70 mm for 0.6 over 100 labs, docs/model.md). The quasi-static model cannot be fitted:
its displacements depend only on which foot rests, a step function of the coefficients, so no gradient leads
anywhere.

scipy.optimize.least_squares (trust region reflective, bounds and scales from fit_params) minimises the sum of
squared residuals (model - measured, in mm), with the Jacobian of forward differences as scipy's 2-point scheme
takes them (1e-3 * |value|), computed in the same evaluation as the residuals: the points x and x + h e_i are
stepped side by side as one batch of chains (dynamic.Chain and ServoChain take a robot and servos for each index
of the batch's leading axis), at the cost of about one. One evaluation of the model is one such batch.
The optimum is then polished by one Gauss-Newton step with the Jacobian over a stencil of twice the uncertainty
either side (fit_stats.polished: the smooth model's optimum, where the optimiser stopped on the roughness of a
model stepped in time). Each parameter's standard uncertainty and 95 % interval are fit_stats' (the residual
variance, that Jacobian, its 4n points one batch, Student's t; with
jitter, the labs' trembling as noise as large as the realisations differ, fit_stats.with_realisations; or a
residual bootstrap); a parameter the data do not move (changed by its own size, or by 1 near 0, it moves no
residual by fit_stats.UNDETERMINED_MM) is reported as not determined (None) and keeps its start value. Ctrl-C
keeps the best values found so far.
"""
import json
import math
from dataclasses import dataclass, field

import numpy as np

from snailctl.errors import UsageError, stopped_by
from snailctl.experiment import fit_params, fit_stats
from snailctl.gait import gaitfile
from snailctl.gait.schedule import Gait, cycle_of, is_knot_gait, shape_at
from snailctl.model import dynamic, predictions

DIFF_STEP = 1e-3
MAX_EVALUATIONS = 200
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


def trial_motion(robot, servos, gait_key, phases_s, cycles, step_s=dynamic.DEFAULT_STEP_S, seeds=1,
                 keep_seeds=False):
    """The dynamic model from rest for `cycles` cycles of the gait (waveform, period_s, amplitude_mm,
    offset_mm) at each phase: (t_s (K,), foot displacements since the start (K, B, 3)); with sequences of P
    robots and servos (_motion) (K, P, B, 3), or (K, P, seeds, B, 3) with keep_seeds."""
    waveform, period_s, amplitude_mm, offset_mm = gait_key
    phases = np.asarray(phases_s, dtype=float)
    phases = np.stack([0 * phases, phases], axis=1)
    command = lambda t: shape_at(waveform, period_s, amplitude_mm, offset_mm, t - phases)[0]  # noqa: E731
    return _motion(robot, servos, command, cycle_of(waveform, period_s), cycles, step_s, seeds, keep_seeds)


def knot_trial_motion(robot, servos, gait, cycles, step_s=dynamic.DEFAULT_STEP_S, seeds=1, keep_seeds=False):
    """trial_motion for a gait from knots (a KnotGait, L2's delay already in its knots): (t_s (K,), foot
    displacements since the start (K, 1, 3)), batched as trial_motion's."""
    def command(t):
        t = np.asarray(t, dtype=float)
        lengths = np.stack(gait.lengths(t[..., 0] if t.ndim else t), axis=-1)
        return lengths if t.ndim else lengths[None, :]
    return _motion(robot, servos, command, gait.cycle_s, cycles, step_s, seeds, keep_seeds)


def _motion(robot, servos, command, cycle_s, cycles, step_s, seeds=1, keep_seeds=False):
    """The dynamic model from rest on command(t) ((B, 2) lengths at a time, (K, B, 2) at times (K, 1, 1)) for
    `cycles` cycles of cycle_s: (t_s (K,), foot displacements since the start (K, B, 3)).

    With sequences of P robots and P servos (of one seed): the P points side by side, each with `seeds`
    realisations of the servos' jitter (dynamic.ServoChain: one random stream, the same for every point) and
    the displacements their mean, (K, P, B, 3); keep_seeds: every realisation's, (K, P, seeds, B, 3)."""
    n = max(dynamic.STEPS_PER_CYCLE_MIN, round(cycle_s / step_s))
    if n * cycles > dynamic.STEPS_MAX:
        raise UsageError(f"the dynamic model would take {n * cycles} steps for {cycles} cycles of {cycle_s:g} s, "
                         f"more than {dynamic.STEPS_MAX}.")
    h = cycle_s / n
    first = command(np.array(0.0))
    batched = isinstance(robot, (list, tuple))
    if batched:
        first = np.broadcast_to(first, (len(robot), seeds) + first.shape)
        robot, servos = list(robot), list(servos)
    servo = dynamic.ServoChain(servos, first, h)
    chain = dynamic.Chain(robot, first, h)
    start = chain.positions_mm()
    mean = batched and not keep_seeds
    moved = np.zeros((n * cycles + 1,) + (start.shape[:1] + start.shape[2:] if mean else start.shape))
    for block in range(1, n * cycles + 1, dynamic.COMMAND_BLOCK):
        steps = np.arange(block, min(block + dynamic.COMMAND_BLOCK, n * cycles + 1))
        for k, target in zip(steps.tolist(), command((steps * h).reshape(-1, 1, 1))):
            chain.step(servo.follow(target, k * h))
            moved[k] = (chain.positions_mm() - start).mean(axis=1) if mean else chain.positions_mm() - start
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


def _interp(x, xp, fp):
    """np.interp of every column of fp (K, ...) at x, along its first axis: (len(x), ...)."""
    x = np.clip(x, xp[0], xp[-1])
    i = np.clip(np.searchsorted(xp, x, side="right") - 1, 0, len(xp) - 2)
    w = ((x - xp[i]) / (xp[i + 1] - xp[i])).reshape((-1,) + (1,) * (fp.ndim - 1))
    return fp[i] * (1 - w) + fp[i + 1] * w


def residuals(found, robot, servos):
    """Model minus measured, in mm: one a hand-measured trial, one a tracked frame of each tracked foot."""
    return model_residuals(found, [(robot, servos)])[0]


def model_residuals(found, points, seeds=1, keep_seeds=False):
    """residuals() at P points (robot, servos of one seed) stepped side by side, the model the mean over `seeds`
    realisations of the servos' jitter: (P, m); keep_seeds: each realisation's, (P, seeds, m)."""
    robots, servos = [p[0] for p in points], [p[1] for p in points]
    out = {}
    for (gait_key, cycles), members in _groups(found).items():
        if gait_key[0] == "trial":
            t, moved = knot_trial_motion(robots, servos, members[0].gait, cycles, seeds=seeds, keep_seeds=keep_seeds)
        else:
            t, moved = trial_motion(robots, servos, gait_key, [o.gait.phase_s for o in members], cycles, seeds=seeds,
                                    keep_seeds=keep_seeds)
        for b, obs in enumerate(members):
            motion = moved[..., b, :]                                   # (K, P[, seeds], 3)
            if obs.feet:
                gaps = [_interp(tf, t, motion[..., foot - 1]) - xf.reshape((-1,) + (1,) * (motion.ndim - 2))
                        for foot, (tf, xf) in sorted(obs.feet.items())]
                out[obs.trial_id] = np.concatenate([gap - gap.mean(axis=0) for gap in gaps])
            else:
                out[obs.trial_id] = (motion[-1].mean(axis=-1) - obs.measured_mm)[None]
    return np.moveaxis(np.concatenate([out[o.trial_id] for o in found]), 0, -1)


@dataclass
class Fitted:
    """One parameter's outcome: where it started, where it ended, its standard uncertainty (None: the data do
    not determine it, or the fit was stopped first) and its 95 % interval (fit_stats)."""

    param: fit_params.Param
    start: float
    value: float
    uncertainty: float
    interval: tuple = (None, None)
    method: str = None           # "linearised" or "bootstrap" (fit_stats), None without an uncertainty
    nonlinear: bool = False

    def as_dict(self):
        p = self.param
        return {"name": p.name, "key": p.key, "kind": p.kind, "foot": p.foot, "start": self.start,
                "value": self.value, "uncertainty": self.uncertainty, "interval_95": list(self.interval),
                "uncertainty_method": self.method, "nonlinear": self.nonlinear}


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
    converged: bool = True  # False: stopped at MAX_EVALUATIONS, or by a signal
    servos: dict = field(default_factory=dict)   # the fitted robot file's [servos] table
    stopped_by: str = None  # "Ctrl-C" or a signal's name: the best values found so far, no uncertainties
    bootstrap_refits: int = 0

    @property
    def servo_fitted(self):
        return [f for f in self.fitted if f.param.kind == "servo"]


@dataclass
class Evaluation:
    """A fit's progress, after each evaluation of the model: the stage ("fitting", "uncertainty", "bootstrap"),
    evaluations so far and at most, the residual RMS of this one and the best, seconds so far and an estimate of
    the seconds left (at most, for the fitting stage: its evaluations are capped, not known)."""

    stage: str
    evaluation: int
    evaluations_max: int
    rms_mm: float
    best_rms_mm: float
    elapsed_s: float
    left_s: float


def _least_squares():
    try:
        from scipy.optimize import least_squares
    except ImportError:
        raise UsageError("snailctl fit needs scipy: pip install 'snailctl[fit]' (`make venv` installs it).") from None
    return least_squares


MODELS = ("dynamic",)   # the quasi-static model's displacements are a step function of the coefficients
BOOTSTRAP_MAX = 1000


def fit(book, experiment_id, params, start, model_name="dynamic", progress=None, bootstrap=0, clock=None):
    """Fit `params` (fit_params.from_names) from `start` (fit_params.start) to the experiment's measured trials.

    progress(Evaluation) after each evaluation; `bootstrap` refits for the uncertainties (0: linearised, see
    fit_stats). Ctrl-C or a terminating signal keeps the best values so far (Fit.stopped_by, no uncertainties);
    one during the uncertainties keeps the fitted values without them."""
    import time
    clock = clock or time.monotonic
    if model_name not in MODELS:
        raise UsageError(f"unknown model {model_name!r} for a fit: use {', '.join(MODELS)} (the quasi-static "
                         "model's displacements depend only on which foot rests, a step function of the "
                         "coefficients, so no gradient leads a fit anywhere).", "model_name")
    if isinstance(bootstrap, bool) or not isinstance(bootstrap, int) or not 0 <= bootstrap <= BOOTSTRAP_MAX:
        raise UsageError(f"the bootstrap takes 0 to {BOOTSTRAP_MAX} refits, not {bootstrap!r}.", "bootstrap")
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
    t0 = clock()
    seeds = JITTER_SEEDS if trembles(start, params) else 1
    state = {"evaluations": 0, "best": None, "stage": "fitting", "cap": MAX_EVALUATIONS + 1, "jac": None}

    def run(points, keep_seeds=False):
        """The residuals at every point of parameters, stepped side by side: one evaluation of the model."""
        out = model_residuals(found, [start.physics(params, np.asarray(v, dtype=float)) for v in points], seeds,
                              keep_seeds)
        state["evaluations"] += 1
        return out

    def report(r):
        if progress is not None:
            done, elapsed = state["evaluations"], clock() - t0
            progress(Evaluation(state["stage"], done, state["cap"], _rms(r), _rms(state["best"][1]), elapsed,
                                elapsed / done * max(state["cap"] - done, 0)))

    def f(x):
        """The residuals at x; beside them, in the same evaluation, the forward differences jac() returns."""
        x = np.array(x, dtype=float)
        ahead = _forward_steps(x, lower, upper)
        rows = run([x] + [x + np.eye(len(x))[i] * h for i, h in enumerate(ahead)])
        r = rows[0]
        state["jac"] = (x, ((rows[1:] - r) / ahead[:, None]).T)
        if state["stage"] == "fitting" and (state["best"] is None or r @ r < state["best"][1] @ state["best"][1]):
            state["best"] = (x, r)
        report(r)
        return r

    def jac(x, *_):
        if state["jac"] is None or not np.array_equal(state["jac"][0], x):
            f(x)
        return state["jac"][1]

    def many(points):
        rows = run(points)
        report(rows[0])
        return list(rows)

    stopped, sigmas, result = None, [fit_stats.Uncertainty() for _ in params], None
    try:
        before = f(x_start)
        result = least_squares(f, x0, jac=jac, bounds=(lower, upper), method="trf", x_scale=scales,
                               max_nfev=MAX_EVALUATIONS, ftol=TOLERANCE, xtol=TOLERANCE)
        x, res = np.asarray(result.x, dtype=float), result.fun
        jittery = seeds > 1 and _servo_values(start, params, x)["jitter_us"] > 0
        state.update(stage="uncertainty", cap=state["evaluations"] + 2 + jittery)
        sigmas, wide = fit_stats.linearised_and_jacobian(f, x, res, result.jac, lower, upper, scales, many=many)
        better = fit_stats.polished(x, res, wide, sigmas, lower, upper)
        if better is not None:   # the smooth model's optimum, off the roughness the optimiser stopped on
            x, res = better, f(better)
            sigmas = fit_stats.moved(sigmas, wide, res, x)
        if jittery:      # the labs' jitter is noise as large as the model's realisations differ, trial by trial
            (each,) = run([x], keep_seeds=True)
            report(res)
            sigmas = fit_stats.with_realisations(sigmas, wide, res, each, x, len(res) - len(params), averaged=seeds)
        if bootstrap:
            sigmas = _bootstrap(least_squares, f, jac, x, res, lower, upper, scales, bootstrap, state, sigmas)
    except KeyboardInterrupt as e:
        if state["best"] is None:
            raise
        stopped = stopped_by(e)
        if result is None:
            x, res = state["best"]
        sigmas = [fit_stats.Uncertainty() for _ in params] if state["stage"] == "fitting" else sigmas
    determined = [u.sigma is not None or stopped is not None for u in sigmas]
    values = [float(v) if d else float(v0) for v, v0, d in zip(x, x_start, determined)]
    after = res if np.array_equal(values, x) or stopped else f(np.array(values))
    fitted = [Fitted(p, float(v0), v, u.sigma, (u.low, u.high), u.method if u.sigma is not None else None,
                     u.nonlinear) for p, v0, v, u in zip(params, x_start, values, sigmas)]
    servo_values = dict(start.servo_values(), **{p.key: v for p, v in zip(params, values) if p.kind == "servo"})
    converged = result is not None and bool(result.status > 0) and stopped is None
    return Fit(book.experiment(experiment_id)["id"], fitted, count, [o.trial_id for o in found], left_out,
               _rms(before), _rms(after), state["evaluations"], start.tables_for(params, values),
               servo_values, converged, start.servos_for(params, values), stopped,
               state.get("refits", 0))


def _bootstrap(least_squares, f, jac, x, res, lower, upper, scales, count, state, linear):
    """fit_stats.bootstrap through least_squares from x; the linearised uncertainties if stopped before two."""
    state.update(stage="bootstrap", refits=0, cap=state["evaluations"] * (count + 1))   # a refit about as long

    def refit(offset):
        state["refits"] += 1
        done = least_squares(lambda v: f(v) - offset, x, jac=jac, bounds=(lower, upper), method="trf",
                             x_scale=scales, max_nfev=MAX_EVALUATIONS, ftol=TOLERANCE, xtol=TOLERANCE)
        return np.asarray(done.x, dtype=float)

    try:
        out, kept = fit_stats.bootstrap(refit, x, res, count)
    except KeyboardInterrupt:
        state["refits"] -= 1
        raise
    return out if kept >= 2 else linear


JITTER_SEEDS = 16     # realisations of the servos' jitter the model averages (what the labs' servos give on average)


def trembles(start, params):
    """Whether the model's servos can jitter: a start value of jitter_us above 0, or jitter_us fitted."""
    return start.servo_values()["jitter_us"] > 0 or any(p.key == "jitter_us" for p in params)


def _servo_values(start, params, x):
    return dict(start.servo_values(), **{p.key: float(v) for p, v in zip(params, x) if p.kind == "servo"})


def _forward_steps(x, lower, upper):
    """The forward differences' steps as scipy's 2-point scheme takes them for diff_step=DIFF_STEP: DIFF_STEP * |x|
    away from 0 (sqrt(machine epsilon) * max(1, |x|) at 0), backward where the step would cross a bound."""
    sign = np.where(x >= 0, 1.0, -1.0)
    h = DIFF_STEP * sign * np.abs(x)
    h = np.where((x + h) - x == 0, np.finfo(float).eps ** 0.5 * sign * np.maximum(1.0, np.abs(x)), h)
    h = np.where(((x + h < lower) | (x + h > upper)) & (x - h >= lower) & (x - h <= upper), -h, h)
    return (x + h) - x


def _rms(residual):
    return math.sqrt(float(residual @ residual) / len(residual))
