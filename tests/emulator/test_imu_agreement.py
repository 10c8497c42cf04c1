"""The accelerometer on both boards agrees: the same robot file (slippery) and table (the cosine-line at
T/2, T = 1 s, which slips) on avrsim://...?imu=1&robot=FILE (the firmware in simavr, its virtual MPU-6050 fed by
the body model from the pulses it measured) and snailsim://?robot=FILE&imu=1 (the simulated board's own
pulses) give the same body accelerations and, over 10 cycles, the same FEEDBACK detect-mode slip estimates,
within tolerances derived here from the sensor's noise and the boards' timing:

- Both boards play bit-identical pulses (the conformance suite) into the same model; the playback starts at
  different times on the two boards' clocks, so their sensors sample the body at offsets up to a register
  period apart (5 ms) and their 1 ms model steps fall up to 1 ms apart within a frame, and their noise differs
  (other seeds, other times). Per-frame means of the noiseless registers then differ by at most about the
  acceleration's change over TIMING_S = 5 ms (RMS: TIMING_S / 20 ms x the RMS change from frame to frame), and
  the noisy ones add two independent per-frame noises: 45.8 LSB x sqrt((1 + 2 x (3/4 rho5 + 2/4 rho10 + 1/4
  rho15)) / 4), rho the DLPF's autocorrelation at 5, 10, 15 ms (closed form below).
- A cycle's slip estimate d = u / 2 x sum of (N + 1 - 2j) a_j over the window's N samples carries the noise with
  those weights; they sum to zero, so the bias's error drops out: sigma^2 = (u / 2 x sigma_a)^2 x VIF x
  sum of (N + 1 - 2j)^2 = (u / 2 x sigma_a)^2 x VIF x N (N^2 - 1) / 3, u = 981 / 65536 um, VIF = 1 / (2 x 48.9 Hz
  x 5 ms) = 2.04 the variance a sum of the correlated samples gains (the weights change slowly from sample to
  sample).
  Two boards' means over n cycles then differ by less than 3 sqrt(2) sigma / sqrt(n), plus what their feet
  differ by (the model's timing: 0.1 mm a cycle allowed).
- Without the noise (imu_noise_ug=0 on both) each cycle's estimate agrees within EDGE_UM: the samples of the two
  boards sit up to a frame's 4 samples apart at the window's edges, where the body is not quite at rest (the
  velocity the window leaves, up to 1,500 LSB sample at T = 1 s) x u: 90 um; 150 um allowed (20 um measured).
test_the_agreement_check_holds_between_two_seeds_of_snailsim runs the same comparison on snailsim twice (other
seeds), the check of the check while the firmware has no FEEDBACK.
"""
import math

import numpy as np
import pytest
import serial

from snailctl.board import ports  # noqa: F401  (registers the URL handlers)
from snailctl.board.client import BoardClient
from snailctl.gait.schedule import Gait
from snailctl.model import imu
from snailctl.table import build, calibration
from snailctl.table.player import pulses_at
from snailctl.wire import defs as P
from snailctl.wire.defs import State

from tests.support import feedback_window
from tests.support.paths import ELF, EMU, require

PERIOD_S = 1.0
CYCLES = 10
TIMING_S = 0.005
EDGE_UM = 150
MODEL_MM_PER_CYCLE = 0.1
ROBOT = "robot=slippery&imu=1"


def rho(tau_s, corner_hz=imu.DLPF_HZ):
    """The autocorrelation of white noise through a 2nd-order Butterworth low-pass (zeta = 1/sqrt 2)."""
    a = 2 * math.pi * corner_hz * tau_s / math.sqrt(2)
    return math.exp(-a) * (math.cos(a) + math.sin(a))


def frame_mean_sigma_lsb():
    s = imu.noise_rms_g() * imu.LSB_PER_G
    return s * math.sqrt((1 + 2 * sum((4 - j) / 4 * rho(j * 0.005) for j in (1, 2, 3))) / 4)


def slip_sigma_um(window_samples):
    u = P.FB_UM_PER_LSB_SAMPLE2_Q16 / 65536
    sigma_a = imu.noise_rms_g() * imu.LSB_PER_G
    vif = 1 / (2 * imu.noise_bandwidth_hz() * imu.REGISTER_NS / 1e9)
    n = window_samples
    return u / 2 * sigma_a * math.sqrt(vif * n * (n * n - 1) / 3)


def cosine_line():
    table = build.build_table(Gait("cosine-line", period_s=PERIOD_S, phase_s=PERIOD_S / 2), calibration.DEFAULT)
    return table, feedback_window.window(table, calibration.DEFAULT)


def walk(url, table, window, detect=True):
    """Play CYCLES cycles, with FEEDBACK detect on unless detect=False: (the per-cycle slip estimates, the body
    sensor)."""
    start, end, travel = window
    port = serial.serial_for_url(url, baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    try:
        board = BoardClient(port, name=url, observer=port.observer)
        board.connect()
        board.upload(table)
        if detect:
            assert board.identify()["sensors"] == 1 and board.status()["imu"] == P.Imu.OK
            board.feedback(P.FB_MODE_DETECT, start, end, travel, event_um=2000)
        board.start(CYCLES)
        slips = {}
        while board.status()["state"] != State.HOLD:
            port.sleep(0.1)
            if detect:
                fs = board.feedback_status()
                slips[fs["cycles"]] = fs["last_slip_um"]
        sensor = port.body_sensor()
        return [slips[c] for c in sorted(slips) if c > 0], sensor
    finally:
        port.close()


def per_frame_means(sensor, table, registers):
    """The registers' mean in each frame from the playback's first (the last ramp frame, whose pulses are the
    table's first setpoint) over CYCLES cycles."""
    first = (pulses_at(table.ch0, 0), pulses_at(table.ch1, 0))
    start = next(t for t, ticks in sensor.frames if ticks == first)
    frames = round(CYCLES * table.wrap / table.step)
    r = np.array(list(registers), dtype=np.int64)
    rel = r[:, 0] - start
    keep = (rel >= 0) & (rel < frames * imu.FRAME_NS)
    index = rel[keep] // imu.FRAME_NS
    return np.bincount(index, weights=r[keep, 1], minlength=frames) / np.bincount(index, minlength=frames)


def feet_travel(sensor):
    return sensor.feet_mm()[1]


def check_agreement(url_a, url_b, detect=True):
    table, window = cosine_line()
    (slips_a, sensor_a), (slips_b, sensor_b) = (walk(url, table, window, detect) for url in (url_a, url_b))
    # The feet: the same pulses into the same model.
    assert feet_travel(sensor_a) == pytest.approx(feet_travel(sensor_b), abs=MODEL_MM_PER_CYCLE * CYCLES)
    # The accelerations, per frame: noiseless within the timing bound, noisy within that and the noise.
    quiet_a, quiet_b = (per_frame_means(s, table, s.quiet_registers) for s in (sensor_a, sensor_b))
    change_rms = np.sqrt(np.mean(np.diff(quiet_a) ** 2))
    timing_lsb = TIMING_S / (imu.FRAME_NS / 1e9) * change_rms
    assert np.sqrt(np.mean(quiet_a ** 2)) > 3 * timing_lsb   # the body does accelerate, well above the bound
    quiet_rms = np.sqrt(np.mean((quiet_a - quiet_b) ** 2))
    assert quiet_rms < timing_lsb
    noisy_a, noisy_b = (per_frame_means(s, table, s.registers) for s in (sensor_a, sensor_b))
    noise = math.sqrt(2) * frame_mean_sigma_lsb()
    frames = len(noisy_a)
    assert np.sqrt(np.mean((noisy_a - noisy_b) ** 2)) < math.sqrt(noise ** 2 * (1 + 3 / math.sqrt(frames / 2))
                                                                  + timing_lsb ** 2)
    if not detect:
        return None
    # The slip estimates over the cycles both evaluated.
    n = min(len(slips_a), len(slips_b))
    assert n >= CYCLES - 2
    start, end, _ = window
    cycle_samples = round(table.wrap / table.step) * P.FB_SAMPLES_PER_FRAME
    window_samples = round((((end - start) % 65536) + P.FB_SETTLE) / 65536 * cycle_samples)
    sigma = slip_sigma_um(window_samples)
    mean_a, mean_b = np.mean(slips_a[:n]), np.mean(slips_b[:n])
    assert abs(mean_a - mean_b) < 3 * math.sqrt(2) * sigma / math.sqrt(n) + 1000 * MODEL_MM_PER_CYCLE
    # The same without the noise: cycle by cycle.
    (quiet_a, _), (quiet_b, _) = (walk(url + "&imu_noise_ug=0", table, window) for url in (url_a, url_b))
    n = min(len(quiet_a), len(quiet_b))
    assert n >= CYCLES - 2 and quiet_a[1] > 1000        # T = 1 s slips: the estimate is no zero that agrees anyway
    assert max(abs(a - b) for a, b in zip(quiet_a[:n], quiet_b[:n])) < EDGE_UM
    return mean_a, mean_b, sigma, quiet_a[n - 1], quiet_b[n - 1]


def test_avrsim_and_snailsim_feel_the_same_body():
    """The sensor's input alone: the firmware need not read it (nor know FEEDBACK)."""
    require(ELF, "firmware")
    require(EMU, "harness")
    check_agreement(f"avrsim://{ELF}?emu={EMU}&{ROBOT}&imu_seed=1", f"snailsim://?{ROBOT}&imu_seed=2", detect=False)


def test_avrsim_and_snailsim_feel_the_same_body_and_estimate_the_same_slip():
    require(ELF, "firmware")
    require(EMU, "harness")
    mean_avr, mean_sim, sigma, quiet_avr, quiet_sim = check_agreement(
        f"avrsim://{ELF}?emu={EMU}&{ROBOT}&imu_seed=1", f"snailsim://?{ROBOT}&imu_seed=2")
    print(f"slip a cycle: avrsim {mean_avr:.0f} um, snailsim {mean_sim:.0f} um, sigma a cycle {sigma:.0f} um; "
          f"without noise {quiet_avr} and {quiet_sim} um")


def test_the_agreement_check_holds_between_two_seeds_of_snailsim():
    mean_a, mean_b, sigma, _, _ = check_agreement(f"snailsim://?{ROBOT}&imu_seed=3", f"snailsim://?{ROBOT}&imu_seed=4")
    print(f"slip a cycle: {mean_a:.0f} um and {mean_b:.0f} um, sigma a cycle {sigma:.0f} um")
