"""pyserial URL handlers of snailctl's virtual boards: `snailsim://` and `avrsim://`.

pyserial's serial_for_url(url) imports `<package>.protocol_<scheme>` for every package listed in
serial.protocol_handler_packages and takes its Serial class; register() adds this package to that
list, as pyserial documents for third-party handlers. snailctl.board.ports calls it on import.
"""
import serial
from serial.serialutil import SerialException

PACKAGE = __name__


class URLOptionError(SerialException, ValueError):
    """A virtual board's URL that names an unknown option or a bad value: the user's mistake, not the board's."""


def register():
    """Let serial.serial_for_url open snailsim:// and avrsim:// URLs (idempotent)."""
    if PACKAGE not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append(PACKAGE)
