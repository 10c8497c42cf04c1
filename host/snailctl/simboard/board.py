"""The simulated board on a virtual clock (the firmware's hw_ files: board, UART, Timer1 interrupt,
watchdog): UART bytes at the baud rate, a 20 ms player frame computed one frame ahead of the pins (as the
firmware's main loop does for its frame interrupt), faults.

Time is integer nanoseconds since power-up. Host bytes reach the device one byte time (10 bits)
apart; the device answers a frame the moment its closing delimiter arrives, its reply bytes
leaving one byte time apart. The player ticks every 20 ms from the end of the boot delay (the
UNO's reset on port open); bytes arriving while it boots are lost. Seeded faults drop or corrupt
bytes in both directions. Power-up reads the EEPROM record (LOADED, AUTORUN, CORRUPT or NONE). A
SAVE keeps the main loop busy while its EEPROM bytes are written (3.3 ms each; the player keeps
playing): bytes arriving meanwhile wait in the receive buffer, and the reply follows the last
write. A hang (TEST_HANG with test hooks) loses the bytes that follow and stops the frame work (the pins
repeat the last frame: an underrun, which the reset's RAM loss hides from STATUS); 250 ms later the watchdog
resets the device: RAM state is lost, it boots from the EEPROM and shows fault WATCHDOG.
"""
from collections import deque

import numpy as np

from snailctl.simboard.eeprom import Eeprom
from snailctl.simboard.link import Link
from snailctl.simboard.servo import Servo, make_feet
from snailctl.table.player import Player
from snailctl.wire import defs as P
from snailctl.wire.defs import Fault, State

FRAME_NS = P.FRAME_US * 1000
WATCHDOG_NS = 250_000_000
FOLLOW_FRAMES_MAX = 1 << 18   # frames the servos may lag behind the pulses (about 1.5 h of board time)


class Faults:
    """Seeded byte faults: each byte is dropped with probability `drop`, else corrupted with `corrupt`."""

    def __init__(self, seed=0, drop=0.0, corrupt=0.0):
        self.seed, self.rng = seed, None
        self.drop, self.corrupt = drop, corrupt
        self.dropped = self.corrupted = 0

    def apply(self, byte):
        """The byte as it arrives, or None if it is lost."""
        if not (self.drop or self.corrupt):
            return byte
        if self.rng is None:   # random loads hashlib and more: only once a byte can be lost
            import random
            self.rng = random.Random(self.seed)
        r = self.rng.random()
        if r < self.drop:
            self.dropped += 1
            return None
        if r < self.drop + self.corrupt:
            self.corrupted += 1
            return byte ^ self.rng.randrange(1, 256)
        return byte


class SimBoard:
    """The whole simulated board; the snailsim:// port drives it with write(), read_ready() and advance()."""

    def __init__(self, calibration, boot_ms=300, s_per_60_degrees=0.1, deadband_us=0.0,
                 faults=None, baud=P.BAUD, build_id=0, eeprom=None, test_hooks=False, robot=None, imu=False,
                 imu_seed=0, imu_lost_s=None, imu_noise_g_rt_hz=None):
        self.calibration = calibration
        self.now_ns = 0
        self.boot_ns = int(boot_ms * 1_000_000)
        self.byte_ns = round(10 * 1e9 / baud)
        self.faults = faults or Faults()
        self.eeprom = eeprom or Eeprom()
        self._board = (build_id, bool(test_hooks))
        self._reset_ns = None
        self.watchdog_resets = 0
        self.received = bytearray()
        self._to_device = deque()   # (arrival ns, byte)
        self._to_host = deque()     # (ready ns, byte)
        self._host_line_free_ns = 0
        self._device_line_free_ns = 0
        self._next_tick_ns = self.boot_ns
        self._servo_args = (s_per_60_degrees, deadband_us)
        self.robot = robot  # None: the paper's quasi-static feet; else the dynamic model's
        self._imu = (bool(imu), imu_seed, imu_noise_g_rt_hz)
        self._imu_lost_ns = None if imu_lost_s is None else round(imu_lost_s * 1e9)
        self.sensor = None          # the body's accelerometer (snailctl.model.imu.BodySensor), with imu
        self.set_calibration(calibration)
        self._power_up()

    def _power_up(self):
        """A fresh firmware (RAM cleared) that reads the EEPROM record; the servos stay where they are."""
        self.player = Player()
        found = self.sensor is not None and self._sensor_answers(self.now_ns)   # WHO_AM_I
        self.link = Link(self.player, self._board[0], self.eeprom, self._board[1], found)
        self._reads = None          # (frame, reads) of the frame on the pins, for the detector once it ends
        self.booted = self.link.dispatcher.power_up()
        self._follow()              # the frames before the reset keep the feet they moved
        self._pulses, self._feet_frames = [], []
        self._run_start_feet = None
        self._out = None            # what the pins show: the pulses of the last frame, None for none
        self._underrun = False      # the frame interrupt found no frame computed (next_frame's flag)
        self._refill()              # setup() computes the first frame before Timer1 starts

    def _watchdog_reset(self, t_ns):
        self._reset_ns = None
        self.watchdog_resets += 1
        self.eeprom.settle(t_ns)
        self._power_up()
        self.player.faults |= Fault.WATCHDOG
        self._next_tick_ns = t_ns + FRAME_NS

    def set_calibration(self, calibration):
        """Use `calibration` for lengths; the servos rest at its us0 (done before any motion)."""
        self.calibration = calibration
        self.servos = [Servo(c.us0, *self._servo_args) for c in calibration.channels]
        self._unfollowed, self._unfollowed_frames = [], 0   # frames played that the servos have not followed yet
        self.feet = make_feet(self.robot, *self._lengths_mm())
        if self._imu[0] and self.robot is None:
            self.sensor = StillSensor()
        elif self._imu[0]:
            from snailctl.model.imu import BodySensor   # only imu=1 needs it
            from snailctl.model import imu as body
            noise = body.NOISE_G_RT_HZ if self._imu[2] is None else self._imu[2]
            self.sensor = BodySensor(self.robot, calibration, seed=self._imu[1], noise_g_rt_hz=noise,
                                     start_us=[s.position_us for s in self.servos], record=True)
            self.feet = SensorFeet(self.sensor)

    def _sensor_answers(self, t_ns):
        return self.sensor is not None and (self._imu_lost_ns is None or t_ns < self._imu_lost_ns)

    def _lengths_mm(self):
        return tuple(float(self.calibration.us_to_mm(ch, s.position_us)) for ch, s in enumerate(self.servos))

    def write(self, data):
        """The host sends `data`: queue each byte's arrival; the clock runs to the end of sending."""
        for byte in data:
            self.received.append(byte)
            self._host_line_free_ns = max(self.now_ns, self._host_line_free_ns) + self.byte_ns
            byte = self.faults.apply(byte)
            if byte is not None:
                self._to_device.append((self._host_line_free_ns, byte))
        self.advance(self._host_line_free_ns)

    def read_ready(self, size):
        """Up to `size` reply bytes that have arrived at the host by now."""
        out = bytearray()
        while self._to_host and len(out) < size and self._to_host[0][0] <= self.now_ns:
            out.append(self._to_host.popleft()[1])
        return bytes(out)

    def ready_count(self):
        count = 0
        for t, _ in self._to_host:   # in arrival order
            if t > self.now_ns:
                break
            count += 1
        return count

    def time_of_byte(self, n):
        """When the n-th (1-based) pending reply byte reaches the host, or None if none is coming."""
        return self._to_host[n - 1][0] if len(self._to_host) >= n else None

    def discard_ready(self):
        while self._to_host and self._to_host[0][0] <= self.now_ns:
            self._to_host.popleft()

    def advance(self, t_ns):
        """Run the device up to time t_ns: byte arrivals and player frames, in time order."""
        while True:
            t_byte = None
            if self._to_device:  # a byte waits in the receive buffer while the main loop is busy
                t_byte = max(self._to_device[0][0], self.link.dispatcher.busy_until_ns)
            t_reset = self._reset_ns
            if t_reset is not None and t_reset <= min(t_ns, self._next_tick_ns) and (
                    t_byte is None or t_reset <= t_byte):
                self._watchdog_reset(t_reset)
            elif t_byte is not None and t_byte <= t_ns and t_byte <= self._next_tick_ns:
                self._arrive(t_byte, self._to_device.popleft()[1])
            elif self._next_tick_ns <= t_ns:
                frames = self._quiet_frames(t_ns, t_byte, t_reset)
                if frames > 1:
                    self._tick_all(frames)
                    self._next_tick_ns += frames * FRAME_NS
                else:
                    self._tick()
                    self._next_tick_ns += FRAME_NS
            else:
                break
        self.eeprom.settle(t_ns)
        self.now_ns = max(self.now_ns, t_ns)

    def _arrive(self, t_ns, byte):
        if t_ns < self.boot_ns:
            return  # the bootloader eats it
        dispatcher = self.link.dispatcher
        starts, dispatcher.now_ns = dispatcher.starts, t_ns
        reply = self.link.receive(bytes([byte]))
        if dispatcher.starts != starts:
            self._run_start_feet = None
        if self.link.hung and self._reset_ns is None:
            self._reset_ns = t_ns + WATCHDOG_NS
        sent_ns = max(t_ns, dispatcher.busy_until_ns)
        for out in reply:
            self._device_line_free_ns = max(sent_ns, self._device_line_free_ns) + self.byte_ns
            out = self.faults.apply(out)
            if out is not None:
                self._to_host.append((self._device_line_free_ns, out))

    def _refill(self):
        """The main loop's frame work (next_frame_refill): the player's next frame, one frame ahead."""
        if self._underrun:
            self._underrun = False
            self.player.faults |= Fault.UNDERRUN
        p = self.player
        was, pos = p.state, p.pos
        self._next_phase = (pos, p.table.samples) if was == State.RUN and pos != p.table.wrap else None
        self._next = (self.player.tick(),)
        self._next_starts_run = was == State.RAMP and self.player.state == State.RUN

    def _tick(self):
        """The frame interrupt takes the frame computed one frame ago (a hung main loop computed none:
        the pins repeat the last frame, an underrun), then the main loop computes the next one."""
        starts_run = False
        if self.sensor is not None and not self.link.hung and self._reads is not None:
            self.link.dispatcher.feedback_frame(*self._reads)   # the main loop, before it computes a frame
        self._reads = None
        if self._next is not None:
            (self._out,), self._next = self._next, None
            self._out_phase = self._next_phase
            starts_run = self._next_starts_run
        else:
            self._underrun = True
            self._out_phase = None
        pulses = self._out
        if self.sensor is not None:
            self._sense(pulses)
        if pulses is not None:   # the servos follow it with the frames before and after (_follow)
            self._pulses.append(pulses)
            self._unfollowed.append(pulses)
            self._unfollowed_frames += 1
        if starts_run:
            self._follow()
            self._run_start_feet = self.feet.positions_mm()
        if not self.link.hung:
            self._refill()

    def _quiet_frames(self, t_ns, t_byte, t_reset):
        """How many frames from the next one on pass with nothing else happening (no byte, no reset, the
        player in RUN or HOLD, the main loop not hung): they can be played in one vectorised step."""
        if self.sensor is not None or self.link.hung or self.player.state not in (State.RUN, State.HOLD) \
                or self._next is None \
                or self._next_starts_run:
            return 1
        until = min(x for x in (t_ns, t_byte, t_reset) if x is not None)
        return max(1, (until - self._next_tick_ns) // FRAME_NS + 1)

    def _tick_all(self, frames):
        """_tick() `frames` times at once: the same pulses, in numpy; the servos and feet follow them when next
        asked (_follow), all the batches since in one go."""
        (first,), self._next = self._next, None
        computed = self.player.run(frames)                 # the main loop's refills, one frame ahead
        out = np.concatenate([np.array([first], dtype=np.int64), computed[:-1]])
        self._out = tuple(int(v) for v in out[-1])
        self._next, self._next_starts_run = (tuple(int(v) for v in computed[-1]),), False
        self._pulses.append(out)
        self._unfollowed.append(out)
        self._unfollowed_frames += frames
        if self._unfollowed_frames >= FOLLOW_FRAMES_MAX:
            self._follow()

    def _sense(self, pulses):
        """The frame that begins now on the pins: the model of the body takes its pulses and runs to its end (the
        feet after it, as feet_frames_mm() gives them); the main loop reads the sensor samples_per_frame times."""
        start = self._next_tick_ns
        self.sensor.add_frame(start, pulses)
        self.sensor.advance(start + FRAME_NS)
        if pulses is not None and isinstance(self.feet, SensorFeet):
            self._feet_frames.append(np.array([self.sensor.feet_mm()]))
        if self.link.hung:
            return
        feedback = self.link.dispatcher.feedback
        reads = []
        for j in range(P.FB_SAMPLES_PER_FRAME):
            t = start + j * FRAME_NS // P.FB_SAMPLES_PER_FRAME
            reads.append(feedback.read(self.sensor.accel_lsb(t) if self._sensor_answers(t) else None))
        self._reads = (self._out_phase, reads)

    def _follow(self):
        """The servos and the feet through the frames played since they last moved (frames without pulses move
        nothing): the same positions as frame by frame, at the cost of one batch for a whole run rather than
        one a STATUS poll."""
        if not self._unfollowed or isinstance(self.feet, SensorFeet):   # a sensor's feet follow frame by frame
            self._unfollowed, self._unfollowed_frames = [], 0
            return
        out = np.concatenate([np.asarray(p, dtype=np.int64).reshape(-1, 2) for p in self._unfollowed])
        self._unfollowed, self._unfollowed_frames = [], 0
        positions = [servo.follow_all(out[:, ch] / 2) for ch, servo in enumerate(self.servos)]
        self._feet_frames.append(
            self.feet.add_all(*(self.calibration.us_to_mm(ch, np.array(pos)) for ch, pos in enumerate(positions))))

    def pulses(self):
        """The (ch0, ch1) pulses in ticks of every frame since power-up or clear_pulses(), as a (frames, 2) array."""
        rows = [np.asarray(p, dtype=np.int64).reshape(-1, 2) for p in self._pulses]
        return np.concatenate(rows) if rows else np.zeros((0, 2), dtype=np.int64)

    def clear_pulses(self):
        """Forget the pulses so far (and the feet they moved: feet_frames_mm() starts again with them)."""
        self._follow()
        self._pulses, self._feet_frames = [], []

    def feet_frames_mm(self):
        """The feet (x1, x2, x3) in mm after each frame of pulses(), one row a row of it: a (frames, 3) array."""
        self._follow()
        return np.concatenate(self._feet_frames) if self._feet_frames else np.zeros((0, 3))

    def power_off(self, keep_pending):
        """The board loses power (keep_pending=False: writes in flight are lost) or runs on unwatched."""
        if keep_pending:
            self.eeprom.settle(float("inf"))
        else:
            self.eeprom.settle(self.now_ns)
            self.eeprom.drop_pending()

    def feet_mm(self):
        self._follow()
        return self.feet.positions_mm()

    def playback_start_feet_mm(self):
        """The feet when the last START's ramp ended and playback began, None before that."""
        return self._run_start_feet


class StillSensor:
    """imu=1 without a robot file: a sensor that answers and reads 0 along the rail (the paper's robot is massless:
    there is no acceleration to model), as avrsim's imu=1 reads what the host sets, 0 until it does."""

    frames = registers = quiet_registers = None

    def add_frame(self, start_ns, ticks):
        pass

    def advance(self, t_ns):
        pass

    def accel_lsb(self, t_ns):
        return 0


class SensorFeet:
    """The feet of the body sensor's own chain (imu): they follow frame by frame (SimBoard._sense)."""

    def __init__(self, sensor):
        self._sensor = sensor

    def positions_mm(self):
        return self._sensor.feet_mm()
