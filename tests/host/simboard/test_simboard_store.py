"""Tests for the simulated board's EEPROM: SAVE, FORGET, power-up from the record, power cuts, the watchdog."""
import numpy as np
import pytest

from snailctl.urlhandler import URLOptionError

from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build
from snailctl.wire import defs as P
from snailctl.wire import eeprom as wire_eeprom
from snailctl.wire.codec import encode_frame
from snailctl.wire.defs import Boot, Fault, Msg, State, Status
from snailctl.wire.messages import pack_request
from golden.eeprom_images import image, small_table

from tests.support.simboard import Raw, open_sim

SAVE_WAIT_S = 3.0


def table_of(**kw):
    return build.build_table(Gait("cosine-line", **kw), calibration.DEFAULT)


def board(options=""):
    return Raw(open_sim(options))


class Seq:
    def __init__(self, start=1):
        self.n = start

    def __call__(self):
        self.n = (self.n + 1) & 0xFF
        return self.n


def upload(b, table, seq):
    assert b.ask(seq(), Msg.BEGIN, table_crc32=table.crc32, header=table.header_bytes())[0] == Status.OK
    for i, data in enumerate(table.chunks()):
        assert b.ask(seq(), Msg.CHUNK, index=i, data=data)[0] == Status.OK
    assert b.ask(seq(), Msg.COMMIT) == (Status.OK, {"table_crc32": table.crc32})


def save(b, seq, autorun=1, cycles=0):
    b.port.timeout = SAVE_WAIT_S
    try:
        return b.ask(seq(), Msg.SAVE, autorun=autorun, cycles=cycles)
    finally:
        b.port.timeout = 0.2


def status(b, seq):
    st, fields = b.ask(seq(), Msg.STATUS)
    assert st == Status.OK
    return fields


def test_a_fresh_board_has_nothing_saved():
    b, seq = board(), Seq()
    st = status(b, seq)
    assert (st["saved_crc32"], st["autorun"], st["boot"], st["table_crc32"]) == (0, 0, Boot.NONE, 0)
    assert b.port.eeprom_image() == wire_eeprom.ERASED


def test_save_checks_its_argument_then_the_table():
    b, seq = board(), Seq()
    assert save(b, seq, autorun=1) == (Status.NO_TABLE, {"saved_crc32": 0})
    assert save(b, seq, autorun=2) == (Status.BAD_ARG, {"saved_crc32": 0})
    (reply,) = b.send(seq(), Msg.SAVE, b"\x01\x00\x00\x00")
    assert reply.payload == bytes([Status.BAD_LENGTH])
    t = small_table()
    upload(b, t, seq)
    assert save(b, seq, autorun=255) == (Status.BAD_ARG, {"saved_crc32": 0})
    assert b.port.eeprom_image() == wire_eeprom.ERASED


def test_save_writes_the_record_byte_for_byte_and_takes_3_3_ms_a_byte():
    b, seq = board(), Seq()
    t = table_of()
    upload(b, t, seq)
    writes = wire_eeprom.save_writes(wire_eeprom.ERASED, t, True, 4)
    assert len(writes) == 516   # erased: every record byte but the 0xFF ones, and the magic
    assert save(b, seq, autorun=1, cycles=4) == (Status.OK, {"saved_crc32": t.crc32})
    img = b.port.eeprom_image()
    assert img == wire_eeprom.apply(wire_eeprom.ERASED, writes)
    assert img[:516] == wire_eeprom.record_bytes(t, True, 4)
    assert b.port.board.eeprom.bytes_written == len(writes)
    st = status(b, seq)
    assert (st["saved_crc32"], st["autorun"], st["boot"], st["table_crc32"]) == (t.crc32, 1, Boot.NONE, t.crc32)


@pytest.mark.parametrize("big", [False, True])
def test_the_reply_comes_after_the_last_write(big):
    b, seq = board(), Seq()
    t = table_of() if big else small_table()
    upload(b, t, seq)
    n = len(wire_eeprom.save_writes(wire_eeprom.ERASED, t, False, 0))
    s = seq()
    b.port.write(encode_frame(s, Msg.SAVE, pack_request(Msg.SAVE, autorun=0, cycles=0)))
    reply = encode_frame(s, Msg.SAVE | 0x80, bytes([Status.OK]) + t.crc32.to_bytes(4, "little"))
    t0 = b.port.clock_s
    b.port.timeout = n * P.EEPROM_BYTE_WRITE_S - 0.0005
    assert b.port.read(64) == b""           # still writing
    b.port.timeout = 0.01
    assert b.port.read(len(reply)) == reply
    assert b.port.clock_s - t0 == pytest.approx(n * P.EEPROM_BYTE_WRITE_S + len(reply) * 10 / P.BAUD, abs=1e-6)


def test_playback_goes_on_while_saving():
    b, seq = board("speed=0"), Seq()
    t = table_of()
    upload(b, t, seq)
    assert b.ask(seq(), Msg.START, cycles=0)[0] == Status.OK
    b.port.sleep(3.0)
    assert save(b, seq)[0] == Status.OK
    b.port.sleep(1.0)
    assert status(b, seq)["state"] == State.RUN
    pulses = b.port.pulses()
    assert len(pulses) > 280 and np.array_equal(pulses, build.predicted_pulses(t, len(pulses)))


def test_a_retransmitted_save_is_a_duplicate_answered_after_the_writes():
    b, seq = board(), Seq()
    t = small_table()
    upload(b, t, seq)
    s = seq()
    wire = encode_frame(s, Msg.SAVE, pack_request(Msg.SAVE, autorun=1, cycles=0))
    b.port.write(wire)
    b.port.sleep(0.05)
    b.port.write(wire)                       # the host timed out and sent it again
    b.port.timeout = SAVE_WAIT_S
    replies = b.decoder.feed(b.port.read(128))
    assert [(f.seq, f.payload) for f in replies] == [(s, bytes([Status.OK]) + t.crc32.to_bytes(4, "little"))] * 2
    assert b.port.board.eeprom.bytes_written == len(wire_eeprom.save_writes(wire_eeprom.ERASED, t, True, 0))
    assert status(b, seq)["duplicates"] == 1


def test_forget_clears_the_magic_only():
    b, seq = board(), Seq()
    upload(b, small_table(), seq)
    assert save(b, seq)[0] == Status.OK
    before = b.port.eeprom_image()
    assert b.ask(seq(), Msg.FORGET) == (Status.OK, {})
    after = b.port.eeprom_image()
    assert after[0] == wire_eeprom.CLEARED and after[1:] == before[1:]
    st = status(b, seq)
    assert (st["saved_crc32"], st["autorun"]) == (0, 0) and st["table_crc32"] == small_table().crc32
    assert b.ask(seq(), Msg.FORGET) == (Status.OK, {})


def test_a_worn_cell_gives_eeprom_fail():
    b, seq = board(), Seq()
    t = small_table()
    upload(b, t, seq)
    b.port.board.eeprom.stuck[wire_eeprom.TABLE_OFFSET + 22] = 0x00
    status_, fields = save(b, seq)
    assert status_ == Status.EEPROM_FAIL and fields["saved_crc32"] != t.crc32
    assert status(b, seq)["saved_crc32"] == 0


@pytest.fixture
def eeprom_file(tmp_path):
    return tmp_path / "eeprom.bin"


def test_power_up_autoruns_the_saved_table_from_home(eeprom_file):
    t = table_of(phase_s=7.5)
    b, seq = board(f"eeprom={eeprom_file}&speed=0"), Seq()
    upload(b, t, seq)
    assert save(b, seq, autorun=1, cycles=2) == (Status.OK, {"saved_crc32": t.crc32})
    b.port.close()
    assert eeprom_file.read_bytes()[:516] == wire_eeprom.record_bytes(t, True, 2) and eeprom_file.stat().st_size == 1024
    port = open_sim(f"eeprom={eeprom_file}&speed=0", boot=False)
    port.sleep(0.3 + 2 * t.cycle_frames * 0.02 + 3.0)
    again, seq = Raw(port), Seq()
    st = status(again, seq)
    assert (st["boot"], st["table_crc32"], st["saved_crc32"], st["autorun"]) == (Boot.AUTORUN, t.crc32, t.crc32, 1)
    assert (st["state"], st["cycles_done"]) == (State.HOLD, 2)
    pulses = port.pulses()
    assert np.array_equal(pulses, build.predicted_pulses(t, len(pulses), cycles=2))


def test_power_up_loads_a_saved_table_without_playing_it(eeprom_file):
    t = small_table()
    eeprom_file.write_bytes(image(t.to_bytes()))      # an image made outside the simulator
    b, seq = board(f"eeprom={eeprom_file}"), Seq()
    st = status(b, seq)
    assert (st["boot"], st["state"], st["table_crc32"], st["autorun"]) == (Boot.LOADED, State.IDLE, t.crc32, 0)
    assert len(b.port.pulses()) == 0
    assert b.ask(seq(), Msg.START, cycles=1)[0] == Status.OK


@pytest.mark.parametrize("bad", [
    image(small_table().to_bytes(), version=3),
    image(small_table(ch0=(40001, 1)).to_bytes()),
    wire_eeprom.apply(image(small_table().to_bytes()), [(wire_eeprom.TABLE_OFFSET + 20, 0x00)]),
])
def test_a_corrupt_record_boots_with_no_table_and_no_pulses(eeprom_file, bad):
    eeprom_file.write_bytes(bad)
    b, seq = board(f"eeprom={eeprom_file}"), Seq()
    b.port.sleep(1.0)
    st = status(b, seq)
    assert (st["boot"], st["table_crc32"], st["saved_crc32"], st["state"]) == (Boot.CORRUPT, 0, 0, State.IDLE)
    assert len(b.port.pulses()) == 0 and (st["ch0_ticks"], st["ch1_ticks"]) == (0, 0)
    assert b.ask(seq(), Msg.START, cycles=1)[0] == Status.NO_TABLE


def test_forget_survives_a_power_cycle(eeprom_file):
    b, seq = board(f"eeprom={eeprom_file}"), Seq()
    upload(b, small_table(), seq)
    assert save(b, seq)[0] == Status.OK
    assert b.ask(seq(), Msg.FORGET)[0] == Status.OK
    b.port.close()
    st = status(board(f"eeprom={eeprom_file}"), Seq())
    assert (st["boot"], st["table_crc32"]) == (Boot.NONE, 0)


def test_a_bad_eeprom_file_is_refused(eeprom_file):
    eeprom_file.write_bytes(b"\xff" * 100)
    with pytest.raises(URLOptionError) as e:
        open_sim(f"eeprom={eeprom_file}")
    assert "has 100 bytes, not the 1024 of an EEPROM image" in str(e.value)
    assert eeprom_file.read_bytes() == b"\xff" * 100          # kept as it was


@pytest.mark.parametrize("cut_ms", [0, 1, 3.3, 10, 100, 1000, 1900, 1990, 2010, 3000])
def test_a_power_cut_during_save_leaves_the_previous_table_or_none(eeprom_file, cut_ms):
    old, new = small_table(), table_of()
    eeprom_file.write_bytes(wire_eeprom.apply(wire_eeprom.ERASED, wire_eeprom.save_writes(wire_eeprom.ERASED, old, False, 0)))
    b, seq = board(f"eeprom={eeprom_file}"), Seq()
    upload(b, new, seq)
    n = len(wire_eeprom.save_writes(eeprom_file.read_bytes(), new, True, 0))
    b.port.write(encode_frame(seq(), Msg.SAVE, pack_request(Msg.SAVE, autorun=1, cycles=0)))
    b.port.sleep(cut_ms / 1000)
    b.port.save_eeprom()
    b.port.power_cut()
    landed = b.port.board.eeprom.bytes_written
    st = status(board(f"eeprom={eeprom_file}"), Seq())
    if landed == 0:
        assert (st["boot"], st["table_crc32"]) == (Boot.LOADED, old.crc32)
    elif landed < n:
        assert (st["boot"], st["table_crc32"]) == (Boot.NONE, 0)
    else:
        assert (st["boot"], st["table_crc32"]) == (Boot.AUTORUN, new.crc32)


def test_test_hang_is_unknown_without_test_hooks():
    b, seq = board(), Seq()
    (reply,) = b.send(seq(), Msg.TEST_HANG)
    assert reply.payload == bytes([Status.UNKNOWN_MSG])


def test_test_hang_resets_through_the_watchdog_into_the_saved_table(eeprom_file):
    t = small_table()
    b, seq = board(f"eeprom={eeprom_file}&test_hooks=1&speed=0"), Seq()
    upload(b, t, seq)
    assert save(b, seq, autorun=1, cycles=0)[0] == Status.OK
    other = table_of()
    upload(b, other, seq)                          # RAM now holds another table
    b.port.timeout = 0.05
    t0 = b.port.clock_s
    assert b.send(seq(), Msg.TEST_HANG) == []
    b.port.sleep(0.1)
    assert b.send(seq(), Msg.STATUS) == []        # hung: its bytes are lost
    assert b.port.board.watchdog_resets == 0 and b.port.clock_s - t0 < 0.25
    b.port.sleep(0.1)
    b.port.timeout = 0.2
    st = status(b, seq)
    assert st["faults"] & Fault.WATCHDOG and st["boot"] == Boot.AUTORUN
    assert st["table_crc32"] == t.crc32 and st["state"] in (State.RAMP, State.RUN)
    assert st["frames_ok"] == 1                   # RAM lost: the counters start again
    assert b.port.board.watchdog_resets == 1
    assert b.ask(seq(), Msg.START, cycles=1)[0] == Status.BUSY


def test_a_watchdog_reset_without_a_saved_table_stops_the_pulses():
    b, seq = board("test_hooks=1"), Seq()
    upload(b, small_table(), seq)
    assert b.ask(seq(), Msg.START, cycles=0)[0] == Status.OK
    b.port.sleep(0.5)
    assert b.send(seq(), Msg.TEST_HANG) == []
    b.port.sleep(0.3)
    st = status(b, seq)
    assert (st["state"], st["table_crc32"], st["boot"]) == (State.IDLE, 0, Boot.NONE)
    assert st["faults"] == Fault.WATCHDOG and (st["ch0_ticks"], st["ch1_ticks"]) == (0, 0)
    assert b.ask(seq(), Msg.START, cycles=0)[0] == Status.NO_TABLE


def test_a_worn_flags_cell_or_magic_cell_gives_eeprom_fail():
    b, seq = board(), Seq()
    t = small_table()
    upload(b, t, seq)
    b.port.board.eeprom.stuck[2] = 0x00          # the autorun flag does not take
    assert save(b, seq, autorun=1) == (Status.EEPROM_FAIL, {"saved_crc32": t.crc32})
    b.port.board.eeprom.stuck = {0: wire_eeprom.MAGIC}  # the magic cannot be cleared
    assert save(b, seq, autorun=0)[0] == Status.OK
    assert b.ask(seq(), Msg.FORGET) == (Status.EEPROM_FAIL, {})
    assert status(b, seq)["saved_crc32"] == t.crc32
