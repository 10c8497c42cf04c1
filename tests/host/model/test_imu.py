"""Tests for snailctl.model.imu: the body's accelerometer against closed forms.

- At rest (only the tail moves, slowly: Eq. 3 holds the body) the sensor reads its noise alone, whose RMS is
  400 ug/sqrt(Hz) x sqrt(the noise bandwidth of a 2nd-order Butterworth at 44 Hz, pi/(2 sqrt 2) x 44 Hz).
- On a slow gait (inertia negligible) its readings are the second derivative of the quasi-static body
  position (snailctl.model.quasistatic on the gait's own lengths, delayed by the servo latency the module
  states), compared through a triangular kernel: its weighted mean of x'' is the second difference.
- 16,384 LSB/g, nearest LSB, int16 saturation: exact values, and the Gaussian tail's share at the rails.
"""
import math

import numpy as np
import pytest

from snailctl.gait.schedule import Gait
from snailctl.model import imu, quasistatic, robot as robots
from snailctl.table.calibration import DEFAULT as CAL

FRAME_NS = imu.FRAME_NS
SLIPPERY = robots.load("slippery")


def gait_ticks(L1, L2):
    """The pulses (ticks, 0.5 us) that put the servos at lengths L1, L2 (mm)."""
    return (int(round(2 * float(CAL.mm_to_us(0, L1)))), int(round(2 * float(CAL.mm_to_us(1, L2)))))


def drive(sensor, lengths_at, frames):
    """Feed `frames` frames from t = 0 whose pulses put the servos at lengths_at(t_s)."""
    for k in range(frames):
        sensor.add_frame(k * FRAME_NS, gait_ticks(*lengths_at(k * FRAME_NS / 1e9)))


def reads(sensor, first_ns, count):
    return np.array([sensor.accel_lsb(first_ns + j * imu.REGISTER_NS) for j in range(count)])


def test_the_scale_is_16384_lsb_per_g_rounded_and_saturates_at_int16():
    g = np.array([0.0, 1.0, -1.0, 0.5 / 16384, 1.49 / 16384, -1.51 / 16384, 1.99993, 2.0, 2.5, -2.0, -7.0])
    assert imu.lsb_from_g(g).tolist() == [0, 16384, -16384, 0, 1, -2, 32767, 32767, 32767, -32768, -32768]


def test_a_body_at_rest_reads_its_noise_whose_rms_is_the_density_times_the_root_of_the_noise_bandwidth():
    # Only the tail moves (L2 fixed), 4 mm at 1 mm/s: Eq. 3 keeps foot 2 still, and the dynamic model with it.
    sensor = imu.BodySensor(SLIPPERY, CAL, seed=11, start_us=[float(CAL.mm_to_us(0, 113)), float(CAL.mm_to_us(1, 113))])
    seconds = 40
    drive(sensor, lambda t: (113 - 2 * math.sin(2 * math.pi * t / seconds), 113), seconds * 50 + 2)
    samples = reads(sensor, 200 * imu.REGISTER_NS, (seconds - 1) * 200)   # after the first second
    expected_lsb = 400e-6 * math.sqrt(math.pi / (2 * math.sqrt(2)) * 44.0) * 16384   # 45.8 LSB
    # 7,800 samples 5 ms apart (correlation 0.52 at one lag): the RMS's standard error is 1 %, the bilinear
    # transform's noise bandwidth 1 % below the analogue one's: 4 % is 3 standard errors beyond that.
    assert np.sqrt(np.mean(samples.astype(float) ** 2)) == pytest.approx(expected_lsb, rel=0.04)
    assert abs(samples.mean()) < 3 * expected_lsb / math.sqrt(len(samples) / 2)
    assert sensor.feet_mm()[1] == 0.0 and sensor.slip_mm()[1] == 0.0


def test_without_noise_a_body_at_rest_reads_exactly_zero_and_the_noise_is_seeded():
    quiet = imu.BodySensor(SLIPPERY, CAL, noise_g_rt_hz=0.0)
    assert set(reads(quiet, 0, 400).tolist()) == {0}
    a, b, c = (imu.BodySensor(SLIPPERY, CAL, seed=s) for s in (1, 1, 2))
    ra, rb, rc = (reads(x, imu.REGISTER_NS, 200) for x in (a, b, c))
    assert ra.tolist() == rb.tolist() and ra.tolist() != rc.tolist()


def test_reads_hold_between_register_updates_and_must_come_in_time_order():
    sensor = imu.BodySensor(SLIPPERY, CAL, seed=3)
    first = sensor.accel_lsb(10 * imu.REGISTER_NS)
    assert sensor.accel_lsb(10 * imu.REGISTER_NS + imu.REGISTER_NS - 1) == first   # the 200 Hz register holds
    sensor.accel_lsb(100 * imu.REGISTER_NS)
    with pytest.raises(ValueError):
        sensor.accel_lsb(10 * imu.REGISTER_NS)


def test_on_a_slow_gait_the_readings_are_the_second_derivative_of_the_quasi_static_body_position():
    gait = Gait.make("cosine-line", period_s=6.0, phase_s=3.0)
    cycle = gait.cycle_s
    L0 = gait.lengths(0.0)
    sensor = imu.BodySensor(SLIPPERY, CAL, noise_g_rt_hz=0.0,
                            start_us=[float(CAL.mm_to_us(ch, float(L0[ch]))) for ch in (0, 1)])
    drive(sensor, lambda t: tuple(float(v) for v in gait.lengths(t)), round((cycle + 1.5) * 1e9 / FRAME_NS))
    # The command passes frame k's lengths 2.5 frames after the frame starts (one frame of latency, the
    # polyline's frame to reach it, half a frame of its one-frame average), the DLPF delays by sqrt(2)/(2 pi 44 Hz).
    delay_s = 2.5 * FRAME_NS / 1e9 + math.sqrt(2) / (2 * math.pi * 44.0)
    dt = imu.REGISTER_NS / 1e9
    first = round(0.5 / dt)                      # a cycle from 0.5 s on
    count = round(cycle / dt)
    a_g = reads(sensor, first * imu.REGISTER_NS, count + 80) / 16384
    t = np.arange(first, first + count + 80) * dt
    fine = np.arange(round((cycle + 2) * 1000)) / 1000.0
    _, x2, _ = quasistatic.feet_from_lengths(*gait.lengths(fine - delay_s))
    x2_at = lambda s: np.interp(s, fine, x2)     # noqa: E731  mm
    w = 0.2
    half = round(w / dt)
    kernel = (w - np.abs(np.arange(-half, half + 1) * dt)) / w ** 2 * dt
    centres = np.arange(half, count + 80 - half, 4)
    measured = np.array([np.dot(kernel, a_g[c - half:c + half + 1]) for c in centres]) * 9.80665e3   # mm/s^2
    expected = (x2_at(t[centres] + w) - 2 * x2_at(t[centres]) + x2_at(t[centres] - w)) / w ** 2
    peak = np.abs(expected).max()
    assert peak > 20   # the body does accelerate: a bad test would compare zeros
    # The dynamic body takes dv / a (its velocity step over what friction gives it: about 25 ms at slippery's
    # 0.08 g for this gait's 19 mm/s) to follow a quasi-static velocity step, so the kernel's mean of a step
    # moves by about dv x 12 ms / w^2 = 6 % of the peak dv / w (2.8 % measured); plus 0.3 mm/s^2, half a LSB.
    # A servo latency one frame off (20 ms) gives 10 %, and so fails.
    assert np.abs(measured - expected).max() < 0.06 * peak + 0.3


def test_a_huge_noise_saturates_at_the_int16_rails_as_often_as_the_gaussian_tail_says():
    density = 0.2   # g/sqrt(Hz): an RMS of 1.40 g against the +-2 g range
    sensor = imu.BodySensor(SLIPPERY, CAL, seed=5, noise_g_rt_hz=density)
    samples = reads(sensor, imu.REGISTER_NS, 2000)
    rms_g = imu.noise_rms_g(density)
    tail = math.erfc(2.0 / rms_g / math.sqrt(2))           # P(|X| > 2 g), about 0.153
    at_rails = np.isin(samples, (-32768, 32767)).mean()
    assert samples.min() == -32768 and samples.max() == 32767
    assert at_rails == pytest.approx(tail, abs=0.05)
