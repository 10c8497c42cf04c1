"""pyserial URL handler `avrsim://`: the real firmware ELF, run in simavr, is the device.

    avrsim://[<elf>][?mode=stepped|free|realtime][&eeprom=<file>][&slice_us=<us>]
             [&isr_stats=1][&stack_paint=1][&emu=<snail-emu>][&board=uno[&reset_on_open=0][&bootloader=<hex>]]
             [&imu=1[&robot=<file>[&imu_seed=<n>][&imu_noise_ug=<n>][&calibration=<file>]]]

`<elf>` is relative to the working directory or absolute (`avrsim:///abs/fw.elf`); `avrsim://`
alone means `build/firmware/snailfw.elf`. The emulator is the harness program `snail-emu` (built
by `make harness` in a snailctl checkout): the URL's `emu=`, else $SNAILCTL_EMU, else `snail-emu`
on PATH, else the build tree's own (`<elf dir>/../emulator/snail-emu`, as `make` lays it out).
Opening starts a fresh emulated chip (as a real UNO resets when its port opens); closing ends it.
`eeprom=<file>` keeps the EEPROM in that file: loaded at open when it exists, saved at close.
`isr_stats=1` times every Timer1 overflow interrupt (CPU cycles, vector taken to end of RETI, plus
the hardware's 4-cycle interrupt response); `stack_paint=1` fills the SRAM above .bss with 0xA5
before the firmware starts, to find the stack's high-water mark. Both are read with `stats()`.
`imu=1` puts a virtual MPU-6050 on the TWI (A4/A5, address 0x68: the robot's accelerometer), at rest (1 g up)
until `imu_accel()` says otherwise; `imu_answering(False)` makes it stop answering (unplugged), True again.
`board=uno` runs the whole UNO: optiboot in the boot section with the UNO's fuses (the one `make
harness` builds beside snail-emu, or `bootloader=<hex>`), the ELF as the application, and a reset when
the port opens (the DTR pulse; the chip is then held in reset for its 65 ms start-up time, and the
bootloader listens until its watchdog ends it); `reset_on_open=0` is an UNO with its auto-reset cut,
which starts the application at once. `resets()` lists what the bootloader saw.
`imu=1` attaches snail-emu's virtual MPU-6050 (--imu); with `robot=<file>` too (stepped mode only) the
acceleration it reads comes from the body model (snailctl.urlhandler.imu_feed: snailctl.model.imu.BodySensor
fed by the frames measured on D9/D10, its servos those of the host's calibration or the URL's calibration=,
its noise seeded by imu_seed=, default 0, of imu_noise_ug= ug/sqrt(Hz), default 400), set before every slice
of emulated time (at most 5 ms).

Time. In `stepped` mode (the default) the emulator runs only when this object grants it time, so
every timeout is in emulated seconds and a run is deterministic whatever the machine's load:
`read()` grants time in slices until it has its bytes or its timeout (emulated) has passed;
`sleep(s)` grants `s`; `flush()` grants the wire time of the bytes written since the last grant;
`write()` and `in_waiting` never advance time, so poll with `sleep()`, not `time.sleep()`.
`free` runs as fast as it can and `realtime` follows the wall clock; in both, timeouts and
`sleep()` are wall-clock like a real port.

The host's view beyond the serial line is `port.observer` (snailctl.observer.BoardObserver).
Beyond the pyserial API:
    sleep(seconds)        advance emulated time (stepped), else time.sleep
    emulated_seconds()    emulated time since power-up
    frames()              the servo frames measured on D9/D10 so far, as a list of Frame
                          (a frame is listed once the next one starts; none while no pin pulses)
    pulses()              the same frames as a (frames, 2) int64 array of ticks, rounded
    clear_pulses()        forget them (they accumulate until then)
    save_eeprom()         write the EEPROM file now (needs eeprom=)
    power_cut()           end the emulator at once without saving the EEPROM, and close
    stats()               dict of the measurements the URL turned on, at the current emulated time
    wire_bytes()          (bytes written to the firmware, bytes it sent) since open (stepped mode)
    resets()              board=uno: the resets and boots so far, as Reset and Boot (emu_process)
    app_flash()           (CRC-32, bytes used) of the flash below the boot section
    body_sensor()         robot=: the body model behind the virtual accelerometer (imu_feed), else None
    imu_accel(x, y, z)    imu=1: the acceleration the sensor measures from now on, in g (x along the rail)
    imu_answering(on)     imu=1: False makes the sensor NACK its address from now on, True answer again

A Frame holds `start_cycle` (the CPU cycle of the frame's first rising edge; 16 per us) and the
high time of each channel in ticks of 0.5 us, as measured (`ch0_ticks`, tail, D9; `ch1_ticks`,
head, D10; 0.0 when the pin stayed low); edges are stamped between instructions (+-1 cycle =
+-0.125 tick), so `round()` gives the exact tick count. simavr applies an OCR1x write made in the
Timer1 overflow interrupt to the frame that just began, one frame earlier than the hardware.
"""
import math
import os
import shutil
import time
import urllib.parse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import serial
from serial.serialutil import PortNotOpenError, SerialBase, SerialException

from snailctl.observer import PortObserver
from snailctl.urlhandler import URLOptionError, check_eeprom_file
from snailctl.urlhandler.emu_process import CPU_HZ, Boot, Frame, HarnessProcess, Reset  # noqa: F401
from snailctl.wire import defs as P

EMU_NAME = "snail-emu"
EMU_ENV = "SNAILCTL_EMU"
DEFAULT_ELF = "build/firmware/snailfw.elf"
MODES = ("stepped", "free", "realtime")
BYTE_BITS_SIMAVR = 11                     # simavr paces a UART byte as 11 bits
WIRE_US_PER_BYTE = 10 * 1e6 / P.BAUD      # fastest a byte can arrive: 10 bits at the protocol's baud rate
PTY_BYTES_S = 5.0                         # wall-clock limit for reported bytes to reach the pty
MEASURES = {"isr_stats": "--isr-stats", "stack_paint": "--stack-paint", "imu": "--imu"}  # URL option: harness flag
BOARDS = ("bare", "uno")                  # board=bare: the chip alone, the application from reset
_OPTIONS_TEXT = (f"mode={'|'.join(MODES)}, eeprom=<file>, slice_us=<us>, isr_stats=0|1, stack_paint=0|1, imu=0|1, "
                 f"emu=<{EMU_NAME}>, board=bare|uno, reset_on_open=0|1, bootloader=<hex>"
                 ", robot=<file>, imu_seed=<n>, imu_noise_ug=<n>, calibration=<file>")
IMU_SEED_MAX = 2**32 - 1
IMU_NOISE_UG_MAX = 100_000


@dataclass(frozen=True)
class EmuURL:
    """An avrsim:// URL, parsed: the firmware, the mode, the EEPROM file, the time slice, harness flags."""

    elf: Path
    mode: str = "stepped"
    eeprom: Path = None
    slice_us: int = 1000
    flags: tuple = ()
    emu: str = None
    robot: str = None           # with imu=1: the body model's robot file (imu_feed)
    imu_seed: int = 0
    calibration: str = None
    imu_noise_ug: int = 400


def parse_url(url):
    """The EmuURL of an avrsim:// URL (the ELF not yet looked for); URLOptionError if an option is bad."""
    parts = urllib.parse.urlsplit(url)
    if parts.scheme.lower() != "avrsim":
        raise URLOptionError(f"expected a URL of the form avrsim://<firmware.elf>?mode=stepped, not {url!r}")
    mode, eeprom, slice_us, measures, emu = "stepped", None, 1000, {}, None
    board, reset_on_open, bootloader = "bare", None, None
    robot, imu_seed, calibration, noise = None, None, None, None
    for option, values in urllib.parse.parse_qs(parts.query, keep_blank_values=True).items():
        value = values[-1]
        if option == "board" and value in BOARDS:
            board = value
        elif option == "reset_on_open" and value in ("0", "1"):
            reset_on_open = value == "1"
        elif option == "bootloader" and value:
            bootloader = str(Path(value).resolve())
        elif option == "mode" and value in MODES:
            mode = value
        elif option == "eeprom" and value:
            check_eeprom_file("eeprom", value)
            eeprom = Path(value).resolve()
        elif option == "slice_us" and value.isdigit() and int(value) > 0:
            slice_us = int(value)
        elif option in MEASURES and value in ("0", "1"):
            measures[option] = value == "1"
        elif option == "emu" and value:
            emu = value
        elif option in ("robot", "calibration") and value:
            robot, calibration = (value, calibration) if option == "robot" else (robot, value)
        elif option == "imu_seed" and value.isdigit() and int(value) <= IMU_SEED_MAX:
            imu_seed = int(value)
        elif option == "imu_noise_ug" and value.isdigit() and int(value) <= IMU_NOISE_UG_MAX:
            noise = int(value)
        else:
            raise URLOptionError(f"avrsim:// does not understand the option {option}={value!r} ({_OPTIONS_TEXT})")
    flags = tuple(flag for option, flag in MEASURES.items() if measures.get(option))
    if board == "bare" and (reset_on_open is not None or bootloader is not None):
        raise URLOptionError("reset_on_open= and bootloader= need board=uno (the bare chip has no bootloader, "
                             "and nothing resets it when the port opens)")
    imu = measures.get("imu", False)
    model = (imu_seed, calibration, noise)
    if (robot or any(x is not None for x in model)) and not imu:
        raise URLOptionError("robot=, imu_seed=, imu_noise_ug= and calibration= need imu=1 (they drive the virtual "
                             "accelerometer)")
    if any(x is not None for x in model) and not robot:
        raise URLOptionError("imu_seed=, imu_noise_ug= and calibration= need robot=<file>: without it the "
                             "accelerometer reads what the host sets")
    if robot and mode != "stepped":
        raise URLOptionError("robot= needs mode=stepped: the body model runs on the emulated clock")
    if board == "uno":
        flags += ("--uno",) + (("--no-reset-on-open",) if reset_on_open is False else ()) + (
            ("--bootloader", bootloader) if bootloader else ())
    return EmuURL(Path(parts.netloc + parts.path or DEFAULT_ELF), mode, eeprom, slice_us, flags, emu, robot,
                  imu_seed or 0, calibration, 400 if noise is None else noise)


ELF_MAGIC = b"\x7fELF"
EM_AVR = 83     # the ELF e_machine of Atmel AVR 8-bit


def find_elf(path):
    """The firmware ELF's absolute path; SerialException saying how to get it if it is not there, or what
    it is if it is no AVR firmware (a text file, a host program)."""
    path = Path(path)
    if not path.is_file():
        hint = " (build it with `make firmware` in a snailctl checkout)" if path.name == "snailfw.elf" else ""
        raise SerialException(f"the firmware ELF {path} does not exist{hint}")
    with open(path, "rb") as f:
        head = f.read(20)
    if head[:4] != ELF_MAGIC:
        raise SerialException(f"{path} is not an ELF file: give the firmware ELF (build/firmware/snailfw.elf)")
    if int.from_bytes(head[18:20], "little" if head[5:6] == b"\x01" else "big") != EM_AVR:
        raise SerialException(f"{path} is an ELF file for another processor, not AVR firmware: give the "
                              "firmware ELF (build/firmware/snailfw.elf)")
    return path.resolve()


def find_emulator(url):
    """The snail-emu program to run for `url` (an EmuURL); SerialException in one sentence if there is none."""
    given = url.emu or os.environ.get(EMU_ENV)
    if given:
        found = shutil.which(given) or (given if os.access(given, os.X_OK) and Path(given).is_file() else None)
        if found is None:
            where = "emu=" if url.emu else f"${EMU_ENV}"
            raise SerialException(f"the emulator {given} given by {where} is not an executable program")
        return Path(found)
    found = shutil.which(EMU_NAME)
    if found:
        return Path(found)
    beside = url.elf.resolve().parent.parent / "emulator" / EMU_NAME
    if os.access(beside, os.X_OK) and beside.is_file():
        return beside
    raise SerialException(f"avrsim:// needs the emulator {EMU_NAME} (build it with `make harness` in a snailctl "
                          f"checkout), found on PATH, in ${EMU_ENV} or given as avrsim://<elf>?emu=<path>")


class Serial(SerialBase):
    """A serial port whose far end is the firmware running in simavr (see the module docstring)."""

    BAUDRATES = (P.BAUD,)

    def __init__(self, *args, calibration=None, **kwargs):
        """The pyserial Serial's arguments, and the calibration of the body model's servos (robot=)."""
        self.observer = EmuObserver(self)
        self._calibration = calibration
        self._imu_feed = None       # robot=: the body model behind the virtual accelerometer
        self._harness = None
        self._pty = None
        self._mode = "stepped"
        self._slice_us = 1000
        self._cycle = 0              # emulated cycle at the last grant (stepped)
        self._host_bytes = 0         # bytes written to the pty by us
        self._device_bytes = 0       # bytes the harness reports having written to the pty
        self._seen_bytes = 0         # of those, bytes read into _rx
        self._unflushed = 0          # bytes written since the last grant
        self._rx = bytearray()
        super().__init__(*args, **kwargs)

    # --- pyserial interface -------------------------------------------------------------
    def open(self):
        """Start the emulator on the URL's firmware and open its pty."""
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        url = parse_url(self._port)
        elf = find_elf(url.elf)
        executable = find_emulator(url)
        self._mode, self._slice_us = url.mode, url.slice_us
        self._imu_feed = _imu_feed(url, self._calibration)
        self._harness = HarnessProcess(executable, elf, self._mode, url.eeprom, url.flags)
        try:
            self._pty = serial.Serial(self._harness.pty_path, P.BAUD, timeout=0)
        except SerialException:
            self._harness.kill()
            raise
        self._cycle = self._host_bytes = self._device_bytes = self._seen_bytes = self._unflushed = 0
        self._rx = bytearray()
        self.is_open = True

    def close(self):
        """End the emulator (saving the EEPROM file if any) and close the pty."""
        self._shutdown("QUIT")

    def _reconfigure_port(self):
        """Serial settings mean nothing to the pty; accepted and ignored."""

    def _update_dtr_state(self):
        """DTR would reset a real UNO; the emulator starts fresh at open, and board=uno resets at the open."""

    def _update_rts_state(self):
        """RTS is not wired on an UNO."""

    def _update_break_state(self):
        """Break is not used by the protocol."""

    @property
    def in_waiting(self):
        """Bytes readable now, without advancing emulated time."""
        self._check_open()
        if self._mode == "stepped":
            self._pull()
            return len(self._rx)
        return len(self._rx) + self._pty.in_waiting

    @property
    def out_waiting(self):
        """Bytes written but not yet taken by the emulator (always 0: the pty takes them)."""
        self._check_open()
        return 0

    def read(self, size=1):
        """Read up to size bytes; stepped: grant emulated time until they come or the timeout passes."""
        self._check_open()
        if self._mode != "stepped":
            data = bytes(self._rx[:size]) + self._pty_read_wall(size - min(size, len(self._rx)))
            del self._rx[:size]
            return data
        self._pull()
        deadline = None if self._timeout is None else self._cycle + round(self._timeout * CPU_HZ)
        while len(self._rx) < size and (deadline is None or self._cycle < deadline):
            missing = size - len(self._rx)
            if deadline is None:
                step_us, until = max(self._slice_us, int((missing - 1) * WIRE_US_PER_BYTE)), None
            else:   # one grant up to the deadline that ends early once the reply has come (the harness waits)
                step_us = math.ceil((deadline - self._cycle) / (CPU_HZ // 1_000_000))
                until = self._device_bytes + missing
            self._grant(step_us, until)
        data = bytes(self._rx[:size])
        del self._rx[:size]
        return data

    def write(self, data):
        """Send bytes to the firmware's UART; they are consumed as emulated time passes."""
        self._check_open()
        data = serial.to_bytes(data)
        self._pty.write(data)
        self._host_bytes += len(data)
        self._unflushed += len(data)
        return len(data)

    def flush(self):
        """Stepped: grant the wire time of the bytes written since the last grant."""
        self._check_open()
        if self._mode == "stepped" and self._unflushed:
            self._grant(math.ceil(self._unflushed * BYTE_BITS_SIMAVR * 1e6 / P.BAUD))

    def reset_input_buffer(self):
        """Drop every byte received so far."""
        self._check_open()
        if self._mode == "stepped":
            self._pull()
        else:
            self._pty.reset_input_buffer()
        self._rx.clear()

    def reset_output_buffer(self):
        """Nothing to drop: written bytes are already on their way to the emulator."""
        self._check_open()

    # modem lines: an UNO wires none of them to the ATmega328P
    cts = dsr = cd = property(lambda self: True)
    ri = property(lambda self: False)

    # --- emulator extras -----------------------------------------------------------------
    def sleep(self, seconds):
        """Let `seconds` pass: emulated time in stepped mode, wall-clock time otherwise."""
        self._check_open()
        if self._mode != "stepped":
            time.sleep(seconds)
            return
        remaining_us = round(seconds * 1e6)
        while remaining_us > 0:
            step_us = min(remaining_us, 5_000_000)   # long grants: each is one round trip to the harness
            self._grant(step_us)
            remaining_us -= step_us

    def emulated_seconds(self):
        """Emulated time since the emulated power-up, in seconds."""
        self._check_open()
        if self._mode != "stepped":
            self._cycle = int(self._harness.ask("NOW", "AT").split()[0])
        return self._cycle / CPU_HZ

    def frames(self):
        """The servo frames measured so far (oldest first), as Frame objects."""
        self._check_open()
        with self._harness.frames_lock:
            return list(self._harness.frames)

    def pulses(self):
        """The frames measured so far as a (frames, 2) int64 array of (tail, head) ticks, rounded."""
        frames = self.frames()
        return np.array([(round(f.ch0_ticks), round(f.ch1_ticks)) for f in frames], dtype=np.int64).reshape(-1, 2)

    def clear_pulses(self):
        """Forget the frames measured so far."""
        self._check_open()
        with self._harness.frames_lock:
            self._harness.frames.clear()

    def body_sensor(self):
        """robot=: the body model behind the virtual accelerometer (snailctl.model.imu.BodySensor, recording its
        last 10 minutes), else None."""
        self._check_open()
        return None if self._imu_feed is None else self._imu_feed.sensor

    def save_eeprom(self):
        """Write the emulated EEPROM to the eeprom= file now."""
        self._check_open()
        self._harness.ask("SAVE_EEPROM", "SAVED")

    def stats(self):
        """The measurements the URL turned on, now: emulated_s, and isr_count, isr_min_cycles,
        isr_mean_cycles, isr_max_cycles (isr_stats=1), stack_used_bytes, stack_free_bytes (stack_paint=1),
        imu_transactions, imu_bytes_read, imu_bytes_written, imu_awake (imu=1: the sensor's TWI traffic),
        twi_transactions, twi_min_cycles, twi_mean_cycles, twi_max_cycles (imu=1: its bus time, START to STOP)."""
        self._check_open()
        out = {}
        for word, rest in self._harness.ask_lines("STATS", "AT"):
            values = rest.split()
            if word == "ISR":
                out.update(isr_count=int(values[0]), isr_min_cycles=int(values[1]),
                           isr_mean_cycles=float(values[2]), isr_max_cycles=int(values[3]))
            elif word == "STACK":
                out.update(stack_used_bytes=int(values[0]), stack_free_bytes=int(values[1]))
            elif word == "IMU":
                out.update(imu_transactions=int(values[0]), imu_bytes_read=int(values[1]),
                           imu_bytes_written=int(values[2]), imu_awake=values[3] == "1")
            elif word == "TWI":
                out.update(twi_transactions=int(values[0]), twi_min_cycles=int(values[1]),
                           twi_mean_cycles=float(values[2]), twi_max_cycles=int(values[3]))
            elif word == "AT":
                out["emulated_s"] = int(values[0]) / CPU_HZ
            else:
                raise SerialException(f"the emulator answered STATS with {word} {rest}")
        return out

    def wire_bytes(self):
        """(bytes written to the firmware's UART, bytes the firmware sent) since open; stepped mode
        counts the firmware's bytes as of the last grant of time."""
        self._check_open()
        return self._host_bytes, self._device_bytes

    def resets(self):
        """board=uno: the resets (Reset) and the boots out of the bootloader (Boot) so far, oldest first."""
        self._check_open()
        with self._harness.frames_lock:
            return list(self._harness.resets)

    def app_flash(self):
        """(CRC-32, bytes up to the last programmed one) of the flash below the boot section, now."""
        self._check_open()
        crc, used = self._harness.ask("FLASH", "FLASH").split()
        return int(crc, 16), int(used)

    def imu_accel(self, x_g, y_g, z_g):
        """imu=1: the acceleration the virtual MPU-6050 measures from now on, in g (x along the rail, + toward
        the head); SerialException if the port has no sensor or a value is not finite."""
        self._check_open()
        self._harness.imu_accel(x_g, y_g, z_g)

    def imu_answering(self, on):
        """imu=1: False makes the sensor stop answering (its address not acknowledged), True answer again."""
        self._check_open()
        self._harness._send(f"IMU_ANSWER {1 if on else 0}")
        self._harness.ask("NOW", "AT")

    def power_cut(self):
        """End the emulator at once, as if the board lost power: the EEPROM file is not saved."""
        self._shutdown("CUT")

    # --- internals ---------------------------------------------------------------------------
    def _check_open(self):
        if not self.is_open:
            raise PortNotOpenError()

    def _shutdown(self, command):
        if self._harness is not None:
            self._harness.stop(command)
            self._harness = None
        if self._pty is not None:
            self._pty.close()
            self._pty = None
        self.is_open = False

    def _grant(self, microseconds, until_written=None):
        """Let the emulator run `microseconds` (or, with until_written, until the firmware has written that
        many bytes in all and gone quiet, whichever is first); with robot=, in slices the body model feeds."""
        if self._imu_feed is not None:
            self._imu_feed.grant(self, microseconds, until_written)
        else:
            self._grant_once(microseconds, until_written)

    def frames_since(self, start_cycle):
        """The frames measured so far that started after start_cycle (clear_pulses() does not lose them here)."""
        with self._harness.frames_lock:
            frames = self._harness.frames
            i = len(frames)
            while i > 0 and frames[i - 1].start_cycle > start_cycle:
                i -= 1
            return frames[i:]

    def _grant_once(self, microseconds, until_written=None):
        command = f"RUN {max(1, int(microseconds))} {self._host_bytes}"
        if until_written is not None:
            command += f" {until_written}"
        at = self._harness.ask(command, "AT", emulated_s=max(1, int(microseconds)) / 1e6).split()
        self._cycle, self._device_bytes = int(at[0]), int(at[1])
        self._unflushed = 0
        self._pull()

    def _pull(self):
        """Read every byte the harness has reported writing, waiting (wall clock) for the pty."""
        missing = self._device_bytes - self._seen_bytes
        if missing <= 0:
            return
        self._pty.timeout = PTY_BYTES_S
        try:
            data = self._pty.read(missing)
        finally:
            self._pty.timeout = 0
        self._rx += data
        self._seen_bytes += len(data)
        if len(data) < missing:
            raise SerialException(f"{missing - len(data)} bytes from the emulator never reached the pty")

    def _pty_read_wall(self, size):
        if size <= 0:
            return b""
        self._pty.timeout = self._timeout
        try:
            return self._pty.read(size)
        finally:
            self._pty.timeout = 0


def _imu_feed(url, calibration):
    """The ImuFeed of an avrsim:// URL with robot=, else None; URLOptionError for a bad robot or calibration."""
    if not url.robot:
        return None
    from snailctl.errors import UsageError
    from snailctl.model import robot as robots
    from snailctl.table import calibration as calib
    from snailctl.urlhandler.imu_feed import ImuFeed
    try:
        robot = robots.load(url.robot)
        calibration = calib.load(url.calibration) if url.calibration else calibration or calib.DEFAULT
    except UsageError as e:
        raise URLOptionError(str(e)) from None
    return ImuFeed(robot, calibration, url.imu_seed, noise_g_rt_hz=url.imu_noise_ug * 1e-6)


class EmuObserver(PortObserver):
    """The host's view of an avrsim:// board: the emulated clock and the pulses measured on D9/D10."""

    def clock_s(self):
        return self._port.emulated_seconds()
