"""Tests for the simulated board (snailsim://): link, dispatcher, virtual clock, player, servos, feet."""
import numpy as np
import pytest
import serial

from snailctl.gait.schedule import Gait
from snailctl.simboard.servo import Servo
from snailctl.table import calibration, build
from snailctl.wire import table as tbl
from snailctl.wire.codec import encode_frame
from snailctl.wire.defs import Msg, State, Status

from tests.support.simboard import Raw, open_sim


@pytest.fixture
def board():
    return Raw(open_sim())


def default_table(**kw):
    return build.build_table(Gait("cosine-line", **kw), calibration.DEFAULT)


def upload(board, table, seq=10):
    status, f = board.ask(seq, Msg.BEGIN, table_crc32=table.crc32, header=table.header_bytes())
    assert status == Status.OK and f["chunks"] == len(table.chunks())
    for i, data in enumerate(table.chunks()):
        assert board.ask(seq + 1 + i, Msg.CHUNK, index=i, data=data)[0] == Status.OK
    return board.ask(seq + 1 + len(table.chunks()), Msg.COMMIT)


def test_identify(board):
    status, f = board.ask(0, Msg.IDENTIFY)
    assert status == Status.OK and f["magic"] == 0x464C4E53 and f["proto_version"] == 1
    assert (f["table_capacity"], f["table_max_bytes"], f["chunk_data_max"], f["channels"]) == (120, 500, 48, 2)


def test_boot_delay_loses_early_bytes():
    port = open_sim("boot_ms=300", boot=False)
    raw = Raw(port)
    assert raw.send(0, Msg.IDENTIFY) == []          # read timed out in virtual time
    assert port.clock_s >= 0.2
    port.sleep(0.3)
    assert len(raw.send(0, Msg.IDENTIFY)) == 1


def test_reads_advance_virtual_time_and_bytes_take_their_time():
    port = open_sim()
    t0 = port.clock_s
    assert port.read(10) == b""
    assert port.clock_s == pytest.approx(t0 + 0.2)
    wire = encode_frame(1, Msg.STATUS)
    t1 = port.clock_s
    port.write(wire)
    reply = port.read(100)                       # returns at the timeout, the reply complete
    n = len(reply)
    assert reply[0] == 0 and reply[-1] == 0 and n > 20
    port.timeout = 0
    port.write(wire)
    t2 = port.clock_s
    assert t2 - t1 > 0.2 and port.read(100) == b""  # the reply starts one byte time after the request
    port.timeout = 1.0
    assert len(port.read(n)) == n
    assert port.clock_s - t2 == pytest.approx(n * 10 / 115200, abs=1e-6)


def test_upload_and_start_play_the_table(board):
    t = default_table()
    status, f = upload(board, t)
    assert (status, f["table_crc32"]) == (Status.OK, t.crc32)
    assert board.ask(40, Msg.START, cycles=1)[0] == Status.OK
    board.port.sleep(17.0)
    _, st = board.ask(41, Msg.STATUS)
    assert (st["state"], st["cycles_done"], st["table_crc32"]) == (State.HOLD, 1, t.crc32)
    pulses = board.port.pulses()
    assert pulses.shape[1] == 2 and len(pulses) > build.ramp_frames(t) + t.cycle_frames
    assert np.array_equal(pulses, build.predicted_pulses(t, len(pulses), cycles=1))


@pytest.mark.parametrize("gait", [Gait("cosine-line", 3.7, phase_s=0.75 * 3.7), Gait("cosine", 5.0, phase_s=1.25)])
def test_pulses_are_bit_exact_with_the_player_also_from_held(board, gait):
    t = build.build_table(gait, calibration.DEFAULT)
    assert upload(board, t)[0] == Status.OK
    board.port.clear_pulses()
    board.ask(50, Msg.START, cycles=0)
    board.port.sleep(9.0)
    first = board.port.pulses()
    assert np.array_equal(first, build.predicted_pulses(t, len(first)))
    board.ask(51, Msg.STOP)
    _, st = board.ask(52, Msg.STATUS)   # the player's frame: one ahead of the last one at the pins
    held = (st["ch0_ticks"], st["ch1_ticks"])
    board.port.sleep(0.1)
    board.port.clear_pulses()
    board.ask(53, Msg.START, cycles=2)
    board.port.sleep(3 * gait.cycle_s + 2)
    again = board.port.pulses()
    assert tuple(again[0]) == held   # the frame computed before START, then START's frames
    assert np.array_equal(again[1:], build.predicted_pulses(t, len(again) - 1, cycles=2, held=held))


def test_begin_chunk_commit_validation(board):
    t = default_table()
    hdr = tbl.parse_header(t.header_bytes())
    ask = board.ask
    assert ask(1, Msg.CHUNK, index=0, data=b"x" * 48)[0] == Status.NO_UPLOAD
    assert ask(2, Msg.COMMIT) == (Status.NO_UPLOAD, {"table_crc32": 0})
    bad = dict(hdr, samples=1)
    assert ask(3, Msg.BEGIN, table_crc32=0, header=_header(bad))[0] == Status.BAD_HEADER
    bad = dict(hdr, ch0_home_ticks=hdr["ch0_max_ticks"] + 1)
    assert ask(4, Msg.BEGIN, table_crc32=0, header=_header(bad))[0] == Status.BAD_LIMITS
    assert ask(5, Msg.CHUNK, index=0, data=t.chunks()[0])[0] == Status.NO_UPLOAD
    assert ask(6, Msg.BEGIN, table_crc32=t.crc32, header=t.header_bytes()) == (Status.OK, {"chunks": 10})
    chunks = t.chunks()
    assert ask(7, Msg.CHUNK, index=1, data=chunks[1])[0] == Status.BAD_CHUNK      # out of order
    assert ask(8, Msg.CHUNK, index=0, data=chunks[0][:47])[0] == Status.BAD_CHUNK  # short
    assert ask(9, Msg.CHUNK, index=0, data=chunks[0])[0] == Status.OK
    assert ask(10, Msg.CHUNK, index=0, data=chunks[0])[0] == Status.OK            # repeat of the last
    assert ask(11, Msg.COMMIT) == (Status.INCOMPLETE, {"table_crc32": 0})
    assert ask(12, Msg.CHUNK, index=1, data=chunks[1])[0] == Status.NO_UPLOAD     # the failed COMMIT ended it
    assert ask(13, Msg.START, cycles=1)[0] == Status.NO_TABLE
    assert ask(14, Msg.STATUS)[1]["table_crc32"] == 0
    assert ask(15, Msg.BEGIN, table_crc32=t.crc32 ^ 1, header=t.header_bytes())[0] == Status.OK
    for i, data in enumerate(chunks):
        ask(16 + i, Msg.CHUNK, index=i, data=data)
    assert ask(30, Msg.COMMIT) == (Status.CRC_MISMATCH, {"table_crc32": t.crc32})
    assert ask(31, Msg.STATUS)[1]["table_crc32"] == 0


def _header(h):
    import struct
    from snailctl.wire.defs import TABLE_HEADER_FIELDS, TABLE_HEADER_STRUCT
    return struct.pack(TABLE_HEADER_STRUCT, *(h[k] for k in TABLE_HEADER_FIELDS))


def test_bad_samples_and_busy_keep_the_table_in_use(board):
    t = default_table()
    assert upload(board, t)[0] == Status.OK
    hot = tbl.Table(t.step, t.ramp_ticks, t.min_ticks, t.max_ticks, t.home_ticks, (40001,) + t.ch0[1:], t.ch1)
    status, f = upload(board, hot, seq=60)
    assert (status, f["table_crc32"]) == (Status.BAD_SAMPLES, hot.crc32)
    board.ask(80, Msg.START, cycles=0)
    assert board.ask(81, Msg.START, cycles=0)[0] == Status.BUSY
    other = default_table(period_s=8.0)
    assert upload(board, other, seq=90)[0] == Status.BUSY
    assert board.ask(110, Msg.STATUS)[1]["table_crc32"] == t.crc32
    board.ask(111, Msg.STOP)
    assert upload(board, other, seq=120)[0] == Status.OK
    assert board.ask(140, Msg.STATUS)[1]["table_crc32"] == other.crc32


def test_length_and_unknown_messages(board):
    assert board.ask(1, Msg.START, cycles=1)[0] == Status.NO_TABLE
    (f,) = board.send(2, Msg.START, b"\x01\x00")
    assert (f.msg, f.payload) == (0x85, bytes([Status.BAD_LENGTH]))
    (f,) = board.send(4, Msg.CHUNK, b"\x00\x00")
    assert f.payload == bytes([Status.BAD_LENGTH])                     # no data: length before state
    (f,) = board.send(5, Msg.CHUNK, bytes(2 + 49))
    assert f.payload == bytes([Status.BAD_LENGTH])
    (f,) = board.send(6, Msg.COMMIT, b"\x00")
    assert f.payload == bytes([Status.BAD_LENGTH])                     # status alone, no table_crc32
    (f,) = board.send(3, 0x42, b"")
    assert (f.msg, f.payload) == (0xC2, bytes([Status.UNKNOWN_MSG]))


def test_nak_duplicates_and_identify_reset(board):
    (nak,) = board.send_wire(_damaged(encode_frame(9, Msg.STATUS)))
    assert (nak.seq, nak.msg, nak.payload) == (9, 0xFF, bytes([Status.BAD_CRC]))
    first = board.send(5, Msg.STOP)
    again = board.send(5, Msg.STOP)
    assert first == again
    _, st = board.ask(6, Msg.STATUS)
    assert (st["frames_ok"], st["duplicates"], st["crc_errors"]) == (2, 1, 1)
    board.ask(6, Msg.IDENTIFY)
    board.ask(6, Msg.IDENTIFY)                       # IDENTIFY is never a duplicate
    board.ask(6, Msg.STATUS)                         # nor the frame after it: the cache was forgotten
    _, st = board.ask(7, Msg.STATUS)
    assert (st["frames_ok"], st["duplicates"]) == (6, 1)


def _damaged(wire):
    bad = bytearray(wire)
    bad[3] ^= 0x40
    return bytes(bad)


def test_resyncs_are_counted(board):
    board.port.write(b"\x00" + b"\x33" * 80 + b"\x00" + bytes.fromhex("deadbeef") + b"\x00")
    _, st = board.ask(1, Msg.STATUS)
    assert (st["resyncs"], st["crc_errors"]) == (2, 0)


def test_feet_follow_the_model_through_the_servos(board):
    t = default_table()
    upload(board, t)
    assert board.port.simulated_feet() == pytest.approx((-113.0, 0.0, 113.0))
    board.ask(40, Msg.START, cycles=1)
    board.port.sleep(17.0)
    start, end = board.port.playback_start_feet(), board.port.simulated_feet()
    assert start == pytest.approx((-142.0, 0.0, 142.0), abs=0.05)
    moved = np.subtract(end, start)
    assert moved == pytest.approx([58.0] * 3, rel=0.01)


def test_servo_speed_limit_and_deadband():
    s = Servo(1500.0, s_per_60_degrees=0.1, deadband_us=2.0)
    s.follow(2000.0)
    assert s.position_us == pytest.approx(1620.0)   # 600 deg/s * 10 us/deg * 20 ms
    for _ in range(4):
        s.follow(2000.0)
    assert s.position_us == 2000.0
    s.follow(2001.5)
    assert s.position_us == 2000.0                  # within the deadband
    s.follow(None)
    assert s.position_us == 2000.0


def test_url_options_are_checked():
    for url in ("snailsim://?bogus=1", "snailsim://?drop=x", "snailsim://?drop=-1", "snailsim://?drop=0.7&corrupt=0.7"):
        with pytest.raises(serial.SerialException):
            serial.serial_for_url(url)
    port = serial.serial_for_url("snailsim://?speed=0.2&deadband_us=0&boot_ms=0&seed=3")
    assert port.options["speed"] == 0.2 and port.options["boot_ms"] == 0


def test_received_bytes_and_fault_injection_both_ways():
    port = open_sim("seed=4&drop=0.2&corrupt=0.2")
    raw = Raw(port)
    wires = b"".join(encode_frame(i, Msg.STATUS) for i in range(50))
    for i in range(50):
        raw.send(i, Msg.STATUS)
    assert port.received_bytes() == wires
    faults = port.board.faults
    assert faults.dropped > 0 and faults.corrupted > 0
    assert raw.decoder.crc_errors + raw.decoder.resyncs > 0
