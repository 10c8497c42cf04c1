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


def _shaped(x, shape):
    x = np.asarray(x, dtype=float)
    return x if x.shape == shape else np.broadcast_to(x, shape)


def balance(c, forward_n, backward_n, mass_kg=0.0, u_free=0.0, step_s=1.0):
    """(u, resting) for relative velocities c (..., N): u (...) the velocity of foot 1, resting (...) the
    index of the foot held at rest (u = -c[resting]) or -1 if every foot slides (only with mass)."""
    c = np.asarray(c, dtype=float)
    batch, feet = c.shape[:-1], c.shape[-1]
    kinks = -c.reshape(-1, feet)
    rows = np.arange(kinks.shape[0])[:, None]
    forward_n, backward_n = (_shaped(f, c.shape).reshape(kinks.shape) for f in (forward_n, backward_n))
    order = np.argsort(kinks, axis=-1, kind="stable")
    sorted_kinks = kinks[rows, order]
    total_backward = backward_n.sum(axis=-1, keepdims=True)
    # slope[j]: the friction sum's derivative left of kink j (j < N), right of every kink (j = N).
    slope = np.concatenate([-total_backward, (forward_n + backward_n)[rows, order].cumsum(axis=-1) - total_backward],
                           axis=-1)
    impulse = step_s * 1000.0 * slope  # N s -> kg mm/s
    mass_kg, u_free = (_shaped(x, batch).reshape(-1, 1) for x in (mass_kg, u_free))
    inertia = mass_kg * (sorted_kinks - u_free)
    left, right = inertia + impulse[:, :-1], inertia + impulse[:, 1:]
    reached = right >= 0
    first = np.argmax(reached, axis=-1)
    any_reached = reached.any(axis=-1)
    flat = rows[:, 0]
    at_kink = any_reached & (left[flat, first] <= 0)
    # Between kinks (only with mass): M (u - u_free) = -impulse on that interval.
    interval = np.where(any_reached, first, feet)
    with np.errstate(divide="ignore", invalid="ignore"):
        free_u = u_free[:, 0] - impulse[flat, interval] / mass_kg[:, 0]
    u = np.where(at_kink, sorted_kinks[flat, first], free_u)
    resting = np.where(at_kink, order[flat, first], -1)
    return u.reshape(batch), resting.reshape(batch)


def relative_velocities(rates):
    """(..., N) c_i = dL_1 + ... + dL_{i-1} for length rates (..., N-1) (c_1 = 0)."""
    rates = np.asarray(rates, dtype=float)
    zero = np.zeros(rates.shape[:-1] + (1,))
    return np.concatenate([zero, np.cumsum(rates, axis=-1)], axis=-1)
