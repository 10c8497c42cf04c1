"""Writing snailfw to an UNO through its bootloader with avrdude, and the firmware this snailctl ships.

`flash()` runs the README's `make flash` command line (avrdude -c arduino -b 115200: the STK500v1
protocol of the UNO's optiboot), reports avrdude's progress bars, lets avrdude read the flash back to
verify it, then opens the port again and IDENTIFYs the new firmware. Everything is checked before
avrdude starts: a bad hex file or a virtual board sends nothing.
"""
import json
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path

from snailctl.board import hexfile, ports
from snailctl.board.client import BoardClient
from snailctl.errors import BoardError, ProtocolError, SnailError, UsageError

AVRDUDE = "avrdude"
AVRDUDE_ARGS = ("-p", "atmega328p", "-c", "arduino", "-b", "115200")   # as `make flash`
INSTALL_AVRDUDE = ("snailctl flash needs avrdude, which is not on PATH: install it (Debian and Ubuntu: "
                   "`sudo apt install avrdude`; macOS: `brew install avrdude`; Windows: "
                   "https://github.com/avrdudes/avrdude/releases)")
PHASES = {"Writing": "writing", "Reading": "verifying"}   # avrdude's progress bars: 50 '#' each
BAR_MARKS = 50
AVRDUDE_QUIET_S = 60.0   # the longest avrdude may print nothing before it is taken for stuck
_FAILURES = ("not in sync", "not responding", "mismatch", "can't open", "cannot open", "error", "failed")


@dataclass(frozen=True)
class Firmware:
    """A hex file to flash, with the build id and protocol version it holds when they are known."""

    hex_path: Path
    build_id: int = None
    protocol_version: int = None


def packaged():
    """The snailfw this snailctl ships (snailctl/firmware/snailfw.hex and .json, committed), or None if it
    was installed without one."""
    from importlib import resources   # here: it costs a dry run's summary more than its whole import
    folder = resources.files("snailctl") / "firmware"
    hex_file, about = folder / "snailfw.hex", folder / "snailfw.json"
    if not (hex_file.is_file() and about.is_file()):
        return None
    fields = json.loads(about.read_text())
    return Firmware(Path(str(hex_file)), fields["build_id"], fields["protocol_version"])


def firmware_to_flash(hex_path=None):
    """The Firmware for --hex FILE (checked to be Intel hex), or the packaged one; UsageError otherwise."""
    if hex_path is None:
        found = packaged()
        if found is None:
            raise UsageError("this snailctl was installed without its firmware: run `make firmware-package` in "
                             "its checkout, or give a hex file with --hex FILE")
        return found
    path = Path(hex_path)
    hexfile.check(path)
    return Firmware(path.resolve())


def build_note(info):
    """One sentence when the board's snailfw build is not the one this snailctl ships, else None. Build 0 is
    no build at all (snailsim://, a firmware built outside git): nothing to compare."""
    if info["build_id"] == 0:
        return None
    shipped = packaged()
    if shipped is None or info["build_id"] == shipped.build_id:
        return None
    return (f"the board runs snailfw build {info['build_id']:08x}, this snailctl ships build "
            f"{shipped.build_id:08x}: `snailctl flash` puts it on the board")


@dataclass
class FlashResult:
    """What `snailctl flash` did: where, what, how much avrdude wrote and verified, and who answered after."""

    port: str
    board: str                # what the USB ids say the board is (None: a port without them, a pty)
    hex_path: str
    bytes_written: int
    bytes_verified: int
    seconds: float
    info: dict

    def as_dict(self):
        return {"port": self.port, "board": self.board, "hex": self.hex_path, "bytes_written": self.bytes_written,
                "bytes_verified": self.bytes_verified, "seconds": round(self.seconds, 2),
                "build_id": f"{self.info['build_id']:08x}", "proto_version": self.info["proto_version"]}


def avrdude_command(avrdude, device, hex_path):
    """avrdude's argument list: the README's `make flash` line for `device` and `hex_path`."""
    return [str(avrdude), *AVRDUDE_ARGS, "-P", device, "-U", f"flash:w:{hex_path}:i"]


class _ProgressReader:
    """Turns avrdude's stderr into (phase, fraction) reports as its progress bars grow."""

    def __init__(self, progress):
        self.progress, self.text, self.phase, self.marks = progress, "", None, 0

    def feed(self, chunk):
        for ch in chunk:
            self.text += ch
            if self.phase is not None and ch == "#":
                self.marks += 1
                if self.progress:
                    self.progress(self.phase, min(1.0, self.marks / BAR_MARKS))
            for word, phase in PHASES.items():
                if self.text.endswith(f"{word} | "):
                    self.phase, self.marks = phase, 0
            if ch == "\n":
                self.phase = None


def _run_avrdude(args, progress, quiet_s=AVRDUDE_QUIET_S):
    """avrdude's exit code and output; BoardError if it says nothing for quiet_s seconds (then it is killed).

    avrdude prints a progress mark every 1/50 of a write or a read back, so a quiet avrdude is a stuck one:
    a bootloader that stopped answering, or a port that never delivers."""
    import selectors
    import subprocess
    reader = _ProgressReader(progress)
    proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        with selectors.DefaultSelector() as sel:
            sel.register(proc.stdout, selectors.EVENT_READ)
            while True:
                if not sel.select(quiet_s):
                    raise BoardError(f"avrdude said nothing for {quiet_s:g} s, so snailctl stopped it: is the "
                                     f"board on {args[args.index('-P') + 1]} an UNO with its bootloader?")
                chunk = os.read(proc.stdout.fileno(), 256)
                if not chunk:
                    break
                reader.feed(chunk.decode("utf-8", "replace"))
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stdout.close()
    return proc.wait(), reader.text


def _failure(text):
    """avrdude's most telling line of a failed run."""
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    telling = [line for line in lines if any(word in line.lower() for word in _FAILURES) and "TIOCM" not in line]
    return re.sub(r"^avrdude( OS)?( error)?: ", "", (telling or lines or ["no output"])[0])


def _bytes(text, what):
    found = re.findall(rf"(\d+) bytes of flash {what}", text)
    return int(found[-1]) if found else 0


def flash(url, hex_path=None, progress=None):
    """Write the firmware (packaged, or --hex) to the UNO on `url` with avrdude, verify, IDENTIFY; FlashResult."""
    firmware = firmware_to_flash(hex_path)
    if ports.scheme(url) in ports.VIRTUAL_SCHEMES:
        raise UsageError(f"{url} is a virtual board with no bootloader to write to: give the serial port of "
                         "an UNO (or of `snail-emu --uno`)")
    import shutil
    avrdude = shutil.which(AVRDUDE)
    if avrdude is None:
        raise BoardError(INSTALL_AVRDUDE)
    listed = {p.device: p.board for p in ports.list_ports()}
    device = ports.resolve(url)
    started = time.monotonic()
    code, text = _run_avrdude(avrdude_command(avrdude, device, firmware.hex_path), progress)
    written, verified = _bytes(text, "written"), _bytes(text, "verified")
    if code != 0 or not written or verified != written:
        raise BoardError(f"avrdude could not write {firmware.hex_path.name} to the UNO on {device}: {_failure(text)}")
    seconds = time.monotonic() - started
    port = ports.open_port(device)
    try:
        board = BoardClient(port.serial, name=port.name, observer=port.observer)
        info = board.connect()
    except SnailError as e:   # the write itself succeeded: say so, and what did not answer
        raise type(e)(f"avrdude wrote and verified {written} bytes of {firmware.hex_path.name} on {device}, but then "
                      f"the board did not answer as snailfw does ({str(e).rstrip('.')}): is "
                      f"{firmware.hex_path.name} a snailfw build?") from None
    finally:
        port.close()
    if firmware.build_id is not None and info["build_id"] != firmware.build_id:
        raise ProtocolError(f"the board on {device} identifies snailfw build {info['build_id']:08x} after "
                            f"flashing build {firmware.build_id:08x}")
    return FlashResult(device, listed.get(device) or None, str(firmware.hex_path), written, verified, seconds, info)
