"""The host end of the link: stop-and-wait requests with retransmission, a windowed upload, and the
board's operations.

Each request gets a new seq; a NAK, a reply with a bad CRC or a reply timeout (counted in device
time: a read that returns nothing after the port's timeout) sends the same frame again with the
same seq, up to `tries` times. An upload's CHUNKs go out go-back-N: as many unanswered as
PROTOCOL.md's window allows (the oldest, plus at most window_bytes more wire bytes); an OK for
chunk j acknowledges every chunk up to j; a NAK, BAD_CHUNK or timeout sends the window again from
the oldest unanswered chunk, each with its own seq. Waits go through the board's observer when it
has one (the virtual clocks of snailsim:// and avrsim://), else time.sleep.
"""
import logging
import time
from dataclasses import asdict, dataclass

import serial

from snailctl.board.bootloader import safe_for_optiboot
from snailctl.wire import messages
from snailctl.wire import defs as P
from snailctl.wire.codec import FrameDecoder, encode_frame
from snailctl.errors import BoardError, ProtocolError
from snailctl.wire.defs import Msg, Status

SAVE_TIMEOUT_S = round(P.EEPROM_SAVE_WRITES_MAX * P.EEPROM_BYTE_WRITE_S * 1.5 + P.REPLY_TIMEOUT_S, 1)  # 2.0 s: 3.2 s
TRIES = 30  # a 1% drop + 1% corrupt link (snailsim faults) loses ~70% of CHUNK round trips
BOOT_TIMEOUT_S = 3.0
IDENTIFY_POLL_S = 0.2
POLL_SLACK_S = 0.001          # a poll ends when less than this is left of it
_READ_BUDGET = 4 * P.FRAME_WIRE_MAX  # bytes read for one reply before giving up on it
log = logging.getLogger("snailctl.link")


def _msg_name(msg):
    try:
        return Msg(msg & ~P.REPLY_FLAG).name + (" reply" if msg & P.REPLY_FLAG else "")
    except ValueError:
        return "NAK" if msg == messages.NAK else f"msg 0x{msg:02x}"

# The seq of connect()'s IDENTIFY polls: the first whose frame an UNO's bootloader leaves alone.
CONNECT_SEQ = next(seq for seq in range(256) if safe_for_optiboot(encode_frame(seq, Msg.IDENTIFY)))


@dataclass
class LinkStats:
    """What the host saw of the link: requests, retransmissions and the damage that caused them."""

    frames: int = 0
    retransmits: int = 0
    crc_errors: int = 0
    naks: int = 0
    timeouts: int = 0
    resyncs: int = 0
    go_backs: int = 0   # times an upload sent its window again from the oldest unanswered chunk

    def as_dict(self):
        return asdict(self)


def port_name(port):
    """The port's name for sentences: its device path or URL."""
    return getattr(port, "portstr", None) or getattr(port, "port", None) or str(port)


def _checked_tries(tries):
    """`tries` if it is a number of sends (the first counts: 1 = no retransmission); ValueError if not."""
    if isinstance(tries, bool) or not isinstance(tries, int) or tries < 1:
        raise ValueError(f"tries is the number of times a frame is sent, at least 1, not {tries!r}")
    return tries


class BoardClient:
    """The host's client of one snail board behind an open pyserial port (observer: its BoardObserver, if virtual)."""

    def __init__(self, port, name=None, observer=None, tries=TRIES, reply_timeout_s=P.REPLY_TIMEOUT_S):
        self.port = port
        self.observer = observer
        self.name = name or port_name(port)
        self.tries = _checked_tries(tries)
        self.reply_timeout_s = reply_timeout_s
        self.link = LinkStats()
        self.bytes_heard = 0        # every byte read from the port, frames or not
        self.info = None
        self._decoder = FrameDecoder()
        self._seq = 0

    def sleep(self, seconds):
        """Wait on the board's clock (virtual on simulated and emulated boards)."""
        if self.observer is not None:
            self._io(self.observer.sleep, seconds)   # a virtual board that has gone is a lost link too
        else:
            time.sleep(seconds)

    # The link.
    def _io(self, call, *args):
        try:
            return call(*args)
        except serial.SerialException as e:
            raise BoardError(f"lost the link to the board on {self.name}: {e}.") from None

    def _receive(self, timeout_s):
        """The frames decoded from one read of the port: what is waiting, else what comes within timeout_s
        (damaged frames included, counted as crc_errors); None when nothing came (a timeout, counted)."""
        if self.port.timeout is None or abs(self.port.timeout - timeout_s) > POLL_SLACK_S:
            self.port.timeout = timeout_s    # (a real port's termios are set again on each change)
        data = self._io(self.port.read, max(1, self._io(lambda: self.port.in_waiting)))
        if not data:
            self.link.timeouts += 1
            return None
        self.bytes_heard += len(data)
        resyncs = self._decoder.resyncs
        frames = self._decoder.feed(data)
        self.link.resyncs += self._decoder.resyncs - resyncs
        for frame in frames:
            if not frame.crc_ok:
                self.link.crc_errors += 1
                log.debug("<- damaged frame for seq %d (bad CRC)", frame.seq)
        return frames

    def _await(self, seq, msg, timeout_s):
        """The reply frame to (seq, msg), or None on a NAK, a damaged reply or a timeout."""
        want, budget_end = messages.reply_msg(msg), self.bytes_heard + _READ_BUDGET
        while self.bytes_heard < budget_end:
            frames = self._receive(timeout_s)
            if frames is None:
                return None
            for frame in frames:
                if not frame.crc_ok:
                    return None
                if frame.msg == messages.NAK and frame.seq == seq:
                    self.link.naks += 1
                    log.debug("<- NAK seq %d", seq)
                    return None
                if frame.seq == seq and frame.msg == want:
                    log.debug("<- seq %d %s: %s", frame.seq, _msg_name(frame.msg), bytes(frame.payload).hex())
                    return frame
                log.debug("<- seq %d %s ignored (waiting for seq %d)", frame.seq, _msg_name(frame.msg), seq)
        self.link.timeouts += 1
        log.debug("   no reply to seq %d within its read budget", seq)
        return None

    def exchange(self, msg, payload=b"", tries=None, timeout_s=None):
        """Send one request until its reply arrives, at most `tries` times (default: the client's); the reply's
        raw payload (status byte first)."""
        tries = self.tries if tries is None else _checked_tries(tries)
        seq, self._seq = self._seq, (self._seq + 1) & 0xFF
        wire = encode_frame(seq, msg, payload)
        self.link.frames += 1
        for attempt in range(tries):
            if attempt:
                self.link.retransmits += 1
                log.info("retransmitting seq %d %s (try %d of %d)", seq, _msg_name(msg), attempt + 1, tries)
            log.debug("-> seq %d %s: %s", seq, _msg_name(msg), bytes(payload).hex())
            started = time.perf_counter()
            self._io(self.port.write, wire)
            frame = self._await(seq, msg, self.reply_timeout_s if timeout_s is None else timeout_s)
            if frame is not None:
                log.debug("   seq %d answered in %.1f ms (host time)", seq, (time.perf_counter() - started) * 1e3)
                return frame.payload
        raise BoardError(f"lost the link to the board on {self.name} after {tries} tries")

    def request(self, msg, allowed=(Status.OK,), timeout_s=None, **fields):
        """(status, reply fields) of one request; ProtocolError for a status not in `allowed`."""
        payload = self.exchange(msg, messages.pack_request(msg, **fields), timeout_s=timeout_s)
        try:
            status, values = messages.unpack_reply(msg, payload)
        except ValueError:
            raise ProtocolError(f"the board on {self.name} sent a malformed reply to {Msg(msg).name}") from None
        if status not in allowed:
            raise ProtocolError(f"the board on {self.name} refused {Msg(msg).name}: {P.STATUS_TEXT[status]}")
        return status, values

    # The board's operations.
    def connect(self, boot_timeout_s=BOOT_TIMEOUT_S, poll_s=IDENTIFY_POLL_S):
        """Poll IDENTIFY until the board answers or boot_timeout_s have passed on its clock; check who it is.

        An UNO resets when its port opens and its bootloader listens first: the polls are a frame that
        optiboot takes for no command (board/bootloader.py), so it leaves at once and snailfw answers
        a later poll. A board that does not reset answers the first one."""
        wire, want = encode_frame(CONNECT_SEQ, Msg.IDENTIFY), messages.reply_msg(Msg.IDENTIFY)
        self._seq = (CONNECT_SEQ + 1) & 0xFF
        self._decoder, start, heard, replies = FrameDecoder(), self._clock(), self.bytes_heard, 0
        while True:
            log.debug("-> seq %d IDENTIFY (connect poll): %s", CONNECT_SEQ, wire.hex())
            self._io(self.port.write, wire)
            poll_start = self._clock()
            while (left_s := poll_s - (self._clock() - poll_start)) > POLL_SLACK_S:
                for frame in self._receive(left_s) or ():
                    replies += frame.crc_ok and bool(frame.msg & P.REPLY_FLAG)
                    if frame.crc_ok and frame.seq == CONNECT_SEQ and frame.msg == want:
                        log.debug("<- seq %d IDENTIFY reply after %.3f s on the board's clock: %s", frame.seq,
                                  self._clock() - start, bytes(frame.payload).hex())
                        info = self._check_identity(frame.payload)
                        self.link = LinkStats(frames=1)  # the polls while the board booted are not link faults
                        return info
            if self._clock() - start >= boot_timeout_s - poll_s / 2:
                break
        got = self.bytes_heard - heard
        log.info("no IDENTIFY reply within %g s: %d bytes heard, %d frames", boot_timeout_s, got, replies)
        heard = (f"got {got} byte{'s' * (got != 1)} but no snailfw frames: another sketch, or another baud rate?"
                 if got and not replies else "is it an UNO running snailfw (`snailctl flash`)?")
        raise BoardError(f"no answer from a board on {self.name} within {boot_timeout_s:g} s: {heard}")

    def _clock(self):
        """Seconds on the board's clock (the virtual boards' own, else the host's)."""
        return self.observer.clock_s() if self.observer is not None else time.monotonic()

    def _check_identity(self, payload):
        magic = int.from_bytes(payload[1:5], "little") if len(payload) >= 5 else None
        if magic != P.MAGIC:
            raise BoardError(f"the device on {self.name} is not a snail board running snailfw "
                              f"(it did not identify itself with the magic number 0x{P.MAGIC:08x})")
        version = payload[5] if len(payload) > 5 else None
        if version is None or version < P.VERSION:
            raise ProtocolError(
                f"the board on {self.name} runs snailfw protocol v{version or 0}, older than this snailctl's "
                f"v{P.VERSION}: update its firmware with `snailctl flash`")
        if version > P.VERSION:
            raise ProtocolError(
                f"the board on {self.name} runs snailfw protocol v{version}, newer than this snailctl's "
                f"v{P.VERSION}: update snailctl, or put this snailctl's firmware on it with `snailctl flash`")
        try:
            status, self.info = messages.unpack_reply(Msg.IDENTIFY, payload)
        except ValueError:
            raise ProtocolError(f"the board on {self.name} sent a malformed reply to IDENTIFY") from None
        return self.info

    def identify(self):
        """The IDENTIFY reply fields (magic, proto_version, build_id, table_capacity, ...)."""
        return self._check_identity(self.exchange(Msg.IDENTIFY))

    def upload(self, table, progress=None, window_bytes=P.WINDOW_BYTES):
        """BEGIN, every CHUNK (windowed: `window_bytes` in flight beyond the oldest unanswered chunk,
        0 = stop-and-wait), COMMIT; the board's CRC-32 of the table, checked against the table's."""
        _, begun = self.request(Msg.BEGIN, table_crc32=table.crc32, header=table.header_bytes())
        chunks = table.chunks()
        if begun["chunks"] != len(chunks):
            raise ProtocolError(f"the board on {self.name} expects {begun['chunks']} chunks, not {len(chunks)}")
        self._send_chunks(chunks, window_bytes, progress)
        status, committed = self.request(Msg.COMMIT, allowed=tuple(Status))
        if status == Status.BUSY:
            raise BoardError(f"the board on {self.name} is playing a table: stop it first (`snailctl stop`)")
        if status not in (Status.OK, Status.CRC_MISMATCH):
            raise ProtocolError(f"the board on {self.name} refused COMMIT: {P.STATUS_TEXT[status]}")
        if committed["table_crc32"] != table.crc32:
            raise ProtocolError(f"the board on {self.name} received a table with CRC-32 "
                                f"0x{committed['table_crc32']:08x}, not 0x{table.crc32:08x}")
        return committed["table_crc32"]

    def _send_chunks(self, chunks, window_bytes, progress):
        """Go-back-N over the CHUNK frames (module docstring); returns once every chunk is acknowledged."""
        wires = []
        for index, data in enumerate(chunks):
            seq, self._seq = self._seq, (self._seq + 1) & 0xFF
            wires.append((seq, encode_frame(seq, Msg.CHUNK, messages.pack_request(Msg.CHUNK, index=index, data=data))))
        by_seq = {seq: index for index, (seq, _) in enumerate(wires)}   # 13 chunks at most: seqs are unique
        base = sent = tries = first_time = 0    # first_time: chunks sent at least once
        while base < len(wires):
            while sent < len(wires) and (sent == base or sum(len(w) for _, w in wires[base + 1:sent + 1]) <= window_bytes):
                if sent < first_time:
                    self.link.retransmits += 1
                else:
                    self.link.frames += 1
                self._io(self.port.write, wires[sent][1])
                sent += 1
                first_time = max(first_time, sent)
            frames = self._receive(self.reply_timeout_s)
            if frames is None:                      # timeout: the oldest's request or reply was lost
                tries += 1
                if tries >= self.tries:
                    raise BoardError(f"lost the link to the board on {self.name} after {tries} tries")
                sent, self.link.go_backs = base, self.link.go_backs + 1
                continue
            refused = None                          # the oldest chunk a NAK or BAD_CHUNK came back for
            for frame in frames:
                index = by_seq.get(frame.seq)
                if not frame.crc_ok or index is None or index < base:
                    continue                        # a late reply to a chunk already acknowledged
                status = frame.payload[0] if frame.payload else None
                if frame.msg == messages.reply_msg(Msg.CHUNK) and status == Status.OK:
                    base, tries = index + 1, 0      # cumulative: the device takes chunks in order only
                elif frame.msg == messages.NAK or (frame.msg == messages.reply_msg(Msg.CHUNK)
                                                   and status == Status.BAD_CHUNK):
                    self.link.naks += frame.msg == messages.NAK
                    refused = index if refused is None else min(refused, index)
                elif frame.msg == messages.reply_msg(Msg.CHUNK):
                    raise ProtocolError(f"the board on {self.name} refused CHUNK: {P.STATUS_TEXT.get(status, status)}")
            if refused is not None and refused >= base:   # not acknowledged by a later OK: send again
                tries += 1
                if tries >= self.tries:
                    raise BoardError(f"lost the link to the board on {self.name} after {tries} tries")
                sent, self.link.go_backs = base, self.link.go_backs + 1
            if progress and frames:
                progress(base, len(wires))

    def start(self, cycles):
        """Ramp to the first setpoint, then play `cycles` cycles (0 = until STOP).

        BoardError when the board holds its servos outside the table's limits (HELD_OUTSIDE) or
        is already playing (BUSY): each with the way out."""
        status, _ = self.request(Msg.START, allowed=tuple(Status), cycles=cycles)
        if status == Status.HELD_OUTSIDE:
            raise BoardError(
                f"the board on {self.name} holds its servos outside the limits of the table to play, "
                "so it refused to start: `snailctl release` lets them go limp (the next start ramps from "
                "the calibration's centre), or use a calibration whose limits include where they are")
        if status == Status.BUSY:
            raise BoardError(f"the board on {self.name} is already playing a table: stop it first (`snailctl stop`)")
        if status != Status.OK:
            raise ProtocolError(f"the board on {self.name} refused START: {P.STATUS_TEXT[status]}")

    def stop(self):
        """Hold the current pulses."""
        self.request(Msg.STOP)

    def release(self):
        """Stop sending pulses: the servos go limp, as after power-up (the next START ramps from home)."""
        self.request(Msg.RELEASE)

    def live(self, step, delay, slew):
        """LIVE: play on at phase step `step` at once, and slew L2's delay toward `delay` by at most `slew` a frame
        (2^-24 sample units; set at once when not playing). BoardError for a board without a table in use or
        firmware without LIVE, ProtocolError for a refused change (the host's checks come first: snailctl.live)."""
        status, _ = self.request(Msg.LIVE, allowed=tuple(Status), step=step, delay=delay, slew=slew)
        if status == Status.NO_TABLE:
            raise BoardError(f"the board on {self.name} has no table in use to change: upload one first")
        if status == Status.UNKNOWN_MSG:
            raise BoardError(f"the board on {self.name} runs a snailfw without live changes: update its firmware "
                             "with `snailctl flash`")
        if status != Status.OK:
            raise ProtocolError(f"the board on {self.name} refused LIVE: {P.STATUS_TEXT[status]}")

    def live_status(self):
        """The LIVE_STATUS fields: step, delay (now), delay_target, slew and pos (the tail's phase)."""
        status, fields = self.request(Msg.LIVE_STATUS, allowed=tuple(Status))
        if status == Status.UNKNOWN_MSG:
            raise BoardError(f"the board on {self.name} runs a snailfw without live changes: update its firmware "
                             "with `snailctl flash`")
        if status != Status.OK:
            raise ProtocolError(f"the board on {self.name} refused LIVE_STATUS: {P.STATUS_TEXT[status]}")
        return fields

    def feedback(self, mode, window_start=0, window_end=1, travel_um=1, event_um=1, target_um=0, gain=0,
                 step_min=0, step_max=0):
        """FEEDBACK: set the slip detector and the speed feedback (PROTOCOL.md, "Slip detection and feedback").
        BoardError for a board without a sensor (NO_IMU), without a table, or firmware without feedback;
        ProtocolError for a refused request (the host's checks come first)."""
        status, _ = self.request(Msg.FEEDBACK, allowed=tuple(Status), mode=mode, window_start=window_start,
                                 window_end=window_end, travel_um=travel_um, event_um=event_um, target_um=target_um,
                                 gain=gain, step_min=step_min, step_max=step_max)
        if status == Status.NO_IMU:
            raise BoardError(f"the board on {self.name} has no accelerometer that answers, so it cannot feel a "
                             "slip: fit an MPU-6050 to the body (docs/feedback.md) or run without --feedback")
        if status == Status.NO_TABLE:
            raise BoardError(f"the board on {self.name} has no table in use: upload one first")
        if status == Status.UNKNOWN_MSG:
            raise BoardError(f"the board on {self.name} runs a snailfw without slip feedback: update its firmware "
                             "with `snailctl flash`")
        if status != Status.OK:
            raise ProtocolError(f"the board on {self.name} refused FEEDBACK: {P.STATUS_TEXT[status]}")

    def feedback_status(self):
        """The FEEDBACK_STATUS fields: mode, imu, samples, accel, bias, cycles, last_slip_um, slip_events,
        slip_um, step."""
        status, fields = self.request(Msg.FEEDBACK_STATUS, allowed=tuple(Status))
        if status == Status.UNKNOWN_MSG:
            raise BoardError(f"the board on {self.name} runs a snailfw without slip feedback: update its firmware "
                             "with `snailctl flash`")
        if status != Status.OK:
            raise ProtocolError(f"the board on {self.name} refused FEEDBACK_STATUS: {P.STATUS_TEXT[status]}")
        return fields

    def status(self):
        """The STATUS fields: state, faults, cycles_done, frame_in_cycle, pulses, counters, table_crc32,
        saved_crc32, autorun, boot."""
        return self.request(Msg.STATUS)[1]

    def save(self, autorun, cycles, table_crc32=None, feedback=False):
        """Store the table in use in EEPROM (autorun: play `cycles` at power-up, 0 = until STOP); `feedback`:
        with the FEEDBACK parameters in use, which power-up applies (untethered walking with the feedback).

        Checks that the board read back `table_crc32` (default: the table in use's CRC-32, from
        STATUS); returns the saved CRC-32. Takes about 2 s on hardware (3.3 ms an EEPROM byte)."""
        if table_crc32 is None:
            table_crc32 = self.status()["table_crc32"]
        keep = {"feedback": 1} if feedback else {}   # left off otherwise: a board before the field takes it
        status, fields = self.request(Msg.SAVE, allowed=tuple(Status), timeout_s=SAVE_TIMEOUT_S,
                                      autorun=int(bool(autorun)), cycles=cycles, **keep)
        if feedback and status == Status.BAD_LENGTH:
            raise BoardError(f"the board on {self.name} runs a snailfw that cannot save the feedback with the table: "
                             "update its firmware with `snailctl flash`")
        if status == Status.NO_IMU:
            raise BoardError(f"the board on {self.name} has no accelerometer that answers, so the feedback cannot be "
                             "saved: fit an MPU-6050 to the body (docs/feedback.md) or save without --feedback")
        if status == Status.BAD_FEEDBACK:
            raise BoardError(f"the board on {self.name} has no feedback in use to save: send it first (run --feedback)")
        if status == Status.NO_TABLE:
            raise BoardError(f"the board on {self.name} has no table in use to save: upload one first")
        if status == Status.EEPROM_FAIL:
            raise BoardError(f"the board on {self.name} could not save the table: its EEPROM read back "
                              f"CRC-32 0x{fields['saved_crc32']:08x}, not 0x{table_crc32:08x} (worn EEPROM?)")
        if status != Status.OK:
            raise ProtocolError(f"the board on {self.name} refused SAVE: {P.STATUS_TEXT[status]}")
        if fields["saved_crc32"] != table_crc32:
            raise ProtocolError(f"the board on {self.name} saved a table with CRC-32 "
                                f"0x{fields['saved_crc32']:08x}, not 0x{table_crc32:08x}")
        return fields["saved_crc32"]

    def forget(self):
        """Invalidate the saved table: the board boots with no table from now on."""
        self.request(Msg.FORGET)
