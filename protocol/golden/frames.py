"""The records of protocol/vectors/frames.vec: CRC and COBS checks, every message's frames, streams, EEPROM.

Written with the other vectors by `make generate` (protocol/generate.py); the firmware's C++
tests and the host tests read the file. Record names are stable: add records, do not rename them.
"""
from snailctl.gait.schedule import Gait
from snailctl.table import build, calibration
from snailctl.wire import messages
from snailctl.wire.codec import FrameDecoder, cobs_encode, crc16, crc32, encode_frame
from snailctl.wire.defs import FB_MODE_ADAPT, FB_MODE_DETECT, MAGIC, VERSION, Boot, Fault, Imu, Msg, State, Status

from golden import eeprom_images

from golden.tables import HEADER


def default_table():
    """The default gait's table (cosine-line, T = 10 s, phi = T/2, default calibration)."""
    return build.build_table(Gait("cosine-line"), calibration.DEFAULT)


def _frames():
    """(name, seq, msg, payload) of every frame record."""
    t = default_table()
    chunks = t.chunks()
    req, rep = messages.pack_request, messages.pack_reply
    R = {m: messages.reply_msg(m) for m in Msg}
    identify = dict(magic=MAGIC, proto_version=VERSION, build_id=0x1A2B3C4D, table_capacity=144,
                    table_max_bytes=596, tick_ns=500, frame_us=20000, baud=115200, chunk_data_max=48, channels=2,
                    sensors=1)
    status = dict(state=int(State.RUN), faults=0, cycles_done=3, frame_in_cycle=412, ch0_ticks=3517,
                  ch1_ticks=2246, frames_ok=61, crc_errors=2, resyncs=1, duplicates=1, table_crc32=t.crc32,
                  saved_crc32=0, autorun=0, boot=int(Boot.NONE), imu=int(Imu.OK), slip_events=3,
                  slip_um=0x00012345)
    booted = dict(status, state=int(State.RAMP), faults=int(Fault.WATCHDOG), cycles_done=0, frame_in_cycle=0,
                  ch0_ticks=3000, ch1_ticks=3000, frames_ok=1, crc_errors=0, resyncs=0, duplicates=0,
                  saved_crc32=t.crc32, autorun=1, boot=int(Boot.AUTORUN), imu=int(Imu.NONE), slip_events=0,
                  slip_um=0)
    ok = Status.OK
    return [
        ("identify_request", 0, Msg.IDENTIFY, req(Msg.IDENTIFY)),
        ("identify_reply", 0, R[Msg.IDENTIFY], rep(Msg.IDENTIFY, ok, **identify)),
        ("begin_request", 1, Msg.BEGIN, req(Msg.BEGIN, table_crc32=t.crc32, header=t.header_bytes())),
        ("begin_reply", 1, R[Msg.BEGIN], rep(Msg.BEGIN, ok, chunks=len(chunks))),
        ("begin_reply_bad_header", 1, R[Msg.BEGIN], rep(Msg.BEGIN, Status.BAD_HEADER)),
        ("chunk_request", 2, Msg.CHUNK, req(Msg.CHUNK, index=0, data=chunks[0])),
        ("chunk_request_last", 13, Msg.CHUNK, req(Msg.CHUNK, index=len(chunks) - 1, data=chunks[-1])),
        ("chunk_reply", 2, R[Msg.CHUNK], rep(Msg.CHUNK, ok)),
        ("chunk_reply_bad_chunk", 2, R[Msg.CHUNK], rep(Msg.CHUNK, Status.BAD_CHUNK)),
        ("commit_request", 14, Msg.COMMIT, req(Msg.COMMIT)),
        ("commit_reply", 14, R[Msg.COMMIT], rep(Msg.COMMIT, ok, table_crc32=t.crc32)),
        ("commit_reply_crc_mismatch", 14, R[Msg.COMMIT], rep(Msg.COMMIT, Status.CRC_MISMATCH, table_crc32=0x0BADF00D)),
        ("commit_reply_busy", 14, R[Msg.COMMIT], rep(Msg.COMMIT, Status.BUSY, table_crc32=0)),
        ("start_request", 15, Msg.START, req(Msg.START, cycles=1)),
        ("start_request_endless", 15, Msg.START, req(Msg.START, cycles=0)),
        ("start_reply", 15, R[Msg.START], rep(Msg.START, ok)),
        ("start_reply_no_table", 15, R[Msg.START], rep(Msg.START, Status.NO_TABLE)),
        ("start_reply_held_outside", 15, R[Msg.START], rep(Msg.START, Status.HELD_OUTSIDE)),
        ("stop_request", 16, Msg.STOP, req(Msg.STOP)),
        ("stop_reply", 16, R[Msg.STOP], rep(Msg.STOP, ok)),
        ("status_request", 255, Msg.STATUS, req(Msg.STATUS)),
        ("status_reply", 255, R[Msg.STATUS], rep(Msg.STATUS, ok, **status)),
        ("status_reply_autorun_after_watchdog", 254, R[Msg.STATUS], rep(Msg.STATUS, ok, **booted)),
        ("save_request", 20, Msg.SAVE, req(Msg.SAVE, autorun=1, cycles=0)),
        ("save_request_no_autorun", 20, Msg.SAVE, req(Msg.SAVE, autorun=0, cycles=0)),
        ("save_request_cycles", 20, Msg.SAVE, req(Msg.SAVE, autorun=1, cycles=0x01020304)),
        ("save_reply", 20, R[Msg.SAVE], rep(Msg.SAVE, ok, saved_crc32=t.crc32)),
        ("save_reply_no_table", 20, R[Msg.SAVE], rep(Msg.SAVE, Status.NO_TABLE, saved_crc32=0)),
        ("save_reply_bad_arg", 20, R[Msg.SAVE], rep(Msg.SAVE, Status.BAD_ARG, saved_crc32=0)),
        ("save_reply_eeprom_fail", 20, R[Msg.SAVE], rep(Msg.SAVE, Status.EEPROM_FAIL, saved_crc32=0x0BADF00D)),
        ("forget_request", 21, Msg.FORGET, req(Msg.FORGET)),
        ("forget_reply", 21, R[Msg.FORGET], rep(Msg.FORGET, ok)),
        ("release_request", 23, Msg.RELEASE, req(Msg.RELEASE)),
        ("release_reply", 23, R[Msg.RELEASE], rep(Msg.RELEASE, ok)),
        ("live_request", 24, Msg.LIVE, req(Msg.LIVE, step=t.step * 2, delay=t.wrap // 2, slew=0x00ABCDEF)),
        ("live_reply", 24, R[Msg.LIVE], rep(Msg.LIVE, ok)),
        ("live_reply_bad_live", 24, R[Msg.LIVE], rep(Msg.LIVE, Status.BAD_LIVE)),
        ("live_reply_no_table", 24, R[Msg.LIVE], rep(Msg.LIVE, Status.NO_TABLE)),
        ("live_status_request", 25, Msg.LIVE_STATUS, req(Msg.LIVE_STATUS)),
        ("live_status_reply", 25, R[Msg.LIVE_STATUS], rep(Msg.LIVE_STATUS, ok, step=t.step, delay=0x01234567,
                                                          delay_target=t.wrap // 2, slew=0x00ABCDEF, pos=0x7F000001)),
        ("feedback_request", 26, Msg.FEEDBACK, req(Msg.FEEDBACK, mode=FB_MODE_ADAPT, window_start=0x5555,
                                                    window_end=0xAAAB, travel_um=58000, event_um=3000, target_um=300,
                                                    gain=1311, step_min=t.step // 2, step_max=t.step * 2)),
        ("feedback_request_backward", 26, Msg.FEEDBACK, req(Msg.FEEDBACK, mode=FB_MODE_DETECT, window_start=0xF000,
                                                             window_end=0x1000, travel_um=-41250, event_um=1,
                                                             target_um=0, gain=0, step_min=t.step, step_max=t.step)),
        ("feedback_reply", 26, R[Msg.FEEDBACK], rep(Msg.FEEDBACK, ok)),
        ("feedback_reply_no_imu", 26, R[Msg.FEEDBACK], rep(Msg.FEEDBACK, Status.NO_IMU)),
        ("feedback_reply_bad_feedback", 26, R[Msg.FEEDBACK], rep(Msg.FEEDBACK, Status.BAD_FEEDBACK)),
        ("feedback_status_request", 27, Msg.FEEDBACK_STATUS, req(Msg.FEEDBACK_STATUS)),
        ("feedback_status_reply", 27, R[Msg.FEEDBACK_STATUS], rep(Msg.FEEDBACK_STATUS, ok, mode=FB_MODE_ADAPT,
                                                                  imu=int(Imu.OK), samples=0x00C0FFEE, accel=-1234,
                                                                  bias=87, cycles=40, last_slip_um=-512,
                                                                  slip_events=2, slip_um=4321, step=t.step)),
        ("test_hang_request", 22, Msg.TEST_HANG, req(Msg.TEST_HANG)),
        ("test_hang_reply_unknown", 22, R[Msg.TEST_HANG], rep(Msg.TEST_HANG, Status.UNKNOWN_MSG)),
        ("unknown_reply", 17, messages.reply_msg(0x55), bytes([Status.UNKNOWN_MSG])),
        ("bad_length_reply", 18, R[Msg.START], rep(Msg.START, Status.BAD_LENGTH)),
        ("nak", 7, messages.NAK, messages.nak_payload()),
        ("largest_frame", 19, Msg.CHUNK, req(Msg.CHUNK, index=0x0100, data=bytes(range(1, 56)))),
    ]


def _wire(frames, name):
    seq, msg, payload = frames[name]
    return encode_frame(seq, msg, payload)


def _corrupt(wire):
    """The frame with one payload byte changed (still valid COBS, so it fails only its CRC)."""
    damaged = bytearray(wire)
    damaged[4] = damaged[4] ^ 0x10 or 0x01
    return bytes(damaged)


def _streams(frames):
    """(name, wire, good frame names) of every stream record; the counts come from the decoder."""
    w = lambda name: _wire(frames, name)  # noqa: E731
    largest = w("largest_frame")
    overlong = largest[:-1] + b"\x55" + b"\x00"  # 63 COBS bytes: one too many
    return [
        ("garbage_then_frame", bytes.fromhex("deadbeef") + w("identify_request"), ["identify_request"]),
        ("corrupt_then_good", _corrupt(w("status_request")) + w("stop_request"), ["stop_request"]),
        ("overlong_then_good", b"\x00" + b"\x55" * 70 + w("start_request"), ["start_request"]),
        ("largest_then_overlong", largest + overlong + w("commit_request"), ["largest_frame", "commit_request"]),
        ("back_to_back", w("start_request") + w("stop_request"), ["start_request", "stop_request"]),
        ("shared_delimiter", w("begin_request") + w("chunk_request")[1:], ["begin_request", "chunk_request"]),
        ("empty_frames_ignored", b"\x00\x00\x00" + w("status_request"), ["status_request"]),
        ("too_short_then_good", bytes.fromhex("00020100") + w("identify_request"), ["identify_request"]),
        ("replies_with_nak", w("nak") + w("chunk_reply") + w("commit_reply"), ["nak", "chunk_reply", "commit_reply"]),
    ]


def _cobs_cases():
    return [b"", b"\x00", b"\x00\x00", b"\x11\x22\x00\x33", b"\x11\x22\x33\x44", b"\x11\x00\x00\x00",
            bytes(range(1, 62)), bytes(range(0, 61)), b"\x01" * 30 + b"\x00" + b"\x02" * 30]


def frame_records():
    """The lines of frames.vec."""
    t = default_table()
    frames = {name: (seq, int(msg), payload) for name, seq, msg, payload in _frames()}
    lines = [HEADER, "# check values, then a frame of every request and reply, then byte streams"]
    for data in (b"", b"123456789", bytes([1, 0x81, 0])):
        lines.append(f"crc16 data={data.hex()} value={crc16(data):04x}")
    for data in (b"", b"123456789", t.to_bytes()):
        lines.append(f"crc32 data={data.hex()} value={crc32(data):08x}")
    for raw in _cobs_cases():
        lines.append(f"cobs raw={raw.hex()} enc={cobs_encode(raw).hex()}")
    for name, (seq, msg, payload) in frames.items():
        lines.append(f"frame name={name} seq={seq} msg={msg} payload={payload.hex()} "
                     f"wire={encode_frame(seq, msg, payload).hex()}")
    for name, wire, good in _streams(frames):
        decoder = FrameDecoder()
        got = [(f.seq, f.msg, f.payload) for f in decoder.feed(wire) if f.crc_ok]
        if got != [frames[g] for g in good]:
            raise AssertionError(f"stream {name} does not decode to {good}")
        lines.append(f"stream name={name} wire={wire.hex()} frames={','.join(good)} "
                     f"crc_errors={decoder.crc_errors} resyncs={decoder.resyncs}")
    lines += eeprom_images.records(t)
    return lines


if __name__ == "__main__":
    print("\n".join(frame_records()))
