"""What each board command does on a connected board, without printing: upload -> verify -> run; save,
forget, status, stop, release.

Every operation takes a connected BoardClient; connected(url) is the one place that opens a port, so a
caller with several things to do (an experiment's trials) opens it once: on an UNO every open is a
reset. The CLI parses options and prints; everything here returns values or raises SnailError. The plan is
made and checked (gait, calibration, limits, cycles) before a port is opened, so bad input sends
nothing. A run reports its progress to an optional callable, one Progress event at a time (the
CLI's progress display), and returns what the board did (RunRecord: its counters, and the pulses and
feet its observer showed, where the port has one: snailctl.observer); what that means as motion is the
model's (snailctl.model.measure.run_motion).
"""
import contextlib
from dataclasses import dataclass

from snailctl.board import feedback as fb
from snailctl.board import ports, served
from snailctl.board.client import BoardClient
from snailctl.errors import BoardError, Terminated, UsageError, stopped_by
from snailctl.table.build import ramp_frames as build_ramp_frames
from snailctl.wire import defs as P
from snailctl.wire.defs import FRAME_S, State

POLL_S = 0.5
VIRTUAL_FRAMES_MAX = 1_000_000   # a run on a virtual board: 5.6 h of board time, simulated (or emulated) frame by
                                 # frame and every frame's pulses kept: about 1 s and 100 MB on snailsim://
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
    feedback: object = None    # with slip feedback: the last cycle the board evaluated (board.feedback.CycleRecord)


def _report(progress, *args, **kwargs):
    if progress is not None:
        progress(Progress(*args, **kwargs))


@dataclass(frozen=True)
class RunRecord:
    """What the board did in one run, as the host saw it (no model in it: see model.measure.run_motion)."""

    port: str
    cycles: int               # asked for (0 = until STOP)
    cycles_done: int
    frame_in_cycle: int       # frames played of the cycle a stop cut short (0 when the run ended on a whole cycle)
    duration_s: float         # board time played: the whole cycles and those frames
    table_crc32: int
    faults: int               # STATUS's fault bits at the end
    link: dict                # the host's link counters on this connection, and `board`: the board's since boot
    interrupted: bool = False
    terminated: bool = False      # stopped by a signal, not Ctrl-C
    stopped_by: str = None        # "Ctrl-C", "SIGTERM", "SIGHUP", "SIGQUIT" when interrupted
    autorun: bool = False
    build_id: int = None      # the board's snailfw build (IDENTIFY)
    board_state: int = None   # STATUS's state when the run ended (wire.defs.State): HOLD unless the board failed
    pulses: object = None     # the observer's (tail, head) pulses in ticks of every frame from START on, as a
                              # (frames, 2) array; None on a real board
    feet_mm: tuple = None     # a simulated robot's feet: ((x1, x2, x3) when playback began, or None if it did
                              # not, (x1, x2, x3) at the end) in mm; None where the board simulates none
    feet_frames_mm: object = None   # a simulated robot's feet after each frame of `pulses`, a (frames, 3) array
    feedback: dict = None     # with slip feedback: the board's slip_events, slip_mm and the period played at the end
    feedback_cycles: tuple = ()   # with slip feedback: a board.feedback.CycleRecord per cycle evaluated

    def as_dict(self):
        """The record's fields for a document (the pulses and feet left out: they are the motion's input)."""
        return {"port": self.port, "cycles": self.cycles_done, "cycles_requested": self.cycles,
                "frame_in_cycle": self.frame_in_cycle, "duration_s": self.duration_s,
                "table_crc32": f"{self.table_crc32:08x}", "faults": self.faults, "interrupted": self.interrupted,
                "terminated": self.terminated, "autorun": self.autorun,
                "build_id": None if self.build_id is None else f"{self.build_id:08x}", "link": self.link,
                **({} if self.feedback is None else {"feedback": self.feedback})}


@contextlib.contextmanager
def connected(url, calibration=None, progress=None):
    """An identified BoardClient on the port `url` (auto, a path or a URL), closed afterwards: the one place
    that opens a port. `calibration`: the simulated servos' on snailsim:// (ports.open_port); give the plan's.
    A port that a `snailctl serve` owns is not opened: the client speaks through the owner (board.served), as to
    a real board (no observer: the owner's board runs on its own clock), and the calibration is the owner's."""
    served_port = served.find(url) if isinstance(url, str) else None
    port = (ports.OpenPort(served_port, url) if served_port is not None else ports.open_port(url, calibration))
    try:
        board = BoardClient(port.serial, name=port.name, observer=port.observer)
        _report(progress, "connecting")
        board.connect()
        yield board
    except BaseException:
        with contextlib.suppress(BoardError):   # the error in flight says more than a port that closed badly
            port.close()
        raise
    port.close()


def _wait(board, the_plan, progress, poll_s, watcher=None, slowest_step=None):
    """Poll STATUS until the board holds after the last cycle; the last status. With a feedback `watcher` the
    period changes as the board plays: it polls FEEDBACK_STATUS too, three times a cycle, and the time allowed is
    the run's at the slowest step the feedback may take."""
    table, cycles = the_plan.table, the_plan.cycles
    ramp = build_ramp_frames(table)
    cycle_frames = table.cycle_frames
    total_s = the_plan.frames_total * FRAME_S
    limit_s = total_s * 1.5 + 10.0
    if watcher is not None:
        limit_s = (ramp + cycles * table.wrap / slowest_step) * FRAME_S * 1.5 + 10.0
    waited_s, frames_ok = 0.0, None
    while True:
        wait_s = _next_poll_s(total_s - waited_s, total_s, poll_s)
        if watcher is not None:
            wait_s = max(FRAME_S, min(wait_s, watcher.cycle_s() / 3))
        board.sleep(wait_s)
        waited_s += wait_s
        st = board.status()
        if watcher is not None:
            watcher.poll(board, waited_s)
        if frames_ok is not None and 0 < (frames_ok - st["frames_ok"]) % 65536 < 32768:
            raise BoardError(f"the board on {board.name} reset during the run (servo power dip?)")
        frames_ok = st["frames_ok"]
        if st["state"] == State.RAMP:
            _report(progress, "ramping", min(ramp, round(waited_s / FRAME_S)), ramp, 0, cycles,
                    (the_plan.frames_total - min(ramp, waited_s / FRAME_S)) * FRAME_S)
        elif st["state"] == State.RUN or (st["state"] == State.HOLD and st["cycles_done"] >= cycles):
            if watcher is not None:
                cycle_frames = watcher.cycle_s() / FRAME_S
            done = min(cycles * cycle_frames, st["cycles_done"] * cycle_frames + st["frame_in_cycle"])
            _report(progress, "playing", int(done), int(cycles * cycle_frames), min(cycles, st["cycles_done"] + 1),
                    cycles, (cycles * cycle_frames - done) * FRAME_S,
                    watcher.cycles[-1] if watcher is not None and watcher.cycles else None)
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


def upload_checked(board, table, progress=None):
    """Upload `table` to the connected `board` to START it (stopping what plays, refusing servos held outside its
    limits); its CRC-32 once the board reports it in use."""
    return _upload_verified(board, table, progress, to_start=True)


def _save_verified(board, table, autorun, cycles, feedback=False):
    """SAVE the table in use (with the feedback in use, if asked) and check that STATUS reports it saved, with the
    autorun flag asked for."""
    board.save(autorun, cycles, table.crc32, feedback=feedback)
    st = board.status()
    if st["saved_crc32"] != table.crc32 or st["autorun"] != int(bool(autorun)):
        raise BoardError(f"the board on {board.name} does not report the table as saved")
    return st


def check_run(url, the_plan):
    """UsageError (naming --cycles) if `the_plan` is to play on the virtual board of `url` (snailsim://,
    avrsim://) for more than VIRTUAL_FRAMES_MAX frames; a real board plays as long as asked. Before the port opens."""
    if ports.scheme(url) in ports.VIRTUAL_SCHEMES:
        _check_virtual_frames(the_plan, url)


def _check_virtual_frames(the_plan, name):
    if the_plan.frames_total > VIRTUAL_FRAMES_MAX:
        raise UsageError(f"{the_plan.cycles} cycles and the ramp are {the_plan.frames_total:.0f} frames: a run on a virtual board ({ports.scheme(name)}://) plays at most {VIRTUAL_FRAMES_MAX}, each "
                         "simulated and kept: use fewer cycles.", "cycles")


def check_sensor(board):
    """BoardError, before anything is sent, for a board whose IDENTIFY says it found no accelerometer."""
    if not (board.info or {}).get("sensors", 0) & 1:
        raise BoardError(f"the board on {board.name} found no accelerometer at power-up, so it cannot feel a slip: "
                         "fit an MPU-6050 to the body (docs/feedback.md), or run without --feedback")


def run(board, the_plan, progress=None, poll_s=POLL_S, autorun=False, feedback=None):
    """Upload, verify and play the plan's cycles on the connected `board`; what it did (RunRecord). Ctrl-C
    sends STOP (the servos hold) and ends the run as interrupted. With `feedback` (board.feedback.FeedbackPlan)
    the board detects slip, and in mode adapt changes its speed, as it plays (FEEDBACK before START; a board
    without a sensor refuses it in one sentence before anything plays).

    With autorun, the table is also saved (before playing) to play the same cycles at every power-up. On a virtual
    board (one with an observer) a run longer than VIRTUAL_FRAMES_MAX frames is refused before anything is sent."""
    if board.observer is not None:
        _check_virtual_frames(the_plan, board.name)
    if feedback is not None:
        check_sensor(board)
    crc = _upload_verified(board, the_plan.table, progress, to_start=True)
    watcher = None
    if feedback is not None:
        board.feedback(**feedback.fields)
        watcher = fb.Watcher(the_plan.table, fb.cycle_per_period(the_plan.gait))
    elif (board.info or {}).get("sensors", 0) & 1:
        board.feedback(P.FB_MODE_OFF)   # a feedback left on by an earlier run would change this one's speed
    if autorun:
        _save_verified(board, the_plan.table, True, the_plan.cycles, feedback=feedback is not None)
    observer = board.observer
    if observer is not None:
        observer.clear_pulses()
    board.start(the_plan.cycles)
    _report(progress, "ramping", 0, build_ramp_frames(the_plan.table), 0, the_plan.cycles,
            the_plan.frames_total * FRAME_S)
    interrupted = terminated = False
    by = None
    try:
        st = _wait(board, the_plan, progress, poll_s, watcher,
                   None if feedback is None else feedback.fields["step_min"])
    except KeyboardInterrupt as e:   # Ctrl-C, or SIGTERM, SIGHUP, SIGQUIT (Terminated): the servos hold
        board.stop()
        st, interrupted, terminated, by = board.status(), True, isinstance(e, Terminated), stopped_by(e)
    part = st["frame_in_cycle"] if interrupted else 0
    feet = None
    if observer is not None and observer.feet_mm() is not None:
        feet = (observer.playback_start_feet_mm(), observer.feet_mm())
    counters = {k: st[k] for k in ("frames_ok", "crc_errors", "resyncs", "duplicates")}
    summary = None
    if watcher is not None:
        watcher.poll(board, None)
        summary = watcher.summary()
    return RunRecord(
        port=board.name, cycles=the_plan.cycles, cycles_done=st["cycles_done"], frame_in_cycle=part,
        duration_s=(st["cycles_done"] * the_plan.table.cycle_frames + part) * FRAME_S, table_crc32=crc,
        faults=st["faults"], link=dict(board.link.as_dict(), board=counters), interrupted=interrupted,
        terminated=terminated, stopped_by=by, autorun=bool(autorun), build_id=board.info["build_id"] if board.info else None,
        board_state=st["state"], pulses=None if observer is None else observer.pulses(), feet_mm=feet,
        feet_frames_mm=None if observer is None else observer.feet_frames_mm(), feedback=summary,
        feedback_cycles=tuple(watcher.cycles) if watcher is not None else ())


def identify(board):
    """The board's IDENTIFY fields (as connected() read them) and its port."""
    return dict(board.info, port=board.name)


def status(board):
    """The board's STATUS fields and its port (opening an UNO's port resets it: expect IDLE on hardware)."""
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
    feedback: bool = False    # the slip feedback saved with the table (applied at every power-up)

    def as_dict(self):
        return {"port": self.port, "saved_crc32": f"{self.table_crc32:08x}", "autorun": self.autorun,
                "cycles": self.cycles, "table_bytes": self.table_bytes, "feedback": self.feedback, "link": self.link}


def save(board, the_plan, autorun, feedback=None):
    """Upload the plan's table to the connected `board` (an UNO's was reset when its port opened), verify
    it, save it with the autorun flag; with `feedback` (board.feedback.FeedbackPlan) the board keeps it with the
    table and applies it at every power-up, so an untethered robot detects its slips and adapts on its own.

    Saving starts nothing, so servos held outside the table's limits do not matter here: an autorun
    table starts at power-up, from the calibration's centre."""
    if feedback is not None:
        check_sensor(board)
    _upload_verified(board, the_plan.table)
    if feedback is not None:
        board.feedback(**feedback.fields)
    _save_verified(board, the_plan.table, autorun, the_plan.cycles, feedback=feedback is not None)
    return SaveResult(board.name, the_plan.table.crc32, bool(autorun), the_plan.cycles,
                      len(the_plan.table.to_bytes()), board.link.as_dict(), feedback is not None)


def forget(board):
    """Invalidate the saved table and stop what it autoran at the reset (the servos hold); the status after."""
    board.forget()
    if board.status()["state"] in (State.RAMP, State.RUN):
        board.stop()
    st = board.status()
    if st["saved_crc32"] != 0:
        raise BoardError(f"the board on {board.name} still reports a saved table")
    return dict(st, port=board.name)


def stop(board):
    """Send STOP (the servos hold) and return the status after it."""
    board.stop()
    return dict(board.status(), port=board.name)


def release(board):
    """Send RELEASE (no pulses: the servos go limp, as after power-up) and return the status after it."""
    board.release()
    return dict(board.status(), port=board.name)
