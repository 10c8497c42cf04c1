"""Stand-ins for the long optimisations, for the tests that check how a result is reported, written or run
from the command line, not what it is (the optimisers' own tests compute it for real: tests/host/experiment/
test_fit.py, tests/host/design/test_search.py, tests/host/model/test_dynamic.py, the docs' tables):

- the fit's least_squares stops where it starts, after one evaluation, and the uncertainties' central
  Jacobian is one of ones (no evaluation); the rest of snailctl fit runs (the notebook's trials, the checks,
  the model's residuals, the uncertainties from those Jacobians, the files);
- the dynamic model's predict and sweep (and with them the optimiser's scoring) are the quasi-static model's,
  a thousandth of the time: a command with --model dynamic parses, renders and writes its files as it does
  (tests/host/model/test_dynamic.py and the docs' tables hold what the dynamic model predicts).

In a child process: `python -m tests.support.stubs snailctl-args...` is snailctl with both (command() gives
the argv and the PYTHONPATH it needs).
"""
import dataclasses
import sys
import types

import numpy as np

from tests.support.paths import ROOT


def least_squares_at_the_start(f, x0, **options):
    """scipy.optimize.least_squares's result for a fit that stops at x0: one evaluation, a Jacobian of ones."""
    x = np.asarray(x0, dtype=float)
    residuals = f(x)
    return types.SimpleNamespace(x=x, fun=residuals, jac=np.ones((len(residuals), len(x))), status=1, nfev=1)


def wide_jacobian_of_ones(f, x, steps, lower, upper, res=None, many=None):
    """fit_stats.wide_jacobian's shape without evaluating the model."""
    return np.ones((len(res), len(x)))


def no_polish(*args, **options):
    """fit_stats.polished that never moves the fit."""
    return None


def fit_without_optimising(monkeypatch=None):
    """Make snailctl fit stop at its start values (through `monkeypatch`, or for the whole process)."""
    from snailctl.experiment import fit, fit_stats
    if monkeypatch is None:
        fit._least_squares = lambda: least_squares_at_the_start
        fit_stats.wide_jacobian = wide_jacobian_of_ones
        fit_stats.polished = no_polish
    else:
        monkeypatch.setattr(fit, "_least_squares", lambda: least_squares_at_the_start)
        monkeypatch.setattr(fit_stats, "wide_jacobian", wide_jacobian_of_ones)
        monkeypatch.setattr(fit_stats, "polished", no_polish)


def quasi_static_for_dynamic(monkeypatch=None):
    """Make the dynamic model's predict and sweep answer with the quasi-static model's predictions, labelled
    dynamic and without slip (so the optimiser scores with them too)."""
    from snailctl.model import dynamic, quasistatic

    def as_dynamic(p):
        return dataclasses.replace(p, model="dynamic", slip_mm_per_cycle=(0.0,) * len(p.feet_mm_per_cycle))

    def predict(gait, robot=None, friction_n=None, servos=None, step_s=None, progress=None):
        return as_dynamic(quasistatic.predict(gait, friction_n, robot))

    def sweep(gait, points, robot=None, friction_n=None, servos=None, step_s=None, progress=None):
        return [as_dynamic(p) for p in quasistatic.sweep(gait, points, friction_n, robot)]

    for name, stand_in in (("predict", predict), ("sweep", sweep)):
        if monkeypatch is None:
            setattr(dynamic, name, stand_in)
        else:
            monkeypatch.setattr(dynamic, name, stand_in)


def serve_without_serving(monkeypatch):
    """Make snailctl serve return where it would start serving: its checks, the board's port opened, the bench
    made and closed, no web server, no registry entry (tests/host/serve and tests/browser serve for real)."""
    from snailctl.serve import server
    monkeypatch.setattr(server, "_run", lambda web_server, started: None)


def command(*args):
    """(argv, environment additions) of snailctl `args` in a child with both stand-ins."""
    return [sys.executable, "-m", "tests.support.stubs", *map(str, args)], {"PYTHONPATH": str(ROOT)}


if __name__ == "__main__":
    fit_without_optimising()
    quasi_static_for_dynamic()
    from snailctl.cli import main
    sys.argv = ["snailctl", *sys.argv[1:]]
    main()
