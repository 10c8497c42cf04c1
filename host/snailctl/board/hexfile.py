"""The firmware file, checked before avrdude starts: Intel HEX whose every record is well formed and
checksummed, closed by an EOF record with nothing after it, and whose data lie in the UNO's application
area, below optiboot's boot section (the UNO's fuses: BOOTSZ = 11, 256 words at 0x7E00).

The format is Intel's "Hexadecimal Object File Format Specification" (rev. A, 1988): `:LLAAAATT<data>CC`,
CC the two's complement of the sum of the other bytes. The python-intelhex package reads it too, but it
takes a file without an EOF record and ignores what follows one, the two faults this check exists for.
"""
from dataclasses import dataclass

from snailctl.errors import UsageError
from snailctl.textfile import check_path

FLASH_BYTES = 32 * 1024                     # the ATmega328P's flash
BOOT_SECTION_BYTES = 512                    # optiboot on an UNO (BOOTSZ = 11)
APP_END = FLASH_BYTES - BOOT_SECTION_BYTES  # 0x7E00: the first address avrdude may not write
MAX_TEXT_BYTES = 128 * 1024                 # a full application area is 31,232 bytes, about 86 KiB of hex
DATA, EOF, EXT_SEGMENT, START_SEGMENT, EXT_LINEAR, START_LINEAR = range(6)


@dataclass(frozen=True)
class Image:
    """A checked hex file: how many bytes it writes and the end of the highest (the next free address)."""

    bytes_used: int
    end: int


def _record(line, n, path):
    """(type, address, data) of the record on line n, or UsageError."""
    bad = f"{path} is not a valid Intel hex file: line {n}"
    if not line.startswith(":"):
        raise UsageError(f"{bad} does not start a record with ':' (build/firmware/snailfw.hex is one).")
    try:
        raw = bytes.fromhex(line[1:])
    except ValueError:
        raise UsageError(f"{bad} holds a character that is not a hex digit.") from None
    if len(raw) < 5 or len(raw) != 5 + raw[0]:
        raise UsageError(f"{bad} is {len(raw)} bytes long, its length field says {5 + raw[0] if raw else 5}.")
    if sum(raw) & 0xFF:
        raise UsageError(f"{bad} has checksum {raw[-1]:02X}, its bytes need {(raw[-1] - sum(raw)) & 0xFF:02X}.")
    kind, address, data = raw[3], raw[1] << 8 | raw[2], raw[4:-1]
    if kind > START_LINEAR:
        raise UsageError(f"{bad} is a record of type {kind:02X}, which Intel HEX does not have.")
    return kind, address, data


def _read(path):
    check_path(path, "hex file", "hex_path")
    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_TEXT_BYTES + 1)
    except FileNotFoundError:
        raise UsageError(f"there is no hex file {path}.") from None
    except OSError as e:
        raise UsageError(f"cannot read the hex file {path}: {e.strerror or e}.") from None
    if len(raw) > MAX_TEXT_BYTES:
        raise UsageError(f"the hex file {path} is over {MAX_TEXT_BYTES // 1024} KiB, more than an UNO's flash "
                         "holds: is it the right file?")
    if not raw.lstrip().startswith(b":") or not raw.isascii():
        raise UsageError(f"{path} is not an Intel hex file (build/firmware/snailfw.hex is one).")
    return raw.decode("ascii")


def check(path):
    """The Image of the hex file at `path`; UsageError (one sentence) if it is not one avrdude may write to
    an UNO: unreadable, too large, a bad record or checksum, no EOF record, or data outside 0-0x7DFF."""
    text = _read(path)
    written, base, ended = set(), 0, None
    for n, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line:
            continue
        if ended is not None:
            raise UsageError(f"{path} has records after its end-of-file record on line {ended}.")
        kind, address, data = _record(line, n, path)
        if kind == EOF:
            ended = n
        elif kind in (EXT_SEGMENT, EXT_LINEAR):
            if len(data) != 2:
                raise UsageError(f"{path} is not a valid Intel hex file: line {n} is an address record of "
                                 f"{len(data)} bytes, not 2.")
            base = (data[0] << 8 | data[1]) << (4 if kind == EXT_SEGMENT else 16)
        elif kind == DATA:
            start, end = base + address, base + address + len(data)
            if end > APP_END:
                raise UsageError(
                    f"{path} writes up to 0x{end - 1:04X} (line {n}), past the UNO's application area, which "
                    f"ends at 0x{APP_END - 1:04X} below the bootloader: it is not a sketch for an UNO.")
            overlap = written.intersection(range(start, end))
            if overlap:
                raise UsageError(f"{path} writes 0x{min(overlap):04X} twice (line {n}).")
            written.update(range(start, end))
    if ended is None:
        raise UsageError(f"{path} has no end-of-file record: is it cut short?")
    if not written:
        raise UsageError(f"{path} holds no data to write.")
    return Image(len(written), max(written) + 1)
