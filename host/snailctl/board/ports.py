"""Serial ports as pyserial URLs: open one (snailsim:// and avrsim:// included), find an UNO, explain failures.

The only code that knows URLs. `auto` picks the one attached board whose USB VID:PID is an UNO's or
an UNO R3 clone's USB-serial chip (CH340, FTDI FT232R, CP210x), and says which it took. OS errors become one-sentence BoardErrors: no such port, permission denied
(dialout group), busy; a malformed URL or a bad URL option is a UsageError on every scheme. A
virtual board's port comes with its observer (snailctl.observer), a real one with None; a simulated robot
gets the host's calibration when its port is built, before it opens (as pyserial passes settings).
"""
import dataclasses
import errno
import os
from dataclasses import dataclass

import serial
import serial.tools.list_ports

from snailctl import urlhandler
from snailctl.errors import BoardError, UsageError
from snailctl.textfile import check_path, shown_path
from snailctl.wire import defs as P

urlhandler.register()

AUTO = "auto"
SIM_URL = "snailsim://"
VIRTUAL_SCHEMES = ("snailsim", "avrsim")   # URL handlers whose port carries a BoardObserver
SERVO_SCHEMES = ("snailsim", "avrsim")   # URL handlers built with a calibration: snailsim's servos, avrsim's
                                        # body model (robot=; the emulator itself has none)
UNO_USB_IDS = {   # VID:PID: what a board with it is (its ATmega16U2 for an Arduino, else the clone's chip)
    (0x2341, 0x0043): "Arduino UNO R3",
    (0x2341, 0x0001): "Arduino UNO",
    (0x2A03, 0x0043): "Arduino UNO R3 (arduino.org)",
    (0x2341, 0x0243): "Arduino UNO R3",
    (0x1A86, 0x7523): "UNO R3 clone (CH340)",
    (0x0403, 0x6001): "UNO R3 clone or USB-serial adapter (FTDI FT232R)",
    (0x10C4, 0xEA60): "UNO R3 clone or USB-serial adapter (CP210x)",
}
_BUSY = {errno.EBUSY, errno.EAGAIN, errno.EWOULDBLOCK}


@dataclass(frozen=True)
class PortInfo:
    """A serial port the OS lists, and whether its USB ids say it is an UNO."""

    device: str
    description: str
    usb_id: str
    likely_uno: bool
    board: str = ""        # what its USB id says it is ("" when it says nothing of an UNO)
    manufacturer: str = ""
    serial_number: str = ""
    location: str = ""     # the USB bus path (1-1.2:1.0), as pyserial's list_ports -v shows it
    auto: bool = False     # the port `--port auto` takes

    def as_dict(self):
        return {"device": self.device, "description": self.description, "usb_id": self.usb_id,
                "likely_uno": self.likely_uno, "board": self.board, "manufacturer": self.manufacturer,
                "serial_number": self.serial_number, "location": self.location, "auto": self.auto}


def list_ports():
    """Every serial port the OS knows, UNO-like ones marked."""
    out = []
    for p in sorted(serial.tools.list_ports.comports(), key=lambda p: p.device):
        usb_id = f"{p.vid:04X}:{p.pid:04X}" if p.vid is not None and p.pid is not None else ""
        board = UNO_USB_IDS.get((p.vid, p.pid), "")
        description = "" if (p.description or "n/a") == "n/a" else p.description
        out.append(PortInfo(p.device, description, usb_id, bool(board), board, p.manufacturer or "",
                            p.serial_number or "", p.location or ""))
    unos = [i for i, p in enumerate(out) if p.likely_uno]
    if len(unos) == 1:   # what find_uno() would take
        out[unos[0]] = dataclasses.replace(out[unos[0]], auto=True)
    return out


def find_uno(ports=None):
    """The device path of the one attached UNO; BoardError if there is none or several."""
    ports = list_ports() if ports is None else ports
    unos = [p for p in ports if p.likely_uno]
    if len(unos) == 1:
        return unos[0].device
    if unos:
        which = ", ".join(f"{p.device} ({p.board})" for p in unos)
        raise BoardError(f"several boards look like an UNO ({which}): choose one with --port")
    seen = ", ".join(f"{p.device} ({p.usb_id or 'no USB id'})" for p in ports) or "no serial ports at all"
    raise BoardError(f"no Arduino UNO found on USB (seen: {seen}): plug it in or choose a port with --port")


def open_error(url, exc):
    """The BoardError (or UsageError for a malformed URL) sentence for a port that failed to open."""
    code = getattr(exc, "errno", None)
    text = str(exc)
    if code == errno.ENOENT or "FileNotFoundError" in text or "No such file" in text:
        return BoardError(f"there is no serial port {url}: is the board plugged in? (`snailctl ports` lists them)")
    if code == errno.EACCES or "PermissionError" in text or "Permission denied" in text:
        return BoardError(f"permission denied on {url}: add yourself to the dialout group "
                           "(`sudo usermod -aG dialout $USER`, then log in again)")
    if code == errno.ENOTTY or "Could not configure port" in text or "Inappropriate ioctl" in text:
        return BoardError(f"{url} is not a serial port: choose the board's port (`snailctl ports` lists them)")
    if code in _BUSY or "exclusively lock" in text or "busy" in text.lower():
        return BoardError(f"{url} is busy: another program (a serial monitor, another snailctl) has it open")
    reason = os.strerror(code) if isinstance(code, int) and code > 0 else text.rstrip(".")
    return BoardError(f"cannot open {url}: {reason}")


def resolve(url):
    """The URL to open: `auto` becomes the attached UNO's device path."""
    return find_uno() if url == AUTO else url


@dataclass
class OpenPort:
    """An open pyserial port, the name sentences give it, and the board's observer (None on a real board)."""

    serial: object
    name: str
    observer: object = None

    def close(self):
        """Close the port; BoardError (one sentence) if closing fails: a simulated board that cannot write its
        EEPROM image (snailsim:// eeprom= on a full disk)."""
        try:
            self.serial.close()
        except (serial.SerialException, OSError) as e:
            raise BoardError(str(e).rstrip(".")) from None


def scheme(url):
    """The URL's scheme ('' for a device path such as /dev/ttyACM0 or COM3)."""
    head, sep, _ = url.partition("://")
    return head.lower() if sep else ""


URL_BYTES_MAX = 16 * 1024   # a port's URL: a device path, or a virtual board's with up to three file paths


def check_url(url):
    """`url` if it is within bounds: at most URL_BYTES_MAX bytes, and a device path (no scheme) within
    snailctl.textfile.check_path's; UsageError (naming --port) otherwise."""
    size = len(url.encode("utf-8", "surrogateescape"))
    if size > URL_BYTES_MAX:
        raise UsageError(f"the port {shown_path(url)} is {size} bytes long: a port or URL is at most {URL_BYTES_MAX} "
                         "bytes.", "port_url")
    if not scheme(url):
        check_path(url, "serial port", "port_url")
    return url


def open_port(url, calibration=None):
    """The OpenPort for `url` (8N1 at the protocol's baud rate, exclusive where the OS can). A board whose
    servos are simulated is built with `calibration` (when not None) for them, unless its URL names its own."""
    url = check_url(resolve(check_url(url)))
    servos = {"calibration": calibration} if calibration is not None and scheme(url) in SERVO_SCHEMES else {}
    try:
        port = serial.serial_for_url(url, baudrate=P.BAUD, timeout=P.REPLY_TIMEOUT_S, exclusive=True, **servos)
    except urlhandler.URLOptionError as e:   # a virtual board's bad option, on every scheme
        raise UsageError(f"cannot open {shown_path(url, 300)}: {str(e).rstrip('.')}.") from None
    except ValueError as e:                   # pyserial's own bad URLs
        raise UsageError(f"cannot open the port {shown_path(repr(url), 300)}: {str(e).rstrip('.')}.") from None
    except serial.SerialException as e:
        raise open_error(url, e) from None
    except OSError as e:
        raise open_error(url, e) from None
    observer = port.observer if scheme(url) in VIRTUAL_SCHEMES else None
    return OpenPort(port, getattr(port, "port", None) or url, observer)
