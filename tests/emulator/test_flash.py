"""Flashing the emulated UNO through its bootloader, from an empty (0xFF) flash: `make flash` (the
README's avrdude line, unchanged) and `snailctl flash` (the hex inside the package), each followed by
the new firmware identifying itself."""
import json
import os
import re
import subprocess

import pytest
from click.testing import CliRunner

from snailctl.board import flash
from snailctl.cli import cli

from tests.support.boards import EmulatedUno
from tests.support.paths import BUILD, ELF, ROOT, require

pytestmark = pytest.mark.avr   # the firmware in simavr: `make firmware harness`

HEX = BUILD / "firmware" / "snailfw.hex"
SNAILCTL = os.path.join(os.path.dirname(os.sys.executable), "snailctl")


def built_id():
    return int((BUILD / "firmware" / "build-id").read_text(), 16)


def snailctl(*args):
    return subprocess.run([SNAILCTL, *args], capture_output=True, text=True, timeout=120)


@pytest.mark.xdist_group("make")     # with the README's make commands: they share build/
def test_make_flash_writes_an_empty_uno_and_snailctl_info_identifies_the_build():
    require(HEX, "firmware")
    with EmulatedUno() as board:
        assert board.app_flash()[1] == 0                       # nothing below the bootloader
        done = subprocess.run(["make", "-s", "flash", f"PORT={board.pty}"], cwd=ROOT, capture_output=True,
                              text=True, timeout=120)
        assert done.returncode == 0, done.stdout + done.stderr
        assert "bytes of flash verified" in done.stderr        # avrdude read it back through optiboot
        _, used = board.app_flash()
        info = snailctl("info", "--port", board.pty, "--json")
        assert info.returncode == 0, info.stderr
        assert json.loads(info.stdout)["build_id"] == f"{built_id():08x}"      # docs/json.md: 8 hex digits
        assert board.resets()[:2] == ["power-on", "external"]   # avrdude's open started the bootloader
    assert used == sum(int(line[1:3], 16) for line in HEX.read_text().split() if line[7:9] == "00")


def test_snailctl_flash_writes_the_packaged_firmware_then_identifies_it():
    shipped = flash.packaged()
    assert shipped is not None, "run `make firmware-package` (it places snailfw.hex in the package)"
    assert shipped.hex_path.read_bytes() == HEX.read_bytes() and shipped.build_id == built_id()
    with EmulatedUno() as board:
        done = snailctl("flash", "--port", board.pty)
        assert done.returncode == 0, done.stderr
        flashed, identified = done.stdout.splitlines()
        assert re.fullmatch(rf"flashed {board.pty}: \d+ bytes written and verified in \d+\.\d s", flashed)
        assert identified == f"snail board on {board.pty}: snailfw protocol v1, build {shipped.build_id:08x}"
        # avrdude's progress outside a terminal: a line a quarter (a bar there showed only "writing", issue 19)
        assert "writing: 100%" in done.stderr.splitlines() and "verifying: 100%" in done.stderr.splitlines()
        info = snailctl("info", "--port", board.pty)
        assert info.returncode == 0 and "note:" not in info.stdout       # the build it ships


def test_snailctl_flash_hex_writes_another_build_and_info_says_so(tmp_path):
    other = tmp_path / "other.hex"
    other.write_text(HEX.read_text())
    with EmulatedUno() as board:
        done = snailctl("flash", "--port", board.pty, "--hex", str(other), "--json")
        assert done.returncode == 0, done.stderr
        out = json.loads(done.stdout)
        assert out["hex"] == str(other) and out["bytes_written"] == out["bytes_verified"] > 7000
        assert out["build_id"] == f"{built_id():08x}"
        assert out["board"] is None     # a pty has no USB ids: null, not "" (issue 19)


FOREIGN = ":02000000FFCF30\n:00000001FF\n"   # a sketch that is not snailfw: rjmp to itself at 0


def test_a_foreign_sketch_is_written_and_the_sentence_says_so(tmp_path):
    """Issue 19: after writing a sketch that is not snailfw, the error said only "no answer"."""
    other = tmp_path / "blink.hex"
    other.write_text(FOREIGN)
    with EmulatedUno() as board:
        done = snailctl("flash", "--port", board.pty, "--hex", str(other))
    assert done.returncode == 1
    error = done.stderr.splitlines()[-1]
    assert error.startswith(f"Error: avrdude wrote and verified 2 bytes of blink.hex on {board.pty}, but then the "
                            "board did not answer as snailfw does ("), error
    assert error.endswith("): is blink.hex a snailfw build?")


@pytest.mark.parametrize("args, sentence", [
    (["--hex", "/nonexistent.hex"], "there is no hex file /nonexistent.hex."),
    (["--hex", str(ELF)], f"{ELF} is not an Intel hex file (build/firmware/snailfw.hex is one)."),
    (["--port", "snailsim://"], "snailsim:// is a virtual board with no bootloader to write to: give the serial "
                                "port of an UNO (or of `snail-emu --uno`)."),
])
def test_bad_input_is_one_sentence_and_runs_nothing(args, sentence):
    result = CliRunner().invoke(cli, ["flash", *args])
    assert result.exit_code == 2 and result.stderr == f"Error: {sentence}\n"


def test_without_avrdude_one_sentence_says_how_to_install_it(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    result = CliRunner().invoke(cli, ["flash", "--port", "/dev/ttyACM0"])
    assert result.exit_code == 1
    assert result.stderr == f"Error: {flash.INSTALL_AVRDUDE}.\n"


def test_an_avrdude_failure_is_one_sentence():
    done = snailctl("flash", "--port", "/dev/ttyNOPE0")
    assert done.returncode == 1
    assert done.stderr == ("Error: avrdude could not write snailfw.hex to the UNO on /dev/ttyNOPE0: "
                           "cannot open port /dev/ttyNOPE0: No such file or directory.\n")
