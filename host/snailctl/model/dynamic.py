"""The dynamic model: feet with mass, static and kinetic friction, servos as speed-limited position sources
with optional jitter and backlash, integrated by Moreau's implicit time stepping.

The servos fix the lengths, so the chain has one degree of freedom, foot 1's velocity u; foot i moves
at v_i = u + c_i (snailctl.model.friction). Momentum p = sum m_i v_i changes only by friction. Each
step h solves  p(end) - p(start) = h * (friction at the end-of-step velocities)  exactly for the
set-valued Coulomb law (friction.balance: a foot either rests, its force anywhere within its limits,
or slides with its kinetic force): no smoothing, no stiff spring, stable for any h, and with zero
mass it is the quasi-static balance of every step. A foot that rests at the start of a step resists
with its static limits through that step, one that slides with its kinetic forces; so a foot holds
until its static limit is exceeded, and once loose slides against the lower kinetic force.

Each servo follows its command (the gait's length, plus a fresh uniform offset within +-jitter_mm every
20 ms frame, seeded) at no more than speed_mm_s; a backlash of backlash_mm lets the servo turn that far
before it drags the length the other way (a play operator: the length holds within the gap).
"""
import math
from dataclasses import dataclass

import numpy as np

from snailctl.errors import UsageError
from snailctl.gait.schedule import cycle_of, is_knot_gait, shape_at
from snailctl.model import quasistatic as model
from snailctl.model.friction import balance, relative_velocities
from snailctl.table import calibration as calib
from snailctl.wire.defs import FRAME_S

DEFAULT_SPEED_MM_S = calib.DEFAULT_MAX_MM_S   # the calibration's default servo speed (its max_mm_s)
DEFAULT_STEP_S = 0.002
STEPS_MAX = 2_000_000
STEPS_PER_CYCLE_MIN = 200   # short periods: never fewer steps a cycle
COMMAND_BLOCK = 512
WARMUP_CYCLES = 2          # from rest, stick-slip can take more than one cycle to settle
SPEED_RANGE_MM_S = (1e-3, calib.MAX_MM_S_MAX)   # a servo's speed: as a calibration's max_mm_s (and the fit's)
SEED_MAX = 2**32 - 1       # the jitter's seed: numpy takes any whole number from 0; 32 bits are plenty


@dataclass(frozen=True)
class Servos:
    """Every servo's speed limit (mm/s of length), command jitter (+- mm per frame) and backlash (mm)."""

    speed_mm_s: float = DEFAULT_SPEED_MM_S
    jitter_mm: float = 0.0
    backlash_mm: float = 0.0
    seed: int = 0

    def __post_init__(self):
        if isinstance(self.speed_mm_s, bool) or not isinstance(self.speed_mm_s, (int, float)) \
                or not 0 < self.speed_mm_s <= math.inf:   # inf: instant servos (the quasi-static limit), for tests
            raise UsageError(f"the servo speed must be a number above 0, not {self.speed_mm_s!r}.", "speed_mm_s")
        for name, field, value in (("jitter", "jitter_mm", self.jitter_mm), ("backlash", "backlash_mm", self.backlash_mm)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1e3:
                raise UsageError(f"the {name} must be a number from 0 to 1000, not {value!r}.", field)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or not 0 <= self.seed <= SEED_MAX:
            raise UsageError(f"the seed must be a whole number from 0 to {SEED_MAX}, not {self.seed!r}.", "seed")

    @classmethod
    def from_pulses(cls, calibration, speed_mm_s=DEFAULT_SPEED_MM_S, jitter_us=0.0, backlash_mm=0.0, seed=0):
        """Servos whose jitter is given in us of pulse, turned into mm by the calibration's mean |us_per_mm|, and
        whose speed, as a user gives it, lies within SPEED_RANGE_MM_S."""
        lo, hi = SPEED_RANGE_MM_S
        if isinstance(speed_mm_s, bool) or not isinstance(speed_mm_s, (int, float)) or not lo <= speed_mm_s <= hi:
            raise UsageError(f"the servo speed must be a number from {lo:g} to {hi:g} mm/s, not {speed_mm_s!r}.",
                             "speed_mm_s")
        if isinstance(jitter_us, bool) or not isinstance(jitter_us, (int, float)) or not 0 <= jitter_us <= 1e3:
            raise UsageError(f"the jitter must be from 0 to 1000 us, not {jitter_us!r}.", "jitter_us")
        us_per_mm = np.mean([abs(c.us_per_mm) for c in calibration.channels])
        return cls(speed_mm_s, float(jitter_us) / us_per_mm, backlash_mm, seed)


class Chain:
    """Moreau stepping of a batch (B) of N-foot chains driven by lengths (B, N-1). `robot` is one Robot for the
    whole batch, or a sequence of P robots, one for each index of the batch's leading axis (lengths (P, ..., N-1)):
    the fit's points of parameters stepped side by side."""

    def __init__(self, robot, lengths_mm, step_s):
        self.h = float(step_s)
        self.lengths = np.array(lengths_mm, dtype=float)
        batch = self.lengths.shape[:-1]
        if isinstance(robot, (list, tuple)):
            if not batch or len(robot) != batch[0]:
                raise ValueError(f"{len(robot)} robots for a batch of shape {batch}")
            lead = (len(robot),) + (1,) * (len(batch) - 1)

            def stacked(values):
                return np.stack(values).reshape(lead + (-1,))
            self.masses = stacked([r.masses_kg for r in robot])
            self.kinetic = tuple(stacked([r.kinetic_n()[i] for r in robot]) for i in (0, 1))
            self.static = tuple(stacked([r.static_n()[i] for r in robot]) for i in (0, 1))
        else:
            self.masses = robot.masses_kg
            self.kinetic, self.static = robot.kinetic_n(), robot.static_n()
        self.mass = self.masses.sum(axis=-1)
        self.massive = bool(np.any(self.mass > 0))
        self.x1 = -self.lengths[..., 0].copy()     # foot 2 starts at 0 (x1 = -L1, x3 = L2, ...)
        self.c = np.zeros(batch + (self.masses.shape[-1],))
        self.u = np.zeros(batch)
        self.resting = np.ones(self.c.shape, dtype=bool)
        self.work_nmm = np.zeros(batch)            # friction work, N * mm
        self.backward_mm = np.zeros(self.c.shape)  # distance slid backward per foot

    def positions_mm(self):
        """(B, N) every foot's position."""
        return self.x1[..., None] + relative_velocities(self.lengths)

    def step(self, lengths_mm):
        """Advance one step h to the new lengths."""
        lengths_mm = np.asarray(lengths_mm, dtype=float)
        c = relative_velocities((lengths_mm - self.lengths) / self.h)
        if self.massive:
            pushed = (self.c - c) @ self.masses if self.masses.ndim == 1 else ((self.c - c) * self.masses).sum(axis=-1)
            u_free = self.u + pushed / np.where(self.mass > 0, self.mass, 1.0)
        else:
            u_free = 0.0
        forward = np.where(self.resting, self.static[0], self.kinetic[0])
        backward = np.where(self.resting, self.static[1], self.kinetic[1])
        self.u, _ = balance(c, forward, backward, self.mass, u_free, self.h)
        v = self.u[..., None] + c
        self.work_nmm += self.h * np.where(v > 0, forward * v, -backward * v).sum(axis=-1)
        self.backward_mm += self.h * np.maximum(-v, 0.0)
        self.resting = v == 0
        self.c, self.lengths = c, lengths_mm
        self.x1 = self.x1 + self.h * self.u


class ServoChain:
    """The servos of a batch: commanded lengths in, speed-limited, jittered, backlashed lengths out. `servos` is one
    Servos for the whole batch, or a sequence of P, one for each index of the leading axis, all of one seed: they
    then share their random numbers (a unit offset for each of the other axes, times each one's jitter)."""

    def __init__(self, servos, lengths_mm, step_s):
        self.h = float(step_s)
        self.shaft = np.array(lengths_mm, dtype=float)
        self.length = self.shaft.copy()
        if isinstance(servos, (list, tuple)):
            if self.shaft.ndim < 2 or len(servos) != self.shaft.shape[0] or len({s.seed for s in servos}) != 1:
                raise ValueError(f"{len(servos)} servos of one seed for a batch of shape {self.shaft.shape[:-1]}")
            lead = (len(servos),) + (1,) * (self.shaft.ndim - 1)
            self.speed, self.jitter, self.half = (np.array([getattr(s, k) for s in servos]).reshape(lead) * scale
                                                  for k, scale in (("speed_mm_s", 1.0), ("jitter_mm", 1.0),
                                                                   ("backlash_mm", 0.5)))
            self.unit_shape, seed = self.shaft.shape[1:], servos[0].seed
        else:
            self.speed, self.jitter, self.half = servos.speed_mm_s, servos.jitter_mm, servos.backlash_mm / 2
            self.unit_shape, seed = None, servos.seed
        self.trembles = bool(np.any(self.jitter))
        self.rng = np.random.default_rng(seed)
        self.offset = np.zeros(self.shaft.shape)
        self.frame = -1

    def follow(self, command_mm, t_s):
        """The lengths at time t_s for the commanded lengths (same shape as the batch's lengths)."""
        frame = int(math.floor(t_s / FRAME_S + 1e-9))
        if self.trembles and frame != self.frame:
            if self.unit_shape is None:
                self.offset = self.rng.uniform(-self.jitter, self.jitter, self.shaft.shape)
            else:
                self.offset = self.jitter * self.rng.uniform(-1.0, 1.0, self.unit_shape)
        self.frame = frame
        reach = self.speed * self.h
        self.shaft = self.shaft + np.clip(command_mm + self.offset - self.shaft, -reach, reach)
        self.length = np.clip(self.length, self.shaft - self.half, self.shaft + self.half)
        return self.length


def simulate(robot, waveform, period_s, amplitude_mm, offset_mm, phases_s, servos=Servos(),
             step_s=DEFAULT_STEP_S, warmup_cycles=WARMUP_CYCLES, progress=None):
    """Over the cycle after `warmup_cycles`, for phases (B, N-1): (feet displacement (B, N), friction
    work (B,) in N mm, backward slip (B, N) in mm); the run starts at rest on the gait's first lengths.
    progress(steps done, steps in all) after each block of COMMAND_BLOCK steps."""
    phases = np.asarray(phases_s, dtype=float)
    command = lambda t: shape_at(waveform, period_s, amplitude_mm, offset_mm, t - phases)[0]  # noqa: E731
    return simulate_commands(robot, command, cycle_of(waveform, period_s), phases.ndim, servos, step_s,
                             warmup_cycles, progress)


def simulate_commands(robot, command, cycle_s, batch_ndim, servos=Servos(), step_s=DEFAULT_STEP_S,
                      warmup_cycles=WARMUP_CYCLES, progress=None):
    """simulate() for any commanded lengths: command(t) gives (..., B, N-1) lengths in mm for times t of
    shape (..., 1, ...) with batch_ndim trailing ones; cycle_s is the gait's cycle."""
    if isinstance(step_s, bool) or not isinstance(step_s, (int, float)) or not 0 < step_s < math.inf:
        raise UsageError(f"the time step must be a finite number of seconds above 0, not {step_s!r}.")
    n = max(STEPS_PER_CYCLE_MIN, round(cycle_s / step_s))
    if n * (warmup_cycles + 1) > STEPS_MAX:
        raise UsageError(f"the dynamic model would take {n * (warmup_cycles + 1)} steps of {step_s:g} s for "
                         f"a cycle of {cycle_s:g} s, more than {STEPS_MAX}: use a shorter period.")
    h = cycle_s / n
    servo = ServoChain(servos, command(np.array(0.0)), h)
    chain = Chain(robot, command(np.array(0.0)), h)

    def run(first, last):
        for block in range(first, last + 1, COMMAND_BLOCK):      # commands computed a block at a time
            steps = np.arange(block, min(block + COMMAND_BLOCK, last + 1))
            commands = command((steps * h).reshape((-1,) + (1,) * batch_ndim))
            for k, target in zip(steps.tolist(), commands):
                chain.step(servo.follow(target, k * h))
            if progress is not None:
                progress(int(steps[-1]), n * (warmup_cycles + 1))

    run(1, n * warmup_cycles)
    start = chain.positions_mm()
    chain.work_nmm[...] = 0
    chain.backward_mm[...] = 0
    run(n * warmup_cycles + 1, n * (warmup_cycles + 1))
    return chain.positions_mm() - start, chain.work_nmm.copy(), chain.backward_mm.copy()


def _knot_commands(gait, phases):
    """command(t) for a KnotGait with L2 delayed by each phase: (..., B, 2) lengths."""
    def command(t):
        L1, _ = gait.lengths(t)
        _, L2 = gait.lengths(t - phases)
        return np.stack([np.broadcast_to(L1, L2.shape), L2], axis=-1)
    return command


def _predictions(gait, phases_s, robot, friction_n, servos, step_s, progress=None):
    robot = model.robot_for(robot, friction_n)
    if len(robot.feet) != 3:
        raise UsageError(f"a gait drives 3 feet, not the {len(robot.feet)} of {robot.source}.")
    phases = np.asarray(phases_s, dtype=float)
    if is_knot_gait(gait):
        feet, work, back = simulate_commands(robot, _knot_commands(gait, phases), gait.cycle_s, 1, servos, step_s,
                                             progress=progress)
    else:
        feet, work, back = simulate(robot, gait.waveform, gait.period_s, gait.amplitude_mm, gait.offset_mm,
                                    np.stack([0 * phases, phases], axis=1), servos, step_s, progress=progress)
    cycle_s = gait.cycle_s
    return model.check_finite([model.Prediction(
        phase_s=float(phase), period_s=gait.period_s, cycle_s=cycle_s, net_mm_per_cycle=float(f.mean()),
        va_mm_s=float(f.mean()) / cycle_s, pa_mw=float(w / cycle_s), feet_mm_per_cycle=tuple(float(x) for x in f),
        model="dynamic", slip_mm_per_cycle=tuple(float(x) for x in b))
        for phase, f, w, b in zip(phases, feet, work, back)], gait)


def predict(gait, robot=None, friction_n=None, servos=Servos(), step_s=DEFAULT_STEP_S, progress=None):
    """The dynamic model's Prediction for `gait` (the cycle after WARMUP_CYCLES from rest), with
    slip_mm_per_cycle: the distance each foot slid backward. Without a robot: the paper's (massless)."""
    return _predictions(gait, [gait.phase_s], robot, friction_n, servos, step_s, progress)[0]


def sweep(gait, points, robot=None, friction_n=None, servos=Servos(), step_s=DEFAULT_STEP_S, progress=None):
    """Dynamic Predictions at `points` equidistant phases over the cycle, both ends included (as the quasi-static
    sweep's), simulated side by side; progress(steps done, steps in all) as simulate's."""
    points = model.check_points(points)
    return _predictions(gait, model.sweep_phases_s(gait.cycle_s, points), robot, friction_n, servos, step_s,
                        progress)
