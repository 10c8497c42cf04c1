"""Where the body moves, and how fast a gait may go before it slips: what the board's slip detector needs to be told,
and the period the feedback should find. No I/O.

The board's accelerometer rides on the body (foot 2). The quasi-static model says when the body moves: with
massless feet a foot moves only when the friction balance makes it (snailctl.model.friction), and the body rests
whenever the other feet's strokes slide against more friction than it has. Which feet hold depends only on how the
feet's friction forces order, not on their values, so a host that knows the floor's friction only roughly still
predicts the body's window right. `body_window` finds, over one cycle of the table the board plays (its own
fixed-point playback, through the calibration), the one window of the tail channel's phase outside which the body
rests, and the body's travel over it: the FEEDBACK request's window and travel (protocol/PROTOCOL.md, "Slip
detection and feedback").

`slip_per_cycle` is the dynamic model's answer to "does it slip at this period": the quasi-static body travel a
cycle minus the dynamic one (inertia makes the holding feet give way, and the body falls short); `fastest_without_slip`
the shortest period at which that stays below a threshold, found on a grid and refined by bisection.
"""
import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from snailctl.errors import UsageError
from snailctl.gait.schedule import Gait
from snailctl.model import dynamic, quasistatic
from snailctl.table.player import pulses_at
from snailctl.wire.defs import TICKS_PER_US

WINDOW_POINTS = 512        # phases a cycle for the window: as fine as the board's 20 ms frames for cycles to 10 s
REST_MM = 1e-9             # a body step below this is rest (the balance gives exactly 0 where a foot holds)
SLIP_THRESHOLD_MM = 0.05   # "does not slip": the body falls short by less than this a cycle
PERIOD_TOLERANCE = 0.002   # bisection to 0.2 % of the period
SLIP_STEP_S = 0.0005       # the dynamic model's step for slip: at 2 ms a stick holds a step too long or too short
                           # and isolated periods slip 0.1-0.5 mm that do not at 0.5 ms (slippery.toml, T = 1.09-1.15 s);
                           # at 0.5 ms the onset is one edge (T = 1.08-1.09 s there) and 0.25 ms moves it < 0.01 s


@dataclass(frozen=True)
class BodyWindow:
    """The window of the tail channel's phase (fractions of a cycle, start may exceed end: it wraps) over which
    the body moves, its travel over it (mm, + toward the head) and the fraction of the cycle it rests."""

    start: float
    end: float
    travel_mm: float
    rest_fraction: float


def table_lengths(table, calibration, points=WINDOW_POINTS):
    """(points, 2) lengths in mm the table commands at `points` phases over its cycle, as the firmware plays it."""
    pos = (np.arange(points, dtype=np.int64) * table.wrap) // points
    out = []
    for ch, samples in enumerate((table.ch0, table.ch1)):
        ticks = np.clip(pulses_at(samples, pos), table.min_ticks[ch], table.max_ticks[ch])
        out.append(calibration.us_to_mm(ch, ticks / TICKS_PER_US))
    return np.stack(out, axis=1)


def body_steps(robot, lengths):
    """The body's (foot 2's) quasi-static step between consecutive rows of `lengths` (cyclic: the last row steps to
    the first), over a second cycle (the first settles which feet rest)."""
    chain = dynamic.Chain(robot, lengths[:1], 1.0)
    chain.masses = np.zeros_like(chain.masses)
    chain.mass = 0.0
    steps = []
    seq = np.concatenate([lengths[1:], lengths, lengths[:1]])
    for k, row in enumerate(seq):
        before = chain.positions_mm()[0, 1]
        chain.step(row[None, :])
        if k >= len(lengths) - 1:
            steps.append(chain.positions_mm()[0, 1] - before)
    return np.array(steps[:len(lengths)])   # steps[i]: from phase i to phase i + 1


def body_window(table, calibration, robot):
    """The BodyWindow of `table` played through `calibration` on the quasi-static `robot`; UsageError when the
    body never rests (the detector needs rest to know its sensor's bias) or never moves. No robot: the paper's."""
    robot = quasistatic.robot_for(robot, None)
    lengths = table_lengths(table, calibration)
    steps = body_steps(robot, lengths)
    n = len(steps)
    moving = np.abs(steps) > REST_MM
    if not moving.any():
        raise UsageError("the body does not move in this gait (it walks nowhere), so there is no slip to feel: "
                         "slip feedback needs a gait that walks.", "feedback")
    if moving.all():
        raise UsageError("the body moves all through this gait's cycle, so the slip detector has no rest to learn "
                         "its sensor's bias from: slip feedback needs a gait in which the body rests (cosine-line "
                         "does).", "feedback")
    # The longest cyclic run of rest; the window is the rest of the cycle.
    rest = ~moving
    first_move = int(np.argmax(moving))
    order = np.roll(rest, -first_move)            # starts with a move
    best_len, best_at, run_len = 0, 0, 0
    for i, r in enumerate(order):
        run_len = run_len + 1 if r else 0
        if run_len > best_len:
            best_len, best_at = run_len, i - run_len + 1
    rest_start = (best_at + first_move) % n       # the first rest step of the longest rest
    start = (rest_start + best_len) % n           # the first moving step after it
    end = rest_start                              # the window ends where that rest begins
    return BodyWindow(start=start / n, end=end / n, travel_mm=float(steps.sum()), rest_fraction=best_len / n)


def slip_per_cycle(gait, robot, servos=dynamic.Servos(), step_s=SLIP_STEP_S):
    """How far the body falls short of its quasi-static travel a cycle in the dynamic model (mm, + = short: slip),
    and the quasi-static travel (mm a cycle)."""
    dyn = dynamic.predict(gait, robot=robot, servos=servos, step_s=step_s)
    qs = dynamic.predict(gait, robot=_without_mass(robot), servos=servos, step_s=step_s)
    travel = qs.feet_mm_per_cycle[1]
    sign = 1.0 if travel >= 0 else -1.0
    return sign * (travel - dyn.feet_mm_per_cycle[1]), travel


def _without_mass(robot):
    """The same robot with massless feet (the loads kept: the friction is the same): the quasi-static model."""
    return dataclasses.replace(robot, feet=tuple(dataclasses.replace(f, mass_kg=0.0) for f in robot.feet))


def friction_scaled(robot, factor):
    """`robot` on a floor whose every friction coefficient is `factor` times its own (the masses and loads kept)."""
    if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not 0 < factor <= 1e3:
        raise UsageError(f"the friction factor must be a number above 0, at most 1000, not {factor!r}.")
    keys = ("mu_forward", "mu_backward", "mu_static_forward", "mu_static_backward")
    feet = tuple(dataclasses.replace(f, **{k: getattr(f, k) * factor for k in keys}) for f in robot.feet)
    return dataclasses.replace(robot, feet=feet, source=f"{robot.source}, friction x {factor:g}")


def at_period(gait, period_s):
    """`gait` at another period with its phase the same fraction of the cycle."""
    return Gait(gait.waveform, period_s, gait.amplitude_mm, gait.offset_mm, gait.phase_s * period_s / gait.period_s)


def fastest_without_slip(gait, robot, shortest_s, longest_s, servos=dynamic.Servos(), threshold_mm=SLIP_THRESHOLD_MM,
                         grid=12):
    """The shortest period in [shortest_s, longest_s] at and above which `gait` (its phase a fixed fraction of the
    cycle) slips less than threshold_mm a cycle in the dynamic model; UsageError if it slips even at longest_s.
    A grid of `grid` periods, then bisection between the last slipping and the first clean one."""
    if not 0 < shortest_s < longest_s or not math.isfinite(longest_s):
        raise UsageError(f"the periods to search must be ordered and above 0, not {shortest_s!r} to {longest_s!r}.")
    periods = np.geomspace(shortest_s, longest_s, grid)
    slips = [slip_per_cycle(at_period(gait, T), robot, servos)[0] for T in periods]
    if slips[-1] >= threshold_mm:
        raise UsageError(f"the gait slips {slips[-1]:.2f} mm a cycle even at {longest_s:g} s.")
    clean_from = len(periods) - 1
    while clean_from > 0 and slips[clean_from - 1] < threshold_mm:
        clean_from -= 1
    if clean_from == 0:
        return float(periods[0])
    lo, hi = float(periods[clean_from - 1]), float(periods[clean_from])   # lo slips, hi does not
    while hi - lo > PERIOD_TOLERANCE * hi:
        mid = math.sqrt(lo * hi)
        if slip_per_cycle(at_period(gait, mid), robot, servos)[0] < threshold_mm:
            hi = mid
        else:
            lo = mid
    return hi
