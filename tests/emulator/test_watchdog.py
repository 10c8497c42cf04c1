"""The watchdog on the emulated firmware: TEST_HANG (snailfw-test.elf, built with SNAILFW_TEST_HOOKS) hangs
the main loop, the pulses go on until the 250 ms watchdog resets the board, which then comes up as at
power-up (no pulses, or the saved table's autorun) with fault WATCHDOG; the shipped ELF has no hang.

simavr 1.6 resets the MCU when the watchdog fires with WDE set, keeps WDRF set in MCUSR and restarts the
watchdog at its shortest timeout, as the hardware does; the EEPROM survives the reset.
"""
import pytest
import serial

from snailctl.board import ports
from snailctl.board.client import BoardClient
from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build
from snailctl.urlhandler.protocol_avrsim import CPU_HZ
from snailctl.wire import defs as P
from snailctl.wire.codec import encode_frame
from snailctl.wire.defs import FRAME_S, Boot, Fault, Msg, State, Status

from tests.support.boards import align, lag_of
from tests.support.paths import ELF, EMU as HARNESS

pytestmark = pytest.mark.avr   # the firmware in simavr: `make firmware harness`

TEST_ELF = ELF.parent / "snailfw-test.elf"
FRAME_CYCLES = P.FRAME_US * CPU_HZ // 1_000_000
WATCHDOG_S = 0.256          # WDTO_250MS: 32768 cycles of the 128 kHz watchdog oscillator


@pytest.fixture(scope="module")
def table():
    assert TEST_ELF.exists() and HARNESS.exists(), "run `make firmware-test-elf harness` first"
    return build.build_table(Gait("cosine-line", period_s=5.0, phase_s=2.5), calibration.DEFAULT)


def open_board(elf, image=None):
    url = f"avrsim://{elf}" + (f"?eeprom={image}" if image else "")
    port = serial.serial_for_url(url, baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    dev = BoardClient(port, observer=port.observer)
    dev.connect()
    return port, dev


def ticks(frames):
    return [(round(f.ch0_ticks), round(f.ch1_ticks)) for f in frames]


def hang(port):
    """Send TEST_HANG; the emulated second at which its last byte was written."""
    port.write(encode_frame(0x61, Msg.TEST_HANG, b""))
    port.flush()
    return port.emulated_seconds()


def split_at_reset(frames):
    """(frames before the reset, frames after it): the reset is the one gap longer than a frame."""
    gaps = [i for i in range(1, len(frames)) if frames[i].start_cycle - frames[i - 1].start_cycle > FRAME_CYCLES + 1]
    assert len(gaps) <= 1, gaps
    cut = gaps[0] if gaps else len(frames)
    return frames[:cut], frames[cut:]


def test_a_hang_resets_the_board_into_its_power_up_state(table):
    port, dev = open_board(TEST_ELF)
    try:
        dev.upload(table)
        dev.start(0)
        port.sleep((build.ramp_frames(table) + 10) * FRAME_S)
        assert dev.status()["state"] == State.RUN
        port.clear_pulses()
        sent_s = hang(port)
        port.sleep(0.6)
        assert port.read(64) == b""     # a hung board does not answer
        before, after = split_at_reset(port.frames())
        assert after == []              # no pulses after the reset
        # The pulses went on, every 20 ms, until the watchdog fired about 256 ms after the hang.
        assert all(b.start_cycle - a.start_cycle in range(FRAME_CYCLES - 1, FRAME_CYCLES + 2)
                   for a, b in zip(before, before[1:]))
        last_s = before[-1].start_s
        assert WATCHDOG_S - 2 * FRAME_S <= last_s - sent_s <= WATCHDOG_S + FRAME_S
        assert all(p != (0, 0) for p in ticks(before))

        info = dev.connect()            # the link works again
        assert info["magic"] == P.MAGIC
        s = dev.status()
        assert s["faults"] == Fault.WATCHDOG
        assert (s["boot"], s["state"], s["table_crc32"], s["ch0_ticks"], s["ch1_ticks"]) == \
            (Boot.NONE, State.IDLE, 0, 0, 0)
        assert s["frames_ok"] == 2      # counters restart: this IDENTIFY and this STATUS
        # It stays up: fed by the main loop, the watchdog does not fire again.
        port.sleep(1.0)
        assert dev.status()["frames_ok"] == 3
        dev.upload(table)
        dev.start(0)
        assert dev.status()["faults"] == Fault.WATCHDOG   # until the next reset
    finally:
        port.close()


def test_after_a_hang_the_saved_table_autoruns_again(tmp_path, table):
    image = tmp_path / "eeprom.bin"
    port, dev = open_board(TEST_ELF, image)
    try:
        dev.upload(table)
        assert dev.request(Msg.SAVE, autorun=1, cycles=0)[1]["saved_crc32"] == table.crc32
        dev.start(0)
        port.sleep(0.3)
        port.clear_pulses()
        hang(port)
        frames = build.ramp_frames(table) + 20
        port.sleep(WATCHDOG_S + (frames + 10) * FRAME_S)
        _, after = split_at_reset(port.frames())
        assert len(after) >= frames
        # From home again (the position is unknown after a reset), exactly as predicted.
        align(ticks(after), build.predicted_pulses(table, frames), lag_of("avrsim"))
        dev.connect()
        s = dev.status()
        assert (s["boot"], s["faults"], s["state"]) == (Boot.AUTORUN, Fault.WATCHDOG, State.RUN)
        assert s["table_crc32"] == s["saved_crc32"] == table.crc32
    finally:
        port.close()


def test_the_shipped_firmware_has_no_hang(table):
    port, dev = open_board(ELF)
    try:
        dev.upload(table)
        dev.start(0)
        port.sleep(0.3)
        assert dev.request(Msg.TEST_HANG, allowed=tuple(Status))[0] == Status.UNKNOWN_MSG
        port.clear_pulses()
        port.sleep(1.0)
        before, after = split_at_reset(port.frames())
        assert after == [] and len(before) >= 45
        s = dev.status()
        assert (s["state"], s["faults"], s["boot"]) == (State.RUN, 0, Boot.NONE)
    finally:
        port.close()
