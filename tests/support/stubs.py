"""Stand-ins for the long optimisations, for the tests that check how a result is reported, written or run
from the command line, not what it is (the optimisers' own tests compute it for real: tests/host/experiment/
test_fit.py, tests/host/design/test_search.py and docs/gaits.md's table):

- the fit's least_squares stops where it starts, after one evaluation; the rest of snailctl fit runs (the
  notebook's trials, the checks, the model's residuals, the uncertainties, the files);
- the optimiser's dynamic model is the quasi-static one (a tenth of a second, not several): the command
  renders, and writes the gait file, as it does.

In a child process: `python -m tests.support.stubs snailctl-args...` is snailctl with both (command() gives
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


def design_without_the_dynamic_model(monkeypatch=None):
    """Make search.design optimise with the quasi-static model when asked for the dynamic one (the result still
    names the dynamic model's physics)."""
    from snailctl.design import search
    from snailctl.model import predictions
    real = search.design

    def design(objective="speed", robot_path=None, model_name="quasi-static", calibration_path=None,
               friction_n=None, *rest):
        result, phys, limits = real(objective, robot_path, "quasi-static", calibration_path, friction_n, *rest)
        if model_name == "dynamic":
            phys = predictions.physics(robot_path, friction_n, model_name, calibration_path)
        return result, phys, limits

    if monkeypatch is None:
        search.design = design
    else:
        monkeypatch.setattr(search, "design", design)


def command(*args):
    """(argv, environment additions) of snailctl `args` in a child with both stand-ins."""
    return [sys.executable, "-m", "tests.support.stubs", *map(str, args)], {"PYTHONPATH": str(ROOT)}


if __name__ == "__main__":
    fit_without_optimising()
    design_without_the_dynamic_model()
    from snailctl.cli import main
    sys.argv = ["snailctl", *sys.argv[1:]]
    main()
