"""The harness's measurements on the real firmware: Timer1 ISR cycles (--isr-stats) and the stack
high-water mark (--stack-paint), through avrsim:// and on the raw control protocol.

They need `make harness firmware`. They assert behaviour (counts, bounds, output), never speed; the interrupt's
cycles against its handler's paths as the disassembly and the datasheet give them.
"""
import subprocess

import pytest
import serial

from snailctl.board import ports
from snailctl.wire import defs as P
from snailctl.urlhandler.protocol_avrsim import CPU_HZ, parse_url
from snailctl.board.client import BoardClient

from tests.support.avr_cycles import path_cycles
from tests.support.paths import ELF as FIRMWARE_ELF
from tests.support.paths import EMU as HARNESS
from tests.support.paths import require
from tests.support.tables import TABLE_A

pytestmark = pytest.mark.avr   # the firmware in simavr: `make firmware harness`
RAM_BYTES = 2048
FRAME_CYCLES = P.FRAME_US * CPU_HZ // 1_000_000


def open_firmware(query):
    require(HARNESS, "harness")
    require(FIRMWARE_ELF, "firmware")
    return serial.serial_for_url(f"avrsim://{FIRMWARE_ELF}?{query}", baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)


def static_ram_bytes():
    """data + bss of the firmware, from avr-size (Berkeley format)."""
    out = subprocess.run(["avr-size", str(FIRMWARE_ELF)], capture_output=True, text=True, check=True).stdout
    _text, data, bss = (int(v) for v in out.splitlines()[1].split()[:3])
    return data + bss


def test_each_interrupt_takes_a_path_of_its_handler_and_their_count_follows_the_frames():
    """The measured cycles against the handler's paths worked out from its disassembly and the datasheet's
    instruction timings (tests.support.avr_cycles): with the outputs off (IDLE) every frame takes one path;
    from START on, the longest (both compare registers written); the mean is the two weighted by frames."""
    paths = path_cycles(FIRMWARE_ELF)
    with open_firmware("isr_stats=1") as port:
        port.sleep(1.0)
        idle = port.stats()
        dev = BoardClient(port, observer=port.observer)
        dev.connect()
        dev.upload(TABLE_A)
        before_start = port.stats()
        dev.start(0)
        port.sleep(0.5)
        playing = port.stats()
    for s in (idle, before_start, playing):
        frames = round(s["emulated_s"] * CPU_HZ) // FRAME_CYCLES   # whole frames since power-up
        assert abs(s["isr_count"] - frames) <= 1, s
    assert idle["emulated_s"] == pytest.approx(1.0, abs=1e-6)
    off = idle["isr_min_cycles"]
    assert off in paths and idle["isr_max_cycles"] == off and idle["isr_mean_cycles"] == off, (idle, paths)
    assert before_start["isr_min_cycles"] == before_start["isr_max_cycles"] == off, before_start
    on = paths[-1]
    assert on > off and playing["isr_min_cycles"] == off and playing["isr_max_cycles"] == on, (playing, paths)
    count, started = playing["isr_count"], before_start["isr_count"]
    expected_mean = (started * off + (count - started) * on) / count
    assert abs(playing["isr_mean_cycles"] - expected_mean) <= (on - off) / count + 0.05, (playing, expected_mean)
    assert "stack_used_bytes" not in playing


def test_stack_high_water_mark_is_within_the_free_ram():
    free_ram = RAM_BYTES - static_ram_bytes()
    with open_firmware("stack_paint=1") as port:
        dev = BoardClient(port, observer=port.observer)
        dev.connect()
        booted = port.stats()
        dev.status()
        after = port.stats()
    for s in (booted, after):
        assert 0 < s["stack_used_bytes"] < free_ram, s
        assert s["stack_used_bytes"] + s["stack_free_bytes"] == free_ram, s
    assert after["stack_used_bytes"] >= booted["stack_used_bytes"]   # a high-water mark never falls
    assert "isr_count" not in after


class Harness:
    """The harness process on the firmware, driven line by line on its control protocol."""

    def __init__(self, *flags):
        require(HARNESS, "harness")
        require(FIRMWARE_ELF, "firmware")
        self.proc = subprocess.Popen([str(HARNESS), *flags, str(FIRMWARE_ELF)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, bufsize=1)
        assert self.next_line().startswith("PTY ")

    def next_line(self):
        while True:
            line = self.proc.stdout.readline()
            assert line, "the harness ended early"
            if not line.startswith("P "):
                return line.strip()

    def send(self, command, last):
        """The reply lines to one command, up to and including the one starting with `last`."""
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()
        lines = [self.next_line()]
        while not lines[-1].startswith(last):
            lines.append(self.next_line())
        return lines

    def quit(self):
        lines = self.send("QUIT", "BYE")
        assert self.proc.wait(timeout=30) == 0
        return lines


def words(lines):
    return [line.split()[0] for line in lines]


def test_measurements_are_reported_on_stats_and_at_exit():
    h = Harness("--isr-stats", "--stack-paint")
    assert words(h.send("RUN 200000", "AT")) == ["AT"]
    stats = h.send("STATS", "AT")
    assert words(stats) == ["ISR", "STACK", "AT"]
    assert int(stats[0].split()[1]) in (9, 10)      # 200 ms of 20 ms frames
    farewell = h.quit()
    assert farewell == stats[:2] + ["BYE"]          # no time passed between STATS and QUIT


def test_without_the_options_the_output_is_unchanged():
    h = Harness()
    assert words(h.send("RUN 200000", "AT")) == ["AT"]
    assert words(h.send("STATS", "AT")) == ["AT"]
    assert h.quit() == ["BYE"]


def test_measurement_url_options():
    url = f"avrsim://{FIRMWARE_ELF}?mode=stepped&isr_stats=1&stack_paint=0"
    assert parse_url(url).flags == ("--isr-stats",)
    assert parse_url(f"avrsim://{FIRMWARE_ELF}?stack_paint=1&isr_stats=1").flags == ("--isr-stats", "--stack-paint")
    assert (parse_url(url).mode, parse_url(url).eeprom, parse_url(url).slice_us) == ("stepped", None, 1000)
    with pytest.raises(serial.SerialException, match="does not understand the option"):
        parse_url(f"avrsim://{FIRMWARE_ELF}?isr_stats=yes")
