"""What the UNO's bootloader makes of the host's bytes: optiboot 4.4's STK500v1 command loop, as a model.

Opening an UNO's port resets it (the USB chip's DTR pulse); the chip then sits in reset for its 65 ms
start-up time, flashes the LED for about 375 ms and listens for an STK500 upload while its watchdog
(1 s, restarted by every byte) runs. Whatever the host sends then goes to optiboot, which reads a
command byte, the command's argument bytes, and then wants CRC_EOP (0x20): any other byte there sets
its watchdog to 16 ms and the application starts. Two commands act before that check: STK_PROG_PAGE
(0x64) erases the flash page at its address at once (page 0 of the application: the sketch is gone)
and STK_LOAD_ADDRESS (0x55) moves that address. The host's connect frames therefore hold no command
byte and no 0x20 anywhere, so from whichever byte the bootloader starts reading it reads two and ends.
"""
from dataclasses import dataclass

CRC_EOP = 0x20
STK_PROG_PAGE = 0x64
# Command byte: argument bytes optiboot reads before it checks CRC_EOP (STK_PROG_PAGE: 3 + a length).
ARGUMENT_BYTES = {
    0x41: 1,    # STK_GET_PARAMETER
    0x42: 20,   # STK_SET_DEVICE
    0x45: 5,    # STK_SET_DEVICE_EXT
    0x55: 2,    # STK_LOAD_ADDRESS
    0x56: 4,    # STK_UNIVERSAL
    0x64: 3,    # STK_PROG_PAGE: length high, length low, memory type, then `length low` bytes (0: 256)
    0x74: 3,    # STK_READ_PAGE
    0x75: 0,    # STK_READ_SIGN
    0x51: 0,    # 'Q': leave, through the watchdog
}


@dataclass(frozen=True)
class Reaction:
    """What optiboot did with a byte stream: read `read` bytes, and `ends` how: 'exits' (a byte where 0x20
    belonged: its watchdog starts the application 16 ms later), 'erases' (STK_PROG_PAGE erased a flash
    page), 'answers' (a whole command: it replies and keeps listening) or 'waits' (the stream ended first)."""

    read: int
    ends: str


def reaction(stream):
    """How optiboot 4.4 takes `stream` (bytes) from its first byte on: its first command only."""
    stream = bytes(stream)
    if not stream:
        return Reaction(0, "waits")
    command = stream[0]
    if command == STK_PROG_PAGE:
        return Reaction(1, "erases")
    read = 1 + ARGUMENT_BYTES.get(command, 0)
    if len(stream) <= read:
        return Reaction(len(stream), "waits")
    return Reaction(read + 1, "answers" if stream[read] == CRC_EOP else "exits")


def safe_for_optiboot(frame):
    """True when optiboot, starting to read anywhere in the repeated `frame` (the host's polls), reads a
    command byte that acts on nothing and leaves at the next byte, never answering, erasing or waiting."""
    stream = bytes(frame) * 2
    return all(reaction(stream[i:]) == Reaction(2, "exits") and stream[i] not in ARGUMENT_BYTES
               for i in range(len(frame)))
