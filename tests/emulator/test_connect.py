"""connect() on the emulated chip: a device that talks but not snailfw gets the whole stated time and a
sentence that says bytes came (the self-test firmware echoes every byte, as another sketch might)."""
import pytest
import serial

from snailctl.board import ports  # noqa: F401  (registers the URL handlers)
from snailctl.board.client import CONNECT_SEQ, BoardClient
from snailctl.errors import BoardError
from snailctl.wire import defs as P
from snailctl.wire.codec import encode_frame
from snailctl.wire.defs import Msg

from tests.support.paths import EMU, SELFTEST_ELF, require

pytestmark = pytest.mark.avr   # the firmware in simavr: `make firmware harness`


def test_an_echo_gets_the_stated_time_and_the_bytes_it_sent():
    require(SELFTEST_ELF, "harness")
    port = serial.serial_for_url(f"avrsim://{SELFTEST_ELF}?emu={EMU}", baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)
    try:
        with pytest.raises(BoardError) as e:
            BoardClient(port, name="the echo", observer=port.observer).connect()
        polls = 15                                       # one every 0.2 s for 3 s
        assert port.emulated_seconds() == pytest.approx(3.0, abs=0.01)
        sent, echoed = port.wire_bytes()
    finally:
        port.close()
    assert sent == echoed == polls * len(encode_frame(CONNECT_SEQ, Msg.IDENTIFY))
    assert str(e.value) == (f"no answer from a board on the echo within 3 s: got {echoed} bytes but "
                            "no snailfw frames: another sketch, or another baud rate?")
