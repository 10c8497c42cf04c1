"""The simulated device's message dispatcher: the semantics of PROTOCOL.md, as the firmware has them.

Upload into a staging table (BEGIN, CHUNK, COMMIT), swap it in only when its CRC-32 and samples
check out and nothing is playing; START, STOP, RELEASE, LIVE (a new step and L2 delay while playing) and STATUS drive the player;
FEEDBACK and FEEDBACK_STATUS the slip detector (simboard.feedback); SAVE and FORGET write
the EEPROM record (snailctl.wire.eeprom) and power-up reads it (boot()). TEST_HANG hangs the device (its
watchdog resets it) only with test hooks on, as a SNAILFW_TEST_HOOKS build; else UNKNOWN_MSG.
"""
from snailctl.simboard.feedback import SlipFeedback
from snailctl.wire import eeprom as record
from snailctl.wire import messages, table as tbl
from snailctl.wire import defs as P
from snailctl.wire.codec import crc32
from snailctl.wire.defs import Boot, Imu, Msg, Status

HANG = object()   # handle()'s status for a request that hangs the device: no reply, a watchdog reset


def _u16(n):
    return n & 0xFFFF


class Dispatcher:
    """Executes one valid request frame at a time; `counters` is the link's (for STATUS)."""

    def __init__(self, player, counters, build_id=0, eeprom=None, test_hooks=False, imu_found=False):
        self.player = player
        self.feedback = SlipFeedback(imu_found)   # the accelerometer, the slip detector and the feedback
        self.counters = counters
        self.build_id = build_id
        self.eeprom = eeprom
        self.test_hooks = test_hooks
        self.now_ns = 0           # the device clock when the request arrived (the caller sets it)
        self.busy_until_ns = 0    # the main loop is writing the EEPROM until then
        self.table_crc32 = 0
        self.boot = Boot.NONE
        self._saved = record.Booted(Boot.NONE)
        self._uploading = False
        self._crc_declared = 0
        self._header = None
        self._body = bytearray()
        self._next_chunk = 0
        self.starts = 0

    def handle(self, msg, payload):
        """(status, reply field values) for one request; the reply packing is the caller's."""
        try:
            msg = Msg(msg)
        except ValueError:
            return Status.UNKNOWN_MSG, {}
        if msg == Msg.TEST_HANG and not self.test_hooks:
            return Status.UNKNOWN_MSG, {}
        try:
            fields = messages.unpack_request(msg, payload)
        except messages.BadLength:
            return Status.BAD_LENGTH, {}
        if msg == Msg.CHUNK and not 0 < len(fields["data"]) <= P.CHUNK_DATA_MAX:
            return Status.BAD_LENGTH, {}
        return getattr(self, "_" + msg.name.lower())(**fields)

    def _identify(self):
        return Status.OK, {
            "magic": P.MAGIC, "proto_version": P.VERSION, "build_id": self.build_id,
            "table_capacity": P.TABLE_SAMPLES_MAX,
            "table_max_bytes": P.TABLE_HEADER_SIZE + tbl.body_size(P.TABLE_SAMPLES_MAX),
            "tick_ns": P.TICK_NS, "frame_us": P.FRAME_US, "baud": P.BAUD,
            "chunk_data_max": P.CHUNK_DATA_MAX, "channels": P.TABLE_CHANNELS, "sensors": self.feedback.sensors}

    def _begin(self, table_crc32, header):
        self._uploading = False
        self._body = bytearray()
        self._next_chunk = 0
        fields = tbl.parse_header(header)
        status = tbl.check_header(fields)
        if status != Status.OK:
            return status, {}
        self._uploading = True
        self._crc_declared = table_crc32
        self._header = bytes(header)
        self._body = bytearray(tbl.body_size(fields["samples"]))
        return Status.OK, {"chunks": tbl.chunk_count(fields["samples"])}

    def _chunk_size(self, index):
        body = len(self._body)
        start = index * P.CHUNK_DATA_MAX
        return min(P.CHUNK_DATA_MAX, body - start) if 0 <= start < body else -1

    def _chunk(self, index, data):
        if not self._uploading:
            return Status.NO_UPLOAD, {}
        in_order = index == self._next_chunk or index == self._next_chunk - 1
        if not in_order or len(data) != self._chunk_size(index):
            return Status.BAD_CHUNK, {}
        start = index * P.CHUNK_DATA_MAX
        self._body[start:start + len(data)] = data
        self._next_chunk = max(self._next_chunk, index + 1)
        return Status.OK, {}

    def _commit(self):
        if not self._uploading:
            return Status.NO_UPLOAD, {"table_crc32": 0}
        self._uploading = False
        if not self.player.can_load():
            return Status.BUSY, {"table_crc32": 0}
        if self._next_chunk < tbl.chunk_count(len(self._body) // 4):
            return Status.INCOMPLETE, {"table_crc32": 0}
        data = self._header + bytes(self._body)
        crc = crc32(data)
        if crc != self._crc_declared:
            return Status.CRC_MISMATCH, {"table_crc32": crc}
        table = tbl.Table.from_bytes(data)
        if tbl.check_samples(table) != Status.OK:
            return Status.BAD_SAMPLES, {"table_crc32": crc}
        self.player.load(table)
        self.table_crc32 = crc
        self.feedback.mode = P.FB_MODE_OFF     # the window and travel were the old table's (as the firmware)
        return Status.OK, {"table_crc32": crc}

    def _start(self, cycles):
        if self.player.table is None:
            return Status.NO_TABLE, {}
        if not self.player.can_load():
            return Status.BUSY, {}
        if not self.player.held_within(self.player.table):
            return Status.HELD_OUTSIDE, {}
        self.player.start(cycles)
        self.feedback.start()
        self.starts += 1
        return Status.OK, {}

    def _stop(self):
        self.player.stop()
        return Status.OK, {}

    def _release(self):
        self.player.release()
        return Status.OK, {}

    def _live(self, step, delay, slew):
        status = tbl.check_live(self.player.table, step, delay, slew)
        if status == Status.OK:
            self.player.live(step, delay, slew)
        return status, {}

    def _live_status(self):
        p = self.player
        return Status.OK, {"step": p.step, "delay": p.delay, "delay_target": p.delay_target, "slew": p.slew,
                           "pos": p.pos}

    def _status(self):
        p, c = self.player, self.counters
        ch0, ch1 = p.pulses()
        return Status.OK, {
            "state": int(p.state), "faults": p.faults, "cycles_done": p.cycles_done & 0xFFFFFFFF,
            "frame_in_cycle": _u16(p.frame_in_cycle), "ch0_ticks": ch0, "ch1_ticks": ch1,
            "frames_ok": _u16(c.frames_ok), "crc_errors": _u16(c.crc_errors),
            "resyncs": _u16(c.resyncs), "duplicates": _u16(c.duplicates),
            "table_crc32": self.table_crc32, "saved_crc32": self._saved.saved_crc32,
            "autorun": int(self._saved.autorun), "boot": int(self.boot), "imu": int(self.feedback.imu),
            "slip_events": self.feedback.slip_events & 0xFFFF, "slip_um": min(self.feedback.slip_um, 0xFFFFFFFF)}

    def _feedback(self, **fields):
        return self.feedback.request(self.player, **fields), {}

    def feedback_frame(self, phase, reads):
        """The detector's frame work: phase (pos, samples) of a frame played in RUN, else None; its reads."""
        if phase is not None:
            self.feedback.frame(phase[0], phase[1], reads, self.player)

    def _feedback_status(self):
        return Status.OK, self.feedback.status_fields(self.player)

    # The saved table.
    def power_up(self):
        """Read the EEPROM record as the firmware does at power-up: load the table, autorun it."""
        booted = record.boot(self.eeprom.final())
        self._saved, self.boot = booted, booted.boot
        if booted.table is not None:
            self.player.load(booted.table)
            self.table_crc32 = booted.table.crc32
            kept = record.saved_feedback(self.eeprom.final())
            if kept is not None and self.feedback.imu == Imu.OK:   # without a sensor: the table alone
                self.feedback.request(self.player, **messages.unpack_request(Msg.FEEDBACK, kept))
            if booted.autorun:
                self.player.start(booted.cycles)
                self.feedback.start()
                self.starts += 1
        return booted

    def _save(self, autorun, cycles, feedback=0):
        if autorun not in (0, 1) or feedback not in (0, 1):
            return Status.BAD_ARG, {"saved_crc32": self._saved.saved_crc32}
        table = self.player.table
        if table is None:
            return Status.NO_TABLE, {"saved_crc32": self._saved.saved_crc32}
        if feedback and self.feedback.imu != Imu.OK:
            return Status.NO_IMU, {"saved_crc32": self._saved.saved_crc32}
        if feedback and self.feedback.mode == P.FB_MODE_OFF:
            return Status.BAD_FEEDBACK, {"saved_crc32": self._saved.saved_crc32}
        writes = record.save_writes(self.eeprom.final(), table, autorun, cycles,
                                    self.feedback.kept if feedback else None)
        self.busy_until_ns = self.eeprom.write(self.now_ns, writes)
        image = self.eeprom.final()
        data = table.to_bytes()
        readback = crc32(image[record.TABLE_OFFSET:record.TABLE_OFFSET + len(data)])
        saved = self._saved = record.boot(image)
        intact = (readback == self.table_crc32 == saved.saved_crc32 and saved.autorun == bool(autorun)
                  and saved.cycles == cycles)
        return (Status.OK if intact else Status.EEPROM_FAIL), {"saved_crc32": readback}

    def _forget(self):
        self.busy_until_ns = self.eeprom.write(self.now_ns, record.forget_writes(self.eeprom.final()))
        self._saved = record.boot(self.eeprom.final())
        return (Status.OK if self._saved.boot == Boot.NONE else Status.EEPROM_FAIL), {}

    def _test_hang(self):
        return HANG, {}

