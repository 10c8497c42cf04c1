"""snailctl experiment: run a protocol of trials, record what was measured, import tracked trajectories."""
import sys

import click

from snailctl.cli import json_out, notebook_render
from snailctl.cli.video_commands import VIDEO_EXTENSIONS, tracked_video, video_options
from snailctl.cli.options import calibration_option, json_option, option, port_option
from snailctl.errors import UsageError, exit_code_stopped_by
from snailctl.experiment import notebook, tracking   # light: sqlite3, csv; the rest loads when a command runs

notebook_option = option(
    "--notebook", "notebook_path", metavar="FILE", envvar=notebook.ENV_VAR, default=None,
    help="The lab notebook (SQLite); default: $XDG_DATA_HOME/snailctl/notebook.sqlite.")


def open_book(notebook_path, create=False):
    """The notebook (a context manager), a note on stderr for the writes kept beside it that it took in."""
    book = notebook.open_notebook(notebook_path, create=create)
    for path, ops in book.taken:
        click.echo(notebook_render.taken(book.path, path, ops), err=True)
    return book


def _minutes(seconds):
    seconds = max(0, int(round(seconds)))
    return f"{seconds // 60} min {seconds % 60:02d} s" if seconds >= 60 else f"{seconds} s"


class ProgressLine:
    """One line on stderr: the trial, its gait, how far it is, the board time left (redrawn on a terminal)."""

    def __init__(self):
        self.tty, self.last, self.width = sys.stderr.isatty(), None, 0

    def __call__(self, p):
        g = p.trial.gait
        text = (f"trial {p.number}/{p.trials}: {g.waveform}, T = {g.period_s:g} s, phi = {p.trial.phase_label}, "
                f"{p.trial.plan.cycles} cycles: {p.fraction:4.0%}, {_minutes(p.time_left_s)} left (board time)")
        if self.tty:
            click.echo("\r" + text.ljust(self.width), nl=False, err=True)
            self.width = len(text)
        elif p.number != self.last:
            click.echo(text, err=True)
        self.last = p.number

    def end(self):
        if self.tty and self.last is not None:
            click.echo(err=True)


def _asker(mode):
    """ask_measured for the runner: prompt after each trial (always, or when the board reports no motion)."""
    if mode == "never" or (mode == "auto" and not sys.stdin.isatty()):
        return None

    closed = []   # stdin ended: no more prompts, every trial left unmeasured as Enter leaves it

    def ask(trial, record):
        if mode == "auto" and trial.device_mm is not None or closed:
            return None
        while True:
            try:
                text = click.prompt(f"\nmeasured displacement of trial {trial.id} in mm (Enter to skip)",
                                    default="", show_default=False, err=True).strip()
            except click.Abort as e:    # Ctrl-C or a signal at the prompt: end the experiment as during a trial
                if isinstance(e.__context__, EOFError):   # not Ctrl-C: the input ran out (< /dev/null, a pipe)
                    click.echo("\nno more input: the trials are left unmeasured (`snailctl experiment measure` "
                               "records them later).", err=True)
                    closed.append(True)
                    return None
                raise (e.__context__ if isinstance(e.__context__, KeyboardInterrupt) else KeyboardInterrupt()) from None
            if not text:
                return None
            try:
                return notebook.check_measured(float(text))
            except (ValueError, UsageError):
                click.echo(f"{text!r} is not a finite number of mm", err=True)
    return ask


@click.group()
def experiment():
    """Run the paper's experiments (protocols of trials) and record them in the lab notebook.

    \b
    Example:
      snailctl experiment run fig9-cosine-line --port snailsim://
    """


@experiment.command("run")
@click.argument("protocol", required=False)
@option("--resume", "resume_id", metavar="ID", default=None,
              help="Go on with an interrupted experiment: play the trials it still misses.")
@port_option
@notebook_option
@calibration_option
@option("--measure", "measure_mode", type=click.Choice(["auto", "always", "never"]), default="auto",
              envvar="SNAILCTL_MEASURE", show_envvar=True, show_default=True, help="Ask for the displacement you measured after each trial (auto: when the "
              "board reports none, i.e. a real robot, on a terminal).")
@option("--camera", "camera_spec", metavar="CAMERA", default=None,
        help="Film each trial and measure it from the video: a camera's device index (0) or a stream's URL "
             "(http://host/stream.mjpg, rtsp://...), or snailsim, the virtual camera of a virtual board "
             "(snailsim://?noise=2&codec=mp4v&...: docs/video.md).")
@json_option
def run_cmd(protocol, resume_id, port_url, notebook_path, calibration_path, measure_mode, camera_spec, as_json):
    """Run a protocol: fig7, fig8, fig9-cosine, fig9-cosine-line or a TOML file.

    Every trial is planned and checked before the first starts; each finished trial is recorded
    in the notebook at once (gait, prediction, what the board reports, calibration, firmware).
    Ctrl-C stops the robot and keeps the trials done; --resume ID goes on.

    \b
    Example:
      snailctl experiment run fig9-cosine-line --port snailsim://
      snailctl experiment run my-sweep.toml --port /dev/ttyACM0
      snailctl experiment run --resume 3 --port /dev/ttyACM0
      snailctl experiment run fig8 --port snailsim:// --camera snailsim
    """
    if (protocol is None) == (resume_id is None):
        raise UsageError("give a PROTOCOL (fig7, fig8, fig9-cosine, fig9-cosine-line or a .toml file), "
                         "or --resume ID, not both.")
    if resume_id is not None and click.get_current_context().get_parameter_source("calibration_path") \
            == click.core.ParameterSource.COMMANDLINE:
        raise UsageError("--resume goes on with the experiment's own calibration: leave --calibration out.")
    from snailctl.experiment import protocols, runner
    from snailctl.table import calibration
    if resume_id is None:
        proto = protocols.load(protocol)
        cal = calibration.load(calibration_path)
        protocols.plan(proto, cal)          # bad input: one sentence before the notebook or a port is opened
    camera = None
    if camera_spec is not None:
        from snailctl.video import camera as cameras
        camera = cameras.parse(camera_spec)
        camera.checked()                    # its options checked (and OpenCV there) before anything runs
        runner.check_camera(camera, port_url)
    progress = ProgressLine()
    with open_book(notebook_path, create=resume_id is None) as book:
        try:
            if resume_id is None:
                outcome = runner.run(book, proto, cal, port_url, progress, _asker(measure_mode), camera)
            else:
                outcome = runner.resume(book, resume_id, port_url, progress, _asker(measure_mode), camera)
        finally:
            progress.end()
        if as_json:
            click.echo(json_out.dumps(outcome.as_dict()))
        else:
            rows = [dict(t.row, trial_id=t.id) for t in outcome.trials]
            click.echo(notebook_render.experiment(book.experiment(outcome.experiment_id), rows))
            click.echo(f"notebook: {book.path}")
    if outcome.interrupted:
        click.echo(f"stopped by {outcome.stopped_by} after {len(outcome.trials)} of {outcome.trials_planned} "
                   f"trials: `snailctl experiment run --resume {outcome.experiment_id}` goes on.", err=True)
        sys.exit(exit_code_stopped_by(outcome.stopped_by))


@experiment.command("measure")
@click.argument("trial_id", metavar="TRIAL")
@option("--mm", "measured_mm", type=float, required=True, help="The robot's displacement you measured, in mm.")
@notebook_option
@json_option
def measure_cmd(trial_id, measured_mm, notebook_path, as_json):
    """Record the displacement you measured for a trial (forward positive, in mm).

    A measurement the trial had already is replaced, and said.

    \b
    Example:
      snailctl experiment measure 12 --mm 57.2
    """
    with open_book(notebook_path) as book:
        tid, replaced = book.set_measured(trial_id, measured_mm, "manual")
    if as_json:
        click.echo(json_out.dumps(notebook_render.measured_json(tid, measured_mm, "manual", replaced)))
    else:
        click.echo(f"trial {tid}: {notebook_render.measured(measured_mm, replaced)}")


@experiment.command("track")
@click.argument("trial_id", metavar="TRIAL")
@click.argument("csv_path", metavar="FILE")
@video_options
@option("--time", "time_column", default="t", show_default=True, help="The time column's name.")
@option("--foot1", default=None, metavar="COLUMN", help="The column of foot 1's (tail's) position.")
@option("--foot2", default=None, metavar="COLUMN", help="The column of foot 2's (middle's) position.")
@option("--foot3", default=None, metavar="COLUMN", help="The column of foot 3's (head's) position.")
@option("--unit", type=click.Choice(list(tracking.LENGTH_UNITS_MM)), default="mm", show_default=True,
              help="The positions' unit.")
@option("--time-unit", type=click.Choice(list(tracking.TIME_UNITS_S)), default="s", show_default=True,
              help="The time column's unit.")
@option("--reverse", is_flag=True, help="Positions grow from head to tail in the video: flip them.")
@notebook_option
@json_option
def track_cmd(trial_id, csv_path, feet_text, fiducials, fiducial_mm, mm_per_px, time_column, foot1, foot2, foot3, unit,
              time_unit, reverse, notebook_path, as_json):
    """Import a trial's foot trajectories from a video-tracking CSV (Tracker, Kinovea), or track a video.

    A FILE named .mp4, .avi, .mkv, .mov, ... is a video: its coloured markers are tracked as
    `snailctl track` does (--feet, --fiducials, --fiducial-mm, --mm-per-px). The whole trajectory
    is stored; the trial's measured displacement becomes the tracked feet's mean displacement from
    the first to the last frame (a measurement it had already is replaced, and said).

    \b
    Example:
      snailctl experiment track 12 trial12.csv --time t --foot1 x1 --foot2 x2 --foot3 x3 --unit cm
      snailctl experiment track 12 trial12.mp4 --fiducial-mm 200
    """
    is_video = str(csv_path).lower().endswith(VIDEO_EXTENSIONS)
    if is_video:
        if any(c is not None for c in (foot1, foot2, foot3)):
            raise UsageError(f"{csv_path} is a video: --foot1, --foot2 and --foot3 name a tracking CSV's columns.")
        from snailctl.video import track
        with open_book(notebook_path) as book:
            book.trial(trial_id)            # no such trial or notebook: said before the video is read
        tracked = tracked_video(csv_path, feet_text, fiducials, fiducial_mm, mm_per_px)
        traj = tracking.from_video(tracked, track.tracker_text(tracked))
    else:
        traj = tracking.load(csv_path, time_column=time_column, foot_columns={1: foot1, 2: foot2, 3: foot3},
                             unit=unit, time_unit=time_unit, reverse=reverse)
    measured_mm = traj.displacement_mm()
    with open_book(notebook_path) as book:
        if is_video:
            tid, _, replaced = book.add_video_trajectory(trial_id, traj, measured_mm)
        else:
            tid, _, replaced = book.add_trajectory(trial_id, traj, measured_mm)
    feet = sorted(traj.x_mm)
    source = "tracked-video" if is_video else f"tracking:{traj.source_name}"
    if as_json:
        doc = notebook_render.measured_json(tid, measured_mm, source, replaced)
        click.echo(json_out.dumps(dict(doc, frames=len(traj.t_s), feet=feet)))
    else:
        click.echo(f"trial {tid}: {len(traj.t_s)} frames of feet {', '.join(str(f) for f in feet)} imported, "
                   f"{notebook_render.measured(measured_mm, replaced)}")
