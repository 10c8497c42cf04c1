"""Run a protocol's trials on a board and record each in the notebook as it finishes.

Every trial is planned and checked first (protocols.plan): bad input raises before a port is opened.
The port is opened once for the whole experiment (an UNO resets at every open) and the board identified
(firmware build, protocol version); then each trial is one snailctl.board.session.run on it, and its
RunRecord becomes motion through snailctl.model.measure.run_motion: what the board itself reports is
snailsim://'s simulated feet, or the emulated firmware's measured pulses. A trial is written in one
transaction when it ends. Ctrl-C stops the robot (session.run sends STOP) and ends the experiment as
'interrupted' with the trials done so far; resume() plays the ones still missing.

The notebook is checked before the port opens (damage, a lock, a read-only file or folder). A trial that
played but that the notebook then refuses (locked past its busy timeout, full, read-only, damaged) is kept
beside it (snailctl.experiment.pending), the experiment stops before its next trial, and the one sentence
says where the trial is; the next command that opens the notebook adds it.

With a camera (snailctl.video.camera: the virtual one, on a virtual board, filming each trial when it ends; or a
real one, snailctl.video.capture, opened before the port and filming each trial while it plays), each trial's
video goes into NOTEBOOK.videos/ beside the notebook, the video tracked, and its path, SHA-256, tracked feet and displacement
stored with the trial (measured_source "tracked-video").
"""
import contextlib
from dataclasses import asdict, dataclass

from snailctl import __version__
from snailctl.board import session
from snailctl.errors import BoardError, NotebookError, SnailError, UsageError, stopped_by
from snailctl.experiment import notebook_rows, protocols, tracking
from snailctl.experiment.notebook import Trial, now
from snailctl.model import measure
from snailctl.wire.defs import FRAME_S


@dataclass
class Progress:
    """Where an experiment is: trial `number` of `trials` (1-based), that trial's fraction done, and the
    board time left for the whole experiment in seconds."""

    number: int
    trials: int
    trial: protocols.TrialPlan
    fraction: float
    time_left_s: float


@dataclass
class Outcome:
    """What run() or resume() left in the notebook."""

    experiment_id: int
    trials: list          # the experiment's recorded trials (notebook.Trial), in order
    trials_planned: int
    interrupted: bool
    stopped_by: str = None   # "Ctrl-C" or the signal's name when interrupted

    def as_dict(self):
        return {"experiment_id": self.experiment_id, "trials": [t.as_dict() for t in self.trials]}


def _device(motion):
    """(kind, mm, feet) that the board itself reported, or (None, None, None) for a real robot."""
    if motion.simulated_mm is not None:
        return "simulated", motion.simulated_mm, list(motion.simulated_feet_mm)
    if motion.measured_mm is not None:
        return "emulated", motion.measured_mm, list(motion.measured_feet_mm)
    return None, None, None


def _row(trial, record, motion, calibration, about, started_at):
    """The notebook row of a trial played: its plan and prediction, what the board did and its motion."""
    plan, pred = trial.plan, trial.prediction
    kind, device_mm, device_feet = _device(motion)
    return {
        "idx": trial.index, "waveform": plan.gait.waveform, "period_s": plan.gait.period_s,
        "phase_s": trial.phase_s, "phase_label": trial.phase_label, "cycles": plan.cycles,
        "gait_json": notebook_rows.dumps(asdict(plan.gait)),
        "predicted_mm": pred.net_mm_per_cycle * plan.cycles, "predicted_va_mm_s": pred.va_mm_s,
        "predicted_pa_mw": pred.pa_mw,
        "predicted_feet_json": notebook_rows.dumps([x * plan.cycles for x in pred.feet_mm_per_cycle]),
        "device_mm": device_mm, "device_kind": kind,
        "device_feet_json": None if device_feet is None else notebook_rows.dumps(device_feet),
        "run_json": notebook_rows.dumps(dict(record.as_dict(), **motion.as_dict())),
        "calibration_json": notebook_rows.dumps(calibration.as_dict()), "port": record.port,
        "firmware_build": about["firmware_build"], "protocol_version": about["protocol_version"],
        "host_version": __version__,
        "started_at": started_at, "finished_at": now(),
    }


def calibration_of(stored_json):
    """The Calibration an experiment was planned with, from its notebook record."""
    return notebook_rows.calibration(notebook_rows.loads(stored_json))


def _about(board):
    """The connected board's firmware build and protocol version, as the notebook keeps them."""
    return {"firmware_build": f"{board.info['build_id']:08x}", "protocol_version": board.info["proto_version"]}


def _state(experiment_id, state):
    return {"op": "state", "experiment_id": experiment_id, "state": state,
            "finished_at": now() if state == "done" else None}


def _kept(book, experiment_id, error, what, ops):
    """The notebook refused to write `what` (error, a NotebookError): keep `ops` beside it; the error to raise,
    one sentence saying where they are."""
    path, why_not = book.keep(ops)
    resume = f"`snailctl experiment run --resume {experiment_id}`"
    if path is None:
        return type(error)(f"cannot write {what} to the notebook {book.path}: {error.reason}; nor keep it "
                           f"({why_not}): it is lost, and {resume} plays it again.", error.reason)
    return type(error)(f"cannot write {what} to the notebook {book.path}: {error.reason}; it is kept in {path}, "
                       f"which the next snailctl command to open the notebook adds to it, and {resume} goes on.",
                       error.reason)


def _record(book, experiment_id, trial, row):
    """Write a trial that played, or keep it beside the notebook (and stop the experiment); its id."""
    op = {"op": "trial", "experiment_id": experiment_id, "row": row}
    try:
        return book.add_trial(experiment_id, row)
    except NotebookError as e:
        raise _kept(book, experiment_id, e, f"trial {trial.index + 1} of experiment {experiment_id}",
                    [op, _state(experiment_id, "interrupted")]) from None
    except KeyboardInterrupt:   # while the lock was waited for: kept too (if it was written, taking it adds nothing)
        book.keep([op])
        raise


def _measured(book, experiment_id, trial_id, measured_mm):
    """Write what the user measured at the prompt, or keep it beside the notebook (and stop the experiment)."""
    try:
        book.set_measured(trial_id, measured_mm, "prompt")
    except NotebookError as e:
        op = {"op": "measured", "trial_id": trial_id, "measured_mm": measured_mm, "source": "prompt"}
        raise _kept(book, experiment_id, e, f"the measured displacement of trial {trial_id}",
                    [op, _state(experiment_id, "interrupted")]) from None


def _end(book, experiment_id, state):
    """Set the experiment's end state, or keep it beside the notebook; the NotebookError if it had to be kept."""
    try:
        book.set_state(experiment_id, state)
    except NotebookError as e:
        path, _ = book.keep([_state(experiment_id, state)])
        where = f"kept in {path}, which the next snailctl command to open the notebook adds to it" if path \
            else "not kept"
        return type(e)(f"cannot mark experiment {experiment_id} {state} in the notebook {book.path}: {e.reason}; "
                       f"every trial played is recorded, and its end is {where}.", e.reason)
    return None


def _videos_folder(book):
    folder = book.videos_folder()
    try:
        folder.mkdir(exist_ok=True)
    except OSError as e:
        raise UsageError(f"cannot make the videos' folder {folder}: {e.strerror or e}.", "camera") from None
    return folder


def _film(book, experiment_id, trial, trial_id, record, camera, filmed=None):
    """Film a trial that played with the virtual `camera` (or take what a real one `filmed` while it played),
    track the video, and store the video's record, the tracked feet and the displacement they give with it."""
    from snailctl.video import camera as cameras, track   # OpenCV: only for an experiment with a camera
    folder = _videos_folder(book)
    name = f"experiment-{experiment_id}-trial-{trial_id}{camera.extension}"
    if filmed is not None:
        recording = filmed.moved_to(folder / name)
        tracked = track.track(recording.path)      # the markers in the tracker's default colours and distance
    else:
        recording = cameras.film(camera, trial.plan, record, folder / name)
        tracked = track.track(recording.path, **cameras.tracking_options(camera))
    trajectory = tracking.from_video(tracked, track.tracker_text(tracked))
    video = {"path": f"{folder.name}/{name}", "sha256": recording.sha256, "camera": camera.spec,
             "frames": recording.frames, "fps": recording.fps}
    try:
        book.add_video_trajectory(trial_id, trajectory, trajectory.displacement_mm(), video)
    except NotebookError as e:   # the trial is recorded; its video is on the disk, for `experiment track` later
        refused = _end(book, experiment_id, "interrupted")
        kept = "" if refused is None else " (nor could it mark the experiment interrupted)"
        raise type(e)(f"cannot write the video of trial {trial_id} to the notebook {book.path}: {e.reason}{kept}; "
                      f"the video is {recording.path}, and `snailctl experiment track {trial_id} {recording.path}` "
                      "stores it.", e.reason) from None


def _play(book, experiment_id, trials, todo, calibration, board, about, progress, ask_measured, camera=None,
          grabber=None):
    """Play the trials in `todo`; what stopped it early ("Ctrl-C", "SIGTERM", ...), or None. A real camera's
    `grabber` films each trial from just before it starts to just after it stops."""
    left_s = sum(t.plan.frames_total for t in todo) * FRAME_S
    for trial in todo:
        trial_s = trial.plan.frames_total * FRAME_S
        playing = trial.plan.cycles * trial.plan.table.cycle_frames   # what session.run's progress counts

        def report(frames, trial=trial, playing=playing, trial_s=trial_s, left_s=left_s):
            if progress:
                fraction = min(1.0, max(0.0, frames / playing))
                progress(Progress(trial.index + 1, len(trials), trial, fraction, left_s - fraction * trial_s))

        def on_event(event):   # session.Progress: only playback counts toward the trial's fraction
            if event.phase == "playing":
                report(event.done)

        report(0)
        started_at = now()
        if grabber is not None:
            grabber.begin(_videos_folder(book) / f"experiment-{experiment_id}-filming{camera.extension}")
        try:
            record = session.run(board, trial.plan, progress=on_event)
        except BaseException:
            if grabber is not None:
                grabber.abandon()           # the trial did not end: neither does its video
            raise
        if record.interrupted:
            if grabber is not None:
                grabber.abandon()
            return record.stopped_by
        filmed = grabber.end() if grabber is not None else None
        motion = measure.run_motion(trial.plan, record)
        row = _row(trial, record, motion, calibration, about, started_at)
        trial_id = _record(book, experiment_id, trial, row)
        report(playing)
        left_s -= trial_s
        if camera is not None:
            _film(book, experiment_id, trial, trial_id, record, camera, filmed)
        if ask_measured is not None:
            recorded = Trial(dict(row, id=trial_id, experiment_id=experiment_id), str(book.path))
            measured_mm = ask_measured(recorded, record)
            if measured_mm is not None:
                _measured(book, experiment_id, trial_id, measured_mm)
    return None


def _go(book, experiment_id, trials, done, calibration, board, about, progress, ask_measured, camera=None,
        grabber=None):
    todo = [t for t in trials if t.index not in done]
    book.set_state(experiment_id, "running")
    try:
        interrupted = _play(book, experiment_id, trials, todo, calibration, board, about, progress, ask_measured,
                            camera, grabber)
    except KeyboardInterrupt as e:
        interrupted = stopped_by(e)
    except NotebookError:
        raise            # what the notebook refused is kept, the experiment's end with it: leave the notebook be
    except SnailError as e:
        _end(book, experiment_id, "interrupted")
        try:
            kept = len(book.trials(experiment_id))
            trials_done = f"its {kept} trial{'' if kept == 1 else 's'} done"
        except NotebookError:
            trials_done = "the trials done"
        raise type(e)(f"{str(e).rstrip('.')}: experiment {experiment_id} keeps {trials_done}, and "
                      f"`snailctl experiment run --resume {experiment_id}` goes on.") from None
    except BaseException:
        _end(book, experiment_id, "interrupted")
        raise
    refused = _end(book, experiment_id, "interrupted" if interrupted else "done")
    if refused is not None:
        raise refused
    return Outcome(experiment_id, book.trials(experiment_id), len(trials), bool(interrupted), interrupted)


def check_camera(camera, url):
    """A virtual camera films a virtual board only (snailctl.video.camera): UsageError before the port is opened."""
    if camera is not None:
        from snailctl.board import ports
        from snailctl.video import camera as cameras
        cameras.check_board(camera, url, ports.scheme(url))


def _filming(camera):
    """A real camera (snailctl.video.capture.DeviceCamera) opened and reading, before the port opens: a Grabber
    to use as a context; nothing for the virtual camera, which films each trial after it ends."""
    from snailctl.video import capture   # no OpenCV until a camera opens
    if not isinstance(camera, capture.DeviceCamera):
        return contextlib.nullcontext()
    return camera.open()


def run(book, protocol, calibration, url, progress=None, ask_measured=None, camera=None):
    """Plan, check, then play every trial of `protocol` on the board at `url` (opened once), recording each
    in `book`.

    ask_measured(trial, record), if given, is called after each trial (the notebook's Trial, the session's
    RunRecord) and returns the displacement the user measured in mm, or None to skip. camera (a
    snailctl.video.camera.VirtualCamera), if given, films each trial, and the tracked video measures it."""
    trials = protocols.plan(protocol, calibration)
    check_camera(camera, url)
    book.check_writable()
    with _filming(camera) as grabber, session.connected(url, calibration) as board:
        about = _about(board)
        experiment_id = book.add_experiment(protocol, calibration, len(trials), url, about, __version__)
        return _go(book, experiment_id, trials, set(), calibration, board, about, progress, ask_measured, camera,
                   grabber)


def resume(book, experiment_id, url, progress=None, ask_measured=None, camera=None):
    """Play the trials an interrupted experiment still misses, with its own protocol and calibration."""
    row = book.experiment(experiment_id)
    if row["state"] == "done":
        raise UsageError(f"experiment {row['id']} is complete: there is nothing to resume.")
    protocol = book.decoded(row, "protocol_json")
    calibration = book.decoded(row, "calibration_json")
    trials = protocols.plan(protocol, calibration)
    done = {t.idx for t in book.trials(row["id"])}
    check_camera(camera, url)
    book.check_writable()
    with _filming(camera) as grabber, session.connected(url, calibration) as board:
        about = _about(board)
        if row["firmware_build"] not in (None, about["firmware_build"]):
            raise BoardError(f"experiment {row['id']} ran on firmware build {row['firmware_build']}, but the board "
                             f"on {url} has build {about['firmware_build']}: start a new experiment.")
        return _go(book, row["id"], trials, done, calibration, board, about, progress, ask_measured, camera, grabber)
