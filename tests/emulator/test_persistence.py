"""Saved tables on the emulated firmware: SAVE with autorun across a power cycle, power cuts in the middle
of a SAVE (every image boots the previous table or none, never another), FORGET.

The EEPROM image is the harness's file (avrsim:// eeprom=): loaded at open, written at close or, for a
power cut, with save_eeprom() at the chosen emulated instant followed by power_cut(). simavr 1.6 writes an
EEPROM byte at once (EEPE clears on the spot; only the EE_READY interrupt waits 3.4 ms), so a SAVE lasts a
few emulated milliseconds here where hardware takes about 2 s; the write order is what is under test.
"""
import shutil

import pytest
import serial

from snailctl.board import ports
from snailctl.board.client import BoardClient
from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build
from snailctl.wire import defs as P
from snailctl.wire.codec import encode_frame
from snailctl.wire.defs import FRAME_S, Boot, Msg, State, Status
from snailctl.wire.messages import pack_request

from tests.support.boards import align, lag_of
from tests.support.paths import ELF, EMU as HARNESS

pytestmark = pytest.mark.avr   # the firmware in simavr: `make firmware harness`

SNAPSHOT_US = 20           # emulated time between two EEPROM snapshots while timing a SAVE
CUT_POINTS = 40


@pytest.fixture(scope="module")
def tables():
    """Two different tables: A (120 samples, 5 s cosine-line) and B (100 samples, 8 s cosine)."""
    assert ELF.exists() and HARNESS.exists(), "run `make firmware harness` first"
    cal = calibration.DEFAULT
    a = build.build_table(Gait("cosine-line", period_s=5.0, phase_s=2.5), cal)
    b = build.build_table(Gait("cosine", period_s=8.0, phase_s=2.0), cal, samples=100, ramp_ticks=35)
    assert a.crc32 != b.crc32 and len(a.to_bytes()) != len(b.to_bytes())
    return a, b


def open_board(image):
    port = serial.serial_for_url(f"avrsim://{ELF}?eeprom={image}", baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    dev = BoardClient(port, observer=port.observer)
    dev.connect()
    return port, dev


def save(dev, autorun, cycles=0):
    """(status, saved_crc32) of SAVE."""
    status, fields = dev.request(Msg.SAVE, allowed=tuple(Status), autorun=autorun, cycles=cycles)
    return status, fields.get("saved_crc32")


def ticks(port):
    return [(round(f.ch0_ticks), round(f.ch1_ticks)) for f in port.frames()]


def check_plays_from_home(port, table, cycles, frames):
    """The pulses measured since power-up are the host's prediction of START(cycles) from home."""
    measured = ticks(port)
    assert len(measured) >= frames
    align(measured, build.predicted_pulses(table, frames, cycles=cycles), lag_of("avrsim"))


def saved_image(tmp_path, table, autorun, cycles=0):
    """An EEPROM image file holding `table` saved on the firmware (erased before)."""
    image = tmp_path / "saved.bin"
    port, dev = open_board(image)
    try:
        assert dev.status()["boot"] == Boot.NONE
        dev.upload(table)
        assert save(dev, autorun, cycles) == (Status.OK, table.crc32)
    finally:
        port.close()  # the harness writes the EEPROM file at close
    return image


def test_a_saved_table_autoruns_after_a_power_cycle(tmp_path, tables):
    a, _ = tables
    image = tmp_path / "eeprom.bin"
    port, dev = open_board(image)
    try:
        s = dev.status()
        assert (s["boot"], s["saved_crc32"], s["autorun"], s["table_crc32"]) == (Boot.NONE, 0, 0, 0)
        dev.upload(a)
        assert save(dev, autorun=1, cycles=1) == (Status.OK, a.crc32)
        s = dev.status()
        assert (s["saved_crc32"], s["autorun"], s["boot"], s["state"]) == (a.crc32, 1, Boot.NONE, State.IDLE)
    finally:
        port.close()
    assert image.stat().st_size == P.EEPROM_SIZE

    port, dev = open_board(image)
    try:
        s = dev.status()
        assert s["boot"] == Boot.AUTORUN and s["state"] in (State.RAMP, State.RUN)
        assert s["table_crc32"] == s["saved_crc32"] == a.crc32 and s["autorun"] == 1
        assert s["faults"] == 0
        frames = build.ramp_frames(a) + int(round(a.cycle_frames)) + 20
        port.sleep((frames + 5) * FRAME_S)
        check_plays_from_home(port, a, cycles=1, frames=frames)
        s = dev.status()
        assert (s["state"], s["cycles_done"]) == (State.HOLD, 1)
    finally:
        port.close()


def test_a_saved_table_without_autorun_waits_for_start(tmp_path, tables):
    _, b = tables
    image = saved_image(tmp_path, b, autorun=0, cycles=3)
    port, dev = open_board(image)
    try:
        s = dev.status()
        assert (s["boot"], s["state"], s["autorun"]) == (Boot.LOADED, State.IDLE, 0)
        assert s["table_crc32"] == s["saved_crc32"] == b.crc32
        port.sleep(0.5)
        assert port.frames() == []
        port.clear_pulses()
        dev.start(0)
        frames = build.ramp_frames(b) + 30
        port.sleep((frames + 5) * FRAME_S)
        align(ticks(port), build.predicted_pulses(b, frames), lag_of("avrsim"))
    finally:
        port.close()


def start_saving(work, new_table):
    """Boot `work` (which autoruns the old table), stop, upload new_table and send SAVE(autorun=1):
    the port right after the SAVE frame was written (no emulated time granted since)."""
    port, dev = open_board(work)
    dev.stop()
    dev.upload(new_table)
    port.write(encode_frame(0x5A, Msg.SAVE, pack_request(Msg.SAVE, autorun=1, cycles=0)))
    return port


def time_the_save(tmp_path, old_image, new_table):
    """(first, last): emulated us after the SAVE frame is written at which snapshots taken every
    SNAPSHOT_US first show the EEPROM changed, and show it last change."""
    work = tmp_path / "timing.bin"
    shutil.copy(old_image, work)
    port = start_saving(work, new_table)
    try:
        before = work.read_bytes()
        changes = []
        for step in range(1, 20_000 // SNAPSHOT_US):
            port.sleep(SNAPSHOT_US * 1e-6)
            port.save_eeprom()
            now = work.read_bytes()
            if now != before:
                changes.append(step * SNAPSHOT_US)
            before = now
            if changes and step * SNAPSHOT_US > changes[-1] + 2000:
                break
        assert changes, "the SAVE wrote nothing"
        assert before[0] == P.EEPROM_MAGIC
    finally:
        port.power_cut()
    return changes[0], changes[-1]


def boot_outcome(image, old, new):
    """What a power-up on `image` does: 'old', 'new' (that table autoruns, exactly as predicted) or
    'none' (nothing loaded, no pulses). Anything else fails."""
    port, dev = open_board(image)
    try:
        s = dev.status()
        port.sleep(0.4)
        if s["boot"] in (Boot.NONE, Boot.CORRUPT):
            assert (s["state"], s["table_crc32"], s["saved_crc32"], s["autorun"]) == (State.IDLE, 0, 0, 0)
            assert port.frames() == []
            assert dev.request(Msg.START, allowed=tuple(Status), cycles=0)[0] == Status.NO_TABLE
            return "none"
        assert s["boot"] == Boot.AUTORUN, s
        table = {old.crc32: old, new.crc32: new}.get(s["table_crc32"])
        assert table is not None, f"the image boots a table that is neither: {s}"
        assert s["saved_crc32"] == table.crc32
        check_plays_from_home(port, table, cycles=0, frames=15)
        return "old" if table is old else "new"
    finally:
        port.power_cut()


def test_a_power_cut_during_a_save_leaves_the_old_table_or_none(tmp_path, tables):
    old, new = tables
    old_image = saved_image(tmp_path, old, autorun=1)
    first, last = time_the_save(tmp_path, old_image, new)
    assert last > first
    span = (last - first) + 6 * SNAPSHOT_US
    cuts = sorted({first - 3 * SNAPSHOT_US + round(i * span / (CUT_POINTS - 1)) for i in range(CUT_POINTS)})
    assert len(cuts) >= 30
    outcomes = []
    for cut_us in cuts:
        image = tmp_path / f"cut-{cut_us}.bin"
        shutil.copy(old_image, image)
        port = start_saving(image, new)
        port.sleep(cut_us * 1e-6)
        port.save_eeprom()     # the EEPROM as it is at this instant ...
        port.power_cut()       # ... and nothing after it
        outcome = boot_outcome(image, old, new)
        outcomes.append(outcome)
        if cut_us <= first - SNAPSHOT_US:
            assert outcome == "old", cut_us        # before the first write
        elif first <= cut_us < last - SNAPSHOT_US:
            assert outcome == "none", cut_us       # the magic is cleared first and set last
        elif cut_us >= last:
            assert outcome == "new", cut_us        # after the last write
    order = {"old": 0, "none": 1, "new": 2}
    assert [order[o] for o in outcomes] == sorted(order[o] for o in outcomes), outcomes
    assert {"old", "none", "new"} <= set(outcomes)


def test_forget_clears_the_saved_table(tmp_path, tables):
    a, _ = tables
    image = saved_image(tmp_path, a, autorun=1)
    port, dev = open_board(image)
    try:
        assert dev.status()["boot"] == Boot.AUTORUN
        dev.stop()
        assert dev.request(Msg.FORGET)[0] == Status.OK
        s = dev.status()
        assert (s["saved_crc32"], s["autorun"], s["table_crc32"]) == (0, 0, a.crc32)  # still in use
    finally:
        port.close()
    assert image.read_bytes()[0] == 0xFF
    port, dev = open_board(image)
    try:
        s = dev.status()
        assert (s["boot"], s["table_crc32"], s["saved_crc32"], s["state"]) == (Boot.NONE, 0, 0, State.IDLE)
        port.sleep(0.3)
        assert port.frames() == []
        assert save(dev, autorun=2) == (Status.BAD_ARG, 0)
        assert save(dev, autorun=0) == (Status.NO_TABLE, 0)
    finally:
        port.close()
