"""What each board command does, without printing: upload -> verify -> run -> summary; save, forget, status,
stop, release.

The CLI parses options and prints; everything here returns values or raises SnailError. The plan is
made and checked (gait, calibration, limits, cycles) before a port is opened, so bad input sends
nothing. A run reports its progress to an optional callable, one Progress event at a time (the
CLI's progress display); the board's observer, where the port has one (snailctl.observer), adds the
simulated and measured motion.
"""
import contextlib
from dataclasses import dataclass

from snailctl.board import ports
from snailctl.board.client import BoardClient
from snailctl.errors import BoardError, Terminated
from snailctl.model import measure, quasistatic
from snailctl.table.build import ramp_frames as build_ramp_frames
from snailctl.wire.defs import FRAME_S, State

POLL_S = 0.5
PHASES = ("connecting", "uploading", "ramping", "playing")


@dataclass(frozen=True)
class Progress:
    """Where a run is: its phase (one of PHASES), how far into it (done of total: chunks while
    uploading, frames while ramping and playing), the cycle it plays and the board time left."""

    phase: str
    done: int = 0
    total: int = 0
    cycle: int = 0
    cycles: int = 0
    seconds_left: float = None


def _report(progress, *args, **kwargs):
    if progress is not None:
        progress(Progress(*args, **kwargs))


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
    terminated: bool = False
    autorun: bool = False
    build_id: int = None      # the board's snailfw build (IDENTIFY)

    def as_dict(self):
        out = {"port": self.port, "cycles": self.cycles_done, "cycles_requested": self.cycles,
               "duration_s": self.duration_s, "predicted_mm": self.predicted_mm,
               "predicted_mm_s": self.predicted_mm_s, "table_crc32": f"{self.table_crc32:08x}",
               "faults": self.faults, "interrupted": self.interrupted, "terminated": self.terminated,
               "autorun": self.autorun,
               "link": self.link}
        if self.simulated_mm is not None:
            out["simulated_mm"] = self.simulated_mm
            out["simulated_feet_mm"] = list(self.simulated_feet_mm)
        if self.measured_mm is not None:
            out["measured_mm"] = self.measured_mm
            out["measured_feet_mm"] = list(self.measured_feet_mm)
        return out


@contextlib.contextmanager
def connected(url, calibration=None, progress=None):
    """An identified BoardClient on the port `url` (auto, a path or a URL), closed afterwards."""
    port = ports.open_port(url, calibration)
    try:
        board = BoardClient(port.serial, name=port.name, observer=port.observer)
        _report(progress, "connecting")
        board.connect()
        yield board
    finally:
        port.close()


def _wait(board, the_plan, progress, poll_s):
    """Poll STATUS until the board holds after the last cycle; the last status."""
    table, cycles = the_plan.table, the_plan.cycles
    ramp = build_ramp_frames(table)
    cycle_frames = table.cycle_frames
    total_s = the_plan.frames_total * FRAME_S
    limit_s = total_s * 1.5 + 10.0
    waited_s, frames_ok = 0.0, None
    while True:
        wait_s = _next_poll_s(total_s - waited_s, total_s, poll_s)
        board.sleep(wait_s)
        waited_s += wait_s
        st = board.status()
        if frames_ok is not None and 0 < (frames_ok - st["frames_ok"]) % 65536 < 32768:
            raise BoardError(f"the board on {board.name} reset during the run (servo power dip?)")
        frames_ok = st["frames_ok"]
        if st["state"] == State.RAMP:
            _report(progress, "ramping", min(ramp, round(waited_s / FRAME_S)), ramp, 0, cycles,
                    (the_plan.frames_total - min(ramp, waited_s / FRAME_S)) * FRAME_S)
        elif st["state"] == State.RUN or (st["state"] == State.HOLD and st["cycles_done"] >= cycles):
            done = min(cycles * cycle_frames, st["cycles_done"] * cycle_frames + st["frame_in_cycle"])
            _report(progress, "playing", int(done), int(cycles * cycle_frames), min(cycles, st["cycles_done"] + 1),
                    cycles, (cycles * cycle_frames - done) * FRAME_S)
        if st["state"] == State.HOLD and st["cycles_done"] >= cycles:
            return st
        if st["table_crc32"] != table.crc32:
            raise BoardError(f"the board on {board.name} reset during the run (servo power dip?)")
        if st["state"] in (State.IDLE, State.HOLD):
            raise BoardError(f"the board on {board.name} stopped after {st['cycles_done']} of {cycles} cycles")
        if waited_s > limit_s:
            raise BoardError(f"the board on {board.name} did not finish {cycles} cycles in {limit_s:.0f} s")


def _next_poll_s(remaining_s, total_s, poll_s):
    """How long to wait before the next STATUS, on the board's clock: a hundredth of the run (at least
    poll_s) while it plays, then just past its expected end, then poll_s until it holds."""
    if remaining_s <= 0:
        return poll_s
    return min(max(poll_s, total_s / 100), remaining_s + 2 * FRAME_S)


def _held_outside(board, st, table):
    """The sentence refusing to play `table` from servos held (STATUS `st`) outside its limits, or None.

    START would refuse it (HELD_OUTSIDE): its ramp would begin outside the limits. The session does
    not RELEASE on its own: the servos would then jump to the calibration's centre at full speed."""
    held = (st["ch0_ticks"], st["ch1_ticks"])
    if st["state"] != State.HOLD or all(lo <= p <= hi for p, lo, hi in zip(held, table.min_ticks, table.max_ticks)):
        return None
    return (f"the servos on {board.name} hold at {held[0] / 2:g} us (tail) and {held[1] / 2:g} us (head), "
            f"outside this calibration's limits ({table.min_ticks[0] / 2:g}-{table.max_ticks[0] / 2:g} us tail, "
            f"{table.min_ticks[1] / 2:g}-{table.max_ticks[1] / 2:g} us head), so the table was not sent: "
            f"`snailctl release --port {board.name}` lets them go limp (the next run ramps from the "
            "calibration's centre), or use a calibration whose limits include them")


def _upload_verified(board, table, progress=None, to_start=False):
    """Stop the board if it plays (an autorun table may, after the reset), upload `table`, check it is in use.

    With to_start, refuses (before uploading) a table that START would refuse from the held pulses."""
    st = board.status()
    if st["state"] in (State.RAMP, State.RUN):
        board.stop()
        st = board.status()
    refusal = _held_outside(board, st, table) if to_start else None
    if refusal:
        raise BoardError(refusal)
    _report(progress, "uploading", 0, len(table.chunks()))
    crc = board.upload(table, lambda done, total: _report(progress, "uploading", done, total))
    if board.status()["table_crc32"] != table.crc32:
        raise BoardError(f"the board on {board.name} does not report the uploaded table as in use")
    return crc


def _save_verified(board, table, autorun, cycles):
    """SAVE the table in use and check that STATUS reports it saved, with the autorun flag asked for."""
    board.save(autorun, cycles, table.crc32)
    st = board.status()
    if st["saved_crc32"] != table.crc32 or st["autorun"] != int(bool(autorun)):
        raise BoardError(f"the board on {board.name} does not report the table as saved")
    return st


def run(the_plan, url, progress=None, poll_s=POLL_S, autorun=False):
    """Upload, verify, play the plan's cycles and summarise; Ctrl-C sends STOP (the servos hold).

    With autorun, the table is also saved (before playing) to play the same cycles at every power-up."""
    with connected(url, the_plan.calibration, progress) as board:
        crc = _upload_verified(board, the_plan.table, progress, to_start=True)
        if autorun:
            _save_verified(board, the_plan.table, True, the_plan.cycles)
        if board.observer is not None:
            board.observer.clear_pulses()
        board.start(the_plan.cycles)
        _report(progress, "ramping", 0, build_ramp_frames(the_plan.table), 0, the_plan.cycles,
                the_plan.frames_total * FRAME_S)
        interrupted = terminated = False
        try:
            st = _wait(board, the_plan, progress, poll_s)
        except KeyboardInterrupt as e:   # Ctrl-C, or SIGTERM (Terminated): the servos hold
            board.stop()
            st, interrupted, terminated = board.status(), True, isinstance(e, Terminated)
        result = _summary(the_plan, board, st, crc, interrupted)
        result.autorun, result.terminated = bool(autorun), terminated
        result.build_id = board.info["build_id"] if board.info else None
        return result


def _summary(the_plan, board, st, crc, interrupted):
    table, pred = the_plan.table, quasistatic.predict(the_plan.gait)
    result = RunResult(
        port=board.name, cycles=the_plan.cycles, cycles_done=st["cycles_done"],
        duration_s=st["cycles_done"] * table.cycle_frames * FRAME_S + (
            st["frame_in_cycle"] * FRAME_S if interrupted else 0.0),
        predicted_mm=measure.predicted_displacement_mm(
            the_plan.gait, st["cycles_done"], st["frame_in_cycle"] if interrupted else 0), predicted_mm_s=pred.va_mm_s,
        table_crc32=crc, link=board.link.as_dict(), faults=st["faults"], interrupted=interrupted)
    observer = board.observer
    if observer is not None and observer.feet_mm() is not None:   # a simulated robot: its feet
        start = observer.playback_start_feet_mm()
        if start is not None:
            moved = tuple(b - a for a, b in zip(start, observer.feet_mm()))
            result.simulated_feet_mm = moved
            result.simulated_mm = sum(moved) / 3
    elif observer is not None:   # an emulated board: the measured pulses through the model
        ticks = observer.pulses()
        first = measure.playback_start(ticks, table)
        if first is not None:
            result.measured_mm, result.measured_feet_mm = measure.displacement_mm(ticks[first:], the_plan.calibration)
    result.link["board"] = {k: st[k] for k in ("frames_ok", "crc_errors", "resyncs", "duplicates")}
    return result


def identify(url):
    """The board's IDENTIFY fields."""
    with connected(url) as board:
        return dict(board.info, port=board.name)


def status(url):
    """The board's STATUS fields (opening an UNO's port resets it: expect IDLE on hardware)."""
    with connected(url) as board:
        return dict(board.status(), port=board.name)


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
    """Upload the plan's table (opening the port reset the board), verify it, save it with the autorun flag.

    Saving starts nothing, so servos held outside the table's limits do not matter here: an autorun
    table starts at power-up, from the calibration's centre."""
    with connected(url, the_plan.calibration) as board:
        _upload_verified(board, the_plan.table)
        _save_verified(board, the_plan.table, autorun, the_plan.cycles)
        return SaveResult(board.name, the_plan.table.crc32, bool(autorun), the_plan.cycles,
                          len(the_plan.table.to_bytes()), board.link.as_dict())


def forget(url):
    """Invalidate the saved table and stop what it autoran at the reset (the servos hold); the status after."""
    with connected(url) as board:
        board.forget()
        if board.status()["state"] in (State.RAMP, State.RUN):
            board.stop()
        st = board.status()
        if st["saved_crc32"] != 0:
            raise BoardError(f"the board on {board.name} still reports a saved table")
        return dict(st, port=board.name)


def stop(url):
    """Send STOP (the servos hold) and return the status after it."""
    with connected(url) as board:
        board.stop()
        return dict(board.status(), port=board.name)


def release(url):
    """Send RELEASE (no pulses: the servos go limp, as after power-up) and return the status after it."""
    with connected(url) as board:
        board.release()
        return dict(board.status(), port=board.name)
