"""The emulated UNO's boot section is protected as the UNO's lock bits protect it: a hex that overlaps
optiboot at 0x7E00, written with avrdude as `make flash` writes (the host's `snailctl flash` refuses
such a file before avrdude starts, so this calls avrdude directly), leaves optiboot's bytes as they
were; avrdude's verify finds the mismatch at 0x7E00 and fails in its normal time, and the board still
boots optiboot, which then writes snailfw as usual.

Arduino burns the UNO's bootloader with lock bits 0x0F (boards.txt: unlock 0x3F, lock 0x0F): BLB1
mode 3, so SPM cannot write the boot section. simavr alone lets optiboot erase and rewrite its own
first page: avrdude then "verified" the hex and the board was left in a watchdog loop.
"""
import json
import os
import subprocess
import sys
import time
import zlib

from tests.support.boards import EmulatedUno
from tests.support.paths import BUILD, ROOT, require

HEX = BUILD / "firmware" / "snailfw.hex"
OPTIBOOT_HEX = BUILD / "emulator" / "optiboot_atmega328.hex"
BOOT_START = 0x7E00
FLASH_BYTES = 0x8000
SNAILCTL = os.path.join(os.path.dirname(sys.executable), "snailctl")
NORMAL_S = 30.0   # writing and verifying snailfw through optiboot takes a few seconds (realtime emulation)


def record(address, data, kind=0):
    """One Intel hex record."""
    body = bytes([len(data), address >> 8, address & 0xFF, kind]) + bytes(data)
    return ":" + body.hex().upper() + f"{-sum(body) & 0xFF:02X}"


def image(hex_path, start, end):
    """The bytes [start, end) of the flash a hex file programs, 0xFF where it programs nothing."""
    flash = bytearray(b"\xff" * (end - start))
    for line in hex_path.read_text().split():
        count, address, kind = int(line[1:3], 16), int(line[3:7], 16), int(line[7:9], 16)
        for i in range(count if kind == 0 else 0):
            if start <= address + i < end:
                flash[address + i - start] = int(line[9 + 2 * i:11 + 2 * i], 16)
    return bytes(flash)


def avrdude(port, hex_path):
    """avrdude as `make flash` runs it (firmware/firmware.mk): the result and its wall time."""
    began = time.monotonic()
    done = subprocess.run(["avrdude", "-p", "atmega328p", "-c", "arduino", "-b", "115200", "-P", port,
                           "-U", f"flash:w:{hex_path}:i"], capture_output=True, text=True, timeout=120)
    return done, time.monotonic() - began


def boot_flash(board):
    """(CRC-32 of the boot section, SPM erases and writes refused so far)."""
    crc, refused = board.ask("BOOT_FLASH", "BOOT_FLASH").split()
    return int(crc, 16), int(refused)


def test_a_hex_over_optiboot_leaves_it_intact_and_avrdude_fails_its_verify(tmp_path):
    require(HEX, "firmware")
    require(OPTIBOOT_HEX, "harness")
    optiboot = image(OPTIBOOT_HEX, BOOT_START, FLASH_BYTES)
    optiboot_crc = zlib.crc32(optiboot)
    overlapping = tmp_path / "overlapping.hex"
    straddle = bytes(range(1, 33))                     # 0x7DE0-0x7E1F: 32 bytes over the boundary
    overlapping.write_text("\n".join([line for line in HEX.read_text().split() if line[7:9] == "00"]
                                     + [record(BOOT_START - 16, straddle[:16]), record(BOOT_START, straddle[16:]),
                                        record(0, b"", 1)]) + "\n")
    with EmulatedUno() as board:
        assert boot_flash(board) == (optiboot_crc, 0)
        done, took_s = avrdude(board.pty, overlapping)
        assert done.returncode == 1, done.stderr
        first = BOOT_START + next(i for i, b in enumerate(straddle[16:]) if b != optiboot[i])
        assert "verification mismatch" in done.stderr and f"at addr 0x{first:04x}" in done.stderr, done.stderr
        assert took_s < NORMAL_S, took_s
        assert boot_flash(board) == (optiboot_crc, 2)  # its page's erase and write: both refused
        _, used = board.app_flash()
        assert used == BOOT_START                     # the application section up to 0x7DFF was written

        written = subprocess.run(["make", "-s", "flash", f"PORT={board.pty}"], cwd=ROOT, capture_output=True,
                                 text=True, timeout=120)
        assert written.returncode == 0, written.stdout + written.stderr
        assert "bytes of flash verified" in written.stderr     # optiboot still answers avrdude
        info = subprocess.run([SNAILCTL, "info", "--port", board.pty, "--json"], capture_output=True, text=True,
                              timeout=120)
        assert info.returncode == 0, info.stderr                # reset, optiboot, then snailfw answers
        assert json.loads(info.stdout)["build_id"] == (BUILD / "firmware" / "build-id").read_text().strip()[2:]
        assert boot_flash(board) == (optiboot_crc, 2)
        assert "HALT" not in [word for word, _ in board.events]
