"""How sure a least-squares fit is: standard uncertainties and 95 % intervals that mean what they say (scipy).

For residuals r(x) (model minus measured) at the optimum x of m residuals and n parameters:

- s^2 = sum r^2 / (m - n), the residual variance: the noise as the data show it;
- J, the Jacobian at the optimum over a stencil of 2 steps either side whose step is the parameter's own first
  uncertainty (from scipy's forward-difference Jacobian): the slope over the range the uncertainty is about,
  not over 1e-3 of the value, where a model stepped in time (stick and slip starting a step earlier or later)
  is rough; one Gauss-Newton step with it (polished) takes the optimum to the smooth model's, off the
  roughness the optimiser stopped on;
- sigma = sqrt(diag(s^2 (J^T J)^-1)), and the 95 % interval x +- t sigma, with t Student's 97.5 % quantile for
  m - n degrees of freedom (s^2 is itself estimated: 2.57 for 5 degrees of freedom, 1.96 for many);
- where the model trembles (servo jitter), the labs' trembling is noise as large as the model's realisations
  differ, residual by residual: with_realisations' covariance of least squares under it;
- where that linearisation does not hold, a residual bootstrap: B refits to the model at the optimum plus
  the residuals resampled with replacement (scaled by sqrt(m / (m - n))); sigma is then the refits' standard
  deviation and the interval their 2.5 and 97.5 percentiles.

`bench/fit_recovery.py 100` measures how often the interval holds the truth over 100 noisy labs (docs/model.md).
"""
import math
from dataclasses import dataclass

import numpy as np

LEVEL = 0.95
UNDETERMINED_MM = 1e-6     # a parameter that moves no residual by this much when changed by its size: not determined
NONLINEAR = 0.25           # the two Jacobians' uncertainties differ by more: the linearisation is in doubt


@dataclass
class Uncertainty:
    """A parameter's standard uncertainty and 95 % interval (None, None: not determined), and how it was found."""

    sigma: float = None
    low: float = None
    high: float = None
    method: str = "linearised"        # "linearised" (J at the optimum, Student's t) or "bootstrap"
    nonlinear: bool = False           # the local and the stencil's Jacobians disagree (NONLINEAR)


def _about(value, sigma, t, method, nonlinear):
    """The Uncertainty sigma with its interval value +- t sigma."""
    return Uncertainty(float(sigma), float(value - t * sigma), float(value + t * sigma), method, nonlinear)


def t_factor(dof, level=LEVEL):
    """Student's t quantile for a two-sided interval of `level` with `dof` degrees of freedom."""
    from scipy.stats import t
    return float(t.ppf(0.5 + level / 2, dof))


def sigmas(jac, res, values):
    """sqrt(diag(s^2 (J^T J)^-1)) a parameter, None for one the data do not move (UNDETERMINED_MM)."""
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


def wide_jacobian(f, x, steps, lower, upper, res=None, many=None):
    """J over a stencil of 2 `steps` either side of x (x + k step, k = -2, -1, 1, 2; a point past a bound left out):
    for each residual, the slope at x of the least-squares parabola through the stencil and x (a straight line
    where only 3 points or fewer are left; a zero column where only x is). Where the model is rough (stick and slip
    a time step earlier or later) the slope over the stencil is the smooth model's; many(points), if given,
    evaluates all the points at once (a list of residuals), else f one point at a time."""
    x = np.asarray(x, dtype=float)
    offsets, points = [], []
    for i, h in enumerate(steps):
        kept = []
        for k in (-2, -1, 1, 2):
            p = x.copy()
            p[i] = x[i] + k * h
            if lower[i] <= p[i] <= upper[i] and p[i] != x[i]:
                kept.append(p[i] - x[i])
                points.append(p)
        offsets.append(kept)
    if res is None:
        points.append(x)
    values = (many(points) if many is not None else [f(p) for p in points]) if points else []
    centre = np.asarray(res if res is not None else values[-1], dtype=float)
    columns, at = [], 0
    for kept in offsets:
        if not kept:
            columns.append(np.zeros_like(centre))
            continue
        d = np.array([0.0] + kept)
        rows = np.stack([centre] + [np.asarray(v, dtype=float) for v in values[at:at + len(kept)]])
        at += len(kept)
        design = np.stack([np.ones_like(d), d] + ([d * d] if len(d) >= 4 else []), axis=1)
        coef = np.linalg.lstsq(design, rows, rcond=None)[0]
        columns.append(coef[1])
    return np.stack(columns, axis=1)


def polished(x, res, jac, uncertainties, lower, upper, reach=2.0):
    """One Gauss-Newton step from x with the stencil's Jacobian: the smooth model's least squares, where the
    optimiser stopped on the roughness (its forward differences of 1e-3 of a value see the time steps, not the
    slope); None when the step would move a parameter by more than `reach` of its uncertainties (off the stencil)
    or past a bound, or moves nothing."""
    determined = np.array([u.sigma is not None for u in uncertainties])
    if not determined.any():
        return None
    step = np.zeros(len(x))
    step[determined] = -np.linalg.pinv(jac[:, determined]) @ res
    sigma = np.array([u.sigma if u.sigma is not None else 0.0 for u in uncertainties])
    new = np.asarray(x, dtype=float) + step
    if (np.abs(step) > reach * sigma).any() or (new < lower).any() or (new > upper).any() or not step.any():
        return None
    return new


def linearised(f, x, res, jac_local, lower, upper, scales, many=None):
    """The Uncertainties from J at x over a stencil of each parameter's first uncertainty (many: as
    wide_jacobian's)."""
    return linearised_and_jacobian(f, x, res, jac_local, lower, upper, scales, many)[0]


def linearised_and_jacobian(f, x, res, jac_local, lower, upper, scales, many=None):
    """linearised(), and the stencil's Jacobian it took."""
    m, n = jac_local.shape
    first = sigmas(jac_local, res, x)
    steps = [s if s else 1e-3 * max(1.0, abs(v), sc) for s, v, sc in zip(first, x, scales)]
    jac = wide_jacobian(f, x, steps, lower, upper, res, many=many)
    second = sigmas(jac, res, x)
    t = t_factor(m - n)
    out = []
    for v, a, b in zip(x, first, second):
        if b is None:
            out.append(Uncertainty())
            continue
        nonlinear = a is None or abs(b - a) > NONLINEAR * max(a, b)
        out.append(_about(v, b, t, "linearised", nonlinear))
    return out, jac


def moved(uncertainties, jac, res, x):
    """The linearised uncertainties again at a new x with its residuals res (after polished): sigma from J and the
    new residual variance, the interval about the new value."""
    m, n = jac.shape
    found, t = sigmas(jac, res, x), t_factor(m - n)
    out = []
    for u, v, sigma in zip(uncertainties, x, found):
        if u.sigma is None or sigma is None:
            out.append(u)
            continue
        out.append(_about(v, sigma, t, u.method, u.nonlinear))
    return out


def bootstrap(refit, x, res, count, seed=0, level=LEVEL, on_refit=None):
    """The Uncertainties from `count` refits: refit(offset) fits again to residuals f(x) - offset (the measured
    values moved by the resampled residuals) from x and returns its optimum, or None when stopped early."""
    m, n = len(res), len(x)
    rng = np.random.default_rng(seed)
    centred = (res - res.mean()) * math.sqrt(m / max(m - n, 1))
    fits = []
    for k in range(count):
        offset = res + rng.choice(centred, size=m, replace=True)
        fitted = refit(offset)
        if fitted is None:
            break
        fits.append(fitted)
        if on_refit is not None:
            on_refit(k + 1, count)
    if len(fits) < 2:
        return [Uncertainty() for _ in x], len(fits)
    fits = np.array(fits)
    low, high = np.percentile(fits, [50 * (1 - level), 50 * (1 + level)], axis=0)
    spread = fits.std(axis=0, ddof=1)
    return [Uncertainty(float(s), float(a), float(b), "bootstrap") for s, a, b in zip(spread, low, high)], len(fits)


def with_realisations(uncertainties, jac, res, realised, x, dof, averaged=1):
    """The uncertainties where the noise holds the model's own randomness (the servos' jitter). Each lab's servos
    tremble with their own random numbers, so each residual varies from lab to lab as much as it does between
    the model's realisations (`realised`: the residuals at x of single realisations; C their covariance), the
    more on the trials the jitter moves most, together within a trial; the fit's model, the mean of `averaged`
    realisations, adds C / averaged. The residuals' covariance is then S = s0^2 I + (1 + 1/averaged) C, s0^2 the
    rest of the noise (r.r less what C explains of it, (r.r - (1 + 1/averaged) tr((I - H) C)) / dof, H the
    hat matrix J (J^T J)^-1 J^T; at least 0), and the optimum's that of least squares under S:
    (J^T J)^-1 J^T S J (J^T J)^-1 (s0^2 as estimated, below 0 at times: the sum is kept, at least half of C's
    part). The interval is t sigma, t Student's for dof."""
    determined = np.array([u.sigma is not None for u in uncertainties])
    if not determined.any():
        return uncertainties
    j = jac[:, determined]
    inverse = np.linalg.pinv(j.T @ j)
    solve = inverse @ j.T                                        # the optimum's move for a change of the residuals
    realised = np.asarray(realised, dtype=float)
    deviations = realised - realised.mean(axis=0)
    count = len(deviations)
    moves = deviations @ solve.T                                 # (realisations, determined)
    explained = (np.sum(deviations ** 2) - np.sum((deviations @ solve.T) * (deviations @ j))) / (count - 1)
    factor = 1.0 + 1.0 / averaged
    rest = (float(res @ res) - factor * explained) / dof     # unbiased, so below 0 at times: the sum is kept
    noise, trembling = rest * np.diag(inverse), factor * np.diag(moves.T @ moves) / (count - 1)
    total = np.maximum(noise + trembling, 0.5 * trembling)
    t = t_factor(dof)
    out, found = [], dict(zip(np.flatnonzero(determined), np.sqrt(total)))
    for i, (u, v) in enumerate(zip(uncertainties, x)):
        if u.sigma is None:
            out.append(u)
            continue
        out.append(_about(v, found[i], t, "linearised+realisations", u.nonlinear))
    return out
