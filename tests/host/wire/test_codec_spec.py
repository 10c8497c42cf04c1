"""snailctl.wire.codec against the specifications, not against vectors the host wrote itself: COBS against the
examples of Cheshire and Baker's paper as Wikipedia's COBS article tabulates them, the CRCs against the
check and residue values of Greg Cook's CRC catalogue (reveng.sourceforge.io/crc-catalogue) for the variants
protocol/snailproto.toml names, and against a bit-by-bit model of the CRC built from the parameters it gives."""
import re

import pytest
from hypothesis import given, strategies as st

from snailctl.wire import codec
from snailctl.wire import defs as P
from snailctl.wire.codec import cobs_decode, cobs_encode
from tests.support.paths import ROOT

try:
    import tomllib
except ImportError:   # Python 3.10
    import tomli as tomllib

PROTOCOL = tomllib.loads((ROOT / "protocol" / "snailproto.toml").read_text())["protocol"]
CHECK_INPUT = b"123456789"


def run_to(first, last):
    return bytes(range(first, last + 1))


# (raw, encoded without the frame delimiters): Wikipedia, "Consistent Overhead Byte Stuffing", encoding
# examples 1 to 11 (each shown there with its trailing 0x00 delimiter).
SPEC_EXAMPLES = [
    (b"\x00", b"\x01\x01"),
    (b"\x00\x00", b"\x01\x01\x01"),
    (b"\x00\x11\x00", b"\x01\x02\x11\x01"),
    (b"\x11\x22\x00\x33", b"\x03\x11\x22\x02\x33"),
    (b"\x11\x22\x33\x44", b"\x05\x11\x22\x33\x44"),
    (b"\x11\x00\x00\x00", b"\x02\x11\x01\x01\x01"),
    (run_to(0x01, 0xFE), b"\xff" + run_to(0x01, 0xFE)),
    (b"\x00" + run_to(0x01, 0xFE), b"\x01\xff" + run_to(0x01, 0xFE)),
    (run_to(0x01, 0xFF), b"\xff" + run_to(0x01, 0xFE) + b"\x02\xff"),
    (run_to(0x02, 0xFF) + b"\x00", b"\xff" + run_to(0x02, 0xFF) + b"\x01\x01"),
    (run_to(0x03, 0xFF) + b"\x00\x01", b"\xfe" + run_to(0x03, 0xFF) + b"\x02\x01"),
]
# Examples 7 and 8 end on a block of 254 non-zero bytes, after which the paper's encoder writes nothing;
# snailctl's writes an empty block (0x01) there, which decodes the same. A frame holds at most RAW_MAX
# (61) bytes, so it never has such a block: the wire is the paper's.
ENDS_ON_A_FULL_BLOCK = (6, 7)


@pytest.mark.parametrize("number", range(1, len(SPEC_EXAMPLES) + 1))
def test_cobs_decodes_the_papers_examples(number):
    raw, encoded = SPEC_EXAMPLES[number - 1]
    assert cobs_decode(encoded) == raw


@pytest.mark.parametrize("number", [
    pytest.param(n + 1, marks=pytest.mark.xfail(strict=True, reason="an empty block after a final full block"))
    if n in ENDS_ON_A_FULL_BLOCK else n + 1 for n in range(len(SPEC_EXAMPLES))])
def test_cobs_encodes_the_papers_examples(number):
    raw, encoded = SPEC_EXAMPLES[number - 1]
    assert cobs_encode(raw) == encoded


def test_no_frame_holds_a_full_cobs_block():
    assert P.RAW_MAX < 254
    for n in ENDS_ON_A_FULL_BLOCK:   # and the host's longer form of those examples decodes to the same bytes
        raw, encoded = SPEC_EXAMPLES[n]
        assert cobs_encode(raw) == encoded + b"\x01" and cobs_decode(encoded + b"\x01") == raw


def crc_model(width, poly, init, reflected, xorout):
    """The CRC of the catalogue's parameters, one bit at a time (reflected: poly given reflected, bits LSB first)."""
    top, mask = 1 << (width - 1), (1 << width) - 1

    def crc(data):
        reg = init
        for byte in data:
            if reflected:
                reg ^= byte
                for _ in range(8):
                    reg = (reg >> 1) ^ poly if reg & 1 else reg >> 1
            else:
                reg ^= byte << (width - 8)
                for _ in range(8):
                    reg = ((reg << 1) ^ poly) & mask if reg & top else (reg << 1) & mask
        return reg ^ xorout
    return crc


def stated(description, word):
    """The hex number after `word` in a CRC's description in snailproto.toml ('poly 0x1021')."""
    return int(re.search(rf"{word} (0x[0-9A-Fa-f]+)", description).group(1), 16)


CRC16_TEXT, CRC32_TEXT = PROTOCOL["crc16"], PROTOCOL["crc32"]
CRC16_MODEL = crc_model(16, stated(CRC16_TEXT, "poly"), stated(CRC16_TEXT, "init"), False, 0)
CRC32_MODEL = crc_model(32, stated(CRC32_TEXT, "poly"), 0xFFFFFFFF, True, 0xFFFFFFFF)


def test_the_protocol_names_the_catalogues_variants():
    assert CRC16_TEXT.startswith("CRC-16/CCITT-FALSE: ") and "no reflection, xorout 0;" in CRC16_TEXT
    assert CRC32_TEXT.startswith("CRC-32/ISO-HDLC ") and "reflected, init and xorout 0xFFFFFFFF" in CRC32_TEXT


def test_crc16_is_the_catalogues_ccitt_false():
    """CRC-16/IBM-3740 (alias CRC-16/CCITT-FALSE): check 0x29b1, residue 0x0000."""
    assert CRC16_MODEL(CHECK_INPUT) == 0x29B1 == codec.crc16(CHECK_INPUT)
    assert codec.crc16(CHECK_INPUT + (0x29B1).to_bytes(2, "big")) == 0x0000


def test_crc32_is_the_catalogues_iso_hdlc():
    """CRC-32/ISO-HDLC: check 0xcbf43926, residue 0xdebb20e3 (the register before xorout, over the data and
    its CRC appended least significant byte first)."""
    assert CRC32_MODEL(CHECK_INPUT) == 0xCBF43926 == codec.crc32(CHECK_INPUT)
    assert codec.crc32(CHECK_INPUT + (0xCBF43926).to_bytes(4, "little")) ^ 0xFFFFFFFF == 0xDEBB20E3


@given(st.binary(max_size=300))
def test_the_crcs_are_the_models_on_any_bytes(data):
    assert codec.crc16(data) == CRC16_MODEL(data) and codec.crc32(data) == CRC32_MODEL(data)
