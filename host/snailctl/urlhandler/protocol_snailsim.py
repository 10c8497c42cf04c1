"""The pyserial port class of `snailsim://`: a SimBoard behind the ordinary Serial API, on virtual time.

URL options (all optional):
`snailsim://?boot_ms=300&speed=0.1&deadband_us=2&seed=1&drop=0.01&corrupt=0.01&realtime=1&eeprom=<file>&robot=<file>&calibration=<file>&test_hooks=1`
  boot_ms      virtual ms after opening during which the board boots and answers nothing (default 300)
  speed        servo speed in s per 60 degrees (default 0.1; 0 = instant)
  deadband_us  servo deadband in us of pulse (default 0: the servos follow every pulse, and a dry run walks
               what the model predicts; a hobby servo's is a few us, e.g. 2)
  seed, drop, corrupt   seeded fault injection: probability that a byte is dropped / corrupted, both ways
  realtime     1 = the virtual clock follows wall time (default 0: reads that would wait advance it instantly)
  eeprom       the EEPROM image file (1024 raw bytes, as avrsim:// eeprom=): loaded at open if it exists
               (else erased), saved at close; without it the EEPROM starts erased and is not kept
  robot        a robot file (snailctl.model.robot): the feet then follow the dynamic model (mass, static and
               kinetic friction, slip) instead of the paper's quasi-static one
  calibration  a calibration file (snailctl.table.calibration): how the simulated servos turn pulses into
               L1, L2. Without it they follow the `calibration` keyword the port was built with (pyserial
               passes serial_for_url's keywords to the class: snailctl.board.ports gives the host's own, so
               the simulated robot is as the host believes it), else the default calibration. The URL's
               wins: it simulates a robot the host's calibration does not describe
  test_hooks   1 = behave as a SNAILFW_TEST_HOOKS build: TEST_HANG hangs until the watchdog resets it
  imu          1 = an MPU-6050 on the body (IDENTIFY.sensors bit 0, STATUS.imu OK, FEEDBACK's slip detector and
               feedback): snailctl.model.imu.BodySensor, fed by the board's own pulses, reads the body's
               acceleration, and the feet follow that sensor's chain (its servos are the dynamic model's, as
               predict --model dynamic takes them: the robot file's [servos], else the calibration's; speed= and
               deadband_us= then do not apply). Without robot= the sensor
               answers and reads 0 (the paper's robot is massless: nothing to accelerate), as avrsim's imu=1 alone.
               Without imu=1: no sensor (FEEDBACK's modes other than off answer NO_IMU)
  imu_seed     the sensor noise's seed (default 0; needs imu=1 and robot=)
  imu_noise_ug the sensor's noise density in ug/sqrt(Hz) (default 400, the datasheet's; 0: none; needs imu=1
               and robot=)
  imu_lost_s   the sensor stops answering this many virtual seconds after power-up (STATUS.imu LOST after
               feedback.lost_after failed reads; needs imu=1)
The robot and the calibration are fixed when the port opens: nothing changes the simulated servos afterwards.
The host's view beyond the serial line is `port.observer` (snailctl.observer.BoardObserver). Extras for
tests and dry runs: sleep(s), clock_s, simulated_feet(), body_sensor(), playback_start_feet(), received_bytes(),
pulses(),
eeprom_image(), save_eeprom(), power_cut(), and `board`, the snailctl.simboard.board.SimBoard itself.
"""
import time
import urllib.parse

from serial.serialutil import PortNotOpenError, SerialBase, SerialException

from snailctl.errors import UsageError
from snailctl.model import robot as robots
from snailctl.observer import PortObserver
from snailctl.simboard.board import Faults, SimBoard
from snailctl.simboard.eeprom import Eeprom
from snailctl.table import calibration as calib
from snailctl.urlhandler import URLOptionError, check_eeprom_file

_FLOAT_OPTIONS = {"boot_ms": 300.0, "speed": 0.1, "deadband_us": 0.0, "drop": 0.0, "corrupt": 0.0, "imu_lost_s": None,
                  "imu_noise_ug": 400.0}
_INT_OPTIONS = {"seed": 0, "realtime": 0, "test_hooks": 0, "imu": 0, "imu_seed": 0}
_TEXT_OPTIONS = {"eeprom": None, "robot": None, "calibration": None}
# Each number's bound (from 0): a minute's boot, a servo slower than 10 s per 60 degrees, a deadband of the whole
# pulse range, probabilities, 32-bit seeds, the flags, a sensor lost within a day.
_MAXIMA = {"boot_ms": 60_000, "speed": 10, "deadband_us": 2000, "drop": 1, "corrupt": 1, "seed": 2**32 - 1,
           "realtime": 1, "test_hooks": 1, "imu": 1, "imu_seed": 2**32 - 1, "imu_lost_s": 86_400,
           "imu_noise_ug": 100_000}


def parse_options(url):
    """The URL's options with their defaults; URLOptionError naming a bad one."""
    parts = urllib.parse.urlsplit(url)
    if parts.scheme != "snailsim":
        raise URLOptionError(f"expected a snailsim:// URL, not {url!r}")
    options = dict(_FLOAT_OPTIONS, **_INT_OPTIONS, **_TEXT_OPTIONS)
    for key, values in urllib.parse.parse_qs(parts.query, keep_blank_values=True).items():
        if key not in options:
            known = ", ".join(sorted(options))
            raise URLOptionError(f"unknown snailsim:// option {key!r} (known: {known})")
        if key in _TEXT_OPTIONS:
            if not values[-1]:
                raise URLOptionError(f"snailsim:// option {key} needs a file name")
            options[key] = values[-1]
            continue
        try:
            value = (float if key in _FLOAT_OPTIONS else int)(values[-1])
        except ValueError:
            raise URLOptionError(f"snailsim:// option {key} needs a number, not {values[-1]!r}") from None
        if not 0 <= value <= _MAXIMA[key]:   # NaN too
            raise URLOptionError(f"snailsim:// option {key} must be a number from 0 to {_MAXIMA[key]:g}, not "
                                 f"{values[-1][:40]!r}")
        options[key] = value
    if options["drop"] + options["corrupt"] > 1:
        raise URLOptionError("snailsim:// options drop + corrupt must not exceed 1")
    if options["imu"] and options["robot"] is None and (
            options["imu_seed"] or options["imu_noise_ug"] != _FLOAT_OPTIONS["imu_noise_ug"]):
        raise URLOptionError("snailsim:// options imu_seed= and imu_noise_ug= need robot=<file>: without it the "
                             "sensor reads 0 (the paper's robot has no mass to accelerate)")
    if not options["imu"] and (options["imu_lost_s"] is not None or options["imu_seed"]
                               or options["imu_noise_ug"] != _FLOAT_OPTIONS["imu_noise_ug"]):
        raise URLOptionError("snailsim:// options imu_lost_s=, imu_seed= and imu_noise_ug= need imu=1")
    return options


class Serial(SerialBase):
    """A serial port whose other end is a simulated snail board."""

    def __init__(self, *args, calibration=None, **kwargs):
        """The pyserial Serial's arguments, and the simulated servos' calibration where the URL names none."""
        self.board = None
        self.observer = SimObserver(self)
        self.options = None
        self._calibration = calibration
        self._wall_t0 = 0.0
        super().__init__(*args, **kwargs)

    def open(self):
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        self.options = o = parse_options(self._port)
        if o["eeprom"]:
            check_eeprom_file("eeprom", o["eeprom"])
        try:
            eeprom = Eeprom.from_file(o["eeprom"])
        except (OSError, ValueError) as e:
            raise URLOptionError(f"cannot load the EEPROM image {o['eeprom']}: {e}") from None
        try:
            robot = None if o["robot"] is None else robots.load(o["robot"])
            calibration = (calib.load(o["calibration"]) if o["calibration"]
                           else calib.DEFAULT if self._calibration is None else self._calibration)
        except UsageError as e:
            raise URLOptionError(str(e)) from None
        self.board = SimBoard(
            calibration, boot_ms=o["boot_ms"], s_per_60_degrees=o["speed"], deadband_us=o["deadband_us"],
            faults=Faults(o["seed"], o["drop"], o["corrupt"]), baud=self._baudrate, eeprom=eeprom,
            test_hooks=o["test_hooks"], robot=robot, imu=o["imu"], imu_seed=o["imu_seed"],
            imu_lost_s=o["imu_lost_s"], imu_noise_g_rt_hz=o["imu_noise_ug"] * 1e-6)
        self._wall_t0 = time.monotonic()
        self.is_open = True

    def close(self):
        """Close the port; the board runs on (EEPROM writes in flight complete) and its image is saved.
        EepromSaveError (the port closed all the same) if the image cannot be written: a full disk."""
        if not self.is_open:
            return
        self.is_open = False
        self.board.power_off(keep_pending=True)
        if self.options["eeprom"]:
            _save(self.board.eeprom, self.options["eeprom"])

    def _reconfigure_port(self):
        pass

    def _update_dtr_state(self):
        pass

    def _update_rts_state(self):
        pass

    def _update_break_state(self):
        pass

    def _board(self):
        if not self.is_open:
            raise PortNotOpenError()
        if self.options["realtime"]:
            self.board.advance(int((time.monotonic() - self._wall_t0) * 1e9))
        return self.board

    @property
    def in_waiting(self):
        return self._board().ready_count()

    @property
    def out_waiting(self):
        return 0

    def write(self, data):
        self._board().write(bytes(data))
        return len(data)

    def read(self, size=1):
        """Up to `size` bytes; waiting for them advances the virtual clock (or wall time with realtime=1)."""
        dev = self._board()
        out = bytearray(dev.read_ready(size))
        if len(out) >= size or self._timeout == 0:
            return bytes(out)
        deadline_ns = None if self._timeout is None else dev.now_ns + int(self._timeout * 1e9)
        while len(out) < size:
            t_next = dev.time_of_byte(size - len(out))
            if self.options["realtime"]:
                if deadline_ns is None and t_next is None:
                    raise SerialException("snailsim:// read without a timeout would wait forever")
                if deadline_ns is not None and dev.now_ns >= deadline_ns:
                    break
                time.sleep(0.0005)
                self._board()
            elif t_next is not None and (deadline_ns is None or t_next <= deadline_ns):
                dev.advance(t_next)
            elif deadline_ns is None:
                raise SerialException("snailsim:// read without a timeout would wait forever")
            else:
                dev.advance(deadline_ns)
                out += dev.read_ready(size - len(out))
                break
            out += dev.read_ready(size - len(out))
        return bytes(out)

    def reset_input_buffer(self):
        self._board().discard_ready()

    def reset_output_buffer(self):
        pass

    # Extras of the simulated port (tests, dry runs).
    def sleep(self, seconds):
        """Let `seconds` pass on the device's clock (instantly unless realtime=1)."""
        if self.options["realtime"]:
            time.sleep(seconds)
            self._board()
        else:
            self._board().advance(self.board.now_ns + int(seconds * 1e9))

    @property
    def clock_s(self):
        """The device's clock: seconds since the port was opened (power-up)."""
        return self._board().now_ns / 1e9

    def simulated_feet(self):
        """Ground truth: (x1, x2, x3) of the simulated feet now, in mm."""
        return self._board().feet_mm()

    def playback_start_feet(self):
        """(x1, x2, x3) in mm when the last START's ramp ended, None if playback has not begun."""
        return self._board().playback_start_feet_mm()

    def simulated_feet_frames(self):
        """Ground truth over time: the feet (x1, x2, x3) in mm after each frame of pulses(), a (frames, 3) array."""
        return self._board().feet_frames_mm()

    def body_sensor(self):
        """imu=1: the body's accelerometer (snailctl.model.imu.BodySensor, recording its last 10 minutes), else
        None."""
        return self._board().sensor

    def received_bytes(self):
        """Every byte the host has written to this device (faults or not)."""
        return bytes(self.board.received) if self.board else b""

    def pulses(self):
        """The (ch0, ch1) pulses in ticks of every frame since power-up or clear_pulses(), as a (frames, 2)
        int64 array."""
        return self._board().pulses()

    def clear_pulses(self):
        """Forget the pulses so far."""
        self._board().clear_pulses()

    def eeprom_image(self):
        """The 1024 EEPROM bytes now (the writes that have landed)."""
        dev = self._board()
        dev.eeprom.settle(dev.now_ns)
        return dev.eeprom.image()

    def save_eeprom(self):
        """Write the EEPROM as it is now to the eeprom= file (as avrsim:// save_eeprom())."""
        if not self.options["eeprom"]:
            raise SerialException("save_eeprom() needs the snailsim:// option eeprom=<file>")
        self._board().eeprom.settle(self.board.now_ns)
        _save(self.board.eeprom, self.options["eeprom"])

    def power_cut(self):
        """Cut the power now: writes in flight are lost and the EEPROM file is not saved (as avrsim://)."""
        self._board().power_off(keep_pending=False)
        self.is_open = False


class EepromSaveError(SerialException):
    """The simulated board's EEPROM image could not be written to its eeprom= file (a full disk, a file system
    made read-only): str() is the sentence."""


def _save(eeprom, path):
    try:
        eeprom.save_file(path)
    except OSError as e:
        raise EepromSaveError(f"the simulated board could not keep its EEPROM in {path}: "
                              f"{e.strerror or e} (the image there is the one from before this command)") from None


class SimObserver(PortObserver):
    """The host's view of a snailsim:// board: its virtual clock, its pulses and its simulated feet."""

    def clock_s(self):
        return self._port.clock_s

    def feet_mm(self):
        return self._port.simulated_feet()

    def playback_start_feet_mm(self):
        return self._port.playback_start_feet()

    def feet_frames_mm(self):
        return self._port.simulated_feet_frames()
