"""pyserial URL handlers of snailctl's virtual boards: `snailsim://` and `avrsim://`.

pyserial's serial_for_url(url) imports `<package>.protocol_<scheme>` for every package listed in
serial.protocol_handler_packages and takes its Serial class; register() adds this package to that
list, as pyserial documents for third-party handlers. snailctl.board.ports calls it on import.
"""
import os

import serial
from serial.serialutil import SerialException

from snailctl.wire import defs as P

PACKAGE = __name__


class URLOptionError(SerialException, ValueError):
    """A virtual board's URL that names an unknown option or a bad value: the user's mistake, not the board's."""


def register():
    """Let serial.serial_for_url open snailsim:// and avrsim:// URLs (idempotent)."""
    if PACKAGE not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append(PACKAGE)


def check_eeprom_file(option, path):
    """Refuse (URLOptionError) an eeprom= file the board could not keep its EEPROM in: a folder, a file that is
    not an EEPROM image (it would be overwritten at close), or one in a folder that does not exist."""
    if os.path.isdir(path):
        raise URLOptionError(f"{option}={path} is a folder, not an EEPROM image file")
    if os.path.exists(path):
        size = os.path.getsize(path)
        if size != P.EEPROM_SIZE:   # an image file holds exactly the EEPROM's bytes
            raise URLOptionError(f"{option}={path} has {size} bytes, not the {P.EEPROM_SIZE} of an EEPROM image: "
                                 "it is not one, and it would be overwritten")
        return
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise URLOptionError(f"{option}={path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise URLOptionError(f"{option}={path}: the folder {folder} is not writable")
