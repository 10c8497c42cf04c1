"""snail-emu's virtual MPU-6050 (--imu) read by a master this project did not write: the Arduino core's Wire
library (tests/emulator/imu_client, built with arduino-mk) on the emulated ATmega328P's TWI. The expected
values are the datasheet's (PS-MPU-6000A rev 3.4, RM-MPU-6000A rev 4.2): WHO_AM_I 0x68, PWR_MGMT_1 0x40 (asleep)
after power-up, sensor registers frozen at 0 while asleep, 16,384 / 2^AFS_SEL LSB per g, a 16-bit ADC that
saturates, TEMP_OUT = (T - 36.53 C) x 340. Time is the emulator's: each step grants 20 ms of emulated time."""
import pytest
import serial

from snailctl.urlhandler.emu_process import HarnessProcess
from tests.support.paths import ELF, EMU, IMU_CLIENT_ELF, require

LSB_PER_G_4G = 16384 // 2    # ACCEL_CONFIG = 0x08: AFS_SEL = 1, +-4 g
TEMP_25C = round((25.0 - 36.53) * 340)


class Client:
    def __init__(self):
        require(EMU, "harness")
        require(IMU_CLIENT_ELF, "harness")
        self.emu = HarnessProcess(EMU, IMU_CLIENT_ELF, "stepped", None, flags=["--imu"])
        self.port = serial.Serial(self.emu.pty_path, 115200, timeout=0.2)
        self.text = b""

    def step(self, ms=20):
        """Grant `ms` of emulated time; the lines the client printed in it (the harness has written them to the pty
        by the time it answers)."""
        self.emu.ask(f"RUN {ms * 1000}", "AT", ms / 1000)
        while True:
            chunk = self.port.read(4096)
            if not chunk:
                break
            self.text += chunk
        *lines, self.text = self.text.split(b"\n")
        return [line.decode().strip() for line in lines]

    def lines_until(self, predicate, steps=20):
        seen = []
        for _ in range(steps):
            seen += self.step()
            if any(predicate(line) for line in seen):
                return seen
        pytest.fail(f"not seen in {steps * 20} ms of emulated time: {seen[-5:]}")

    def last_reading(self, steps=3):
        """The last burst read after `steps` more steps (the value set before them has been latched)."""
        readings = [line for _ in range(steps) for line in self.step() if line.startswith("A ")]
        assert readings, "the client read nothing"
        return [int(v) for v in readings[-1].split()[1:]]

    def close(self):
        self.port.close()
        self.emu.stop("QUIT")


@pytest.fixture
def client():
    c = Client()
    yield c
    c.close()


def test_a_wire_client_finds_the_part_asleep_wakes_it_and_reads_what_the_host_set(client):
    lines = client.lines_until(lambda line: line.startswith("CFG "))
    assert "WHO 68" in lines and "PWR 40" in lines
    assert "ASLEEP 0 0 0" in lines            # asleep since power-up: the host's 1 g up was never latched
    assert "CFG 8" in lines                  # ACCEL_CONFIG is read back as written
    assert client.last_reading() == [0, 0, LSB_PER_G_4G, TEMP_25C, 0, 0, 0]   # at rest: 1 g up, 25 C
    for g in [(0.5, -0.25, 1.0), (0.0, 0.0, 0.0), (-1.75, 3.9, 0.001)]:
        client.emu.imu_accel(*g)
        assert client.last_reading()[:3] == [round(v * LSB_PER_G_4G) for v in g], g


def test_the_adc_saturates_beyond_the_range(client):
    client.lines_until(lambda line: line.startswith("CFG "))
    client.emu.imu_accel(5, -5, 4.5)          # beyond +-4 g
    assert client.last_reading()[:3] == [32767, -32768, 32767]


def test_the_part_reports_its_traffic_and_refuses_a_bad_line(client):
    client.lines_until(lambda line: line.startswith("A "))
    stats = dict(client.emu.ask_lines("STATS", "AT"))
    transactions, read, written, awake = (int(v) for v in stats["IMU"].split())
    assert awake == 1 and transactions >= 8 and read >= 14 and written >= 6
    assert client.emu.ask("IMU 1 nan 0", "ERR").startswith("IMU takes three finite accelerations in g")
    assert client.emu.ask("IMU 1 2", "ERR").startswith("IMU takes three finite accelerations in g")


def test_without_imu_the_harness_has_no_part_and_says_so():
    require(EMU, "harness")
    emu = HarnessProcess(EMU, ELF, "stepped", None)
    try:
        assert emu.ask("IMU 0 0 1", "ERR") == "IMU needs --imu"
        assert "IMU" not in dict(emu.ask_lines("STATS", "AT"))
    finally:
        emu.stop("QUIT")
