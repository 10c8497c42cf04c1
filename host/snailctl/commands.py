"""What each snailctl command does, without printing: plan -> check -> upload -> verify -> run -> summary.

The CLI parses options and prints; everything here returns values or raises SnailError. Input is
validated (gait, calibration, limits, cycles) before any port is opened, so bad input sends nothing.
"""
import contextlib
from dataclasses import dataclass

from . import measure, model, phase, plan, ports
from .client import Device
from .errors import DeviceError, UsageError
from .protocol_defs import FRAME_US, State
from .schedule import Gait

FRAME_S = FRAME_US / 1e6
POLL_S = 0.5
CYCLES_MAX = 0xFFFFFFFF
ENDLESS = 0   # cycles of a saved table that plays until power-off


def make_gait(waveform="cosine-line", period_s=10.0, phase_text=None, amplitude_mm=29.0, offset_mm=113.0):
    """The validated Gait; the phase is text like T/2 (None: T/2). UsageError for bad input."""
    period_s = Gait(waveform, period_s, amplitude_mm, offset_mm).period_s
    phase_s = None if phase_text is None else phase.parse_phase(phase_text, period_s)
    return Gait(waveform, period_s, amplitude_mm, offset_mm, phase_s)


def check_cycles(cycles):
    """The number of cycles to play: a whole number of at least 1 (UsageError otherwise)."""
    if isinstance(cycles, bool) or not isinstance(cycles, int) or not 1 <= cycles <= CYCLES_MAX:
        raise UsageError(f"the number of cycles must be a whole number from 1 to {CYCLES_MAX}, not {cycles!r}.")
    return cycles


@dataclass
class Plan:
    """A checked gait ready to upload: its table and the model's prediction."""

    gait: Gait
    calibration: object
    table: object
    prediction: object
    cycles: int

    @property
    def frames_total(self):
        """Frames from START to the end of the last cycle, the ramp from home included."""
        return plan.ramp_frames(self.table) + self.cycles * self.table.cycle_frames


def make_plan(gait, calibration, cycles=1, friction_n=1.0, endless_ok=False):
    """Check the cycles and the limits, build the table, predict the motion (nothing is sent).

    cycles=ENDLESS (play until power-off) is allowed with endless_ok (a table saved to autorun)."""
    if not (endless_ok and cycles == ENDLESS):
        check_cycles(cycles)
    table = plan.build_table(gait, calibration)
    return Plan(gait, calibration, table, model.predict(gait, friction_n), cycles)


@dataclass
class RunResult:
    """The summary of a run."""

    port: str
    cycles: int
    cycles_done: int
    duration_s: float
    predicted_mm: float
    predicted_mm_s: float
    table_crc32: int
    link: dict
    simulated_mm: float = None
    simulated_feet_mm: tuple = None
    measured_mm: float = None
    measured_feet_mm: tuple = None
    faults: int = 0
    interrupted: bool = False
    autorun: bool = False

    def as_dict(self):
        out = {"port": self.port, "cycles": self.cycles_done, "cycles_requested": self.cycles,
               "duration_s": self.duration_s, "predicted_mm": self.predicted_mm,
               "predicted_mm_s": self.predicted_mm_s, "table_crc32": f"{self.table_crc32:08x}",
               "faults": self.faults, "interrupted": self.interrupted, "autorun": self.autorun,
               "link": self.link}
        if self.simulated_mm is not None:
            out["simulated_mm"] = self.simulated_mm
            out["simulated_feet_mm"] = list(self.simulated_feet_mm)
        if self.measured_mm is not None:
            out["measured_mm"] = self.measured_mm
            out["measured_feet_mm"] = list(self.measured_feet_mm)
        return out


@contextlib.contextmanager
def connected(url, calibration=None):
    """An identified Device on the port `url` (auto, a path or a URL), closed afterwards."""
    port = ports.open_port(url, calibration)
    try:
        device = Device(port, name=port_label(url, port))
        device.connect()
        yield device
    finally:
        port.close()


def port_label(url, port):
    """The name of the port in sentences: the URL or path it was opened with."""
    return getattr(port, "port", None) or url


def _wait(device, the_plan, progress, poll_s):
    """Poll STATUS until the board holds after the last cycle; the last status."""
    table, cycles = the_plan.table, the_plan.cycles
    limit_s = the_plan.frames_total * FRAME_S * 1.5 + 10.0
    waited_s, frames_ok = 0.0, None
    while True:
        device.sleep(poll_s)
        waited_s += poll_s
        st = device.status()
        if frames_ok is not None and 0 < (frames_ok - st["frames_ok"]) % 65536 < 32768:
            raise DeviceError(f"the board on {device.name} reset during the run (servo power dip?)")
        frames_ok = st["frames_ok"]
        if progress:
            progress(min(the_plan.frames_total, st["cycles_done"] * table.cycle_frames + st["frame_in_cycle"]))
        if st["state"] == State.HOLD and st["cycles_done"] >= cycles:
            return st
        if st["table_crc32"] != table.crc32:
            raise DeviceError(f"the board on {device.name} reset during the run (servo power dip?)")
        if st["state"] in (State.IDLE, State.HOLD):
            raise DeviceError(f"the board on {device.name} stopped after {st['cycles_done']} of {cycles} cycles")
        if waited_s > limit_s:
            raise DeviceError(f"the board on {device.name} did not finish {cycles} cycles in {limit_s:.0f} s")


def _upload_verified(device, table):
    """Stop the board if it plays (an autorun table may, after the reset), upload `table`, check it is in use."""
    st = device.status()
    if st["state"] in (State.RAMP, State.RUN):
        device.stop()
    crc = device.upload(table)
    if device.status()["table_crc32"] != table.crc32:
        raise DeviceError(f"the board on {device.name} does not report the uploaded table as in use")
    return crc


def _save_verified(device, table, autorun, cycles):
    """SAVE the table in use and check that STATUS reports it saved, with the autorun flag asked for."""
    device.save(autorun, cycles, table.crc32)
    st = device.status()
    if st["saved_crc32"] != table.crc32 or st["autorun"] != int(bool(autorun)):
        raise DeviceError(f"the board on {device.name} does not report the table as saved")
    return st


def run(the_plan, url, progress=None, poll_s=POLL_S, autorun=False):
    """Upload, verify, play the plan's cycles and summarise; Ctrl-C sends STOP (the servos hold).

    With autorun, the table is also saved (before playing) to play the same cycles at every power-up."""
    with connected(url, the_plan.calibration) as device:
        crc = _upload_verified(device, the_plan.table)
        if autorun:
            _save_verified(device, the_plan.table, True, the_plan.cycles)
        if ports.measures_pulses(device.port):
            device.port.clear_pulses()
        device.start(the_plan.cycles)
        interrupted = False
        try:
            st = _wait(device, the_plan, progress, poll_s)
        except KeyboardInterrupt:
            device.stop()
            st, interrupted = device.status(), True
        result = _summary(the_plan, device, st, crc, interrupted)
        result.autorun = bool(autorun)
        return result


def _summary(the_plan, device, st, crc, interrupted):
    table, pred = the_plan.table, the_plan.prediction
    result = RunResult(
        port=device.name, cycles=the_plan.cycles, cycles_done=st["cycles_done"],
        duration_s=st["cycles_done"] * table.cycle_frames * FRAME_S + (
            st["frame_in_cycle"] * FRAME_S if interrupted else 0.0),
        predicted_mm=pred.net_mm_per_cycle * st["cycles_done"], predicted_mm_s=pred.va_mm_s,
        table_crc32=crc, link=device.link.as_dict(), faults=st["faults"], interrupted=interrupted)
    port = device.port
    start = getattr(port, "playback_start_feet", lambda: None)() if ports.is_simulated(port) else None
    if start is not None:
        end = port.simulated_feet()
        moved = tuple(b - a for a, b in zip(start, end))
        result.simulated_feet_mm = moved
        result.simulated_mm = sum(moved) / 3
    if ports.measures_pulses(port):
        ticks = [(round(f.ch0_ticks), round(f.ch1_ticks)) for f in port.pulses()]
        first = measure.playback_start(ticks, table)
        if first is not None:
            result.measured_mm, result.measured_feet_mm = measure.displacement_mm(ticks[first:], the_plan.calibration)
    result.link["board"] = {k: st[k] for k in ("frames_ok", "crc_errors", "resyncs", "duplicates")}
    return result


def identify(url):
    """The board's IDENTIFY fields."""
    with connected(url) as device:
        return dict(device.info, port=device.name)


def status(url):
    """The board's STATUS fields (opening an UNO's port resets it: expect IDLE on hardware)."""
    with connected(url) as device:
        return dict(device.status(), port=device.name)


@dataclass
class SaveResult:
    """What `snailctl save` left on the board."""

    port: str
    table_crc32: int
    autorun: bool
    cycles: int
    table_bytes: int
    link: dict

    def as_dict(self):
        return {"port": self.port, "saved_crc32": f"{self.table_crc32:08x}", "autorun": self.autorun,
                "cycles": self.cycles, "table_bytes": self.table_bytes, "link": self.link}


def save(the_plan, url, autorun):
    """Upload the plan's table (opening the port reset the board), verify it, save it with the autorun flag."""
    with connected(url, the_plan.calibration) as device:
        _upload_verified(device, the_plan.table)
        _save_verified(device, the_plan.table, autorun, the_plan.cycles)
        return SaveResult(device.name, the_plan.table.crc32, bool(autorun), the_plan.cycles,
                          len(the_plan.table.to_bytes()), device.link.as_dict())


def forget(url):
    """Invalidate the saved table and stop what it autoran at the reset (the servos hold); the status after."""
    with connected(url) as device:
        device.forget()
        if device.status()["state"] in (State.RAMP, State.RUN):
            device.stop()
        st = device.status()
        if st["saved_crc32"] != 0:
            raise DeviceError(f"the board on {device.name} still reports a saved table")
        return dict(st, port=device.name)


def stop(url):
    """Send STOP (the servos hold) and return the status after it."""
    with connected(url) as device:
        device.stop()
        return dict(device.status(), port=device.name)
