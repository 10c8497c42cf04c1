"""Tests for snailctl.urlhandler.imu_feed and avrsim://'s imu options: every grant is cut into slices that end on
the sensor's 5 ms register grid, each preceded by the register value a body sensor fed the same frames gives at
the slice's start (a second BodySensor, fed directly), the frames reported late as the emulator reports them."""
import math

import pytest

from snailctl.model import imu, robot as robots
from snailctl.table.calibration import DEFAULT as CAL
from snailctl.urlhandler import URLOptionError
from snailctl.urlhandler.emu_process import CPU_HZ, Frame
from snailctl.urlhandler.imu_feed import ImuFeed
from snailctl.urlhandler.protocol_avrsim import parse_url

CYCLES_PER_US = CPU_HZ // 1_000_000
FRAME_CYCLES = 20_000 * CYCLES_PER_US
OFFSET_CYCLES = 12_345        # the firmware's frames start off the sensor's grid


def ticks_of(k):
    wave = math.sin(2 * math.pi * k / 25)          # 0.5 s: 20 and 15 mm of amplitude, fast enough to accelerate
    return (3000 + round(800 * wave), 3000 - round(600 * wave))


class FakeEmulator:
    """A port whose emulator reports frame k (start OFFSET + k frames, ticks_of(k)) once frame k + 1 has started,
    and stops a grant with until_written early when its 'firmware' has written that many bytes."""

    def __init__(self, write_at_cycle=None):
        self._cycle = 0
        self._device_bytes = 0
        self.sent = []                      # (cycle, line)
        self.grants = []                    # (start cycle, us)
        self._harness = self
        self.write_at_cycle = write_at_cycle

    def _send(self, line):
        self.sent.append((self._cycle, line))

    def _grant_once(self, us, until_written=None):
        self.grants.append((self._cycle, us))
        end = self._cycle + us * CYCLES_PER_US
        if until_written is not None and self.write_at_cycle is not None and self._cycle < self.write_at_cycle < end:
            self._device_bytes = until_written
            end = self.write_at_cycle + 1000 * CYCLES_PER_US   # quiet for 1 ms, then the harness stops
        self._cycle = end

    def frames_since(self, start_cycle):
        out = []
        k = 0
        while OFFSET_CYCLES + (k + 1) * FRAME_CYCLES <= self._cycle:
            start = OFFSET_CYCLES + k * FRAME_CYCLES
            if start > start_cycle:
                out.append(Frame(start, *ticks_of(k)))
            k += 1
        return out


def ns(cycle):
    return cycle * 1000 // CYCLES_PER_US


def test_every_slice_ends_on_the_register_grid_and_is_preceded_by_the_models_value():
    robot = robots.load("slippery")
    feed, port = ImuFeed(robot, CAL, seed=9), FakeEmulator()
    for us in (1, 7_300, 30_000, 123_457, 400_000):   # grants as read() and sleep() make them
        feed.grant(port, us)
    starts = [c for c, _ in port.grants]
    ends = [c + us * CYCLES_PER_US for c, us in port.grants]
    assert all(us <= 5000 for _, us in port.grants)
    grid = imu.REGISTER_NS
    on_grid = sum(ns(e) % grid == 0 for e in ends)
    assert on_grid >= len(ends) - 5                     # all but where a grant itself ended
    reference = imu.BodySensor(robot, CAL, seed=9)
    fed = 0
    values = {}
    for c, line in port.sent:
        values[c] = float(line.split()[1])
        assert line.endswith(" 0 1")                   # y 0, z 1 g of gravity
    held = None
    for c in starts:
        while OFFSET_CYCLES + (fed + 1) * FRAME_CYCLES <= c:   # the frames reported by then
            reference.add_frame(ns(OFFSET_CYCLES + fed * FRAME_CYCLES), ticks_of(fed))
            fed += 1
        expected = reference.accel_lsb(ns(c)) / imu.LSB_PER_G
        held = values.get(c, held)                     # a line only when the value changes
        assert held == expected
    assert feed.sensor.late_frames == 0 and fed > 20
    assert any(abs(v) > 0.01 for v in values.values())   # the body did accelerate: the values are not all noise


def test_a_grant_until_written_stops_when_the_harness_stops_early():
    feed, port = ImuFeed(robots.load("slippery"), CAL), FakeEmulator(write_at_cycle=41_000 * CYCLES_PER_US)
    port._device_bytes = 0
    feed.grant(port, 200_000, until_written=10)
    assert port._cycle == 42_000 * CYCLES_PER_US       # the slice in which the reply came, and no more


@pytest.mark.parametrize("url, words", [
    ("avrsim://fw.elf?robot=slippery", "need imu=1"),
    ("avrsim://fw.elf?imu=1&imu_seed=3", "need robot=<file>"),
    ("avrsim://fw.elf?imu=1&robot=slippery&imu_noise_ug=100001", "does not understand the option imu_noise_ug"),
    ("avrsim://fw.elf?imu=1&robot=slippery&mode=free", "robot= needs mode=stepped"),
    ("avrsim://fw.elf?imu=1&robot=slippery&imu_seed=-1", "does not understand the option imu_seed='-1'"),
    ("avrsim://fw.elf?imu=2", "does not understand the option imu='2'"),
])
def test_bad_imu_options_are_refused_in_a_sentence(url, words):
    with pytest.raises(URLOptionError, match=words.replace("(", r"\(").replace("[", r"\[")):
        parse_url(url)


def test_imu_passes_imu_to_the_emulator_and_robot_keeps_its_file_and_seed():
    url = parse_url("avrsim://fw.elf?imu=1&robot=slippery&imu_seed=7")
    assert "--imu" in url.flags and url.robot == "slippery" and url.imu_seed == 7
    assert "--imu" not in parse_url("avrsim://fw.elf").flags
