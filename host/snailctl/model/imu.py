"""The accelerometer on the body: an MPU-6050 on the guide that carries foot 2, fed by the servo pulses.

BodySensor turns each 20 ms frame's two pulse widths (ticks) into lengths through the calibration and
drives the dynamic model with them (snailctl.model.dynamic: its ServoChain for the servos' speed limit,
its Chain for the feet, stepped every STEP_NS = 1 ms). The servos' latency is one frame: a frame that
starts at s with pulse p acts on the servo from s + 20 ms on (a servo reads a pulse as it ends; this
latency is also what lets avrsim:// feed the model with the frames the emulator reports once the next frame
begins). The servo's command goes through the frames' pulses smoothly: the polyline that moves linearly
from the previous frame's pulse to p over [s + 20 ms, s + 40 ms], averaged over the last 20 ms (a quadratic
B-spline through the pulses, so the command's speed has no jumps: a servo's motor and gears have inertia,
and a polyline's kinks every frame would ask the feet for a velocity step 50 times a second, which slips
them however slow the gait). A frame without pulses leaves the command where it was.

What the sensor reads, along the rail (its X axis, + toward the head), as the datasheet (MPU-6000/6050
Product Specification rev. 3.4, section 6.2 and the register map's CONFIG) gives it for CONFIG 3,
SMPLRT_DIV 4, ACCEL_CONFIG 0:
- the DLPF: DLPF_CFG 3 has an accelerometer bandwidth of 44 Hz and a delay of 4.9 ms at an internal
  sample rate of 1 kHz. Modelled as a second-order Butterworth low-pass at 44 Hz (its -3 dB point is the
  bandwidth, and its group delay at low frequency, sqrt(2) / (2 pi 44 Hz) = 5.1 ms, is the datasheet's
  4.9 ms within 0.2 ms; a first-order filter would give 3.6 ms), discretised at 1 kHz by the bilinear
  transform with the corner pre-warped;
- white noise of NOISE_G_RT_HZ = 400 ug/sqrt(Hz) (the datasheet's accelerometer noise density), added at
  the 1 kHz internal rate before the DLPF (sigma = density x sqrt(500 Hz)), so the output's RMS is the
  density x sqrt(the DLPF's noise bandwidth): pi / (2 sqrt 2) x 44 Hz = 48.9 Hz, 2.80 mg = 45.8 LSB;
  seeded (numpy's default_rng(seed));
- the data registers update at the sample rate, 1 kHz / (1 + SMPLRT_DIV) = 200 Hz, on the sensor's own
  5 ms grid from t = 0: a read at t gets the filter's output at the last grid point at or before t;
- 16,384 LSB/g (+-2 g), rounded to the nearest LSB, saturating at the int16 limits.
Times are integer nanoseconds on the caller's clock (0 = the sensor's power-up, a point of its grid).
"""
import math
from collections import deque

import numpy as np

from snailctl.model import dynamic
from snailctl.wire import defs as P

STEP_NS = 1_000_000                  # the model's step and the sensor's internal sample period (1 kHz)
FRAME_NS = P.FRAME_US * 1000
SMOOTH_STEPS = FRAME_NS // STEP_NS   # the command's average: one frame
REGISTER_NS = 1_000_000_000 // P.FB_SAMPLE_HZ   # the data registers update every 5 ms
DLPF_HZ = 44.0                       # DLPF_CFG 3: accelerometer bandwidth
NOISE_G_RT_HZ = 400e-6               # accelerometer noise density, g / sqrt(Hz)
LSB_PER_G = P.FB_LSB_PER_G
STANDARD_GRAVITY = 9.80665           # m/s^2 per g
INT16 = (-32768, 32767)
RECORD_S = 600                       # record=True keeps the last 10 minutes


def noise_bandwidth_hz(corner_hz=DLPF_HZ):
    """The equivalent noise bandwidth of a second-order Butterworth low-pass: pi / (2 sqrt 2) x its corner."""
    return math.pi / (2 * math.sqrt(2)) * corner_hz


def noise_rms_g(density_g_rt_hz=NOISE_G_RT_HZ, corner_hz=DLPF_HZ):
    """The RMS of the sensor's noise after its DLPF, in g."""
    return density_g_rt_hz * math.sqrt(noise_bandwidth_hz(corner_hz))


def lsb_from_g(g):
    """The register value for an acceleration in g: 16,384 LSB/g, nearest LSB, saturating at int16 (numpy)."""
    return np.clip(np.rint(np.asarray(g, dtype=float) * LSB_PER_G), *INT16).astype(np.int64)


def butterworth2(corner_hz, rate_hz):
    """(b, a) of the bilinear-transform second-order Butterworth low-pass, its corner pre-warped."""
    k = math.tan(math.pi * corner_hz / rate_hz)
    norm = 1 + math.sqrt(2) * k + k * k
    b = np.array([k * k, 2 * k * k, k * k]) / norm
    a = np.array([1.0, 2 * (k * k - 1) / norm, (1 - math.sqrt(2) * k + k * k) / norm])
    return b, a


class BodySensor:
    """The body's accelerometer and the feet of one robot driven by servo frames (see the module docstring).

    robot: a snailctl.model.robot.Robot (3 feet); calibration: the servos' pulse -> length map; servos: the
    dynamic model's Servos (default: the robot file's [servos], else the calibration's, as predict takes them);
    seed: the noise's; noise_g_rt_hz: the noise density (0: none); start_us: the servos' pulses at power-up (default:
    the calibration's us0, as the simulated board's servos); record: keep every frame given (frames: start ns,
    ticks) and every register value (registers: ns, LSB, and quiet_registers: the same without noise) of the
    last RECORD_S seconds, for comparing two boards' sensors."""

    def __init__(self, robot, calibration, servos=None, seed=0, noise_g_rt_hz=NOISE_G_RT_HZ, start_us=None,
                 record=False):
        if len(robot.feet) != 3:
            raise ValueError(f"the body sensor needs a robot of 3 feet, not {len(robot.feet)}")
        self.calibration = calibration
        if servos is None:   # as predict --model dynamic takes them: the robot file's [servos], else the calibration's
            from snailctl.model.predictions import servos_for
            servos = servos_for("dynamic", calibration, robot_servos=robot.servos)
        start_us = [c.us0 for c in calibration.channels] if start_us is None else list(start_us)
        lengths = np.array([[float(calibration.us_to_mm(ch, us)) for ch, us in enumerate(start_us)]])
        h = STEP_NS / 1e9
        self._servo = dynamic.ServoChain(servos, lengths, h)
        self._chain = dynamic.Chain(robot, lengths, h)
        self._knots = [(-FRAME_NS, lengths[0].copy())]   # the command's corners (ns, lengths), oldest first
        self._command = lengths[0].copy()                  # the command at the last knot
        self._recent = np.tile(lengths[0], (SMOOTH_STEPS, 1))  # the polyline's last values, one a step (a ring)
        self._ring_at = 0
        self._now_ns = 0                                   # the model has run up to here
        self._v_body = 0.0                                 # foot 2's velocity at _now_ns, mm/s
        self._b, self._a = butterworth2(DLPF_HZ, 1e9 / STEP_NS)
        self._x = [0.0, 0.0]                               # the filter's last inputs and outputs, g
        self._y = [0.0, 0.0]
        self._rng = np.random.default_rng(seed)
        self._sigma_g = noise_g_rt_hz * math.sqrt(1e9 / STEP_NS / 2)
        self._out = {0: 0}                                 # the filter's output (LSB) at register times
        self._frame_start_ns = None
        self.late_frames = 0                               # frames whose ramp began after the model had run on
        self.frames = deque(maxlen=RECORD_S * 50) if record else None
        self.registers = deque(maxlen=RECORD_S * P.FB_SAMPLE_HZ) if record else None
        self.quiet_registers = deque(maxlen=RECORD_S * P.FB_SAMPLE_HZ) if record else None
        self._yq = [0.0, 0.0, 0.0, 0.0]                    # the noiseless filter's x1, x2, y1, y2

    @property
    def now_ns(self):
        """How far the model has run."""
        return self._now_ns

    def add_frame(self, start_ns, ticks):
        """A servo frame starting at start_ns (after the last one's start) with pulses (tail, head) in ticks,
        or None for a frame without pulses."""
        start_ns = int(start_ns)
        if self._frame_start_ns is not None and start_ns <= self._frame_start_ns:
            raise ValueError(f"frames must come in time order: {start_ns} ns after {self._frame_start_ns} ns")
        self._frame_start_ns = start_ns
        if self.frames is not None:
            self.frames.append((start_ns, None if ticks is None else tuple(int(t) for t in ticks)))
        begin = start_ns + FRAME_NS
        if begin < self._now_ns:
            self.late_frames += 1
            begin = self._now_ns
        if ticks is None:
            self._knots.append((begin, self._command.copy()))
            return
        target = np.array([float(self.calibration.us_to_mm(ch, t / 2)) for ch, t in enumerate(ticks)])
        self._knots.append((begin, self._command.copy()))
        self._knots.append((max(begin + 1, start_ns + 2 * FRAME_NS), target))
        self._command = target

    def _command_at(self, t_ns):
        knots = self._knots
        while len(knots) > 1 and knots[1][0] <= t_ns:     # the corners already passed are dropped
            knots.pop(0)
        if len(knots) == 1 or t_ns <= knots[0][0]:
            return knots[0][1]
        (t0, l0), (t1, l1) = knots[0], knots[1]
        return l0 + (l1 - l0) * ((t_ns - t0) / (t1 - t0))

    def advance(self, t_ns):
        """Run the model on to t_ns (beyond the frames given, the command holds its last value)."""
        b, a = self._b, self._a
        while self._now_ns + STEP_NS <= t_ns:
            t = self._now_ns + STEP_NS
            self._recent[self._ring_at] = self._command_at(t)
            self._ring_at = (self._ring_at + 1) % SMOOTH_STEPS
            lengths = self._servo.follow(self._recent.mean(axis=0)[None, :], t / 1e9)
            self._chain.step(lengths)
            v = float(self._chain.u[0] + self._chain.c[0, 1])
            accel_g = (v - self._v_body) / (STEP_NS / 1e9) / 1000.0 / STANDARD_GRAVITY
            self._v_body = v
            x0 = accel_g + (self._rng.standard_normal() * self._sigma_g if self._sigma_g else 0.0)
            y0 = b[0] * x0 + b[1] * self._x[0] + b[2] * self._x[1] - a[1] * self._y[0] - a[2] * self._y[1]
            self._x = [x0, self._x[0]]
            self._y = [y0, self._y[0]]
            self._now_ns = t
            if self.registers is not None:
                q = self._yq
                yq = b[0] * accel_g + b[1] * q[0] + b[2] * q[1] - a[1] * q[2] - a[2] * q[3]
                self._yq = [accel_g, q[0], yq, q[2]]
            if t % REGISTER_NS == 0:
                self._out[t] = int(lsb_from_g(y0))
                if self.registers is not None:
                    self.registers.append((t, self._out[t]))
                    self.quiet_registers.append((t, int(lsb_from_g(yq))))

    def accel_lsb(self, t_ns):
        """ACCEL_XOUT as read at t_ns (at or after the last read's register time): the model runs on to it."""
        t_ns = int(t_ns)
        at = (t_ns // REGISTER_NS) * REGISTER_NS
        if at > self._now_ns:
            self.advance(at)
        if at not in self._out:
            raise ValueError(f"the sensor's register at {at} ns is gone: reads must come in time order")
        for old in [k for k in self._out if k < at - 4 * REGISTER_NS]:
            del self._out[old]
        return self._out[at]

    def accel_g_at(self, t_ns):
        """accel_lsb() in g."""
        return self.accel_lsb(t_ns) / LSB_PER_G

    def feet_mm(self):
        """(x1, x2, x3) at now_ns, in mm (foot 2 starts at 0)."""
        return tuple(float(v) for v in self._chain.positions_mm()[0])

    def slip_mm(self):
        """How far each foot has slid backward so far, mm."""
        return tuple(float(v) for v in self._chain.backward_mm[0])
