"""The EEPROM records of protocol/vectors/frames.vec: saved records, SAVE/FORGET write lists, power-up verdicts.

    eeprom        name=<n> table=<hex> autorun=0|1 cycles=<dec> record=<hex>
                  # the 16 record bytes (0..15) stored before the table, which sits at byte 16
    eeprom_save   name=<n> from=erased|<eeprom name> to=<eeprom name> writes=<addr>:<hex2>,...
                  # SAVE's byte writes in order, unchanged bytes skipped
    eeprom_forget name=<n> from=<eeprom name> writes=<addr>:<hex2>,...
    eeprom_boot   name=<n> image=<hex> boot=<dec> saved_crc32=<hex8> autorun=0|1 cycles=<dec>
                  # a 1024-byte image (given up to its last non-ff byte; the rest is ff) and what
                  # power-up makes of it (the feedback_* images: records of version_feedback, SAVE
                  # having kept FEEDBACK's parameters in the block after the table)
"""
import struct

from snailctl.wire import defs as P
from snailctl.wire import eeprom as wire_eeprom
from snailctl.wire.codec import crc16, crc32
from snailctl.wire.messages import pack_request
from snailctl.wire.defs import Msg
from snailctl.wire.table import Table

# FEEDBACK's request bytes a SAVE keeps: detect, the window over the cycle's second quarter, 5 mm.
FEEDBACK_KEPT = pack_request(Msg.FEEDBACK, mode=P.FB_MODE_DETECT, window_start=0x4000, window_end=0x8000,
                             travel_um=5000, event_um=500, target_um=0, gain=0, step_min=0, step_max=0)


def small_table(**changes):
    """A 2-sample table (100-frame cycle) for short records; `changes` override its fields."""
    fields = dict(step=(2 << 24) // 100, ramp_ticks=20, min_ticks=(1600, 1600), max_ticks=(4400, 4400),
                  home_ticks=(3000, 3000), ch0=(24000, 25000), ch1=(23000, 22000))
    fields.update(changes)
    return Table(**fields)


def image(table_bytes, version=P.EEPROM_VERSION, flags=0, cycles=0, length=None, table_crc32=None, magic=None):
    """An image holding a record with the given fields; both CRCs are right unless a field is forced."""
    length = len(table_bytes) if length is None else length
    table_crc32 = crc32(table_bytes[:length]) if table_crc32 is None else table_crc32
    head = struct.pack("<BBBBIHI", wire_eeprom.MAGIC, version, flags, 0, cycles, length, table_crc32)
    head += struct.pack("<H", crc16(head))
    out = bytearray(wire_eeprom.ERASED)
    out[:len(head)] = head
    out[wire_eeprom.TABLE_OFFSET:wire_eeprom.TABLE_OFFSET + len(table_bytes)] = table_bytes
    if magic is not None:
        out[0] = magic
    return bytes(out)


def _writes(writes):
    return ",".join(f"{a}:{v:02x}" for a, v in writes)


def _trimmed(img):
    return bytes(img).rstrip(b"\xff").hex()


def _records_of(default):
    """{name: (table, autorun, cycles)} of the eeprom records."""
    return {
        "default_autorun": (default, True, 0),
        "small_loaded": (small_table(), False, 0),
        "small_autorun_7": (small_table(), True, 7),
        "small_other_samples": (small_table(ch0=(26000, 24000)), False, 0),
    }


def _boot_cases(images, recs):
    small = small_table().to_bytes()
    ramp0 = small_table(ramp_ticks=0).to_bytes()
    big = small_table(ch0=(40001, 24000)).to_bytes()
    limits = small_table(home_ticks=(1500, 3000)).to_bytes()
    cut = wire_eeprom.save_writes(images["small_loaded"], *recs["small_other_samples"])
    feedback = wire_eeprom.apply(wire_eeprom.ERASED, wire_eeprom.save_writes(wire_eeprom.ERASED, small_table(), True, 3,
                                                                            FEEDBACK_KEPT))
    block_at = wire_eeprom.TABLE_OFFSET + len(small)
    return [
        ("erased", wire_eeprom.ERASED),
        ("default_autorun", images["default_autorun"]),
        ("small_loaded", images["small_loaded"]),
        ("small_autorun_7", images["small_autorun_7"]),
        ("forgotten", wire_eeprom.apply(images["small_loaded"], wire_eeprom.forget_writes(images["small_loaded"]))),
        ("magic_zeroed", image(small, magic=0x00)),
        ("bad_version", image(small, version=3)),
        ("feedback_kept", feedback),
        ("feedback_block_crc_wrong", wire_eeprom.apply(feedback, [(block_at + 3, feedback[block_at + 3] ^ 0x01)])),
        ("feedback_block_cut", wire_eeprom.apply(feedback, [(block_at + i, 0xFF) for i in range(20, 25)])),
        ("feedback_version_without_block", image(small, version=P.EEPROM_VERSION_FEEDBACK)),
        ("bad_record_crc", wire_eeprom.apply(image(small), [(4, 0x01)])),
        ("bad_table_crc", wire_eeprom.apply(image(small), [(wire_eeprom.TABLE_OFFSET + 20, small[20] ^ 0x01)])),
        ("bad_length", image(small, length=len(small) + 1)),
        ("length_past_the_end", image(bytes(small[:1]) + bytes([250]) + small[2:], length=20 + 4 * 250)),
        ("bad_header_ramp_0", image(ramp0)),
        ("bad_limits", image(limits)),
        ("sample_above_40000", image(big)),
        ("cut_before_the_magic", wire_eeprom.apply(images["small_loaded"], cut[:-1])),
        ("cut_after_clearing", wire_eeprom.apply(images["small_loaded"], cut[:1])),
    ]


def records(default):
    """The EEPROM lines of frames.vec; `default` is the default gait's table."""
    lines = ["# EEPROM records (snailctl.wire.eeprom): record bytes, SAVE and FORGET writes, power-up"]
    recs = _records_of(default)
    images = {}
    for name, (table, autorun, cycles) in recs.items():
        data = table.to_bytes()
        images[name] = wire_eeprom.apply(wire_eeprom.ERASED, wire_eeprom.save_writes(wire_eeprom.ERASED, table, autorun, cycles))
        record = wire_eeprom.record_bytes(table, autorun, cycles)[:wire_eeprom.RECORD_SIZE]
        lines.append(f"eeprom name={name} table={data.hex()} autorun={int(autorun)} cycles={cycles} "
                     f"record={record.hex()}")
    saves = [("erased_to_default", None, "default_autorun"), ("default_to_small", "default_autorun", "small_loaded"),
             ("small_to_autorun_7", "small_loaded", "small_autorun_7"),
             ("autorun_7_again", "small_autorun_7", "small_autorun_7"),
             ("small_to_other_samples", "small_loaded", "small_other_samples")]
    for name, before, after in saves:
        old = wire_eeprom.ERASED if before is None else images[before]
        writes = wire_eeprom.save_writes(old, *recs[after])
        size = len(wire_eeprom.record_bytes(*recs[after]))
        if wire_eeprom.apply(old, writes)[:size] != images[after][:size]:
            raise AssertionError(f"eeprom_save {name} does not give the record {after}")
        lines.append(f"eeprom_save name={name} from={before or 'erased'} to={after} writes={_writes(writes)}")
    lines.append(f"eeprom_forget name=forget_small from=small_loaded "
                 f"writes={_writes(wire_eeprom.forget_writes(images['small_loaded']))}")
    for name, img in _boot_cases(images, recs):
        b = wire_eeprom.boot(img)
        lines.append(f"eeprom_boot name={name} image={_trimmed(img)} boot={int(b.boot)} "
                     f"saved_crc32={b.saved_crc32:08x} autorun={int(b.autorun)} cycles={b.cycles}")
    return lines
