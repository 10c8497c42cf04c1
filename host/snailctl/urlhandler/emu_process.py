"""The snail-emu harness process behind an avrsim:// port: its control lines on stdin, its reports read by two threads.

The harness's line protocol is described at the top of emulator/snail_emu.c.
"""
import subprocess
import threading
from collections import deque
from dataclasses import dataclass
from queue import Empty, Queue

from serial.serialutil import SerialException

CPU_HZ = 16_000_000
CYCLES_PER_TICK = 8
HARNESS_REPLY_S = 30.0                    # wall-clock limit on any one answer from the harness, a net for a hang
WALL_S_PER_EMULATED_S = 10.0              # and more per emulated second it was granted: 50 x the slowest run of an
                                          # idle 2-core machine (a firmware that never sleeps: 5 emulated s a wall s)


@dataclass(frozen=True)
class Reset:
    """A reset of the emulated UNO (board=uno): the CPU cycle and why (power-on, external: the port's open,
    watchdog), or a halt (the CPU crashed, as an empty flash makes it: halted until the next open)."""

    cycle: int
    reason: str


@dataclass(frozen=True)
class Boot:
    """The CPU left the bootloader after an external reset (board=uno): when, how many bytes reached the UART
    while the chip was held in reset or its receiver was off (lost), and the bytes the bootloader read."""

    cycle: int
    lost: int
    read: int
    first_bytes: bytes   # the first 64 bytes read, at most


@dataclass(frozen=True)
class Frame:
    """One 20 ms servo frame measured on the pins: start cycle and high times in 0.5 us ticks."""

    start_cycle: int
    ch0_ticks: float
    ch1_ticks: float

    @property
    def start_s(self):
        """Emulated time of the frame's first rising edge, in seconds."""
        return self.start_cycle / CPU_HZ


def _event(word, values):
    if word == "RESET":
        return Reset(int(values[0]), values[1])
    if word == "HALT":
        return Reset(int(values[0]), "halt")
    return Boot(int(values[0]), int(values[1]), int(values[2]), bytes(int(v, 16) for v in values[3:]))


class HarnessProcess:
    """The snail-emu process: its control lines on stdin, its report lines read by two threads."""

    def __init__(self, executable, elf, mode, eeprom, flags=()):
        args = [str(executable), f"--{mode}", *flags]
        if eeprom is not None:
            args += ["--eeprom", str(eeprom)]
        self.frames = []
        self.resets = []     # Reset and Boot events, in the order the harness reported them
        self.frames_lock = threading.Lock()
        self.replies = Queue()
        self.stderr_tail = deque(maxlen=20)
        self.pty_path = None
        self._pty_ready = threading.Event()
        # Its own session: a Ctrl-C at the terminal reaches the host, which stops the board, not the emulator.
        self.proc = subprocess.Popen(args + [str(elf)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, bufsize=1, start_new_session=True)
        threading.Thread(target=self._read_stdout, daemon=True).start()
        self._stderr_reader = threading.Thread(target=self._read_stderr, daemon=True)
        self._stderr_reader.start()
        if not self._pty_ready.wait(HARNESS_REPLY_S) or self.pty_path is None:
            self.kill()
            self._stderr_reader.join(timeout=1.0)
            raise SerialException(f"the emulator did not start: {self.last_words()}")

    def _read_stdout(self):
        for line in self.proc.stdout:
            word, _, rest = line.strip().partition(" ")
            if word == "P":
                start, high0, high1 = (int(v) for v in rest.split())
                with self.frames_lock:
                    self.frames.append(Frame(start, high0 / CYCLES_PER_TICK, high1 / CYCLES_PER_TICK))
            elif word in ("RESET", "BOOT", "HALT"):
                with self.frames_lock:
                    self.resets.append(_event(word, rest.split()))
            elif word == "PTY":
                self.pty_path = rest
                self._pty_ready.set()
            elif word:
                self.replies.put((word, rest))
        self._pty_ready.set()
        self.replies.put(("EOF", ""))

    def _read_stderr(self):
        for line in self.proc.stderr:
            self.stderr_tail.append(line.rstrip())

    def last_words(self):
        """What the emulator said on stderr lately, for an error message."""
        return " / ".join(self.stderr_tail) or f"exit status {self.proc.poll()}"

    def ask(self, command, expect, emulated_s=0.0):
        """Send one control line and return the rest of the reply line starting with `expect`; `emulated_s`: the
        emulated time the command grants, which a slow or loaded machine may take long to run."""
        self._send(command)
        word, rest = self._reply(command, HARNESS_REPLY_S + WALL_S_PER_EMULATED_S * emulated_s)
        if word != expect:
            raise SerialException(f"the emulator answered {command!r} with {word} {rest}")
        return rest

    def ask_lines(self, command, last):
        """Send one control line; its reply lines as (word, rest), up to and including the one starting with `last`."""
        self._send(command)
        lines = [self._reply(command)]
        while lines[-1][0] != last:
            lines.append(self._reply(command))
        return lines

    def imu_accel(self, x_g, y_g, z_g):
        """--imu: the acceleration the virtual MPU-6050 measures from now on, in g (x along the rail, + toward the
        head); SerialException when the harness refuses it (no sensor, a value not finite)."""
        self._send(f"IMU {float(x_g)!r} {float(y_g)!r} {float(z_g)!r}")
        self.ask("NOW", "AT")   # an ERR comes first

    def _send(self, command):
        try:
            self.proc.stdin.write(command + "\n")
            self.proc.stdin.flush()
        except (BrokenPipeError, ValueError, OSError):
            raise SerialException(f"the emulator has stopped: {self.last_words()}") from None

    def _reply(self, command, wall_s=HARNESS_REPLY_S):
        try:
            word, rest = self.replies.get(timeout=wall_s)
        except Empty:
            raise SerialException(f"the emulator did not answer {command!r}") from None
        if word in ("EOF", "END"):
            raise SerialException(f"the emulated firmware stopped ({rest or 'emulator exited'}): "
                                  f"{self.last_words()}")
        return word, rest

    def stop(self, command):
        """Send QUIT (save the EEPROM) or CUT (power cut) and wait for the process to end."""
        try:
            self.proc.stdin.write(command + "\n")
            self.proc.stdin.close()
        except (BrokenPipeError, ValueError, OSError):
            pass
        try:
            self.proc.wait(timeout=HARNESS_REPLY_S)
        except subprocess.TimeoutExpired:
            self.kill()

    def kill(self):
        """End the process without asking."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
