"""The two gait problems as linear programmes over the rate vertices (snailctl.design.rates), solved with
scipy's HiGHS (scipy is the `optimize` extra: imported only here, only when a programme is solved).

A periodic gait spends the fraction w_p of its cycle at rate vertex r_p (sum w_p = 1, w_p >= 0) and
returns to its lengths: sum w_p r_p = 0. Its mean velocity is sum w_p V(r_p), its friction power
sum w_p P(r_p) (V, P linear between vertices, so these are exact for any gait, not only for one made of
vertices).
  speed:       maximise sum w V            (the fastest forward gait)
  efficiency:  minimise sum w P  subject to  sum w V = v   (least energy per mm at the speed v)
"""
from dataclasses import dataclass

import numpy as np

from snailctl.design import rates
from snailctl.errors import UsageError


@dataclass(frozen=True)
class Mix:
    """A solution: the vertices, their time fractions, the mean velocity (mm/s) and friction power (mW)."""

    vertices: np.ndarray
    weights: np.ndarray
    va_mm_s: float
    pa_mw: float

    @property
    def energy_mj_per_mm(self):
        return self.pa_mw / self.va_mm_s if self.va_mm_s > 0 else float("inf")

    def moving(self, tol=1e-9):
        """(vertices, weights) of the phases that move (rest dropped), weights renormalised to 1."""
        keep = (self.weights > tol) & np.any(self.vertices != 0, axis=1)
        w = self.weights[keep]
        return self.vertices[keep], w / w.sum()


def _linprog():
    try:
        from scipy.optimize import linprog
    except ImportError:
        raise UsageError("the optimiser needs scipy: pip install 'snailctl[optimize]'.") from None
    return linprog


def _solve(cost, extra_rows, extra_rhs, robot, speed_mm_s):
    r = rates.vertices(speed_mm_s)
    V, P = rates.velocity_and_power(r, robot)
    a_eq = np.vstack([r[:, 0], r[:, 1], np.ones(len(r))] + [row(V, P) for row in extra_rows])
    b_eq = np.array([0.0, 0.0, 1.0] + list(extra_rhs))
    res = _linprog()(cost(V, P), A_eq=a_eq, b_eq=b_eq, bounds=[(0, None)] * len(r), method="highs")
    if res.status != 0:
        return None
    w = np.where(res.x > 1e-12, res.x, 0.0)
    return Mix(r, w, float(w @ V), float(w @ P))


def fastest(robot, speed_mm_s):
    """The Mix of the fastest forward gait under the speed limits (tail, head) in mm/s."""
    return _solve(lambda V, P: -V, [], [], robot, speed_mm_s)


def most_efficient(robot, speed_mm_s, va_mm_s):
    """The Mix with the least friction power at mean velocity va_mm_s (mm/s, above 0); UsageError if no gait
    within the speed limits is that fast."""
    top = fastest(robot, speed_mm_s)
    if not 0 < va_mm_s <= top.va_mm_s * (1 + 1e-9):
        raise UsageError(f"no gait within the servos' limits walks forward at {va_mm_s:.4g} mm/s: the fastest "
                         f"walks at {top.va_mm_s:.4g} mm/s (give --speed above 0 and at most that).")
    va_mm_s = min(va_mm_s, top.va_mm_s)
    return _solve(lambda V, P: P, [lambda V, P: V], [va_mm_s], robot, speed_mm_s)
