"""Driving a connected board live: a new phase, period or speed while it walks, without stopping (LIVE).

A Driver owns the table it plays: the gait at phase 0 (a gait file: its own timing), uploaded at the first
phase, speed or period, then played endlessly; the phase is L2's delay behind that table and the period the
player's step, both changed through LIVE while the board stays in RUN. Each change is checked before it is sent:
the period by the calibration's servo speed (the sentence `run` gives), the phase by the slew the head servo
has room for at that period (snailctl.table.live); a change the servos could not follow is refused in one
sentence (LimitError) and nothing is sent. The speed is the model's phase for it (snailctl.model.speed).

state() reads STATUS and LIVE_STATUS; subscribe() calls back with the state whenever it changes (a command,
or a poll that sees the slew end, a stop, a cycle goal...). wait() lets time pass on the board's clock
(virtual on snailsim:// and avrsim://: no wall-clock time in tests), polling as it goes.
"""
import math
import time

from snailctl.board.session import upload_checked
from snailctl.errors import LimitError, UsageError
from snailctl.gait.schedule import Gait, check_period, cycle_of, is_knot_gait
from snailctl.model import predictions, speed as speeds
from snailctl.table import live as tlive
from snailctl.table.build import build_table, table_step
from snailctl.table.limits import check_speed
from snailctl.wire.defs import TICKS_PER_US, Fault, Imu, State

POLL_S = 0.5                  # board seconds between polls while waiting
def _imu_name(code):
    try:
        return Imu(code).name
    except ValueError:
        return f"UNKNOWN_{int(code)}"


_QUIET = ("t_s", "pulses_us", "feet_mm", "cycles_done", "frame_in_cycle")   # not state changes on their own


class Driver:
    """Live control of the connected BoardClient `board` playing `gait` (a built-in Gait or a KnotGait) within
    `calibration`, the model `phys` giving speeds; ignore_speed_limit as `run --ignore-speed-limit`."""

    def __init__(self, board, gait, calibration, phys=predictions.Physics(), ignore_speed_limit=False,
                 poll_s=POLL_S):
        self.board = board
        self.calibration = calibration
        self.phys = phys
        self.ignore_speed_limit = ignore_speed_limit
        self.poll_s = poll_s
        self.knots = is_knot_gait(gait)
        self.base = gait
        self.period_s = gait.cycle_s if self.knots else gait.period_s
        self.phase_s = 0.0 if self.knots else gait.phase_s     # what the next start plays
        self.table = None
        self._listeners = []
        self._last = None
        self._speeds = {}
        self._t0 = time.monotonic()
        self.gait_at(self.period_s)          # every value checked before anything is sent

    # What is played.
    def gait_at(self, period_s, phase_s=0.0):
        """The gait at period_s (a gait file: its cycle) with L2 behind by phase_s; UsageError for a bad period."""
        if self.knots:
            check_period(period_s, "file", "cycle", "period_s")
            gait = self.base if period_s == self.base.cycle_s else self.base.with_cycle(period_s)
            return gait.shifted(phase_s) if math.fmod(phase_s, period_s) else gait
        b = self.base
        return Gait(b.waveform, period_s, b.amplitude_mm, b.offset_mm, phase_s)

    def cycle_s(self, period_s=None):
        """The cycle in seconds at period_s (default: the period in effect)."""
        period_s = self.period_s if period_s is None else period_s
        return period_s if self.knots else cycle_of(self.base.waveform, period_s)

    def _ensure_table(self):
        if self.table is None:
            table = build_table(self.gait_at(self.period_s), self.calibration)
            upload_checked(self.board, table)
            self.table = table
        return self.table

    def _check_period(self, period_s):
        gait = self.gait_at(period_s)
        if not self.ignore_speed_limit:
            check_speed(gait, self.calibration)
        return gait

    def _slew(self, table, step, moving):
        """The slew to send at `step`; LimitError when the delay must move and the head servo has no room."""
        slew = tlive.slew_max(table, self.calibration, step)
        if slew >= 1:
            return slew
        if moving and not self.ignore_speed_limit:
            c = self.calibration.channel(1)
            raise LimitError(
                f"the {c.name} servo has no speed to spare at T = {self.period_s:g} s to move the phase while it "
                f"walks (its {c.max_mm_s:g} mm/s are all taken): use a longer period, or stop it first.")
        return max(1, tlive.slew_max(table, self.calibration, 0) if moving else 1)   # ignoring the limit: as from rest

    def _send(self, period_s, phase_s, start):
        table = self._ensure_table()
        step = table_step(self.cycle_s(period_s), table.samples)
        delay = tlive.delay_of(phase_s, self.cycle_s(period_s), table)
        st = self.board.status()
        playing = st["state"] in (State.RAMP, State.RUN)
        now = self.board.live_status()["delay"] if playing else delay
        slew = self._slew(table, step, playing and now != delay)
        self.board.live(step, delay, slew)
        if start and not playing:
            self.board.start(0)
        self.period_s, self.phase_s = period_s, math.fmod(phase_s, self.cycle_s(period_s)) % self.cycle_s(period_s)

    # Commands.
    def set_phase(self, phase_s):
        """Walk with L2 behind L1 by phase_s seconds (slewed there while walking; from a stop: ramps and starts)."""
        if isinstance(phase_s, bool) or not isinstance(phase_s, (int, float)) or not math.isfinite(phase_s):
            raise UsageError(f"the phase must be a finite number of seconds, not {phase_s!r}.", "phase_s")
        self._check_period(self.period_s)
        self._send(self.period_s, float(phase_s), start=True)
        return self.poll(force=True)

    def set_period(self, period_s):
        """Play at period T = period_s (a gait file: its cycle), keeping the phase as a fraction of the cycle."""
        if isinstance(period_s, bool) or not isinstance(period_s, (int, float)) or not math.isfinite(period_s):
            raise UsageError(f"the period must be a finite number of seconds, not {period_s!r}.", "period_s")
        self._check_period(float(period_s))
        fraction = self.phase_s / self.cycle_s()
        phase_s = fraction * self.cycle_s(float(period_s))
        if self.table is None:
            self.period_s, self.phase_s = float(period_s), phase_s
        else:
            self._send(float(period_s), phase_s, start=False)
        return self.poll(force=True)

    def phase_for_speed(self, mm_s):
        """The phase in seconds that walks at mm_s at the period in effect (UsageError beyond the reach)."""
        return speeds.phase_for_speed(self.gait_at(self.period_s), mm_s, self.phys)

    def set_speed(self, mm_s):
        """Walk at a mean speed of mm_s (negative: backward): the model's phase for it on the branch T/2..T."""
        return self.set_phase(self.phase_for_speed(mm_s))

    def stop(self):
        """Hold the servos where they are."""
        self.board.stop()
        return self.poll(force=True)

    def release(self):
        """No pulses: the servos go limp (the next phase ramps from the calibration's centre)."""
        self.board.release()
        return self.poll(force=True)

    def wait(self, seconds):
        """Let `seconds` pass on the board's clock, polling every poll_s (virtual boards: virtual time); it ends with
        the poll after them (a few ms of the link's bytes later). The state then."""
        end = self._clock() + float(seconds)       # the polls' own traffic takes board time too
        state = None
        while (left := end - self._clock()) > 1e-9:
            self.board.sleep(min(self.poll_s, left))
            state = self.poll()
        return state if state is not None else self.poll()

    def _clock(self):
        observer = self.board.observer
        return observer.clock_s() if observer is not None else time.monotonic()

    def t_s(self):
        """The time of state()'s t_s now: the virtual board's clock, or seconds since the Driver began."""
        return self._clock() - (0.0 if self.board.observer is not None else self._t0)

    def apply(self, command):
        """Play one drive line (snailctl.live.commands.Command); False for quit, else True."""
        name = command.name
        if name == "quit":
            return False
        if name == "phase":
            self.set_phase(command.phase_s(self.period_s))
        elif name == "period":
            self.set_period(command.seconds)
        elif name == "speed":
            self.set_speed(command.mm_s)
        elif name == "wait":
            self.wait(command.seconds)
        elif name == "stop":
            self.stop()
        elif name == "release":
            self.release()
        return True

    # What the board does.
    def state(self):
        """The board's state now, JSON-ready (docs/live.md): state (IDLE, RAMP, RUN, HOLD), phase_s, phase_T (the phase in
        periods), period_s, cycle_s, target_phase_s (where the phase slews to), speed_mm_s (the model's at the phase
        and period played; 0 unless RAMP or RUN), pulses_us ([tail, head], null without pulses), feet_mm (simulated
        boards, else null), t_s and clock ("board": the virtual board's clock, "host": seconds since the Driver
        began), cycles_done, frame_in_cycle, faults (names), and the accelerometer's state (imu) and the slips its
        detector counted since the start (slip_events, slip_mm)."""
        st = self.board.status()
        period_s, phase_s, target_s = self.period_s, self.phase_s, self.phase_s
        if self.table is not None:
            live = self.board.live_status()
            cycle_s = tlive.cycle_of_step(live["step"], self.table)
            period_s = cycle_s if self.knots else cycle_s / cycle_of(self.base.waveform, 1.0)
            phase_s = tlive.phase_of(live["delay"], cycle_s, self.table)
            target_s = tlive.phase_of(live["delay_target"], cycle_s, self.table)
        state = State(st["state"])
        observer = self.board.observer
        feet = observer.feet_mm() if observer is not None else None
        pulses = None if state == State.IDLE else [st["ch0_ticks"] / TICKS_PER_US, st["ch1_ticks"] / TICKS_PER_US]
        return {
            "state": state.name, "phase_s": phase_s, "phase_T": phase_s / period_s, "period_s": period_s,
            "cycle_s": self.cycle_s(period_s), "target_phase_s": target_s,
            "speed_mm_s": self._speed(period_s, phase_s) if state in (State.RAMP, State.RUN) else 0.0,
            "pulses_us": pulses, "feet_mm": None if feet is None else [float(x) for x in feet],
            "t_s": self.t_s(),
            "clock": "board" if observer is not None else "host",
            "cycles_done": st["cycles_done"], "frame_in_cycle": st["frame_in_cycle"],
            "faults": [f.name for f in Fault if st["faults"] & f],
            "imu": _imu_name(st["imu"]), "slip_events": st["slip_events"], "slip_mm": st["slip_um"] / 1000}

    def _speed(self, period_s, phase_s):
        key = (round(period_s, 9), round(phase_s, 9))
        if key not in self._speeds:
            if len(self._speeds) > 1000:
                self._speeds.clear()
            self._speeds[key] = float(predictions.predict(self.gait_at(period_s, phase_s), self.phys).va_mm_s)
        return self._speeds[key]

    def subscribe(self, callback):
        """Call callback(state) at every change of state from now on (the current state first); returns the
        function that unsubscribes it."""
        self._listeners.append(callback)
        if self._last is None:
            self.poll(force=True)
        else:
            callback(self._last)
        return lambda: self._listeners.remove(callback) if callback in self._listeners else None

    def poll(self, force=False):
        """The state now; the subscribers hear of it if it changed since the last (or `force`)."""
        state = self.state()
        key = {k: v for k, v in state.items() if k not in _QUIET}
        last = None if self._last is None else {k: v for k, v in self._last.items() if k not in _QUIET}
        if force or key != last:
            self._last = state
            for callback in list(self._listeners):
                callback(state)
        return state
