"""The boards the conformance suite holds to one behaviour: snailsim://, snailfw in simavr, and the whole
emulated UNO (optiboot, reset when the port opens), with raw-frame access and one way to read their pulses
(the BoardObserver's); and a free-running emulated UNO behind a plain pty, for avrdude and the CLI."""
import contextlib
import queue
import subprocess
import threading

import serial

from snailctl.board import ports  # noqa: F401  (registers the snailctl URL handlers with pyserial)
from snailctl.board.client import BoardClient
from snailctl.wire import defs as P
from snailctl.wire.codec import FrameDecoder, encode_frame
from snailctl.wire.messages import pack_request, unpack_reply
from tests.support.paths import ELF, EMU, require

URLS = {"snailsim": "snailsim://", "avrsim": f"avrsim://{ELF}?emu={EMU}",
        "uno": f"avrsim://{ELF}?emu={EMU}&board=uno"}
KINDS = tuple(URLS)
EMULATED = ("avrsim", "uno")   # the kinds that run the real firmware (pulses measured on the pins)


class Board:
    """An open device with raw-frame access, for tests that must see exactly what crosses the link."""

    def __init__(self, kind, port):
        self.kind = kind
        self.port = port
        self.observer = port.observer
        self.dev = BoardClient(port, observer=port.observer)
        self.info = self.dev.connect()
        self.decoder = FrameDecoder()
        self.seq = 0x40

    def next_seq(self):
        self.seq = (self.seq + 1) & 0xFF
        return self.seq

    def send(self, data):
        self.port.write(data)

    def frames(self, want=1, timeout_s=0.3):
        """The frames the device sends within timeout_s of device time (stops early at `want`)."""
        out, waited = [], 0.0
        self.port.timeout = 0.02
        while len(out) < want and waited < timeout_s:
            data = self.port.read(256)
            if not data:
                waited += 0.02
            out += self.decoder.feed(data)
        return out

    def raw(self, msg, payload=b"", seq=None):
        """Send one frame; its single reply frame (asserts exactly one arrives)."""
        seq = self.next_seq() if seq is None else seq
        self.send(encode_frame(seq, msg, payload))
        replies = self.frames()
        assert len(replies) == 1, f"{self.kind}: expected one reply to msg {msg}, got {replies}"
        return replies[0]

    def call(self, msg, **fields):
        """(status, fields) of one request sent as a raw frame."""
        reply = self.raw(msg, pack_request(msg, **fields))
        assert reply.crc_ok and reply.msg == msg | P.REPLY_FLAG
        return unpack_reply(msg, reply.payload)

    def status(self):
        return self.dev.status()

    def lag(self, held=None):
        """Where START's first frame falls among the pulses measured from just before it (see align)."""
        return lag_of(self.kind, held)

    def sleep(self, seconds):
        self.observer.sleep(seconds)

    def mark_pulses(self):
        """Forget the pulses seen so far."""
        self.observer.clear_pulses()

    def pulses(self):
        """[(ch0, ch1)] ticks of each frame since power-up or mark_pulses() (on avrsim: measured on the pins)."""
        return [tuple(int(x) for x in row) for row in self.observer.pulses()]


# Where START's first frame falls among the pulses measured from just before START, per board: measured[i + lag]
# is the frame i after START. From IDLE, snailsim:// shows it first (0); simavr applies an OCR write at once,
# one frame earlier than the hardware, so the frame in which the outputs switch on shows no pulse and the next
# one already shows the second setpoint (-1). From held pulses (HOLD), the frames already in flight still show
# them: one on snailsim://, two on the firmware, whose player runs a frame ahead of its pins.
LAG_FROM_IDLE = {"snailsim": 0, "avrsim": -1, "uno": -1}
LAG_FROM_HELD = {"snailsim": 1, "avrsim": 2, "uno": 2}


def lag_of(kind, held=None):
    """The board's lag (align) for a START from IDLE, or from `held` pulses."""
    return (LAG_FROM_IDLE if held is None else LAG_FROM_HELD)[kind]


def align(measured, predicted, lag, held=None):
    """Assert measured[i + lag] == predicted[i] for every predicted frame (frames after START; with lag -1 the
    first has no pulse to compare) and that the `lag` frames before START's first show the `held` pulses;
    returns the lag."""
    predicted = [tuple(int(x) for x in p) for p in predicted]
    measured = [tuple(p) for p in measured]
    skip = max(0, -lag)
    assert len(measured) >= lag + len(predicted), f"{len(measured)} frames measured, {lag + len(predicted)} wanted"
    assert all(p == tuple(held or (0, 0)) for p in measured[:max(lag, 0)]), measured[:lag]
    shown = measured[lag + skip:lag + len(predicted)]
    if shown != predicted[skip:]:
        first_bad = next(i for i, (m, p) in enumerate(zip(shown, predicted[skip:])) if m != p) + skip
        raise AssertionError(f"pulses differ from the prediction at frame {first_bad} after START (lag {lag}): "
                             f"measured {shown[first_bad - skip:first_bad - skip + 4]}..., "
                             f"predicted {predicted[first_bad:first_bad + 4]}...")
    return lag


def open_board(kind, eeprom=None):
    """The open port of a fresh (just powered-up) board; `eeprom`: its EEPROM image file."""
    if kind in EMULATED:
        require(ELF, "firmware")
        require(EMU, "harness")
    sep = "&" if "?" in URLS[kind] else "?"
    url = URLS[kind] + (f"{sep}eeprom={eeprom}" if eeprom else "")
    return serial.serial_for_url(url, baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S)


@contextlib.contextmanager
def opened_board(kind, eeprom=None):
    """A Board on a fresh port, closed afterwards."""
    port = open_board(kind, eeprom)
    try:
        yield Board(kind, port)
    finally:
        port.close()


class EmulatedUno:
    """`snail-emu --uno --realtime` behind a plain pty, as a user's UNO on /dev/ttyACM0: its flash empty (0xFF)
    unless `elf` is given; avrdude and the CLI open `pty` like any port, and each open resets it."""

    def __init__(self, elf=None, *flags):
        require(EMU, "harness")
        args = [str(EMU), "--uno", "--realtime", *flags] + ([str(elf)] if elf else [])
        self.proc = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, bufsize=1)
        self.lines = queue.Queue()
        word, self.pty = self.proc.stdout.readline().split()
        assert word == "PTY", word
        threading.Thread(target=self._read, daemon=True).start()
        self.events = []   # (word, rest) of its RESET and BOOT lines, as they came

    def _read(self):
        for line in self.proc.stdout:
            self.lines.put(line.split(maxsplit=1))

    def _drain(self):
        while not self.lines.empty():
            word, *rest = self.lines.get()
            self.events.append((word, rest[0].strip() if rest else ""))

    def ask(self, command, expect, timeout_s=10.0):
        """Send one control line; the rest of its reply line starting with `expect`."""
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()
        while True:
            word, *rest = self.lines.get(timeout=timeout_s)
            rest = rest[0].strip() if rest else ""
            if word == expect:
                self._drain()
                return rest
            self.events.append((word, rest))

    def app_flash(self):
        """(CRC-32, bytes used) of the flash below the boot section."""
        crc, used = self.ask("FLASH", "FLASH").split()
        return int(crc, 16), int(used)

    def resets(self):
        """The reasons of the resets so far (power-on, external, watchdog), oldest first."""
        self.ask("NOW", "AT")
        return [rest.split()[1] for word, rest in self.events if word == "RESET"]

    def close(self):
        if self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(timeout=30)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
