"""The simulated device's accelerometer, slip detector and speed feedback: PROTOCOL.md's "Slip detection and
feedback", written from its text (a second implementation beside the firmware's), in its integers.

The sensor's reads come from the board (SimBoard: feedback.samples_per_frame a frame, None for a read that
failed); a frame's reads are handed to frame() with the tail channel's phase of the frame they were read in,
once the frame has ended. Only frames the player played in RUN are evaluated (a ramp and a hold have no
phase of the table). It keeps the window's v = sum of a - b, x = sum of v and N (PROTOCOL.md's y is 2x - (N + 1) v,
which the firmware keeps instead); Python's integers do not wrap, and while N <= window_samples_max neither do the
firmware's.
"""
from snailctl.wire import defs as P
from snailctl.wire import messages
from snailctl.wire import table as tbl
from snailctl.wire.defs import Imu, Msg, Status

PHASE_ONE = 1 << 16


def _div0(a, b):
    """a / b rounded toward zero, as C's integer division."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b > 0) else -q


class SlipFeedback:
    """The sensor's state (NONE, OK, LOST), the detector and the controller of one power-up."""

    def __init__(self, found):
        self.imu = Imu.OK if found else Imu.NONE
        self.sensors = 1 if found else 0          # IDENTIFY.sensors bit 0: found at power-up
        self.samples = 0
        self.accel = 0
        self._fails = 0
        self.mode = P.FB_MODE_OFF
        self.window_start = self.window_end = 0
        self.travel_um = self.event_um = self.target_um = self.gain = 0
        self.step_min = self.step_max = 0
        self.bias = 0
        self.cycles = self.last_slip_um = self.slip_events = self.slip_um = 0
        self._disarm()
        self._after_start = False
        self.kept = None                          # the last FEEDBACK accepted with a mode other than off

    def _disarm(self):
        self._rest_sum = self._rest_n = 0
        self._armed = False
        self._in_window = False
        self._v = self._x = self._n = 0

    # The sensor.
    def read(self, value):
        """One read of ACCEL_XOUT: its value in LSB, or None if the sensor did not answer. The value the
        detector gets (None for a failed read, or while the sensor is not OK)."""
        if self.imu != Imu.OK:
            return None
        if value is None:
            self._fails += 1
            if self._fails >= P.FB_LOST_AFTER:
                self.imu = Imu.LOST
                self.mode = P.FB_MODE_OFF
            return None
        self._fails = 0
        self.samples += 1
        self.accel = int(value)
        return self.accel

    # The messages.
    def request(self, player, mode, window_start, window_end, travel_um, event_um, target_um, gain, step_min,
                step_max):
        """FEEDBACK's status; on OK the new settings hold from the next frame on, the detector disarmed."""
        if mode == P.FB_MODE_OFF:
            self.mode = mode
            self._disarm()
            return Status.OK
        if self.imu != Imu.OK:
            return Status.NO_IMU
        if player.table is None:
            return Status.NO_TABLE
        if mode > P.FB_MODE_ADAPT or window_start == window_end or travel_um == 0 \
                or abs(travel_um) > P.FB_TRAVEL_MAX_UM or event_um == 0:
            return Status.BAD_FEEDBACK
        if mode == P.FB_MODE_ADAPT:
            n = player.table.samples
            lo, hi = tbl.step_min(n), tbl.step_max(n)
            if not (lo <= step_min <= hi and lo <= step_max <= hi and step_min <= step_max):
                return Status.BAD_FEEDBACK
        self.kept = messages.pack_request(Msg.FEEDBACK, mode=mode, window_start=window_start, window_end=window_end,
                                          travel_um=travel_um, event_um=event_um, target_um=target_um, gain=gain,
                                          step_min=step_min, step_max=step_max)   # what SAVE keeps
        self.mode, self.window_start, self.window_end = mode, window_start, window_end
        self.travel_um, self.event_um, self.target_um, self.gain = travel_um, event_um, target_um, gain
        self.step_min, self.step_max = step_min, step_max
        self._disarm()
        return Status.OK

    def start(self):
        """START: the counters cleared, the first window not armed."""
        self.cycles = self.slip_events = self.slip_um = 0
        self.last_slip_um = 0
        self._disarm()
        self._after_start = True                  # the first window after START is not armed

    def status_fields(self, player):
        return {"mode": self.mode, "imu": int(self.imu), "samples": self.samples & 0xFFFFFFFF,
                "accel": self.accel, "bias": max(-32768, min(32767, self.bias)), "cycles": self.cycles & 0xFFFFFFFF,
                "last_slip_um": max(-2**31, min(2**31 - 1, self.last_slip_um)),
                "slip_events": self.slip_events & 0xFFFF, "slip_um": min(self.slip_um, 0xFFFFFFFF),
                "step": player.step}

    # The detector, every frame.
    def frame(self, pos, samples, readings, player):
        """A frame played in RUN with the tail phase pos (2^-24 sample) of a table of `samples` samples, and the
        reads made while it was on the pins (None for a failed one)."""
        if self.mode == P.FB_MODE_OFF or self.imu != Imu.OK:
            return
        a = [r for r in readings if r is not None]
        phi = pos * PHASE_ONE // (samples << P.TABLE_PHASE_FRAC_BITS)
        span = ((self.window_end - self.window_start) % PHASE_ONE) + P.FB_SETTLE
        in_window = (phi - self.window_start) % PHASE_ONE < span
        if not in_window:
            if self._in_window and self._armed:
                self._evaluate(player)
            self._armed = False
            self._rest_sum += sum(a)
            self._rest_n += len(a)
        else:
            if not self._in_window:
                if self._rest_n >= P.FB_REST_SAMPLES_MIN and not self._after_start:
                    self.bias = _div0(self._rest_sum, self._rest_n)
                    self._armed = True
                    self._v = self._x = self._n = 0
                else:
                    self._armed = False
                self._after_start = False
                self._rest_sum = self._rest_n = 0
            if self._n > P.FB_WINDOW_SAMPLES_MAX - P.FB_SAMPLES_PER_FRAME:
                self._armed = False               # too long a window: not evaluated
            if self._armed:
                for value in a:
                    self._v += value - self.bias
                    self._x += self._v
                    self._n += 1
        self._in_window = in_window

    def _evaluate(self, player):
        # The body rests before and after the window: its travel is x - (N + 1) v / 2 in LSB sample^2.
        d = ((2 * self._x - (self._n + 1) * self._v) * P.FB_UM_PER_LSB_SAMPLE2_Q16) >> 17
        s = self.travel_um - d if self.travel_um > 0 else d - self.travel_um
        self.cycles += 1
        self.last_slip_um = s
        if s > self.event_um:
            self.slip_events += 1
        if s > 0:
            self.slip_um += s
        if self.mode == P.FB_MODE_ADAPT:
            e = max(-P.FB_ERROR_MAX_UM, min(P.FB_ERROR_MAX_UM, s - self.target_um))
            r = max(-P.FB_GAIN_CHANGE_MAX_Q16, min(P.FB_GAIN_CHANGE_MAX_Q16, _div0(self.gain * e, 1000)))
            step = player.step - ((player.step * r) >> 16)
            player.step = max(self.step_min, min(self.step_max, step))
