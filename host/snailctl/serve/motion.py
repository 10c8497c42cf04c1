"""What the bench plays and how a command changes it, by today's firmware: a built-in gait as a table; a new phase,
period or speed is a new table (STOP, upload, START until STOP: the board ramps from where it holds).

The speed is turned into a phase on the branch from T/2 (forward, fastest) through 3T/4 to T (backward, fastest),
where the model's Va falls from +Va(T/2) to Va(T) (module serve.state, va_curve); a speed beyond the branch's
reach is refused in one sentence with the reach.
"""
import dataclasses

import numpy as np

from snailctl.errors import UsageError
from snailctl.model import quasistatic
from snailctl.serve import state as states
from snailctl.table import build

BRANCH_POINTS = 41     # phases from T/2 to T the speed is interpolated between


def speed_branch(gait):
    """(phases_s, va_mm_s) on the branch T/2 -> T of `gait`'s period, Va falling."""
    phases = np.linspace(gait.period_s / 2, gait.period_s, BRANCH_POINTS)
    va = [quasistatic.predict(dataclasses.replace(gait, phase_s=float(p))).va_mm_s for p in phases]
    return phases, np.array(va)


def phase_for_speed(gait, speed_mm_s):
    """The phase on the branch (module docstring) at which `gait` walks `speed_mm_s` by the model; UsageError
    (field speed_mm_s) beyond its reach."""
    phases, va = speed_branch(gait)
    top, bottom = float(va.max()), float(va.min())
    if not bottom - 1e-9 <= speed_mm_s <= top + 1e-9:
        raise UsageError(f"{speed_mm_s:g} mm/s is beyond this gait's reach at T = {gait.period_s:g} s: "
                         f"from {bottom:.3g} to {top:.3g} mm/s.", "speed_mm_s")
    order = np.argsort(va)
    return float(np.interp(speed_mm_s, va[order], phases[order]))


class TableMotion:
    """The gait the bench plays (module docstring): `gait` to begin with, nothing playing until a command."""

    def __init__(self, bench, gait):
        self.bench = bench
        self.gait = gait
        self.playing = False
        self._curve = states.va_curve(gait)
        self._point = states.operating_point(gait)

    def state(self):
        return {"playing": self.playing, "waveform": self.gait.waveform, "amplitude_mm": self.gait.amplitude_mm,
                "offset_mm": self.gait.offset_mm, "curve": self._curve, **self._point}

    def stopped(self):
        self.playing = False

    def set_phase(self, since, phase_s):
        return self._play(since, dataclasses.replace(self.gait, phase_s=float(phase_s)))

    def set_period(self, since, period_s):
        ratio = self.gait.phase_s / self.gait.period_s
        return self._play(since, dataclasses.replace(self.gait, period_s=float(period_s),
                                                     phase_s=float(period_s) * ratio))

    def set_speed(self, since, speed_mm_s):
        return self.set_phase(since, phase_for_speed(self.gait, float(speed_mm_s)))

    def _play(self, since, gait):
        plan = build.make_plan(gait, self.bench.calibration, cycles=None, saved=True)   # until STOP
        if gait.period_s != self.gait.period_s:
            self._curve = states.va_curve(gait)
        self.gait, self._point = gait, states.operating_point(gait)
        locked = self.bench.locked
        status = locked(self.bench.board.status, since=since)
        if status["state"] in (states.State.RAMP, states.State.RUN):
            locked(self.bench.board.stop, since=since)
        if locked(self.bench.board.status, since=since)["table_crc32"] != plan.table.crc32:
            locked(self.bench.board.upload, plan.table, since=since)
        locked(self.bench.board.start, plan.cycles, since=since)
        self.playing = True
        return self._point
