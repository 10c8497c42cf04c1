"""The firmware file is checked before avrdude starts: against Intel's HEX specification's record format,
on the example records of the specification's Wikipedia article, and on the snailfw.hex make builds."""
import os
import stat

import pytest

from snailctl.board import flash, hexfile
from snailctl import textfile
from snailctl.errors import BoardError, UsageError
from tests.support.paths import BUILD

# Wikipedia, "Intel HEX", the example file: 64 bytes at 0x0100-0x013F, then the EOF record.
EXAMPLE = [":10010000214601360121470136007EFE09D2190140",
           ":100110002146017E17C20001FF5F16002148011928",
           ":10012000194E79234623965778239EDA3F01B2CAA7",
           ":100130003F0156702B5E712B722B732146013421C7"]
EOF_RECORD = ":00000001FF"


def record(address, data, kind=0):
    """A record as the specification writes it: the checksum is the two's complement of the byte sum."""
    body = bytes([len(data), address >> 8, address & 0xFF, kind, *data])
    return ":" + (body + bytes([-sum(body) & 0xFF])).hex().upper()


def hex_file(tmp_path, lines, name="fw.hex"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def refusal(path):
    with pytest.raises(UsageError) as e:
        hexfile.check(path)
    return str(e.value)


def test_the_specification_example_is_accepted(tmp_path):
    assert record(0x0100, bytes.fromhex("214601360121470136007EFE09D21901")) == EXAMPLE[0]   # the helper, checked
    assert hexfile.check(hex_file(tmp_path, EXAMPLE + [EOF_RECORD])) == hexfile.Image(64, 0x0140)


def test_the_firmware_make_builds_is_accepted():
    built = BUILD / "firmware" / "snailfw.hex"
    shipped = flash.packaged()
    path = built if built.is_file() else (shipped.hex_path if shipped else None)
    if path is None:
        pytest.skip("no snailfw.hex built or packaged")
    image = hexfile.check(path)
    assert 4000 < image.bytes_used <= image.end <= hexfile.APP_END


def test_a_bad_checksum_names_the_line_and_the_checksum_it_needs(tmp_path):
    lines = EXAMPLE[:1] + [EXAMPLE[1][:-2] + "29"] + EXAMPLE[2:] + [EOF_RECORD]
    assert refusal(hex_file(tmp_path, lines)) == f"{tmp_path / 'fw.hex'} is not a valid Intel hex file: line 2 has checksum 29, its bytes need 28."


def test_a_file_cut_short_has_no_eof_record(tmp_path):
    assert refusal(hex_file(tmp_path, EXAMPLE[:2])).endswith("has no end-of-file record: is it cut short?")


def test_records_after_the_eof_record_are_refused(tmp_path):
    message = refusal(hex_file(tmp_path, EXAMPLE[:2] + [EOF_RECORD] + EXAMPLE[2:]))
    assert message.endswith("has records after its end-of-file record on line 3.")


def test_data_over_the_bootloader_is_refused(tmp_path):
    assert hexfile.APP_END == 0x7E00                    # the UNO's optiboot: BOOTSZ = 11, 512 bytes at the top
    ok = hex_file(tmp_path, [record(0x7DF0, bytes(16)), EOF_RECORD])
    assert hexfile.check(ok) == hexfile.Image(16, 0x7E00)
    message = refusal(hex_file(tmp_path, [record(0x7DF8, bytes(16)), EOF_RECORD]))
    assert "writes up to 0x7E07 (line 1), past the UNO's application area, which ends at 0x7DFF" in message


def test_an_extended_address_counts(tmp_path):
    message = refusal(hex_file(tmp_path, [record(0, b"\x00\x01", kind=4), record(0, bytes(4)), EOF_RECORD]))
    assert "writes up to 0x10003 (line 2)" in message
    segment = hex_file(tmp_path, [record(0, b"\x07\xE0", kind=2), record(0, bytes(4)), EOF_RECORD])   # 0x7E00
    assert "writes up to 0x7E03" in refusal(segment)


@pytest.mark.parametrize("line, says", [
    (":1001000021460136012147013600", "is 14 bytes long, its length field says 21."),
    (":10010000214601360121470136007EFE09D21901ZZ", "holds a character that is not a hex digit."),
    (":0000000AF6", "is a record of type 0A, which Intel HEX does not have."),
    ("10010000214601360121470136007EFE09D2190140", "does not start a record with ':'"),
])
def test_a_malformed_record_is_named(tmp_path, line, says):
    assert f"line 2 {says}" in refusal(hex_file(tmp_path, EXAMPLE[:1] + [line, EOF_RECORD]))


def test_an_address_written_twice_is_refused(tmp_path):
    assert refusal(hex_file(tmp_path, EXAMPLE[:2] + EXAMPLE[1:2] + [EOF_RECORD])).endswith("writes 0x0110 twice (line 3).")


def test_no_data_binary_and_oversized_files(tmp_path):
    assert refusal(hex_file(tmp_path, [EOF_RECORD])).endswith("holds no data to write.")
    elf = tmp_path / "fw.elf"
    elf.write_bytes(b"\x7fELF\x01\x01\x01" + bytes(100))
    assert refusal(elf) == f"{elf} is not an Intel hex file (build/firmware/snailfw.hex is one)."
    big = hex_file(tmp_path, [record(0, bytes(16))] * 5000, "big.hex")
    assert "is over 128 KiB" in refusal(big)


def test_a_silent_avrdude_is_stopped(tmp_path):
    stuck = tmp_path / "avrdude"
    stuck.write_text("#!/bin/sh\nexec sleep 600\n")
    stuck.chmod(stuck.stat().st_mode | stat.S_IEXEC)
    with pytest.raises(BoardError) as e:
        flash._run_avrdude([str(stuck), "-P", "/dev/ttyACM9"], None, quiet_s=0.2)
    assert str(e.value) == ("avrdude said nothing for 0.2 s, so snailctl stopped it: is the board on /dev/ttyACM9 "
                            "an UNO with its bootloader?")


def test_snailctl_flash_refuses_a_bad_hex_before_avrdude_starts(tmp_path, monkeypatch):
    from click.testing import CliRunner

    from snailctl.cli import cli
    ran = tmp_path / "avrdude-ran"
    fake = tmp_path / "bin" / "avrdude"
    fake.parent.mkdir()
    fake.write_text(f"#!/bin/sh\ntouch {ran}\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake.parent}:{os.environ['PATH']}")
    cut = hex_file(tmp_path, EXAMPLE[:2])
    result = CliRunner().invoke(cli, ["flash", "--port", "/dev/ttyACM0", "--hex", str(cut)])
    assert result.exit_code == 2 and result.stderr == f"Error: {cut} has no end-of-file record: is it cut short?\n"
    assert not ran.exists()


@pytest.mark.parametrize("name, says", [
    ("missing.hex", "there is no hex file {path}."),
    ("a" * 5000, "the hex file path {shown} is {size} bytes long: a path is at most 4095 bytes."),
    ("", "cannot read the hex file {path}: Is a directory."),
])
def test_a_path_that_cannot_be_read_is_one_sentence(tmp_path, name, says):
    path = tmp_path / name
    assert refusal(path) == says.format(path=path, shown=textfile.shown_path(path), size=len(str(path)))
