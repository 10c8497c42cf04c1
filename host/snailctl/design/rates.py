"""The friction balance as a function of the two length rates, and the rate vectors an optimum needs.

For a quasi-static robot (any loads and coefficients, snailctl.model.friction) the body velocity V and
the friction power P at length rates r = (dL1/dt, dL2/dt) depend on r alone and are positively
homogeneous: V(k r) = k V(r), P(k r) = k P(r) for k >= 0. The foot at rest and every foot's direction
change only where the order of c = (0, a, a + b) changes: on the lines a = 0, b = 0 and a + b = 0.
These six rays cut the rate rectangle |a| <= s1, |b| <= s2 into sectors on each of which V and P are
linear; the corners of the pieces are the origin, the rectangle's corners, the ends of the axes and
the points (m, -m), (-m, m), m = min(s1, s2). So every time-average of V and P a gait can reach is a
weighted mean of their values at these VERTEX points: the gait problems are linear programmes on them.
"""
import numpy as np

from snailctl.model.friction import balance, relative_velocities


def vertices(speed_mm_s):
    """(11, 2) rate vectors in mm/s: the origin, the corners, the axis ends and the anti-diagonal ends."""
    s1, s2 = speed_mm_s
    m = min(s1, s2)
    return np.array([(0, 0), (s1, s2), (s1, -s2), (-s1, s2), (-s1, -s2),
                     (s1, 0), (-s1, 0), (0, s2), (0, -s2), (m, -m), (-m, m)], dtype=float)


def velocity_and_power(rates_mm_s, robot):
    """(V (...), P (...)) in mm/s and mW for rate vectors (..., 2) on `robot` (3 feet): the body's mean
    velocity (v1 + v2 + v3) / 3 and the power friction dissipates."""
    forward, backward = robot.kinetic_n()
    c = relative_velocities(rates_mm_s)
    u, _ = balance(c, forward, backward)
    v = u[..., None] + c
    return v.mean(axis=-1), np.where(v > 0, v * forward, -v * backward).sum(axis=-1)
