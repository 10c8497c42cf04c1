"""Conformance, saved tables: SAVE and FORGET, what each device does at power-up with its EEPROM image
(autorun, loaded, none, corrupt), and the same image format on both devices."""
import contextlib

import pytest

from snailctl.table import build
from snailctl.wire.defs import FRAME_S, Boot, Msg, State, Status

from tests.support.boards import EMULATED, KINDS, Board, align, open_board
from tests.support.tables import TABLE_A, gait_table


@pytest.fixture(params=KINDS)
def kind(request):
    return request.param


@contextlib.contextmanager
def power_up(kind, image):
    """A freshly powered-up board with the EEPROM image file `image`, powered down afterwards."""
    port = open_board(kind, eeprom=image)
    try:
        yield Board(kind, port)
    finally:
        port.close()


def saved_board(kind, image, table, autorun, cycles=0):
    """Power up, upload and save `table`, power down (the image file keeps the EEPROM)."""
    with power_up(kind, image) as board:
        board.dev.upload(table)
        board.dev.save(autorun, cycles)
        s = board.status()
        assert (s["saved_crc32"], s["autorun"], s["boot"]) == (table.crc32, autorun, Boot.NONE)


def test_autorun_plays_the_saved_table_at_power_up(kind, tmp_path):
    table = gait_table(period_s=2.0)
    saved_board(kind, tmp_path / "eeprom.bin", table, autorun=1, cycles=2)
    with power_up(kind, tmp_path / "eeprom.bin") as board:
        s = board.status()
        assert s["boot"] == Boot.AUTORUN and s["table_crc32"] == s["saved_crc32"] == table.crc32
        assert s["state"] in (State.RAMP, State.RUN)
        frames = build.ramp_frames(table) + 2 * int(table.cycle_frames) + 10
        board.sleep(frames * FRAME_S)
        assert board.status()["state"] == State.HOLD and board.status()["cycles_done"] == 2
        if kind in EMULATED:  # measured since power-up (snailsim keeps its pulses since the last START)
            align(board.pulses(), build.predicted_pulses(table, frames - 20, cycles=2), board.lag())
        else:
            assert board.pulses()[:frames - 20] == [tuple(p) for p in build.predicted_pulses(table, frames - 20, cycles=2)]


def test_a_saved_table_without_autorun_is_loaded_but_idle(kind, tmp_path):
    saved_board(kind, tmp_path / "eeprom.bin", TABLE_A, autorun=0)
    with power_up(kind, tmp_path / "eeprom.bin") as board:
        s = board.status()
        assert (s["boot"], s["state"], s["table_crc32"], s["ch0_ticks"]) == (Boot.LOADED, State.IDLE, TABLE_A.crc32, 0)
        board.dev.start(1)  # no upload needed
        board.sleep((build.ramp_frames(TABLE_A) + TABLE_A.cycle_frames + 5) * FRAME_S)
        assert board.status()["state"] == State.HOLD


def test_forget(kind, tmp_path):
    saved_board(kind, tmp_path / "eeprom.bin", TABLE_A, autorun=1)
    with power_up(kind, tmp_path / "eeprom.bin") as board:
        board.dev.stop()
        board.dev.forget()
        assert board.status()["saved_crc32"] == 0
    with power_up(kind, tmp_path / "eeprom.bin") as board:
        s = board.status()
        assert (s["boot"], s["table_crc32"], s["state"]) == (Boot.NONE, 0, State.IDLE)


@pytest.mark.parametrize("offset", [2, 5, 9, 12, 15, 16, 20, 40, 16 + 20 + 4 * 4 - 1])
def test_a_corrupt_record_is_ignored(kind, tmp_path, offset):
    image = tmp_path / "eeprom.bin"
    saved_board(kind, image, TABLE_A, autorun=1)
    data = bytearray(image.read_bytes())
    data[offset] ^= 0x10
    image.write_bytes(bytes(data))
    with power_up(kind, image) as board:
        s = board.status()
        assert (s["boot"], s["table_crc32"], s["saved_crc32"], s["state"]) == (Boot.CORRUPT, 0, 0, State.IDLE)
        board.sleep(0.2)
        assert board.pulses() == []
        assert board.call(Msg.START, cycles=1)[0] == Status.NO_TABLE


def test_save_refuses_bad_arguments_and_no_table(kind, tmp_path):
    with power_up(kind, tmp_path / "eeprom.bin") as board:
        assert board.call(Msg.SAVE, autorun=1, cycles=0) == (Status.NO_TABLE, {"saved_crc32": 0})
        board.dev.upload(TABLE_A)
        assert board.call(Msg.SAVE, autorun=2, cycles=0) == (Status.BAD_ARG, {"saved_crc32": 0})
        assert board.call(Msg.SAVE, autorun=0, cycles=3) == (Status.OK, {"saved_crc32": TABLE_A.crc32})
        assert board.call(Msg.FORGET) == (Status.OK, {})


def test_save_while_playing_leaves_the_pulses_alone(kind, tmp_path):
    table = gait_table(period_s=2.0)
    with power_up(kind, tmp_path / "eeprom.bin") as board:
        board.dev.upload(table)
        board.mark_pulses()
        board.dev.start(1)
        board.sleep(0.5)
        board.dev.save(1, 1)
        frames = build.ramp_frames(table) + int(table.cycle_frames) + 10
        board.sleep(frames * FRAME_S)
        align(board.pulses(), build.predicted_pulses(table, frames - 40, cycles=1), board.lag())
