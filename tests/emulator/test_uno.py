"""The whole UNO in the emulator (snail-emu --uno): optiboot in the boot section, a reset each time the
port opens, and what the host's connect frames do to the bootloader while it listens."""
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
import serial

from snailctl.board import bootloader, client, ports  # noqa: F401  (ports registers the URL handlers)
from snailctl.board.client import CONNECT_SEQ, BoardClient
from snailctl.errors import BoardError
from snailctl.experiment import notebook, protocols, runner
from snailctl.table import calibration
from snailctl.urlhandler import protocol_avrsim
from snailctl.urlhandler.protocol_avrsim import Boot, Reset
from snailctl.wire import defs as P
from snailctl.wire.codec import encode_frame
from snailctl.wire.defs import Msg

from tests.support.boards import EmulatedUno
from tests.support.paths import ELF, EMU, require

pytestmark = pytest.mark.avr   # the firmware in simavr: `make firmware harness`

DEBIAN_OPTIBOOT = Path("/usr/share/arduino/hardware/arduino/avr/bootloaders/optiboot/optiboot_atmega328.hex")
BUILT_OPTIBOOT = EMU.parent / "optiboot_atmega328.hex"
CONNECT_WIRE = encode_frame(CONNECT_SEQ, Msg.IDENTIFY)
CPU_HZ = 16_000_000
HOLD_CYCLES = 65_000 * 16          # the start-up time after an external reset
WATCHDOG_16MS_CYCLES = 16_000 * 16


def uno(query=""):
    require(ELF, "firmware")
    require(EMU, "harness")
    return serial.serial_for_url(f"avrsim://{ELF}?emu={EMU}&board=uno{query}", baudrate=P.BAUD,
                                 timeout=P.REPLY_TIMEOUT_S)


def hex_addresses(path):
    """(first, last) byte address the data records of an Intel hex file write."""
    out = []
    for line in Path(path).read_text().split():
        count, address, kind = int(line[1:3], 16), int(line[3:7], 16), int(line[7:9], 16)
        if kind == 0:
            out += [address, address + count - 1]
    return min(out), max(out)


def test_the_debian_optiboot_hex_runs_past_the_flash_and_is_refused():
    assert hex_addresses(DEBIAN_OPTIBOOT) == (0x7E00, 0x8013)   # 532 bytes: the last 20 beyond 32 KB
    done = subprocess.run([str(EMU), "--uno", "--bootloader", str(DEBIAN_OPTIBOOT)], capture_output=True,
                          text=True, timeout=30)
    assert done.returncode == 2
    assert done.stderr == (f"snail-emu: {DEBIAN_OPTIBOOT} does not fit the UNO's boot section: line 33 writes "
                           "0x8000-0x800f, outside 0x7e00-0x7fff\n")


def test_the_optiboot_built_from_debian_s_source_fits_the_boot_section():
    require(BUILT_OPTIBOOT, "harness")
    first, last = hex_addresses(BUILT_OPTIBOOT)
    assert first == 0x7E00 and last == 0x7FFF     # code from 0x7E00, its version word at 0x7FFE
    assert BUILT_OPTIBOOT.read_text().splitlines()[-3] == ":027FFE00040479"   # optiboot 4.4


def test_what_the_connect_frames_do_to_optiboot():
    port = uno()
    try:
        flash_before = port.app_flash()
        dev = BoardClient(port, observer=port.observer)
        info = dev.connect()
        events = port.resets()
        assert info["build_id"] and dev.link.frames == 1
        assert port.app_flash() == flash_before              # optiboot erased and wrote nothing
    finally:
        port.close()
    power_on, opened, watchdog, boot = events
    assert (power_on, opened) == (Reset(0, "power-on"), Reset(0, "external"))
    # The first poll reached the chip while it was held in reset; optiboot read the next poll's first two
    # bytes (0x00: no command; 0x01 where CRC_EOP belonged), set its watchdog to 16 ms and reset into snailfw.
    assert boot == Boot(boot.cycle, lost=len(CONNECT_WIRE), read=2, first_bytes=CONNECT_WIRE[:2])
    assert bootloader.reaction(CONNECT_WIRE * 2) == bootloader.Reaction(2, "exits")
    assert watchdog.reason == "watchdog" and watchdog.cycle < boot.cycle < watchdog.cycle + CPU_HZ // 1000
    assert HOLD_CYCLES < watchdog.cycle < CPU_HZ        # long before optiboot's own 1 s timeout


def test_a_program_page_command_in_the_window_erases_the_sketch_as_the_model_says():
    """The hazard the connect frames avoid: STK_PROG_PAGE (0x64) erases the page at once, before any check."""
    stream = bytes([bootloader.STK_PROG_PAGE, 0x00, 0x80, ord("F")])
    assert bootloader.reaction(stream) == bootloader.Reaction(1, "erases")
    assert not bootloader.safe_for_optiboot(stream)
    port = uno()
    try:
        crc, used = port.app_flash()
        port.sleep(0.1)                     # past the 65 ms the chip is held in reset (bytes then are lost)
        port.write(stream)
        port.sleep(0.5)                     # the LED flashes 375 ms, then optiboot reads
        assert port.app_flash()[1] == used and port.app_flash()[0] != crc   # page 0 (the vectors) erased
        assert port.resets()[-1] == Reset(0, "external")                    # still in the bootloader
    finally:
        port.power_cut()


@pytest.mark.parametrize("query", ["&reset_on_open=0", None])
def test_a_board_that_does_not_reset_on_open_connects_at_once(query):
    if query is None:   # the bare chip (no UNO mode)
        port = serial.serial_for_url(f"avrsim://{ELF}?emu={EMU}", baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    else:
        port = uno(query)
    try:
        dev = BoardClient(port, observer=port.observer)
        dev.connect()
        assert port.emulated_seconds() < 0.01          # the first poll answered
        assert port.wire_bytes()[0] == len(CONNECT_WIRE)
        assert port.resets() == ([Reset(0, "power-on")] if query else [])
    finally:
        port.close()


def test_each_open_of_the_pty_resets_the_uno():
    with EmulatedUno(ELF) as board:
        for _ in range(2):
            with serial.Serial(board.pty, P.BAUD, timeout=P.REPLY_TIMEOUT_S) as port:
                BoardClient(port).connect()
        assert board.resets() == ["power-on", "external", "watchdog", "external", "watchdog"]
    with EmulatedUno(ELF, "--no-reset-on-open") as board:
        with serial.Serial(board.pty, P.BAUD, timeout=P.REPLY_TIMEOUT_S) as port:
            BoardClient(port).connect()
        assert board.resets() == ["power-on"]


def test_an_empty_uno_gets_the_whole_stated_time():
    with EmulatedUno(None) as board:           # an empty flash: optiboot, then 0xFFFF up to it, again and again
        with serial.Serial(board.pty, P.BAUD, timeout=P.REPLY_TIMEOUT_S) as port:
            started = time.monotonic()
            with pytest.raises(BoardError) as e:
                BoardClient(port, name="the UNO").connect()
            waited_s = time.monotonic() - started
        assert board.resets()[:3] == ["power-on", "external", "watchdog"]
    assert str(e.value).startswith("no answer from a board on the UNO within 3 s: ")
    # The client polls IDENTIFY every IDENTIFY_POLL_S and stops within half a poll of its deadline: a client that
    # gave up at the first watchdog reset (about 1 s in) would fail this, one that waits the 3 s passes on any load.
    assert waited_s >= client.BOOT_TIMEOUT_S - client.IDENTIFY_POLL_S


def test_snailctl_run_works_first_time_every_time_on_the_uno_behind_a_pty():
    """`snailctl run` on the port as a user runs it (a plain serial port, wall-clock time), three times:
    each open resets the UNO, optiboot listens and leaves, and the first upload goes through."""
    snailctl = Path(sys.executable).with_name("snailctl")
    with EmulatedUno(ELF) as board:
        for _ in range(3):
            done = subprocess.run([str(snailctl), "run", "--phase", "T/2", "--period", "1", "--port", board.pty,
                                   "--json"], capture_output=True, text=True, timeout=60)
            assert done.returncode == 0, done.stderr
            out = json.loads(done.stdout)
            assert out["cycles"] == 1 and out["link"]["retransmits"] == 0 and out["link"]["timeouts"] == 0
        assert board.resets() == ["power-on"] + ["external", "watchdog"] * 3


def test_a_two_trial_experiment_opens_the_uno_once_so_it_resets_once(tmp_path, monkeypatch):
    opened, resets = [], []
    open_, close = protocol_avrsim.Serial.open, protocol_avrsim.Serial.close

    def open_and_count(self):
        open_(self)
        opened.append(self)

    def close_and_count(self):
        if self.is_open:
            resets.extend(e for e in self.resets() if isinstance(e, Reset) and e.reason == "external")
        close(self)
    monkeypatch.setattr(protocol_avrsim.Serial, "open", open_and_count)
    monkeypatch.setattr(protocol_avrsim.Serial, "close", close_and_count)
    two = protocols.from_dict({"waveform": "cosine-line", "periods_s": [2], "phases": ["T/2", "T"], "cycles": 1,
                               "amplitude_mm": 10})
    require(ELF, "firmware")
    require(EMU, "harness")
    with notebook.Notebook(tmp_path / "nb.sqlite") as book:
        outcome = runner.run(book, two, calibration.DEFAULT, f"avrsim://{ELF}?emu={EMU}&board=uno")
    assert len(outcome.trials) == 2 and (len(opened), len(resets)) == (1, 1)    # not 3: identify and each trial
    assert [t.device_mm for t in outcome.trials] == pytest.approx([20.0, -20.0], abs=0.2)   # 2A = 20 mm a cycle
