"""The saved table's EEPROM record (protocol/PROTOCOL.md, "Saving a table"): its bytes, write order, boot check.

Pure functions on 1024-byte images (erased = 0xFF), byte for byte the firmware's store:
    record_bytes(table, autorun, cycles, feedback=None)   the 16-byte record header followed by the table bytes
        and, with `feedback` (FEEDBACK's 23 request bytes, kept by SAVE), the feedback block: those bytes and
        their CRC-16 (the record is then of version eeprom.version_feedback, else eeprom.version)
    save_writes(image, table, autorun, cycles, feedback=None)  the ordered (address, byte) writes of a SAVE:
        clear the magic (byte 0 := CLEARED), the table (and the feedback block) at byte 16, bytes 1..15, the
        magic last; a byte that already holds the value to write is skipped (EEPROM wear)
    forget_writes(image)                   FORGET's writes: clear the magic
    boot(image) -> Booted(boot, table, autorun, cycles)   what power-up makes of the image
    saved_feedback(image)                  the FEEDBACK request bytes a valid record of version_feedback keeps, or None
A power cut after any prefix of save_writes leaves an image that boots to the previous table or none.
"""
import struct
from typing import NamedTuple

from snailctl.wire import defs as P
from snailctl.wire.codec import crc16, crc32
from snailctl.wire.defs import Boot, Status
from snailctl.wire.table import Table, check_samples

SIZE = P.EEPROM_SIZE
MAGIC = P.EEPROM_MAGIC
CLEARED = 0xFF          # the value of a cleared magic byte (the erased state)
ERASED = bytes([0xFF]) * SIZE
TABLE_OFFSET = P.EEPROM_TABLE_OFFSET
RECORD_SIZE = struct.calcsize(P.EEPROM_RECORD_STRUCT)
CRC_SPAN = RECORD_SIZE - 2   # record_crc16 covers bytes 0..13
AUTORUN_FLAG = 0x01


class Booted(NamedTuple):
    """What power-up found: the Boot code, the table loaded (None unless LOADED/AUTORUN), autorun, cycles."""

    boot: Boot
    table: Table = None
    autorun: bool = False
    cycles: int = 0

    @property
    def saved_crc32(self):
        """STATUS.saved_crc32: the CRC-32 of the valid saved table, 0 if none."""
        return self.table.crc32 if self.table is not None else 0


FEEDBACK_BYTES = P.EEPROM_FEEDBACK_BLOCK_SIZE - 2   # FEEDBACK's request payload; its CRC-16 follows


def record_header(table_bytes, autorun, cycles, feedback=False):
    """Bytes 0..15 of the record of `table_bytes` (the magic included, as it is once complete); `feedback`: the
    feedback block follows the table (version_feedback)."""
    version = P.EEPROM_VERSION_FEEDBACK if feedback else P.EEPROM_VERSION
    head = struct.pack(P.EEPROM_RECORD_STRUCT[:-1], MAGIC, version, AUTORUN_FLAG if autorun else 0, 0,
                       cycles, len(table_bytes), crc32(table_bytes))
    return head + struct.pack("<H", crc16(head))


def feedback_block(feedback):
    """The feedback block of FEEDBACK's 23 request bytes: the bytes, then their CRC-16 (little-endian)."""
    feedback = bytes(feedback)
    if len(feedback) != FEEDBACK_BYTES:
        raise ValueError(f"the feedback block keeps FEEDBACK's {FEEDBACK_BYTES} request bytes, not {len(feedback)}")
    return feedback + struct.pack("<H", crc16(feedback))


def record_bytes(table, autorun, cycles, feedback=None):
    """The whole record of `table` as it lies in EEPROM from byte 0: header (16 bytes), the table, and with
    `feedback` the feedback block."""
    data = table.to_bytes()
    block = b"" if feedback is None else feedback_block(feedback)
    return record_header(data, autorun, cycles, feedback is not None) + data + block


def _check_fits(table, cycles, feedback=None):
    if TABLE_OFFSET + len(table.to_bytes()) + (0 if feedback is None else P.EEPROM_FEEDBACK_BLOCK_SIZE) > SIZE:
        raise ValueError(f"a table of {table.samples} samples does not fit the {SIZE}-byte EEPROM")
    if not 0 <= cycles <= 0xFFFFFFFF:
        raise ValueError(f"cycles must fit a u32, not {cycles}")


def save_writes(image, table, autorun, cycles, feedback=None):
    """The ordered (address, byte) writes that turn `image` into the record of `table` (and `feedback`'s block),
    unchanged bytes skipped."""
    _check_fits(table, cycles, feedback)
    record = record_bytes(table, autorun, cycles, feedback)
    now = bytearray(image)
    writes = []

    def write(address, value):
        if now[address] != value:
            now[address] = value
            writes.append((address, value))

    write(0, CLEARED)
    for address in range(TABLE_OFFSET, len(record)):
        write(address, record[address])
    for address in range(1, RECORD_SIZE):
        write(address, record[address])
    write(0, MAGIC)
    return writes


def forget_writes(image):
    """FORGET's writes: the magic byte cleared (nothing when it already is)."""
    return [] if image[0] == CLEARED else [(0, CLEARED)]


def apply(image, writes):
    """A new image: `image` with `writes` done in order."""
    out = bytearray(image)
    for address, value in writes:
        out[address] = value
    return bytes(out)


def boot(image):
    """Power-up's reading of `image`: magic, version, record CRC-16, length, table CRC-32, header and samples."""
    if len(image) != SIZE:
        raise ValueError(f"an EEPROM image has {SIZE} bytes, not {len(image)}")
    if image[0] != MAGIC:
        return Booted(Boot.NONE)
    fields = dict(zip(P.EEPROM_RECORD_FIELDS, struct.unpack_from(P.EEPROM_RECORD_STRUCT, image, 0)))
    corrupt = Booted(Boot.CORRUPT)
    version = fields["version"]
    if version not in (P.EEPROM_VERSION, P.EEPROM_VERSION_FEEDBACK) or crc16(image[:CRC_SPAN]) != fields["record_crc16"]:
        return corrupt
    samples = image[TABLE_OFFSET + 1]
    length = fields["length"]
    if length != P.TABLE_HEADER_SIZE + 4 * samples or TABLE_OFFSET + length > SIZE:
        return corrupt
    data = bytes(image[TABLE_OFFSET:TABLE_OFFSET + length])
    if crc32(data) != fields["table_crc32"]:
        return corrupt
    try:
        table = Table.from_bytes(data)   # the header checks of BEGIN
    except ValueError:
        return corrupt
    if check_samples(table) != Status.OK:
        return corrupt
    if version == P.EEPROM_VERSION_FEEDBACK and _block(image, length) is None:
        return corrupt
    autorun = bool(fields["flags"] & AUTORUN_FLAG)
    return Booted(Boot.AUTORUN if autorun else Boot.LOADED, table, autorun, fields["cycles"])


def _block(image, length):
    """FEEDBACK's bytes in the feedback block after a table of `length` bytes, or None if its CRC-16 is wrong."""
    at = TABLE_OFFSET + length
    block = bytes(image[at:at + P.EEPROM_FEEDBACK_BLOCK_SIZE])
    if len(block) < P.EEPROM_FEEDBACK_BLOCK_SIZE or feedback_block(block[:FEEDBACK_BYTES]) != block:
        return None
    return block[:FEEDBACK_BYTES]


def saved_feedback(image):
    """The FEEDBACK request bytes the record of `image` keeps for power-up (a valid record of version_feedback),
    else None."""
    booted = boot(image)
    if booted.table is None or image[1] != P.EEPROM_VERSION_FEEDBACK:
        return None
    return _block(image, len(booted.table.to_bytes()))
