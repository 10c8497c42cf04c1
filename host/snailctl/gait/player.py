"""A Python twin of the firmware's player: the exact fixed-point playback of protocol/PROTOCOL.md.

The host predicts with it, bit for bit, the pulse the firmware emits at every frame; the simulated
device plays tables with it. tests/host and the firmware's tests hold it to the shared golden vectors.
"""
from snailctl.wire.defs import Fault, State, TABLE_PHASE_FRAC_BITS

ROUND = 1 << 18
SHIFT = 19


def pulse_at(samples, pos):
    """The interpolated pulse in ticks at phase pos (2^-24 sample), before clamping."""
    n = len(samples)
    i = pos >> TABLE_PHASE_FRAC_BITS
    f = (pos >> 8) & 0xFFFF
    j = i + 1 if i + 1 < n else 0
    v = samples[i] * (65536 - f) + samples[j] * f
    return (v + ROUND) >> SHIFT


class Player:
    """The firmware player's state machine; tick() is one Timer1 overflow."""

    def __init__(self):
        self.table = None
        self.state = State.IDLE
        self.pos = 0
        self.cur = [0, 0]
        self.target = [0, 0]
        self.known = False
        self.cycles_done = 0
        self.cycles_goal = 0
        self.frame_in_cycle = 0
        self.faults = 0

    def _clamp(self, ch, p):
        t = self.table
        q = min(max(p, t.min_ticks[ch]), t.max_ticks[ch])
        if q != p:
            self.faults |= Fault.CLAMPED
        return q

    def _pulse(self, ch):
        return self._clamp(ch, pulse_at(self.table.ch0 if ch == 0 else self.table.ch1, self.pos))

    def can_load(self):
        """A new table may replace the current one only while not ramping or running."""
        return self.state not in (State.RAMP, State.RUN)

    def load(self, table):
        """Make `table` the table in use (the caller checks can_load())."""
        self.table = table

    def held_within(self, table):
        """Whether START of `table` may ramp from here: the position is unknown (the ramp starts at
        home) or the held pulses lie within the table's limits on both channels."""
        return not self.known or all(table.min_ticks[ch] <= self.cur[ch] <= table.max_ticks[ch] for ch in (0, 1))

    def start(self, cycles):
        """START: ramp from where the servos are (home after power-up) to the first setpoint.

        The caller checks held_within(self.table) first (the device answers HELD_OUTSIDE otherwise)."""
        self.faults &= ~Fault.CLAMPED
        self.pos = 0
        for ch in (0, 1):
            if not self.known:
                self.cur[ch] = self.table.home_ticks[ch]
            self.target[ch] = self._pulse(ch)
        self.state = State.RAMP
        self.cycles_done = 0
        self.cycles_goal = cycles
        self.frame_in_cycle = 0

    def stop(self):
        """STOP: hold the current pulses."""
        if self.state in (State.RAMP, State.RUN):
            self.state = State.HOLD

    def release(self):
        """RELEASE: no pulses, position unknown (the power-up state; the table stays loaded)."""
        self.state = State.IDLE
        self.known = False

    def pulses(self):
        """The pulses being emitted now, (0, 0) when there are none."""
        return (0, 0) if self.state == State.IDLE else tuple(self.cur)

    def tick(self):
        """One frame: returns the (ch0, ch1) pulses in ticks, or None when there are no pulses."""
        if self.state == State.IDLE:
            return None
        if self.state == State.RAMP:
            r = self.table.ramp_ticks
            for ch in (0, 1):
                d = self.target[ch] - self.cur[ch]
                self.cur[ch] += max(-r, min(r, d))
            self.known = True
            if self.cur == self.target:
                self.state = State.RUN
                self.pos = 0
                self.frame_in_cycle = 0
        elif self.state == State.RUN:
            self.cur = [self._pulse(0), self._pulse(1)]
            self.pos += self.table.step
            self.frame_in_cycle += 1
            if self.pos >= self.table.wrap:
                self.pos -= self.table.wrap
                self.cycles_done += 1
                self.frame_in_cycle = 0
                if self.cycles_goal and self.cycles_done >= self.cycles_goal:
                    self.state = State.HOLD
        return tuple(self.cur)


def run_pulses(table, frames, cycles=0, held=None):
    """The pulses of the `frames` frames after START, from power-up or from `held` (ch0, ch1) pulses.

    ValueError when `held` lies outside the table's limits: the device refuses that START (HELD_OUTSIDE)."""
    p = Player()
    p.load(table)
    if held is not None:
        p.cur, p.known, p.state = list(held), True, State.HOLD
    if not p.held_within(table):
        raise ValueError(f"held pulses {tuple(held)} lie outside the table's limits: START is refused")
    p.start(cycles)
    out = [p.tick() for _ in range(frames)]
    return out, p
