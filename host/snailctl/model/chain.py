"""The quasi-static model of N feet in a chain, integrated exactly over a cycle (vectorised over gaits).

Every length L_j (j = 1..N-1) plays the same shape (cosine-line or cosine, amplitude A, offset B,
period T) started at its own phase phi_j: L_j(t) = shape(t - phi_j). The body velocity at each
instant is the friction balance of snailctl.model.friction (massless); the foot at rest changes only
where the order of the relative velocities c_i changes, i.e. at zeros of a contiguous sum of rates
dL_a + ... + dL_b. Between the shape's kinks each such sum is a sinusoid -A w |Z| sin(w t + arg Z),
Z = sum of exp(-i w s_j) over the lengths then on a cosine begun at s_j, so its zeros are exact. Between
consecutive breakpoints the resting foot k and every foot's direction are constant, and foot i moves
by (X_i - X_k)(b) - (X_i - X_k)(a), X_i = L_1 + ... + L_{i-1}: displacements, travel and friction
work are sums of exact length increments.
"""
import math

import numpy as np

from snailctl.gait.schedule import cycle_of, shape_at
from snailctl.model.friction import balance, relative_velocities


def _rotors(waveform, period_s, cycle_s, t, phases):
    """(..., N-1) exp(-i w s_j) for each length at times t (...), s_j the start of the cosine it plays
    (t - ((t - phi_j) mod cycle)), and 0 where it holds (cosine-line's line)."""
    u = np.mod(t[..., None] - phases[..., None, :], cycle_s)
    rotor = np.exp(-1j * (2 * math.pi / period_s) * (t[..., None] - u))
    return np.where(u < period_s, rotor, 0) if waveform == "cosine-line" else rotor


def breakpoints(waveform, period_s, phases_s):
    """(P, W) sorted times in [0, cycle] for phases (P, N-1), splitting each cycle into constant pieces."""
    phases = np.asarray(phases_s, dtype=float)
    cycle_s, omega = cycle_of(waveform, period_s), 2 * math.pi / period_s
    P, lengths = phases.shape
    ends = np.broadcast_to(np.array([0.0, cycle_s]), (P, 2))
    kinks = np.mod(np.concatenate([phases, phases + period_s], axis=1), cycle_s)
    if waveform != "cosine-line":
        kinks = kinks[:, :0]   # a pure cosine has none
    edges = np.sort(np.concatenate([ends, kinks], axis=1), axis=1)             # (P, K)
    lo, hi = edges[:, :-1], edges[:, 1:]
    rotor = _rotors(waveform, period_s, cycle_s, (lo + hi) / 2, phases)           # (P, K-1, N-1)
    zeros = []
    for a in range(lengths):
        for b in range(a + 1, lengths + 1):
            theta = np.angle(rotor[..., a:b].sum(axis=-1))                   # (P, K-1)
            # zeros (k pi - theta) / w from the first one at or after lo: a piece is at most T long,
            # so it holds at most 3 of them (half a period apart)
            first = np.ceil((omega * lo + theta) / math.pi)
            t = ((first[..., None] + np.arange(3)) * math.pi - theta[..., None]) / omega
            zeros.append(np.clip(t, lo[..., None], hi[..., None]).reshape(P, -1))
    return np.sort(np.concatenate([edges] + zeros, axis=1), axis=1)


def integrate(waveform, period_s, amplitude_mm, offset_mm, phases_s, forward_n, backward_n):
    """Over one cycle, for phases (P, N-1): (feet displacement (P, N), friction work (P,) in N mm,
    backward travel (P, N)), with kinetic friction forward_n, backward_n (N,) in N."""
    phases = np.asarray(phases_s, dtype=float)
    t = breakpoints(waveform, period_s, phases)
    shifted = t[..., None] - phases[:, None, :]                                # (P, W, N-1)
    lengths = shape_at(waveform, period_s, amplitude_mm, offset_mm, shifted)[0]
    mid = (shifted[:, :-1] + shifted[:, 1:]) / 2
    rates = shape_at(waveform, period_s, amplitude_mm, offset_mm, mid)[1]
    _, resting = balance(relative_velocities(rates), forward_n, backward_n)
    dx = np.diff(relative_velocities(lengths), axis=1)                         # increments of X_i
    steps = dx - np.take_along_axis(dx, resting[..., None], axis=-1)
    work = np.where(steps > 0, steps * forward_n, -steps * backward_n).sum(axis=(1, 2))
    return steps.sum(axis=1), work, np.maximum(-steps, 0.0).sum(axis=1)


def integrate_polyline(lengths_mm, forward_n, backward_n):
    """Over one cycle of lengths (P, W + 1, N-1) joined by straight lines (closed: the last row is the
    first): (feet displacement (P, N), friction work (P,) in N mm, backward travel (P, N)). Each segment's
    rates are constant, so its resting foot and every foot's direction are too: exact."""
    lengths = np.asarray(lengths_mm, dtype=float)
    dx = relative_velocities(np.diff(lengths, axis=1))                        # increments of X_i (P, W, N)
    _, resting = balance(dx, forward_n, backward_n)
    steps = dx - np.take_along_axis(dx, resting[..., None], axis=-1)
    work = np.where(steps > 0, steps * forward_n, -steps * backward_n).sum(axis=(1, 2))
    return steps.sum(axis=1), work, np.maximum(-steps, 0.0).sum(axis=1)
