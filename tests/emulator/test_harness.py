"""Tests of the simavr harness (build/emulator/snail-emu) and the avrsim:// pyserial handler.

They need `make harness` (harness and self-test ELF) and, for the IDENTIFY test, `make firmware`.
"""
import os
import struct
import subprocess
import sys
from pathlib import Path

import pytest
import serial

from snailctl.wire import codec
from snailctl.wire import defs as P
from snailctl import urlhandler
from snailctl.urlhandler.protocol_avrsim import CPU_HZ, EmuURL, Frame, find_elf, find_emulator, parse_url

from tests.support.paths import ELF as FIRMWARE_ELF
from tests.support.paths import EMU as HARNESS
from tests.support.paths import SELFTEST_ELF, require

pytestmark = pytest.mark.avr   # the firmware in simavr: `make firmware harness`
SELFTEST_URL = f"avrsim://{SELFTEST_ELF}"
BOOT_QUERY = 0xEE            # the self-test firmware answers it with EEPROM byte 0 read at boot
FRAME_CYCLES = 20_000 * 16   # one 20 ms servo frame

urlhandler.register()


AVR_ELF_HEADER = b"\x7fELF\x01\x01\x01" + bytes(11) + (83).to_bytes(2, "little") + bytes(32)   # EM_AVR


def selftest_pulse_ticks(ch, k):
    """Python twin of emulator/selftest/sequence.h: the widths the self-test firmware plays."""
    k &= 0xFFFF
    return 1500 + (k * 397) % 3001 if ch == 0 else 4500 - (k * 211) % 3001


def open_selftest(**kwargs):
    require(HARNESS, "harness")
    require(SELFTEST_ELF, "harness")
    return serial.serial_for_url(SELFTEST_URL, **kwargs)


def run_selftest(*flags):
    require(HARNESS, "harness")
    return subprocess.run([str(HARNESS), "--self-test", *flags, str(SELFTEST_ELF)],
                          capture_output=True, text=True, timeout=60)


def test_self_test_passes_with_the_timer1_fix():
    result = run_selftest()
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.startswith("SELFTEST PASS frames=98 ")


def test_self_test_fails_without_the_timer1_fix():
    result = run_selftest("--no-fix")
    assert result.returncode == 1
    assert "SELFTEST FAIL" in result.stdout
    assert "OCR updates are not reaching the pins" in result.stdout


def test_echo_round_trip_through_the_pty():
    payload = bytes(b for b in range(256) if b != BOOT_QUERY)
    with open_selftest(timeout=1.0) as port:
        for start in range(0, len(payload), 50):   # the firmware's echo ring holds 63 bytes
            chunk = payload[start:start + 50]
            port.write(chunk)
            assert port.read(len(chunk)) == chunk
        assert port.read(1) == b""


def test_uart_bytes_are_consumed_at_line_rate_in_emulated_time():
    with open_selftest(timeout=0) as port:
        port.write(b"x" * 50)
        port.sleep(0.001)
        first_ms = port.in_waiting
        port.sleep(0.1)
        assert 5 <= first_ms <= 12        # 115200 baud: about 10 bytes a millisecond
        assert port.in_waiting == 50


def test_read_timeout_counts_emulated_seconds():
    with open_selftest(timeout=0.25) as port:
        before = port.emulated_seconds()
        assert port.read(1) == b""
        waited = port.emulated_seconds() - before
        assert 0.25 <= waited < 0.25 + 2e-6


def test_pulse_widths_follow_the_ocr_sequence_exactly():
    with open_selftest(timeout=0) as port:
        port.sleep(1.0)
        frames = port.frames()
    assert len(frames) == 49     # a frame is reported once the next one starts
    measured = frames[2:]   # the first frames play values set before the timer started
    for frame in measured:
        for ticks in (frame.ch0_ticks, frame.ch1_ticks):
            assert abs(ticks - round(ticks)) <= 0.25, frame   # +-2 cycles of stamping noise
    # simavr shows an OCR1x write made in the overflow ISR one frame early: offset 0 in the
    # emulator, -1 on hardware; either is accepted, but the same one for every frame
    offsets = [o for o in (0, -1)
               if round(measured[0].ch0_ticks) == selftest_pulse_ticks(0, 2 + o)]
    assert len(offsets) == 1, measured[0]
    for j, frame in enumerate(measured, start=2):
        k = j + offsets[0]
        assert (round(frame.ch0_ticks), round(frame.ch1_ticks)) == (
            selftest_pulse_ticks(0, k), selftest_pulse_ticks(1, k)), (j, frame)


def test_frame_period_is_20000_us():
    with open_selftest(timeout=0) as port:
        port.sleep(0.5)
        frames = port.frames()
    periods = [b.start_cycle - a.start_cycle for a, b in zip(frames, frames[1:])]
    assert len(periods) == 23
    assert all(abs(p - FRAME_CYCLES) <= 2 for p in periods), periods
    assert round((frames[-1].start_cycle - frames[0].start_cycle) / len(periods) / 16) == 20_000


def test_clear_pulses_forgets_the_frames_so_far():
    with open_selftest(timeout=0) as port:
        port.sleep(0.2)
        assert len(port.frames()) == 9
        port.clear_pulses()
        assert port.frames() == []
        port.sleep(0.1)
        frames = port.frames()
    assert len(frames) == 5
    assert all(isinstance(f, Frame) and 0.18 <= f.start_s < 0.3 for f in frames)


def _scripted_session():
    with open_selftest(timeout=0.5) as port:
        port.write(b"stepped")
        reply = port.read(7)
        arrival = port.emulated_seconds()
        port.sleep(0.3)
        return reply, arrival, port.frames()


def test_stepped_runs_are_deterministic():
    first, second = _scripted_session(), _scripted_session()
    assert first[0] == b"stepped"
    assert first == second


def test_eeprom_file_survives_close_but_not_a_power_cut(tmp_path):
    image = tmp_path / "eeprom.bin"
    url = f"{SELFTEST_URL}?eeprom={image}"

    def boot_mark():
        port = serial.serial_for_url(url, timeout=0.1)
        port.write(bytes([BOOT_QUERY]))
        return port, port.read(1)

    port, mark = boot_mark()
    assert mark == b"\xff"          # erased EEPROM
    port.close()
    assert image.stat().st_size == 1024
    port, mark = boot_mark()
    assert mark == b"\x00"          # the first boot's increment was saved
    port.power_cut()
    port, mark = boot_mark()
    assert mark == b"\x00"          # the second boot's increment was lost with the power
    port.save_eeprom()
    port.power_cut()
    port, mark = boot_mark()
    assert mark == b"\x01"          # ... unless saved explicitly
    port.close()


def test_closing_ends_the_emulator():
    port = open_selftest()
    proc = port._harness.proc
    port.close()
    assert proc.poll() == 0
    assert not port.is_open


def test_a_missing_emulator_named_by_the_environment_is_reported(monkeypatch):
    monkeypatch.setenv("SNAILCTL_EMU", "/nonexistent/snail-emu")
    with pytest.raises(serial.SerialException, match=r"the emulator /nonexistent/snail-emu given by \$SNAILCTL_EMU"):
        serial.serial_for_url(SELFTEST_URL)


def test_without_any_emulator_it_says_what_it_needs(monkeypatch, tmp_path):
    """Outside a checkout: no emu=, no $SNAILCTL_EMU, nothing on PATH, no build tree beside the ELF."""
    monkeypatch.delenv("SNAILCTL_EMU", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    elf = tmp_path / "fw" / "snailfw.elf"
    elf.parent.mkdir()
    elf.write_bytes(AVR_ELF_HEADER)
    with pytest.raises(serial.SerialException) as e:
        serial.serial_for_url(f"avrsim://{elf}")
    assert str(e.value) == ("avrsim:// needs the emulator snail-emu (build it with `make harness` in a snailctl "
                            "checkout), found on PATH, in $SNAILCTL_EMU or given as avrsim://<elf>?emu=<path>")


def test_the_emulator_is_found_on_path_or_beside_the_build(monkeypatch, tmp_path):
    require(HARNESS, "harness")
    monkeypatch.delenv("SNAILCTL_EMU", raising=False)
    monkeypatch.setenv("PATH", str(HARNESS.parent))
    assert find_emulator(EmuURL(tmp_path / "x.elf")) == HARNESS
    monkeypatch.setenv("PATH", str(tmp_path))
    assert find_emulator(EmuURL(FIRMWARE_ELF)) == HARNESS          # build/firmware/.. /emulator/snail-emu
    assert find_emulator(EmuURL(tmp_path / "x.elf", emu=str(HARNESS))) == HARNESS


def test_a_file_that_is_no_elf_is_reported(tmp_path):
    bogus = tmp_path / "bogus.elf"
    bogus.write_bytes(b"not an ELF file")
    with pytest.raises(serial.SerialException, match="bogus.elf is not an ELF file"):
        serial.serial_for_url(f"avrsim://{bogus}")


def test_url_parsing():
    url = parse_url(f"avrsim://{SELFTEST_ELF}?mode=free&slice_us=500")
    assert (url.elf, url.mode, url.eeprom, url.slice_us) == (SELFTEST_ELF, "free", None, 500)
    rel = os.path.relpath(SELFTEST_ELF, Path.cwd())
    assert find_elf(parse_url(f"avrsim://{rel}").elf) == SELFTEST_ELF
    assert parse_url("avrsim://").elf == Path("build/firmware/snailfw.elf")
    with pytest.raises(urlhandler.URLOptionError, match="does not understand the option"):
        parse_url(f"avrsim://{SELFTEST_ELF}?mode=fast")
    with pytest.raises(serial.SerialException, match="does not exist"):
        find_elf(parse_url("avrsim://no/such/firmware.elf").elf)


def _read_frame(port, decoder):
    while True:
        data = port.read(1)
        assert data, "no reply frame before the timeout"
        frames = decoder.feed(data)
        if frames:
            return frames[0]


def test_real_firmware_answers_identify_with_the_magic():
    require(FIRMWARE_ELF, "firmware")
    with serial.serial_for_url(f"avrsim://{FIRMWARE_ELF}", timeout=0.5) as port:
        port.sleep(0.5)            # let the firmware boot
        port.reset_input_buffer()
        port.write(codec.encode_frame(7, P.Msg.IDENTIFY))
        reply = _read_frame(port, codec.FrameDecoder())
    assert reply.crc_ok
    assert (reply.seq, reply.msg, reply.payload[0]) == (7, P.Msg.IDENTIFY | P.REPLY_FLAG, 0)
    magic, version = struct.unpack_from("<IB", reply.payload, 1)
    assert (magic, version) == (P.MAGIC, P.VERSION)


@pytest.mark.parametrize("path, words", [("/etc/passwd", "is not an ELF file"),
                                         (sys.executable, "is an ELF file for another processor")])
def test_a_file_that_is_no_avr_firmware_is_named(path, words):
    with pytest.raises(serial.SerialException, match=words):
        find_elf(path)


def test_an_eeprom_file_that_is_no_image_is_refused_and_kept(tmp_path):
    precious = tmp_path / "notes.txt"
    precious.write_text("not an EEPROM image")
    with pytest.raises(urlhandler.URLOptionError, match="not the 1024 of an EEPROM image"):
        parse_url(f"avrsim://{FIRMWARE_ELF}?eeprom={precious}")
    assert precious.read_text() == "not an EEPROM image"


def test_the_emulator_runs_in_its_own_session():
    """A Ctrl-C at the terminal goes to the process group: the host's, not the emulator's (the host stops the board)."""
    require(FIRMWARE_ELF, "firmware")
    port = serial.serial_for_url(f"avrsim://{FIRMWARE_ELF}")
    try:
        assert os.getsid(port._harness.proc.pid) != os.getsid(0)
    finally:
        port.close()
