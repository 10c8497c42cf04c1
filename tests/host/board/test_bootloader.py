"""The model of what optiboot 4.4 makes of the host's bytes (snailctl.board.bootloader), and the connect
frame it lets the host choose (tests/emulator/test_uno.py holds it to the real optiboot)."""
import pytest

from snailctl.board.bootloader import Reaction, reaction, safe_for_optiboot
from snailctl.board.client import CONNECT_SEQ
from snailctl.wire.codec import encode_frame
from snailctl.wire.defs import Msg


@pytest.mark.parametrize("stream, expected", [
    (b"0 ", Reaction(2, "answers")),               # avrdude's STK_GET_SYNC + CRC_EOP
    (b"u ", Reaction(2, "answers")),               # STK_READ_SIGN
    (b"A\x81 ", Reaction(3, "answers")),           # STK_GET_PARAMETER
    (b"U\x00\x00 ", Reaction(4, "answers")),       # STK_LOAD_ADDRESS
    (b"V" + bytes(4) + b" ", Reaction(6, "answers")),
    (b"B" + bytes(20) + b"x", Reaction(22, "exits")),
    (b"d\x00\x80F", Reaction(1, "erases")),        # STK_PROG_PAGE erases before it checks anything
    (b"\x00\x01", Reaction(2, "exits")),           # no command, then no CRC_EOP
    (b"U\x00", Reaction(2, "waits")),
    (b"", Reaction(0, "waits")),
])
def test_reaction(stream, expected):
    assert reaction(stream) == expected


def test_the_connect_frame_is_safe_from_every_byte_it_may_be_read_from():
    wire = encode_frame(CONNECT_SEQ, Msg.IDENTIFY)
    assert safe_for_optiboot(wire)
    assert CONNECT_SEQ == 0 and wire == bytes.fromhex("00 01 04 01 2e 0d 00")


def test_frames_that_are_not_safe():
    assert not safe_for_optiboot(b"\x00\x05\x20\x01\x00")      # a CRC_EOP completes a command
    assert not safe_for_optiboot(b"\x00\x64\x01\x00")          # read from 0x64 on, it erases page 0
    assert not safe_for_optiboot(b"\x00\x55\x01\x02\x03\x00")  # a command byte with arguments
    unsafe = [seq for seq in range(256) if not safe_for_optiboot(encode_frame(seq, Msg.IDENTIFY))]
    assert 0 < len(unsafe) < 256                                # the choice of seq matters
