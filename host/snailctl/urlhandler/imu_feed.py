"""avrsim://...?robot=FILE&imu=1: the acceleration snail-emu's virtual MPU-6050 reads, from the body model.

The emulator's sensor holds whatever the host last told it (`IMU <x_g> <y_g> <z_g>`). ImuFeed keeps a
snailctl.model.imu.BodySensor driven by the servo frames the emulator reports (its P lines: a frame is
reported once the next one starts, which the sensor's one frame of servo latency allows for), and splits every
grant of emulated time into slices that end on the sensor's 5 ms register grid (from emulated time 0, the
chip's power-up): before each slice it sends the register value the model gives for that slice, so the
firmware reads, whenever it reads within the slice, what the simulated board's firmware would read at that
time (x along the rail, y 0, z 1 g of gravity). Stepped mode only: the model runs on the emulated clock.
"""
from snailctl.model.imu import LSB_PER_G, NOISE_G_RT_HZ, REGISTER_NS, BodySensor
from snailctl.urlhandler.emu_process import CPU_HZ

NS_PER_CYCLE_NUM, NS_PER_CYCLE_DEN = 1_000_000_000, CPU_HZ   # 62.5 ns a cycle at 16 MHz


def cycle_to_ns(cycle):
    return cycle * NS_PER_CYCLE_NUM // NS_PER_CYCLE_DEN


class ImuFeed:
    """The body model behind one avrsim:// port's virtual sensor."""

    def __init__(self, robot, calibration, seed=0, record=True, noise_g_rt_hz=NOISE_G_RT_HZ):
        self.sensor = BodySensor(robot, calibration, seed=seed, record=record, noise_g_rt_hz=noise_g_rt_hz)
        self._last_start = -1          # the start cycle of the last frame fed
        self._sent = None              # the acceleration the emulator holds, LSB
        self.lines_sent = 0
        self.slices = 0

    def feed_frames(self, frames):
        """Give the model every frame (emu_process.Frame, oldest first) it has not had yet."""
        for f in frames:
            if f.start_cycle <= self._last_start:
                continue
            self._last_start = f.start_cycle
            ticks = (round(f.ch0_ticks), round(f.ch1_ticks))
            self.sensor.add_frame(cycle_to_ns(f.start_cycle), None if 0 in ticks else ticks)   # a low pin: no pulse

    def slice_us(self, now_cycle, remaining_us):
        """The next slice from now: at most to the next register update, in whole microseconds."""
        now_ns = cycle_to_ns(now_cycle)
        to_grid_ns = REGISTER_NS - now_ns % REGISTER_NS
        return max(1, min(remaining_us, -(-to_grid_ns // 1000)))

    def line_for(self, now_cycle):
        """The IMU control line for the slice starting now, or None if the emulator already holds its value."""
        lsb = self.sensor.accel_lsb(cycle_to_ns(now_cycle))
        if lsb == self._sent:
            return None
        self._sent = lsb
        self.lines_sent += 1
        return f"IMU {lsb / LSB_PER_G!r} 0 1"

    def grant(self, port, microseconds, until_written=None):
        """Run `port`'s emulator for `microseconds` (or until its firmware has written until_written bytes and
        gone quiet) in slices, the sensor's value set before each; port._grant_once runs one slice."""
        remaining = max(1, int(microseconds))
        while remaining > 0:
            self.feed_frames(port.frames_since(self._last_start))
            line = self.line_for(port._cycle)
            if line is not None:
                port._harness._send(line)
            step = self.slice_us(port._cycle, remaining)
            before = port._cycle
            port._grant_once(step, until_written)
            self.slices += 1
            remaining -= step
            ran_us = (port._cycle - before) // (CPU_HZ // 1_000_000)
            if until_written is not None and port._device_bytes >= until_written and ran_us < step:
                break   # the harness stopped early: the reply is complete
        self.feed_frames(port.frames_since(self._last_start))
