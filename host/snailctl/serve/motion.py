"""What the bench plays and how a command changes it: snailctl.live's Driver (LIVE: a new phase, period or speed
while the robot walks, slewed within the servos' speed, no stop), each of its calls made holding the bench's lock
from start to end, so an emergency stop comes before or after a change, never inside one. Before each, the board's
table is checked to be the Driver's: a command through the server (`snailctl run --port` the same port) may have
replaced it, and the Driver then uploads its own again (from a stop: the board ramps).

Each frame the bench adds what plays (state()): the phase now (slewing toward its target, from LIVE_STATUS), the
period, the model's Va there, and the model's Va(phase) over one cycle at that period (serve.state.va_curve).
"""
from snailctl.live.driver import Driver
from snailctl.model import predictions
from snailctl.serve import state as states
from snailctl.table import live as tlive
from snailctl.wire.defs import State

SPEEDS_KEPT_MAX = 1000


class DriverMotion:
    """The Driver of `bench`'s board playing `gait` within the bench's calibration (module docstring)."""

    def __init__(self, bench, gait):
        self.bench = bench
        self.driver = Driver(bench.board, gait, bench.calibration)
        self.gait = gait
        self.playing = False
        self._curves = {}
        self._speeds = {}

    def _call(self, since, call, *args):
        def checked():
            d = self.driver
            if d.table is not None and self.bench.board.status()["table_crc32"] != d.table.crc32:
                d.table = None     # another command (a run through the server) replaced it: upload it again
            return call(*args)
        self.bench.locked(checked, since=since)
        return self.point()

    def set_phase(self, since, phase_s):
        point = self._call(since, self.driver.set_phase, phase_s)
        self.playing = True
        return point

    def set_speed(self, since, speed_mm_s):
        point = self._call(since, self.driver.set_speed, speed_mm_s)
        self.playing = True
        return point

    def set_period(self, since, period_s):
        return self._call(since, self.driver.set_period, period_s)

    def stopped(self):
        self.playing = False

    def point(self):
        """Where the robot is asked to play: the target phase, the period, the model's Va there."""
        d = self.driver
        return {"phase_s": round(d.phase_s, 4), "period_s": round(d.period_s, 4),
                "va_mm_s": round(self._va(d.period_s, d.phase_s), 4)}

    def _va(self, period_s, phase_s):
        key = (round(period_s, 6), round(phase_s, 6))
        if key not in self._speeds:
            if len(self._speeds) >= SPEEDS_KEPT_MAX:
                self._speeds.clear()
            self._speeds[key] = float(predictions.predict(self.driver.gait_at(period_s, phase_s)).va_mm_s)
        return self._speeds[key]

    def state(self, status):
        """What plays in this frame (`status`: its STATUS), JSON-ready."""
        d = self.driver
        period_s, target_s = d.period_s, d.phase_s
        phase_s = target_s
        if d.table is not None and status["state"] in (State.RAMP, State.RUN):
            live = self.bench.locked(self.bench.board.live_status)
            cycle_s = tlive.cycle_of_step(live["step"], d.table)
            phase_s = tlive.phase_of(live["delay"], cycle_s, d.table)
            target_s = tlive.phase_of(live["delay_target"], cycle_s, d.table)
        key = round(period_s, 6)
        if key not in self._curves:
            self._curves = {key: states.va_curve(d.gait_at(period_s, 0.0))}
        return {"playing": self.playing and status["state"] in (State.RAMP, State.RUN),
                "waveform": getattr(self.gait, "waveform", "file"),
                "phase_s": round(phase_s, 4), "target_phase_s": round(target_s, 4), "period_s": round(period_s, 4),
                "cycle_s": round(d.cycle_s(period_s), 4), "va_mm_s": round(self._va(period_s, phase_s), 4),
                "curve": self._curves[key]}
