"""A Python twin of the firmware's player: the exact fixed-point playback of protocol/PROTOCOL.md.

The host predicts with it, bit for bit, the pulse the firmware emits at every frame; the simulated
device plays tables with it. tests/host and the firmware's tests hold it to the shared golden vectors.
"""
import numpy as np

from snailctl.wire.defs import TABLE_PHASE_FRAC_BITS, Fault, State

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


def pulses_at(samples, pos):
    """pulse_at for an int64 array of phases (the same integers, numpy's)."""
    s = np.asarray(samples, dtype=np.int64)
    i = pos >> TABLE_PHASE_FRAC_BITS
    f = (pos >> 8) & 0xFFFF
    j = np.where(i + 1 < len(s), i + 1, 0)
    return (s[i] * (65536 - f) + s[j] * f + ROUND) >> SHIFT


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
        self.step = 0            # the live parameters (LIVE): the table's step and delay 0 from load() on
        self.delay = 0           # the head channel's delay behind the table, 2^-24 sample
        self.delay_target = 0
        self.slew = 0            # the largest change of the delay a RUN frame; 0: no LIVE since load()

    def _clamp(self, ch, p):
        t = self.table
        q = min(max(p, t.min_ticks[ch]), t.max_ticks[ch])
        if q != p:
            self.faults |= Fault.CLAMPED
        return q

    def _phase(self, ch):
        """Channel ch's phase: the tail's pos, the head's pos - delay modulo wrap."""
        if ch == 0 or self.delay <= self.pos:
            return self.pos - (self.delay if ch else 0)
        return self.pos + self.table.wrap - self.delay

    def _pulse(self, ch):
        return self._clamp(ch, pulse_at(self.table.ch0 if ch == 0 else self.table.ch1, self._phase(ch)))

    def can_load(self):
        """A new table may replace the current one only while not ramping or running."""
        return self.state not in (State.RAMP, State.RUN)

    def load(self, table):
        """Make `table` the table in use (the caller checks can_load()); the live parameters become its own:
        its step, delay 0 (COMMIT and power-up)."""
        self.table = table
        self.step, self.delay, self.delay_target, self.slew = table.step, 0, 0, 0

    def live(self, step, delay, slew):
        """LIVE, checked by the caller (wire.table.check_live): the step at once; the delay slews toward `delay`
        by at most `slew` a RUN frame while RAMP or RUN, and is set at once in IDLE and HOLD."""
        self.step, self.delay_target, self.slew = step, delay, slew
        if self.state not in (State.RAMP, State.RUN):
            self.delay = delay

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
            closing = self.pos == self.table.wrap   # after the last cycle's wrap: its closing sample
            if closing:
                self.pos = 0
            self.cur = [self._pulse(0), self._pulse(1)]
            if closing:
                self.state = State.HOLD
                return tuple(self.cur)
            d = self.delay_target - self.delay
            self.delay += max(-self.slew, min(self.slew, d))
            self.pos += self.step
            self.frame_in_cycle += 1
            if self.pos >= self.table.wrap:
                self.pos -= self.table.wrap
                self.cycles_done += 1
                self.frame_in_cycle = 0
                if self.cycles_goal and self.cycles_done >= self.cycles_goal:
                    self.pos = self.table.wrap
        return tuple(self.cur)


    def run(self, frames):
        """tick() `frames` times at once: the (frames, 2) int64 array of the pulses, exactly as tick() gives
        them; only from RUN or HOLD (the caller ticks through IDLE and RAMP one frame at a time)."""
        if self.state == State.HOLD:
            return np.tile(np.array(self.cur, dtype=np.int64), (frames, 1))
        if self.state != State.RUN:
            raise ValueError("Player.run() plays RUN and HOLD frames only")
        t = self.table
        if self.pos == t.wrap:                                               # the closing frame, then HOLD
            return np.tile(np.array(self.tick(), dtype=np.int64), (frames, 1))
        if self.delay != self.delay_target:                                  # the delay slews: frame by frame
            slewing = min(frames, -(-abs(self.delay_target - self.delay) // self.slew))
            head = np.array([self.tick() for _ in range(slewing)], dtype=np.int64).reshape(slewing, 2)
            return head if slewing == frames else np.concatenate([head, self.run(frames - slewing)])
        step = self.step
        ends = self.pos + (np.arange(frames, dtype=np.int64) + 1) * step     # after each tick, unwrapped
        wraps = ends // t.wrap                                               # cycles completed by then
        running = frames                                                     # ticks still in RUN
        if self.cycles_goal:
            reached = np.flatnonzero(wraps >= self.cycles_goal - self.cycles_done)
            running = int(reached[0]) + 1 if reached.size else frames
        phases = (ends[:running] - step) % t.wrap                            # each tick's phase (step < wrap)
        out = np.empty((frames, 2), dtype=np.int64)
        for ch, samples in enumerate((t.ch0, t.ch1)):
            raw = pulses_at(samples, (phases - self.delay) % t.wrap if ch else phases)
            clamped = np.clip(raw, t.min_ticks[ch], t.max_ticks[ch])
            if np.any(clamped != raw):
                self.faults |= Fault.CLAMPED
            out[:running, ch] = clamped
        done = int(wraps[running - 1])
        if done:
            last_wrap = int(np.flatnonzero(wraps[:running] == done)[0])     # the tick that wrapped last
            self.frame_in_cycle = running - 1 - last_wrap
        else:
            self.frame_in_cycle += running
        self.pos = int(ends[running - 1] % t.wrap)
        self.cycles_done += done
        self.cur = [int(out[running - 1, 0]), int(out[running - 1, 1])]
        if self.cycles_goal and self.cycles_done >= self.cycles_goal:
            self.pos = t.wrap
            if running < frames:
                out[running:] = self.tick()                                  # the closing frame, then HOLD
        return out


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
