"""A stand-in for the fit's optimiser, for the tests that check how a fit is reported, written or run from the
command line, not where it converges (tests/host/experiment/test_fit.py runs it for real): scipy's
least_squares replaced by one that stops where it starts, after one evaluation. Everything else of
snailctl fit runs: the notebook's trials, the checks, the model's residuals, the uncertainties, the files.

In a child process: `python -m tests.support.stubs snailctl-args...` is snailctl with it (command() gives
the argv and the PYTHONPATH it needs).
"""
import sys
import types

import numpy as np

from tests.support.paths import ROOT


def least_squares_at_the_start(f, x0, **options):
    """scipy.optimize.least_squares's result for a fit that stops at x0: one evaluation, a Jacobian of ones."""
    x = np.asarray(x0, dtype=float)
    residuals = f(x)
    return types.SimpleNamespace(x=x, fun=residuals, jac=np.ones((len(residuals), len(x))), status=1, nfev=1)


def fit_without_optimising(monkeypatch=None):
    """Make snailctl fit stop at its start values (through `monkeypatch`, or for the whole process)."""
    from snailctl.experiment import fit
    if monkeypatch is None:
        fit._least_squares = lambda: least_squares_at_the_start
    else:
        monkeypatch.setattr(fit, "_least_squares", lambda: least_squares_at_the_start)


def command(*args):
    """(argv, environment additions) of snailctl `args` in a child whose fit does not optimise."""
    return [sys.executable, "-m", "tests.support.stubs", *map(str, args)], {"PYTHONPATH": str(ROOT)}


if __name__ == "__main__":
    fit_without_optimising()
    from snailctl.cli import main
    sys.argv = ["snailctl", *sys.argv[1:]]
    main()
