"""Property tests of the simulated board (snailsim://) under arbitrary bytes and random frame sequences.

Tables the test uploads correctly ("good") keep every limit at or below 3000 ticks; the uploads
meant to be refused ("bad": wrong CRC-32, a changed chunk, a missing chunk, a sample above 40000)
sit at 3001 ticks and above. So a pulse above 3000 means the board played a table it should have
refused, whatever the samples say. The oracle only uses what this test sent and zlib.crc32.
"""
import struct
import zlib

from hypothesis import HealthCheck, event, given, settings, strategies as st

from tests.support import simboard as simhelp
from snailctl.wire import messages
from snailctl.wire import defs as P
from snailctl.wire.codec import FrameDecoder, encode_frame
from snailctl.wire.defs import Msg, State, Status

SETTINGS = settings(max_examples=200, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
GOOD_TOP = 3000
EEPROM_WAIT_S = {Msg.SAVE: 4.0, Msg.FORGET: 0.5}  # 1 KB at 3.3 ms a byte, at most
BAD_KINDS = ("crc", "changed_chunk", "missing_chunk", "big_sample")


@st.composite
def tables(draw, good):
    """(header bytes, body bytes) of a valid header; limits below or above GOOD_TOP."""
    n = draw(st.integers(2, 16))
    wrap = n << 24
    step = draw(st.integers(-(-wrap // 65535), wrap // 2))
    lo_range = (1000, GOOD_TOP) if good else (GOOD_TOP + 1, 5000)
    limits = []
    for _ in range(2):
        lo, home, hi = sorted(draw(st.lists(st.integers(*lo_range), min_size=3, max_size=3)))
        limits += [lo, hi, home]
    header = struct.pack(P.TABLE_HEADER_STRUCT, P.TABLE_FORMAT, n, step, draw(st.integers(1, 50)), *limits)
    samples = draw(st.lists(st.integers(0, 40000), min_size=2 * n, max_size=2 * n))
    return header, struct.pack(f"<{2 * n}H", *samples)


upload_action = st.tuples(st.just("upload"), tables(good=True))
start_action = st.tuples(st.just("start"), st.integers(0, 3))
sleep_action = st.tuples(st.just("sleep"), st.integers(0, 150))  # player frames
play_action = st.tuples(st.just("play"), upload_action, start_action, sleep_action)
actions = st.one_of(  # uploads, starts and sleeps weighted up so that tables get played
    play_action, upload_action, start_action, start_action, sleep_action, sleep_action,
    st.tuples(st.just("bad_upload"), tables(good=False), st.sampled_from(BAD_KINDS)),
    st.tuples(st.just("stop")),
    st.tuples(st.just("status")),
    st.tuples(st.just("frame"), st.integers(0, 255), st.integers(0, 255), st.binary(max_size=P.PAYLOAD_MAX)),
    st.tuples(st.just("garbage"), st.binary(max_size=90)),
    st.tuples(st.just("save"), st.integers(0, 2), st.integers(0, 2**32 - 1)),
    st.tuples(st.just("forget")),
    st.tuples(st.just("release")),
)


class Host:
    """Sends frames with fresh seqs and checks every reply frame the board sends back."""

    def __init__(self, port):
        self.port = port
        self.decoder = FrameDecoder()
        self.seq = 0
        self.in_use_crc = 0       # CRC-32 of the last good table the board said it committed
        self.good_crcs = set()    # CRC-32s of the good tables sent whole and right
        self.dirty = False        # bytes after the last delimiter sent may be half a frame
        self.saved = (0, 0)       # (saved_crc32, autorun) the board must report
        self.limits = {}          # CRC-32 of a good table -> ((ch0 min, max), (ch1 min, max)) ticks

    def send_wire(self, wire, wait_s=0.0):
        self.port.write(wire)
        self.port.sleep(wait_s)
        out = []
        while True:
            data = self.port.read(256)
            if not data:
                break
            out += self.decoder.feed(data)
        assert self.decoder.crc_errors == 0 and self.decoder.resyncs == 0  # the board's frames are sound
        for f in out:
            assert len(encode_frame(f.seq, f.msg, f.payload)) <= P.FRAME_WIRE_MAX
            if f.msg == messages.reply_msg(Msg.COMMIT) and f.payload[:1] == bytes([Status.OK]):
                crc = struct.unpack("<I", f.payload[1:5])[0]
                assert crc in self.good_crcs  # only a table sent whole with its right CRC-32
                self.in_use_crc = crc
        return out

    def ask(self, msg, payload=b""):
        """(status, fields) of a request with a fresh seq: exactly one reply, to it."""
        seq, self.seq = self.seq, (self.seq + 1) & 0xFF
        replies = self.send_wire(encode_frame(seq, msg, payload), EEPROM_WAIT_S.get(msg, 0.0))
        # After garbage, the request's leading 0x00 may end one garbage frame: one more reply.
        assert len(replies) <= (2 if self.dirty else 1)
        self.dirty = False
        assert (replies[-1].seq, replies[-1].msg) == (seq, messages.reply_msg(msg))
        return messages.unpack_reply(msg, replies[-1].payload)

    def upload(self, header, body, crc):
        status, fields = self.ask(Msg.BEGIN, struct.pack("<I", crc) + header)
        assert status == Status.OK
        chunks = [body[i:i + P.CHUNK_DATA_MAX] for i in range(0, len(body), P.CHUNK_DATA_MAX)]
        assert fields["chunks"] == len(chunks)
        return chunks

    def status(self):
        status, fields = self.ask(Msg.STATUS)
        assert status == Status.OK
        assert fields["table_crc32"] == self.in_use_crc
        if self.saved is not None:
            assert (fields["saved_crc32"], fields["autorun"]) == self.saved
        return fields


def run_action(host, action):
    kind = action[0]
    if kind == "play":
        for step in action[1:]:
            run_action(host, step)
        return
    if kind == "upload":
        header, body = action[1]
        crc = zlib.crc32(header + body)
        host.good_crcs.add(crc)
        lim = struct.unpack(P.TABLE_HEADER_STRUCT, header)[4:]
        host.limits[crc] = ((lim[0], lim[1]), (lim[3], lim[4]))
        for i, chunk in enumerate(host.upload(header, body, crc)):
            assert host.ask(Msg.CHUNK, struct.pack("<H", i) + chunk)[0] == Status.OK
        before = host.in_use_crc
        busy = host.status()["state"] in (State.RAMP, State.RUN)  # RUN may end before the COMMIT
        status, _ = host.ask(Msg.COMMIT)
        assert status in ((Status.BUSY, Status.OK) if busy else (Status.OK,))
        assert host.status()["table_crc32"] == (crc if status == Status.OK else before)
    elif kind == "bad_upload":
        (header, body), how = action[1], action[2]
        if how == "big_sample":
            body = struct.pack("<H", 40001) + body[2:]
        crc = zlib.crc32(header + body) ^ (1 if how == "crc" else 0)
        chunks = host.upload(header, body, crc)
        if how == "changed_chunk":
            chunks[-1] = bytes([chunks[-1][0] ^ 0x01]) + chunks[-1][1:]
        for i, chunk in enumerate(chunks[:-1] if how == "missing_chunk" else chunks):
            assert host.ask(Msg.CHUNK, struct.pack("<H", i) + chunk)[0] == Status.OK
        before = host.in_use_crc
        assert host.ask(Msg.COMMIT)[0] != Status.OK
        assert host.status()["table_crc32"] == before
    elif kind == "start":
        before = host.status()
        busy = before["state"] in (State.RAMP, State.RUN)  # RUN may end before the START
        status, _ = host.ask(Msg.START, struct.pack("<I", action[1]))
        if host.in_use_crc == 0:
            assert status == Status.NO_TABLE
        elif busy:
            assert status in (Status.BUSY, Status.OK, Status.HELD_OUTSIDE)
        else:  # IDLE: position unknown, the ramp starts at home; HOLD: it must start within the limits
            held = (before["ch0_ticks"], before["ch1_ticks"])
            outside = before["state"] == State.HOLD and any(
                not lo <= p <= hi for p, (lo, hi) in zip(held, host.limits[host.in_use_crc]))
            assert status == (Status.HELD_OUTSIDE if outside else Status.OK)
            if outside:
                event("start refused: held outside")
    elif kind == "release":
        assert host.ask(Msg.RELEASE)[0] == Status.OK
        fields = host.status()
        assert (fields["state"], fields["ch0_ticks"], fields["ch1_ticks"]) == (State.IDLE, 0, 0)
    elif kind == "stop":
        assert host.ask(Msg.STOP)[0] == Status.OK
    elif kind == "status":
        host.status()
    elif kind == "sleep":
        host.port.sleep(action[1] * P.FRAME_US / 1e6)
    elif kind == "save":
        _, autorun, cycles = action
        status, fields = host.ask(Msg.SAVE, struct.pack("<BI", autorun, cycles))
        if host.in_use_crc == 0:
            assert status in ((Status.NO_TABLE, Status.BAD_ARG) if autorun > 1 else (Status.NO_TABLE,))
        elif autorun > 1:
            assert status == Status.BAD_ARG
        else:
            assert (status, fields["saved_crc32"]) == (Status.OK, host.in_use_crc)
            host.saved = (host.in_use_crc, autorun)
    elif kind == "forget":
        assert host.ask(Msg.FORGET)[0] == Status.OK
        host.saved = (0, 0)
    elif kind == "frame":
        _, seq, msg, payload = action
        host.send_wire(encode_frame(seq, msg, payload), EEPROM_WAIT_S.get(msg, 0.0))
        host.seq = (seq + 1) & 0xFF  # the next request must not look like a duplicate of it
        host.dirty = True
        if msg in (Msg.SAVE, Msg.FORGET):
            host.saved = None  # a random SAVE / FORGET may have changed it: stop checking
    else:
        host.send_wire(action[1])
        host.dirty = True


def check_pulses(port):
    pulses = port.pulses()
    if len(pulses):
        event("pulses played")
        assert pulses.min() >= P.TABLE_PULSE_MIN_TICKS and pulses.max() <= GOOD_TOP


@SETTINGS
@given(st.lists(actions, min_size=1, max_size=20))
def test_random_sessions_only_ever_play_verified_tables(session):
    port = simhelp.open_sim("speed=0")
    host = Host(port)
    for action in session:
        run_action(host, action)
        check_pulses(port)
    status, fields = host.ask(Msg.IDENTIFY)
    assert status == Status.OK and fields["magic"] == P.MAGIC
    host.status()


def test_test_hang_leaves_a_normal_board_answering():
    """TEST_HANG is UNKNOWN_MSG outside test builds (PROTOCOL.md); the board must not break on it."""
    host = Host(simhelp.open_sim())
    seq = host.seq
    replies = host.send_wire(encode_frame(seq, Msg.TEST_HANG))
    assert [(f.seq, f.msg, f.payload) for f in replies] in (
        [], [(seq, messages.reply_msg(Msg.TEST_HANG), bytes([Status.UNKNOWN_MSG]))])
    host.seq += 1
    if not replies:
        host.port.sleep(1.0)  # a board that hung on it must have been reset by its watchdog
    status, fields = host.ask(Msg.IDENTIFY)
    assert status == Status.OK and fields["magic"] == P.MAGIC


@SETTINGS
@given(st.binary(max_size=700), st.binary(max_size=70))
def test_arbitrary_bytes_leave_the_board_answering(noise, more):
    port = simhelp.open_sim("speed=0")
    host = Host(port)
    host.send_wire(noise)
    host.port.sleep(0.5)
    host.send_wire(more)
    host.dirty = True
    status, fields = host.ask(Msg.IDENTIFY)
    assert status == Status.OK and fields["magic"] == P.MAGIC and fields["proto_version"] == P.VERSION
    fields = host.status()
    assert fields["state"] == State.IDLE  # no table: nothing can have started
    assert len(port.pulses()) == 0
