"""Tests for snailctl.board.client: stop-and-wait with retransmission, identity checks, upload, run control."""
import pytest
import serial

from snailctl.board import ports
from snailctl.board.client import BoardClient
from snailctl.errors import BoardError, ProtocolError
from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build
from snailctl.wire import defs as P
from snailctl.wire.codec import encode_frame
from snailctl.wire.defs import Msg, State, Status


def open_device(options=""):
    port = ports.open_port("snailsim://" + (f"?{options}" if options else "")).serial
    dev = BoardClient(port, observer=port.observer)
    dev.connect()
    return port, dev


def table(**kw):
    return build.build_table(Gait("cosine-line", **kw), calibration.DEFAULT)


def test_connect_polls_identify_through_the_boot_delay():
    port = ports.open_port("snailsim://?boot_ms=1000").serial
    dev = BoardClient(port, observer=port.observer)
    info = dev.connect()
    assert info["magic"] == 0x464C4E53 and info["table_capacity"] == 120
    assert 1.0 <= port.clock_s < 1.3                  # polled every 0.2 s, no fixed sleep
    assert dev.link.frames == 1 and dev.link.retransmits == 0
    assert port.received_bytes() == encode_frame(0, Msg.IDENTIFY) * 6  # 5 lost while it booted


def test_no_answer_within_3_s():
    port = ports.open_port("snailsim://?boot_ms=5000").serial
    with pytest.raises(BoardError) as e:
        BoardClient(port, observer=port.observer).connect()
    assert str(e.value) == ("no answer from a board on snailsim://?boot_ms=5000 within 3 s: "
                            "is it an UNO running snailfw (`snailctl flash`)?")
    assert port.clock_s == pytest.approx(3.0, abs=0.05)


def test_upload_start_and_status():
    port, dev = open_device()
    t = table()
    assert dev.upload(t) == t.crc32
    assert dev.link.retransmits == 0 and dev.link.frames == 3 + len(t.chunks())
    dev.start(1)
    dev.sleep(17.0)
    st = dev.status()
    assert (st["state"], st["cycles_done"], st["table_crc32"]) == (State.HOLD, 1, t.crc32)


def test_fault_injected_upload_completes_with_retransmits_counted():
    port, dev = open_device("seed=1&drop=0.01&corrupt=0.01")
    t = table()
    for _ in range(3):
        assert dev.upload(t) == t.crc32
    st = dev.status()
    assert st["table_crc32"] == t.crc32
    assert dev.link.retransmits > 0 and dev.link.go_backs > 0
    # stop-and-wait requests resend one frame a fault, a go-back at most the window (2 chunk frames)
    assert dev.link.crc_errors + dev.link.naks + dev.link.timeouts + 2 * dev.link.go_backs >= dev.link.retransmits
    assert st["duplicates"] > 0                       # lost replies were answered from the cache
    assert st["crc_errors"] + st["resyncs"] > 0


def test_nak_and_bad_reply_crc_cause_a_retransmission_of_the_same_frame():
    port, dev = open_device()
    sent = []
    write = port.board.write

    def damage_first_request(data):
        sent.append(bytes(data))
        if len(sent) == 1:
            data = data[:3] + bytes([data[3] ^ 0x20]) + data[4:]
        write(data)
    port.board.write = damage_first_request
    dev.stop()
    assert sent[0] == sent[1] and dev.link.naks == 1 and dev.link.retransmits == 1

    receive = port.board.link.receive
    replies = []

    def damage_first_reply(data):
        out = receive(data)
        if out:
            replies.append(out)
            if len(replies) == 1:
                out = out[:3] + bytes([out[3] ^ 0x20]) + out[4:]
        return out
    port.board.link.receive = damage_first_reply
    dev.stop()
    assert dev.link.crc_errors == 1 and dev.link.retransmits == 2
    assert dev.status()["duplicates"] == 1            # the resent STOP was not executed again


def test_lost_link_after_n_tries():
    port, dev = open_device()
    port.board.faults.drop = 1.0
    with pytest.raises(BoardError) as e:
        dev.status()
    assert str(e.value) == "lost the link to the board on snailsim:// after 30 tries"
    dev.tries = 5
    with pytest.raises(BoardError) as e:
        dev.stop()
    assert str(e.value) == "lost the link to the board on snailsim:// after 5 tries"


def _identify_as(port, **changes):
    dispatcher = port.board.link.dispatcher
    identify = dispatcher._identify

    def patched():
        status, fields = identify()
        return status, dict(fields, **changes)
    dispatcher._identify = patched


def test_version_and_magic_checks():
    port = ports.open_port("snailsim://").serial
    _identify_as(port, proto_version=2)
    with pytest.raises(ProtocolError) as e:
        BoardClient(port, observer=port.observer).connect()
    assert str(e.value) == ("the board on snailsim:// runs snailfw protocol v2, newer than this snailctl's v1: "
                            "update snailctl, or put this snailctl's firmware on it with `snailctl flash`")
    port = ports.open_port("snailsim://").serial
    _identify_as(port, magic=0x12345678)
    with pytest.raises(BoardError) as e:
        BoardClient(port, observer=port.observer).connect()
    assert str(e.value).startswith("the device on snailsim:// is not a snail board running snailfw")


def test_commit_crc_is_verified():
    port, dev = open_device()
    dispatcher = port.board.link.dispatcher
    chunk = dispatcher._chunk
    dispatcher._chunk = lambda index, data: chunk(index, bytes([data[0] ^ 1]) + data[1:])
    t = table()
    with pytest.raises(ProtocolError) as e:
        dev.upload(t)
    assert str(e.value).startswith("the board on snailsim:// received a table with CRC-32 0x")
    assert str(e.value).endswith(f", not 0x{t.crc32:08x}")


def test_busy_and_refusals_are_sentences():
    port, dev = open_device()
    with pytest.raises(ProtocolError) as e:
        dev.start(1)
    assert str(e.value) == "the board on snailsim:// refused START: no verified table has been committed"
    dev.upload(table())
    dev.start(0)
    with pytest.raises(BoardError) as e:
        dev.upload(table(period_s=8.0))
    assert str(e.value) == "the board on snailsim:// is playing a table: stop it first (`snailctl stop`)"
    dev.stop()
    assert dev.status()["state"] == State.HOLD
    assert dev.request(0x07)[0] == Status.OK


class _BrokenPort:
    port = "/dev/ttyACM0"
    timeout = 0.2
    in_waiting = 0

    def write(self, data):
        raise serial.SerialException("write failed: [Errno 5] Input/output error")


def test_serial_errors_become_device_errors():
    with pytest.raises(BoardError) as e:
        BoardClient(_BrokenPort()).status()
    assert str(e.value) == ("lost the link to the board on /dev/ttyACM0: "
                            "write failed: [Errno 5] Input/output error.")


def test_save_the_largest_table_within_the_save_timeout_and_forget():
    from snailctl.board import client
    from snailctl.wire import eeprom as store
    port, dev = open_device()
    t = table()
    assert len(t.to_bytes()) == 500
    dev.upload(t)
    t0 = port.clock_s
    assert dev.save(True, 3) == t.crc32
    assert dev.link.retransmits == 0 and dev.link.timeouts == 0      # 2 s of writes, one reply
    assert 516 * P.EEPROM_BYTE_WRITE_S < port.clock_s - t0 < client.SAVE_TIMEOUT_S
    st = dev.status()
    assert (st["saved_crc32"], st["autorun"]) == (t.crc32, 1)
    assert port.eeprom_image()[:516] == store.record_bytes(t, True, 3)
    dev.forget()
    assert dev.status()["saved_crc32"] == 0


def test_save_over_a_lossy_link_still_saves_once():
    port, dev = open_device("seed=3&drop=0.01&corrupt=0.01")
    t = table()
    dev.upload(t)
    for autorun in (True, False):
        assert dev.save(autorun, 0) == t.crc32
        assert dev.status()["autorun"] == int(autorun)


def test_save_refusals_are_sentences():
    port, dev = open_device()
    with pytest.raises(BoardError) as e:
        dev.save(True, 0)
    assert str(e.value) == "the board on snailsim:// has no table in use to save: upload one first"
    t = table()
    dev.upload(t)
    port.board.eeprom.stuck[16 + 30] = 0x00
    with pytest.raises(BoardError) as e:
        dev.save(True, 0)
    assert str(e.value).startswith("the board on snailsim:// could not save the table: its EEPROM read back CRC-32 0x")
    assert str(e.value).endswith(f", not 0x{t.crc32:08x} (worn EEPROM?)")
    port.board.eeprom.stuck.clear()
    with pytest.raises(ProtocolError) as e:
        dev.save(True, 0, table_crc32=t.crc32 ^ 1)
    assert "saved a table with CRC-32" in str(e.value)


def test_start_from_pulses_held_outside_the_tables_limits_is_refused_with_the_way_out():
    from tests.support.tables import hand_table
    port, dev = open_device()
    dev.upload(hand_table([4800, 4800], [1200, 1200], ramp=50))
    dev.start(0)
    port.observer.sleep(3.0)
    dev.stop()
    narrow = hand_table([2300, 2400], [2300, 2200], lo=(2000, 2000), hi=(2600, 2600), home=(2300, 2300))
    dev.upload(narrow)
    with pytest.raises(BoardError) as e:
        dev.start(0)
    assert str(e.value) == (
        "the board on snailsim:// holds its servos outside the limits of the table to play, so it refused "
        "to start: `snailctl release` lets them go limp (the next start ramps from the calibration's centre), "
        "or use a calibration whose limits include where they are")
    st = dev.status()
    assert (st["state"], st["ch0_ticks"], st["ch1_ticks"]) == (State.HOLD, 4800, 1200)
    dev.release()
    st = dev.status()
    assert (st["state"], st["ch0_ticks"], st["ch1_ticks"]) == (State.IDLE, 0, 0)
    dev.start(0)
    port.observer.sleep(1.0)
    st = dev.status()
    assert st["state"] == State.RUN and 2000 <= st["ch0_ticks"] <= 2600 and st["faults"] == 0


def test_a_board_that_loses_power_while_the_host_waits_is_a_lost_link():
    port = ports.open_port("snailsim://").serial
    dev = BoardClient(port, observer=port.observer)
    dev.connect()
    port.power_cut()
    with pytest.raises(BoardError) as e:
        dev.sleep(0.5)
    assert str(e.value).startswith("lost the link to the board on snailsim://")


def test_tries_counts_the_sends_and_an_explicit_zero_is_refused_not_made_the_default():
    port, dev = open_device()
    port.board.faults.drop = 1.0
    before = len(port.received_bytes())
    with pytest.raises(BoardError) as e:
        dev.exchange(Msg.STATUS, tries=1)                   # one send, no retransmission
    assert str(e.value) == "lost the link to the board on snailsim:// after 1 tries"
    assert len(port.received_bytes()) - before == len(encode_frame(0, Msg.STATUS))
    assert (dev.link.retransmits, dev.link.timeouts) == (0, 1)
    for call in (lambda: dev.exchange(Msg.STATUS, tries=0), lambda: BoardClient(port, tries=0)):
        with pytest.raises(ValueError) as e:
            call()
        assert str(e.value) == "tries is the number of times a frame is sent, at least 1, not 0"
    assert len(port.received_bytes()) - before == len(encode_frame(0, Msg.STATUS))   # tries=0 sent nothing


def test_an_explicit_zero_reply_timeout_is_kept_not_made_the_default():
    port, dev = open_device()
    port.board.faults.drop = 1.0
    started = port.clock_s
    with pytest.raises(BoardError):
        dev.exchange(Msg.STATUS, tries=3, timeout_s=0)     # reads that do not wait for a reply
    assert port.clock_s - started < 0.01 and dev.link.timeouts == 3   # the frames' wire time, not 3 x 0.2 s
