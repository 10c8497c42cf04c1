"""The simulated board's 1024-byte EEPROM: byte writes that land 3.3 ms apart, a raw image file, power cuts.

The image file is the emulator harness's format (avrsim:// eeprom=): 1024 raw bytes, erased = 0xFF.
Writes are scheduled on the device clock and land one at a time; `settle(t)` makes those due by t
visible, so a power cut mid-SAVE keeps exactly the writes that landed. `stuck` maps addresses to the
value they keep whatever is written (a worn cell, for EEPROM_FAIL tests).
"""
import os
from collections import deque

from snailctl.wire import defs as P
from snailctl.wire import eeprom as record


class Eeprom:
    """EEPROM cells plus the writes still in flight."""

    def __init__(self, image=None):
        image = record.ERASED if image is None else bytes(image)
        if len(image) != record.SIZE:
            raise ValueError(f"an EEPROM image has {record.SIZE} bytes, not {len(image)}")
        self.cells = bytearray(image)
        self.stuck = {}
        self.bytes_written = 0
        self._pending = deque()   # (ns when it lands, address, value)
        self._free_ns = 0

    @classmethod
    def from_file(cls, path):
        """The EEPROM kept in `path` (1024 bytes), erased if the file does not exist yet."""
        if path and os.path.exists(path):
            with open(path, "rb") as f:
                return cls(f.read())
        return cls()

    def save_file(self, path):
        """Write the cells (the writes that have landed) to `path`, atomically: a crash leaves the old image or
        the new one, never a part."""
        tmp = f"{path}.tmp-{os.getpid()}"
        with open(tmp, "wb") as f:
            f.write(bytes(self.cells))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)

    def write(self, now_ns, writes):
        """Schedule `writes` in order from now_ns, one byte write (eeprom.byte_write_us) each; the ns when the last
        one lands."""
        t = max(now_ns, self._free_ns)
        for address, value in writes:
            t += P.EEPROM_BYTE_WRITE_US * 1000
            self._pending.append((t, address, value))
        self._free_ns = t
        return t

    def settle(self, t_ns):
        """Let the writes due by t_ns land."""
        while self._pending and self._pending[0][0] <= t_ns:
            _, address, value = self._pending.popleft()
            self.cells[address] = self.stuck.get(address, value)
            self.bytes_written += 1

    def final(self):
        """The image once every scheduled write has landed (what reading it back after the writes gives)."""
        out = bytearray(self.cells)
        for _, address, value in self._pending:
            out[address] = self.stuck.get(address, value)
        return bytes(out)

    def image(self):
        """The cells now."""
        return bytes(self.cells)

    def drop_pending(self):
        """Power is gone: the writes not yet landed never happen."""
        self._pending.clear()
