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

`played_slips` is the dynamic model's answer to "does it slip at this period": the body's travel a cycle on the
massless robot minus that on the robot with its masses, both driven by the pulses the board plays through the servo
model (inertia makes the holding feet give way, and the body falls short); `fastest_without_slip` the shortest period
at which that stays below a threshold, on a grid refined once. Driven by the played pulses rather than the gait's
smooth lengths, because the table is linear between its samples: the command's speed turns at every sample, the
servo's smoothing rounds each turn into a short acceleration, and those slip the slippery robot from T = 1.25 s,
where the smooth cosine holds to 1.08 s (measured: docs/feedback.md).
"""
import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from snailctl.errors import UsageError
from snailctl.gait.schedule import Gait
from snailctl.model import dynamic, quasistatic
from snailctl.table.player import pulses_at
from snailctl.wire.defs import FRAME_US, TICKS_PER_US

WINDOW_POINTS = 512        # phases a cycle for the window: as fine as the board's 20 ms frames for cycles to 10 s
REST_MM = 1e-9             # a body step below this is rest (the balance gives exactly 0 where a foot holds)
SLIP_THRESHOLD_MM = 0.05   # "does not slip": the body falls short by less than this a cycle (0.1 % of 58 mm)
GRID_POINTS = 12           # fastest_without_slip's grids: 12 periods, then 12 between the two around the onset
FRAME_MS = FRAME_US // 1000
STEP_MS = 1                # played_slips' step, as the body sensor's (snailctl.model.imu)
SMOOTH_MS = FRAME_MS       # the servo command's average over a frame, as the body sensor's
LATENCY_FRAMES = 3         # a frame's pulse moves the servo from the next frame on, and the average takes another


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


def without_mass(robot):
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


def played_slips(gaits, calibration, robot, servos=None, warmup_cycles=dynamic.WARMUP_CYCLES):
    """For built-in gaits, each at its own period: the inertial slip a cycle (mm, + = the body short of the massless
    robot's travel on the same pulses) and that travel, when the board plays each gait's table: the pulses of its
    fixed-point playback (ramp included), each frame's pulse acting from the next frame on and the frames' pulses
    joined smoothly (a polyline through them, averaged over a frame: the servo command of snailctl.model.imu's
    BodySensor, which a test holds this to), through the servos' speed limit, into the dynamic model at 1 ms, the
    massive robot and the massless one side by side as one batch. The travel is measured once a cycle at the middle
    of the body's rest (body_window), three frames late for the servos' latency, over the cycle after the warm-up."""
    from snailctl.model.predictions import servos_for
    from snailctl.table import build
    if servos is None:
        servos = servos_for("dynamic", calibration, robot_servos=robot.servos)
    cycles = warmup_cycles + 1
    plans = [build.make_plan(g, calibration, cycles, ignore_speed_limit=True) for g in gaits]
    frames = max(math.ceil(p.frames_total) + 4 for p in plans)
    start = np.array([float(calibration.us_to_mm(ch, c.us0)) for ch, c in enumerate(calibration.channels)])
    knots_ms = np.concatenate([[FRAME_MS], (np.arange(frames) + 2) * FRAME_MS])
    steps = (frames + 2) * FRAME_MS // STEP_MS
    t_ms = np.arange(1, steps + 1) * STEP_MS
    commands = np.empty((len(plans), steps, 2))
    samples = []
    for b, plan in enumerate(plans):
        ticks = build.predicted_pulses(plan.table, frames, cycles=cycles)
        for ch in (0, 1):
            lengths = calibration.us_to_mm(ch, ticks[:, ch] / TICKS_PER_US)
            line = np.interp(t_ms, knots_ms, np.concatenate([[start[ch]], lengths]), left=start[ch])
            padded = np.concatenate([np.full(SMOOTH_MS // STEP_MS - 1, start[ch]), line])
            commands[b, :, ch] = np.convolve(padded, np.ones(SMOOTH_MS // STEP_MS) / (SMOOTH_MS // STEP_MS),
                                             mode="valid")
        window = body_window(plan.table, calibration, quasistatic.robot_for(None, None))
        rest_mid = (window.end + window.rest_fraction / 2) % 1.0
        ramp = build.ramp_frames(plan.table)
        phases = build.run_phases(plan.table, frames - ramp)
        crossings = [ramp + i + LATENCY_FRAMES for i in range(1, len(phases))
                     if (phases[i - 1] - rest_mid) % 1.0 > (phases[i] - rest_mid) % 1.0]
        samples.append(crossings[cycles - 2:cycles])   # the last cycle: from the end of the warm-up to its end
    h = STEP_MS / 1000
    batch = np.tile(start, (2 * len(plans), 1))
    servo = dynamic.ServoChain(servos, batch, h)
    massive, massless = (dynamic.Chain(r, batch[:len(plans)], h) for r in (robot, without_mass(robot)))
    x2 = np.empty((2, len(plans), frames + 3))
    for k in range(steps):
        lengths = servo.follow(np.concatenate([commands[:, k], commands[:, k]]), t_ms[k] / 1000)
        massive.step(lengths[:len(plans)])
        massless.step(lengths[len(plans):])
        if (k + 1) % (FRAME_MS // STEP_MS) == 0:
            frame = (k + 1) // (FRAME_MS // STEP_MS)
            x2[0, :, frame] = massive.positions_mm()[:, 1]
            x2[1, :, frame] = massless.positions_mm()[:, 1]
    out = []
    for b, (first, last) in enumerate(samples):
        dyn, qs = (x2[i, b, last] - x2[i, b, first] for i in (0, 1))
        sign = 1.0 if qs >= 0 else -1.0
        out.append((sign * (qs - dyn), qs))
    return out


def fastest_without_slip(gait, robot, shortest_s, longest_s, calibration=None, threshold_mm=SLIP_THRESHOLD_MM,
                         grid=GRID_POINTS):
    """The shortest period in [shortest_s, longest_s] at and above which `gait` (a built-in waveform, its phase a
    fixed fraction of the cycle) played by the board slips less than threshold_mm a cycle (played_slips); UsageError
    if it slips even at longest_s. A grid of `grid` periods, then a finer one of `grid` between the last slipping
    period and the first clean one above it, and the threshold's crossing interpolated linearly between the two
    neighbours of that grid."""
    from snailctl.table import calibration as calib
    calibration = calib.DEFAULT if calibration is None else calibration
    if not 0 < shortest_s < longest_s or not math.isfinite(longest_s):
        raise UsageError(f"the periods to search must be ordered and above 0, not {shortest_s!r} to {longest_s!r}.")
    lo, hi = float(shortest_s), float(longest_s)
    for _ in range(2):
        periods = np.geomspace(lo, hi, grid)
        slips = np.array([s for s, _ in played_slips([at_period(gait, T) for T in periods], calibration, robot)])
        if slips[-1] >= threshold_mm:
            raise UsageError(f"the gait slips {slips[-1]:.2f} mm a cycle even at {periods[-1]:g} s.")
        dirty = np.nonzero(slips >= threshold_mm)[0]
        if len(dirty) == 0:
            return float(periods[0])
        k = int(dirty[-1])                        # the longest period that slips; k + 1 is clean, and all above it
        lo, hi = float(periods[k]), float(periods[k + 1])
        crossing = lo + (hi - lo) * (slips[k] - threshold_mm) / (slips[k] - slips[k + 1])
    return float(crossing)
