"""Servo and feet kinematics of the simulated robot: pulses -> servo positions -> L1, L2 -> feet.

A hobby servo is modelled as a position (in pulse-equivalent microseconds: 10 us of pulse per
degree) that follows the commanded pulse at a limited speed (default 0.1 s per 60 degrees, i.e.
6000 us/s or 120 us per 20 ms frame) and ignores errors within its deadband (default 0 us; a hobby
servo's is a few us, and the feet then walk less: the quasi-static balance depends on how the two
servos' motions interleave, and a deadband moves them in lumps).
Lengths come from the calibration's inverse (us_to_mm); the feet from model.feet_from_lengths,
applied incrementally so the state carries across frames, or, given a robot file, from the dynamic
model (DynamicFeet: mass, static and kinetic friction, the servo moving at constant speed within
each frame), so a dry run shows the slip.
"""
import numpy as np

from snailctl.model import quasistatic as model
from snailctl.wire.defs import FRAME_S

US_PER_DEGREE = 10.0


class Servo:
    """One servo's shaft position, stepped once per 20 ms frame toward the commanded pulse."""

    def __init__(self, position_us, s_per_60_degrees=0.1, deadband_us=0.0):
        self.position_us = float(position_us)
        self.deadband_us = float(deadband_us)
        if s_per_60_degrees > 0:
            self.max_step_us = 60 * US_PER_DEGREE / s_per_60_degrees * FRAME_S
        else:
            self.max_step_us = float("inf")

    def follow(self, command_us):
        """One frame with a pulse of `command_us` (None: unpowered, the shaft stays put)."""
        if command_us is None:
            return
        error = command_us - self.position_us
        if abs(error) > self.deadband_us:
            self.position_us += max(-self.max_step_us, min(self.max_step_us, error))

    def follow_all(self, commands_us):
        """follow() for each pulse of a sequence (an array), in order; the positions after each frame (a list)."""
        position, deadband, step = self.position_us, self.deadband_us, self.max_step_us
        out = []
        for command in np.asarray(commands_us, dtype=float).tolist():   # a recurrence: each frame starts where
            error = command - position                                  # the last one ended
            if error > deadband or error < -deadband:
                position += step if error > step else -step if error < -step else error
            out.append(position)
        self.position_us = position
        return out


class Feet:
    """The three feet's positions (mm), advanced by model.feet_from_lengths one batch of frames at a time."""

    FLUSH_FRAMES = 4096

    def __init__(self, l1_mm, l2_mm):
        self._x_mm = np.array([-float(l1_mm), 0.0, float(l2_mm)])
        self._last = (float(l1_mm), float(l2_mm))
        self._pending = []

    def add(self, l1_mm, l2_mm):
        """Lengths after one more frame."""
        self._pending.append((float(l1_mm), float(l2_mm)))
        if len(self._pending) >= self.FLUSH_FRAMES:
            self._flush()

    def add_all(self, l1_mm, l2_mm):
        """Lengths after each of several more frames (arrays), as add() one frame at a time; the feet after each
        frame, a (frames, 3) array in mm."""
        self._flush()
        l1 = np.concatenate(([self._last[0]], l1_mm))
        l2 = np.concatenate(([self._last[1]], l2_mm))
        steps = model.feet_steps(np.diff(l1), np.diff(l2))
        after = self._x_mm + np.cumsum(steps, axis=0)
        self._x_mm += steps.sum(axis=0)
        self._last = (float(l1[-1]), float(l2[-1]))
        return after

    def _flush(self):
        if not self._pending:
            return
        series = np.array([self._last] + self._pending)
        x1, x2, x3 = model.feet_from_lengths(series[:, 0], series[:, 1])
        self._x_mm += np.array([x1[-1] - x1[0], x2[-1] - x2[0], x3[-1] - x3[0]])
        self._last = self._pending[-1]
        self._pending = []

    def positions_mm(self):
        """(x1, x2, x3) now, in mm."""
        self._flush()
        return tuple(float(v) for v in self._x_mm)


class DynamicFeet:
    """The feet of a robot (snailctl.model.robot.Robot) through the dynamic model, SUBSTEPS steps a frame."""

    SUBSTEPS = 4

    def __init__(self, robot, l1_mm, l2_mm):
        self._last = np.array([[float(l1_mm), float(l2_mm)]])
        from snailctl.model import dynamic   # only a robot file's feet need it
        self._chain = dynamic.Chain(robot, self._last, FRAME_S / self.SUBSTEPS)

    def add(self, l1_mm, l2_mm):
        """Lengths after one more frame, reached at constant speed through the frame."""
        new = np.array([[float(l1_mm), float(l2_mm)]])
        for k in range(1, self.SUBSTEPS + 1):
            self._chain.step(self._last + (new - self._last) * (k / self.SUBSTEPS))
        self._last = new

    def add_all(self, l1_mm, l2_mm):
        """add() for each frame of two arrays of lengths (the dynamic model steps through them in order); the feet
        after each frame, a (frames, 3) array in mm."""
        after = []
        for a, b in zip(l1_mm, l2_mm):
            self.add(a, b)
            after.append(self.positions_mm())
        return np.array(after, dtype=float).reshape(-1, 3)

    def positions_mm(self):
        """(x1, x2, x3) now, in mm."""
        return tuple(float(v) for v in self._chain.positions_mm()[0])

    def slip_mm(self):
        """How far each foot has slid backward so far, in mm."""
        return tuple(float(v) for v in self._chain.backward_mm[0])


def make_feet(robot, l1_mm, l2_mm):
    """The paper's quasi-static feet (robot None) or a robot's dynamic feet, at lengths l1, l2."""
    return Feet(l1_mm, l2_mm) if robot is None else DynamicFeet(robot, l1_mm, l2_mm)
