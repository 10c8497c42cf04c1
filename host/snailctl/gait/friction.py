"""The friction balance of a chain of feet, exact and vectorised: which velocity the body takes.

The lengths fix every foot's velocity relative to foot 1: v_i = u + c_i (c_1 = 0, c_i = dL_1 + ... +
dL_{i-1}). Foot i resists with -F_forward_i when v_i > 0, +F_backward_i when v_i < 0, and anything
in [-F_forward_i, F_backward_i] at rest. One unknown u remains. With mass M and a time step h
(Moreau's implicit step, velocities at the end of the step), u solves

    M (u - u_free) in h * (sum of the feet's friction at u),

i.e. u minimises  M/2 (u - u_free)^2 + h * sum_i D_i(u + c_i),  D_i(v) = F_forward_i v+ + F_backward_i v-,
a strictly convex piecewise quadratic: its minimum is at one foot's kink u = -c_k (foot k at rest)
or between kinks. With M = 0 the first term vanishes and u is the friction forces' weighted median:
the quasi-static balance (and with equal, isotropic feet the paper's Eq. 3: the foot whose relative
velocity is the median rests). Forces are in N, masses in kg, velocities in mm/s, h in s.
"""
import numpy as np


def balance(c, forward_n, backward_n, mass_kg=0.0, u_free=0.0, step_s=1.0):
    """(u, resting) for relative velocities c (..., N): u (...) the velocity of foot 1, resting (...) the
    index of the foot held at rest (u = -c[resting]) or -1 if every foot slides (only with mass)."""
    c = np.asarray(c, dtype=float)
    forward_n = np.broadcast_to(forward_n, c.shape)
    backward_n = np.broadcast_to(backward_n, c.shape)
    kinks = -c
    order = np.argsort(kinks, axis=-1, kind="stable")
    sorted_kinks = np.take_along_axis(kinks, order, axis=-1)
    jumps = np.take_along_axis(forward_n + backward_n, order, axis=-1)
    total_backward = backward_n.sum(axis=-1, keepdims=True)
    # slope[j]: the friction sum's derivative left of kink j (j < N), right of every kink (j = N).
    slope = np.concatenate([-total_backward, jumps.cumsum(axis=-1) - total_backward], axis=-1)
    impulse = step_s * 1000.0 * slope  # N s -> kg mm/s
    mass_kg = np.asarray(mass_kg, dtype=float)[..., None]
    u_free = np.asarray(u_free, dtype=float)[..., None]
    inertia = mass_kg * (sorted_kinks - u_free)
    left, right = inertia + impulse[..., :-1], inertia + impulse[..., 1:]
    reached = right >= 0
    first = np.argmax(reached, axis=-1)[..., None]
    any_reached = reached.any(axis=-1)
    at_kink = any_reached & (np.take_along_axis(left, first, axis=-1)[..., 0] <= 0)
    # Between kinks (only with mass): M (u - u_free) = -impulse on that interval.
    interval = np.where(any_reached, first[..., 0], slope.shape[-1] - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        free_u = u_free[..., 0] - np.take_along_axis(impulse, interval[..., None], axis=-1)[..., 0] / mass_kg[..., 0]
    kink_u = np.take_along_axis(sorted_kinks, first, axis=-1)[..., 0]
    resting = np.where(at_kink, np.take_along_axis(order, first, axis=-1)[..., 0], -1)
    return np.where(at_kink, kink_u, free_u), resting


def relative_velocities(rates):
    """(..., N) c_i = dL_1 + ... + dL_{i-1} for length rates (..., N-1) (c_1 = 0)."""
    rates = np.asarray(rates, dtype=float)
    zero = np.zeros(rates.shape[:-1] + (1,))
    return np.concatenate([zero, np.cumsum(rates, axis=-1)], axis=-1)
