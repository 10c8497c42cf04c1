"""snailctl.experiment.fit_stats: intervals that hold the truth as often as they say, on a model whose truth is known
in closed form (an exponential decay, y = a exp(-b t), a few noisy points: few degrees of freedom, where an interval
of 2 sigma without Student's t holds the truth in 86 % of the labs, not 95 %), and the bootstrap's refits."""
import numpy as np
import pytest
from scipy.optimize import least_squares
from scipy.stats import binom

from snailctl.experiment import fit_stats

T = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
TRUTH = np.array([10.0, 0.8])
NOISE = 0.3
REPEATS = 200
LOWER, UPPER = np.array([0.0, 0.0]), np.array([100.0, 10.0])


def lab(rng):
    measured = TRUTH[0] * np.exp(-TRUTH[1] * T) + rng.normal(0.0, NOISE, len(T))
    return lambda x: x[0] * np.exp(-x[1] * T) - measured


def fitted(f):
    result = least_squares(f, [8.0, 1.0], bounds=(LOWER, UPPER), diff_step=1e-3)
    return result, fit_stats.linearised(f, result.x, result.fun, result.jac, LOWER, UPPER, [1.0, 0.1])


def test_the_95_percent_interval_holds_the_truth_in_95_percent_of_the_labs():
    """200 seeded labs; the count inside must be one a 95 % interval gives but for 1 lab in 200 (binomial)."""
    rng = np.random.default_rng(19)
    inside, within_two = np.zeros(2, int), np.zeros(2, int)
    for _ in range(REPEATS):
        result, found = fitted(lab(rng))
        for i, u in enumerate(found):
            inside[i] += u.low <= TRUTH[i] <= u.high
            within_two[i] += abs(result.x[i] - TRUTH[i]) <= 2 * u.sigma
            assert u.high - result.x[i] == pytest.approx(result.x[i] - u.low)
            assert (u.high - u.low) / (2 * u.sigma) == pytest.approx(fit_stats.t_factor(len(T) - 2))   # 3.18
    low = binom.ppf(0.005, REPEATS, 0.95)            # 183 of 200: below it, 1 in 200 labs of a true 95 %
    assert (inside >= low).all(), inside
    assert (within_two < low).all(), within_two     # the old claim, 2 sigma as 95 %, does not hold here


def test_the_wide_jacobian_is_the_slope_over_the_uncertainty():
    """A rough function (a staircase of 1e-3 under a slope of 2): scipy's forward difference of 1e-4 sees the step,
    not the slope; the stencil over the uncertainty sees the slope."""
    def f(x):
        v = x[0]
        return np.array([2 * (np.floor(v * 1000) / 1000), 2 * v, -2 * v]) - np.array([1.0, 1.1, -0.9])
    res = f(np.array([0.5]))
    jac = ((f(np.array([0.5001])) - res) / 1e-4)[:, None]
    assert jac[0, 0] == 0.0                     # the forward difference sees a stair's tread
    (u,) = fit_stats.linearised(f, np.array([0.5]), res, jac, np.array([0.0]), np.array([1.0]), [0.1])
    assert u.sigma == pytest.approx(np.sqrt(res @ res / 2 / 12), rel=0.05)        # J^T J = 4 + 4 + 4
    assert fit_stats.sigmas(jac, res, [0.5])[0] == pytest.approx(np.sqrt(res @ res / 2 / 8))   # the tread's 0


def test_the_wide_jacobian_is_the_parabolas_slope_and_leaves_out_what_lies_past_a_bound():
    def f(x):
        return np.array([x[0] ** 2, 3 * x[0] + x[1], x[0] * x[1]])
    x = np.array([1.0, 2.0])
    jac = fit_stats.wide_jacobian(f, x, [0.1, 0.2], np.array([-5.0, -5.0]), np.array([5.0, 5.0]))
    # through a parabola's own points the least-squares parabola is exact: J = [[2x, 0], [3, 1], [y, x]]
    assert jac == pytest.approx(np.array([[2.0, 0.0], [3.0, 1.0], [2.0, 1.0]]), abs=1e-9)
    # at the lower bound only x, x + h, x + 2h are left: the least-squares line's slope, (f(2h) - f(0)) / 2h
    at_bound = fit_stats.wide_jacobian(f, np.array([0.0, 2.0]), [0.1, 0.2], np.array([0.0, -5.0]),
                                       np.array([5.0, 5.0]))
    assert at_bound[0, 0] == pytest.approx(0.04 / 0.2) and at_bound[1, 0] == pytest.approx(3.0)


def test_the_polish_takes_a_linear_model_to_its_least_squares_and_refuses_a_step_off_the_stencil():
    a = np.array([[1.0, 0.0], [1.0, 1.0], [1.0, 2.0], [1.0, 3.0]])
    y = np.array([1.0, 2.9, 5.2, 6.8])
    best = np.linalg.lstsq(a, y, rcond=None)[0]                  # 1.05 and 1.94

    def f(x):
        return a @ x - y
    x = best + np.array([0.05, -0.03])                            # where an optimiser might have stopped
    found = fit_stats.linearised(f, x, f(x), a, np.array([-9.0, -9.0]), np.array([9.0, 9.0]), [1.0, 1.0])
    jac = fit_stats.wide_jacobian(f, x, [u.sigma for u in found], np.array([-9.0, -9.0]), np.array([9.0, 9.0]))
    assert fit_stats.polished(x, f(x), jac, found, np.array([-9.0, -9.0]), np.array([9.0, 9.0])) == \
        pytest.approx(best)
    far = best + np.array([5.0, 0.0])                             # 5 mm off: many uncertainties away
    assert fit_stats.polished(far, f(far), jac, found, np.array([-9.0, -9.0]), np.array([9.0, 9.0])) is None
    assert fit_stats.polished(x, f(x), jac, found, np.array([-9.0, -9.0]), np.array([1.0, 9.0])) is None  # 1.05 > 1


def test_the_bootstrap_refits_resampled_residuals_and_its_interval_holds_the_truth():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 2, 12)
    measured = TRUTH[0] * np.exp(-TRUTH[1] * t) + rng.normal(0.0, NOISE, len(t))

    def f(x):
        return x[0] * np.exp(-x[1] * t) - measured
    result = least_squares(f, [8.0, 1.0], bounds=(LOWER, UPPER))
    refits = []

    def refit(offset):
        refits.append(offset)
        return least_squares(lambda x: f(x) - offset, result.x, bounds=(LOWER, UPPER)).x
    found, kept = fit_stats.bootstrap(refit, result.x, result.fun, 60, seed=1)
    assert kept == 60 and len(refits) == 60 and all(u.method == "bootstrap" for u in found)
    linear = fit_stats.linearised(f, result.x, result.fun, result.jac, LOWER, UPPER, [1.0, 0.1])
    for i, (u, v) in enumerate(zip(found, linear)):
        assert u.low <= TRUTH[i] <= u.high
        assert u.sigma == pytest.approx(v.sigma, rel=0.35)     # a smooth model: both ways agree within the scatter
    stopped = fit_stats.bootstrap(lambda offset: None, result.x, result.fun, 10)
    assert stopped[1] == 0 and all(u.sigma is None for u in stopped[0])


def test_with_the_models_realisations_the_interval_holds_the_truth_where_the_noise_differs_trial_by_trial():
    """A straight line y = a + b t through 7 points whose noise is mostly the model's own randomness, as large as
    it is in the servo fit's trials (bench/fit_recovery.py's second case: 0.005 to 0.3 mm a trial from the labs'
    jitter, 0.1 mm of measurement): each lab's points tremble with their own draws, the fitted model is the mean
    of 16 draws of its own. 400 seeded labs; the count inside must be one a 95 % interval gives but for 1 lab in
    100 (binomial, both ways). s^2 (J^T J)^-1 alone pools the noise over the points and holds the truth far more
    often than it says (99 % when measured): it fails the band."""
    t = np.linspace(0.0, 1.5, 7)
    spread = np.array([0.005, 0.17, 0.3, 0.19, 0.3, 0.17, 0.005])
    truth, jac, seeds, repeats = np.array([1.0, 2.0]), np.stack([np.ones_like(t), t], axis=1), 16, 400
    rng = np.random.default_rng(19)
    inside, alone = np.zeros(2, int), np.zeros(2, int)
    for _ in range(repeats):
        measured = jac @ truth + rng.normal(0.0, spread) + rng.normal(0.0, 0.1, len(t))
        draws = rng.normal(0.0, spread, (seeds, len(t)))

        def f(x):
            return jac @ x + draws.mean(axis=0) - measured
        x = np.linalg.lstsq(jac, measured - draws.mean(axis=0), rcond=None)[0]
        linear = fit_stats.linearised(f, x, f(x), jac, np.full(2, -10.0), np.full(2, 10.0), [1.0, 1.0])
        found = fit_stats.with_realisations(linear, jac, f(x), [jac @ x + d - measured for d in draws], x,
                                            len(t) - 2, averaged=seeds)
        for i in range(2):
            inside[i] += found[i].low <= truth[i] <= found[i].high
            alone[i] += linear[i].low <= truth[i] <= linear[i].high
            assert found[i].method == "linearised+realisations"
    low, high = binom.ppf(0.005, repeats, 0.95), binom.ppf(0.995, repeats, 0.95)     # 370 and 389 of 400
    assert ((low <= inside) & (inside <= high)).all(), inside
    assert (alone > high).all(), alone
