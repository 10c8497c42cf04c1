"""snailctl track, experiment track VIDEO and experiment run --camera: the whole chain board -> feet -> pixels ->
tracker -> notebook -> figure, checked against the board's own feet; bad videos exit 2 and store nothing."""
import hashlib
import json
import pathlib
import sqlite3

import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from tests.support import videos
from tests.support.paths import ELF, require, use_checkout_emulator

pytest.importorskip("cv2")


def invoke(args, env=None, notebook=None):
    env = dict({"SNAILCTL_PORT": None, "SNAILCTL_NOTEBOOK": None}, **(env or {}))
    if notebook is not None:
        env["SNAILCTL_NOTEBOOK"] = str(notebook)
    return CliRunner().invoke(cli, args, env=env)


def one_sentence(result, code=2):
    assert result.exit_code == code, result.output
    assert "Traceback" not in result.output and result.stdout == ""
    (line,) = result.stderr.splitlines()
    assert line.startswith("Error: ") and line.endswith(".")
    return line[len("Error: "):]


def test_track_prints_the_feet_writes_tracker_and_csv_files_and_json(tmp_path):
    rec = videos.small(tmp_path / "v.avi")
    done = invoke(["track", rec.path, "-o", str(tmp_path / "feet.txt")])
    assert done.exit_code == 0, done.output
    lines = done.stdout.splitlines()
    head, scale = lines[0].rsplit("; ", 1)
    assert head == f"{rec.path}: 11 frames at 10 frames/s, 0 lost"
    assert float(scale.removesuffix(" mm/px")) == pytest.approx(1 / 1.5, rel=1e-3)   # the camera's 1.5 px/mm
    truth = videos.feet_mm([1.0])[0] - videos.feet_mm([0.0])[0]          # the closed form's displacement
    moved = [float(w.split()[2]) for w in lines[1].removeprefix("moved: ").split(", ")]
    assert moved == pytest.approx(list(truth), abs=0.1)                  # 0.15 px at 1.5 px/mm
    assert (tmp_path / "feet.txt").read_text().splitlines()[:2] == ["feet", "t\tx1\tx2\tx3"]
    assert invoke(["track", rec.path, "-o", str(tmp_path / "feet.csv")]).exit_code == 0
    assert (tmp_path / "feet.csv").read_text().startswith("t,x1,x2,x3\n")
    doc = json.loads(invoke(["track", rec.path, "--json"]).stdout)
    assert doc["fps"] == 10 and doc["lost"] == [] and len(doc["feet_mm"]) == 11 == len(doc["t_s"])


def test_track_with_a_given_scale_and_bad_options(tmp_path):
    rec = videos.small(tmp_path / "v.avi")
    assert one_sentence(invoke(["track", rec.path, "--mm-per-px", "0.5", "--fiducial-mm", "100"])) == \
        "give either --mm-per-px or the fiducials (--fiducials, --fiducial-mm), not both."
    assert one_sentence(invoke(["track", rec.path, "--feet", "red,pink,blue"])) == \
        "feet has no colour 'pink': use one of red, orange, yellow, green, cyan, blue, magenta (--feet)."
    assert one_sentence(invoke(["track", rec.path, "--mm-per-px", "-1"])) == \
        "the scale in mm per pixel is from 0.0001 to 1000, not -1.0 (--mm-per-px)."
    assert one_sentence(invoke(["track", rec.path, "--fiducials", "red"])) == \
        "the fiducials' colour red is also a foot's: give them another (--fiducials)."


def trial_state(notebook):
    db = sqlite3.connect(notebook)
    try:
        return (db.execute("SELECT id, measured_mm, measured_source FROM trials ORDER BY id").fetchall(),
                db.execute("SELECT count(*) FROM trajectories").fetchone()[0],
                db.execute("SELECT count(*) FROM trial_videos").fetchone()[0])
    finally:
        db.close()


@pytest.fixture
def one_trial(tmp_path):
    """A notebook with one short trial on snailsim:// (no camera)."""
    (tmp_path / "p.toml").write_text('waveform = "cosine-line"\nperiods_s = [1]\nphases = ["T/2"]\ncycles = 1\n')
    notebook = tmp_path / "nb.sqlite"
    done = invoke(["experiment", "run", str(tmp_path / "p.toml"), "--port", "snailsim://"], notebook=notebook)
    assert done.exit_code == 0, done.output
    return notebook


def test_experiment_track_of_a_video_stores_the_feet_as_tracked_video(tmp_path, one_trial):
    rec = videos.small(tmp_path / "v.avi")
    done = invoke(["experiment", "track", "1", rec.path, "--json"], notebook=one_trial)
    assert done.exit_code == 0, done.output
    doc = json.loads(done.stdout)
    truth = float((videos.feet_mm([1.0])[0] - videos.feet_mm([0.0])[0]).mean())
    assert doc["measured_source"] == "tracked-video" and doc["frames"] == 11 and doc["feet"] == [1, 2, 3]
    assert doc["measured_mm"] == pytest.approx(truth, abs=0.1)
    (trial,), trajectories, filmed = trial_state(one_trial)
    assert trial[2] == "tracked-video" and trajectories == 1 and filmed == 0   # a video given, not filmed
    assert invoke(["notebook", "check"], notebook=one_trial).exit_code == 0


def merged_fiducials(tmp_path):
    import cv2
    rec = videos.small(tmp_path / "v.mkv", codec="FFV1")
    (ax, ay), (bx, by) = rec.fiducials_px
    read, out = cv2.VideoCapture(rec.path), cv2.VideoWriter(str(tmp_path / "merged.mkv"),
                                                            cv2.VideoWriter_fourcc(*"FFV1"), 10, (640, 96))
    while (frame := read.read())[0]:
        for x, y in rec.fiducials_px:           # the two fiducials moved together until they touch: one marker
            cv2.circle(frame[1], (int(x), int(y)), 12, (120, 120, 120), -1)
        for dx in (-6, 6):
            cv2.circle(frame[1], (int((ax + bx) / 2) + dx, int(ay)), 7, (0, 215, 225), -1)
        out.write(frame[1])
    out.release()
    return str(tmp_path / "merged.mkv")


def test_a_bad_video_is_one_sentence_exit_2_and_nothing_stored(tmp_path, one_trial):
    before = trial_state(one_trial)
    text = tmp_path / "notes.mp4"
    text.write_text("no video here\n" * 50)
    grey = tmp_path / "grey.avi"
    videos.small(grey, noise=0)
    import cv2
    import numpy as np
    writer = cv2.VideoWriter(str(grey), cv2.VideoWriter_fourcc(*"MJPG"), 10, (640, 96))
    for _ in range(5):
        writer.write(np.full((96, 640, 3), 120, np.uint8))
    writer.release()
    red = tmp_path / "red.avi"
    writer = cv2.VideoWriter(str(red), cv2.VideoWriter_fourcc(*"MJPG"), 10, (640, 96))
    for _ in range(5):
        writer.write(np.full((96, 640, 3), (30, 30, 225), np.uint8))
    writer.release()
    cases = [
        (text, f"{text} is not a video OpenCV can read here (mp4v, MJPG and the codecs of its FFmpeg)."),
        (grey, f"{grey} shows no single red marker of foot 1 in any frame."),
        (merged_fiducials(tmp_path), "{} shows two separate yellow fiducials in none of its frames (missing, or merged "
                                     "into one): film both, apart, or give --mm-per-px."),
        (red, f"foot 1's red marker cannot be told from the background of {red}: 100% of its first frame is red "
              "(a marker covers under 2%); choose another colour."),
    ]
    for path, sentence in cases:
        for args in (["experiment", "track", "1", str(path)], ["track", str(path)]):
            assert one_sentence(invoke(args, notebook=one_trial)) == sentence.format(path)
    assert trial_state(one_trial) == before


def test_a_camera_on_a_real_board_or_a_camera_snailctl_cannot_film_with_is_refused_before_a_port_opens(tmp_path):
    notebook = tmp_path / "nb.sqlite"
    assert one_sentence(invoke(["experiment", "run", "fig8", "--port", "/dev/ttyNOPE0", "--camera", "snailsim"],
                               notebook=notebook)) == (
        "the virtual camera films a virtual board's feet, and /dev/ttyNOPE0 has none: use --port snailsim:// or "
        "avrsim://..., or leave --camera out.")
    assert one_sentence(invoke(["experiment", "run", "fig8", "--port", "snailsim://", "--camera", "rtp:0"],
                               notebook=notebook)).startswith("the camera 'rtp:0' is not one snailctl films with")
    assert one_sentence(invoke(["experiment", "run", "fig8", "--port", "snailsim://", "--camera",
                                "snailsim://?noise=99"], notebook=notebook)) == \
        "the camera's noise is from 0 to 50, not 99.0 (--camera)."
    assert not notebook.exists()
    assert not pathlib.Path("/dev/video63").exists()    # a device index no camera has here: opened, and refused
    assert one_sentence(invoke(["experiment", "run", "fig8", "--port", "snailsim://", "--camera", "63"],
                               notebook=notebook), code=1) == \
        "the camera 63 gives no picture: check that it is connected and that OpenCV can open it."
    with sqlite3.connect(notebook) as db:               # the port never opened: no experiment, no trial
        assert db.execute("SELECT count(*) FROM experiments").fetchone() == (0,)


def check_filmed(notebook, doc, tolerance_mm):
    """Every trial measured from its own video, within tolerance_mm of what the board reports of its feet; the
    videos beside the notebook, their SHA-256 as stored."""
    db = sqlite3.connect(notebook)
    rows = db.execute("SELECT t.id, t.measured_source, v.path, v.sha256, v.frames FROM trials t "
                      "JOIN trial_videos v ON v.trial_id = t.id ORDER BY t.id").fetchall()
    db.close()
    assert [r[0] for r in rows] == [t["trial_id"] for t in doc["trials"]]
    for trial in doc["trials"]:
        assert trial["measured_mm"] == pytest.approx(trial["device_mm"], abs=tolerance_mm), trial
    for tid, source, path, sha, frames in rows:
        video = notebook.parent / path
        assert source == "tracked-video" and path.startswith("nb.videos/")
        assert hashlib.sha256(video.read_bytes()).hexdigest() == sha and frames > 1


@pytest.mark.xdist_group("fig8-camera")
def test_done_when_fig8_on_snailsim_with_the_virtual_camera_measures_every_trial_within_0_2_mm(tmp_path):
    notebook = tmp_path / "nb.sqlite"
    done = invoke(["experiment", "run", "fig8", "--port", "snailsim://", "--camera", "snailsim", "--json"],
                  notebook=notebook)
    assert done.exit_code == 0, done.output
    doc = json.loads(done.stdout)
    assert [round(t["device_mm"]) for t in doc["trials"]] == [116, 0, -116]      # 2A a cycle forward, none, back
    check_filmed(notebook, doc, 0.2)
    assert invoke(["notebook", "check"], notebook=notebook).exit_code == 0
    pytest.importorskip("matplotlib")
    drawn = invoke(["plot", "trajectory", "1", "-o", str(tmp_path / "t1.svg")], notebook=notebook)
    assert drawn.exit_code == 0, drawn.output
    svg = (tmp_path / "t1.svg").read_text()
    assert all(f'id="measured{f}"' in svg and f'id="predicted{f}"' in svg for f in (1, 2, 3))
    from snailctl.experiment import notebook as notebooks
    from snailctl.plot import notebook_figures
    with notebooks.open_notebook(notebook) as book:
        fig = notebook_figures.trajectory(book.trial(1).row, book.trajectory_points(1))
    labels = {line.get_gid(): line.get_label() for line in fig.axes[0].get_lines()}
    assert labels["measured1"] == "foot 1, tracked from video"
    tracked = {line.get_gid(): line.get_ydata() for line in fig.axes[0].get_lines()}
    model_end = [tracked[f"predicted{f}"][-1] - tracked[f"predicted{f}"][0] for f in (1, 2, 3)]
    video_end = [tracked[f"measured{f}"][-1] - tracked[f"measured{f}"][0] for f in (1, 2, 3)]
    assert video_end == pytest.approx(model_end, abs=0.2)      # the tracked feet beside the model's: 116 mm each


@pytest.mark.avr
def test_the_chain_on_the_emulated_firmware_measures_the_trial_within_0_2_mm(tmp_path):
    require(ELF, "firmware")
    use_checkout_emulator()
    (tmp_path / "p.toml").write_text('waveform = "cosine-line"\nperiods_s = [2]\nphases = ["T/2"]\ncycles = 1\n')
    notebook = tmp_path / "nb.sqlite"
    done = invoke(["experiment", "run", str(tmp_path / "p.toml"), "--port", f"avrsim://{ELF}", "--camera",
                   "snailsim", "--json"], notebook=notebook)
    assert done.exit_code == 0, done.output
    doc = json.loads(done.stdout)
    assert doc["trials"][0]["device_mm"] == pytest.approx(58.0, abs=0.5)   # 2A in one cycle, from the pulses
    check_filmed(notebook, doc, 0.2)


def test_a_notebook_that_refuses_the_video_keeps_the_trial_and_says_where_the_video_is(tmp_path, monkeypatch):
    from snailctl.errors import NotebookUnwritable
    from snailctl.experiment import notebook as notebooks

    def full(self, *args, **kwargs):
        raise NotebookUnwritable("cannot write.", reason="the disk is full")
    monkeypatch.setattr(notebooks.Notebook, "add_video_trajectory", full)
    (tmp_path / "p.toml").write_text('waveform = "cosine-line"\nperiods_s = [1]\nphases = ["T/2", "T"]\ncycles = 1\n')
    notebook = tmp_path / "nb.sqlite"
    video = tmp_path / "nb.videos" / "experiment-1-trial-1.mp4"
    done = invoke(["experiment", "run", str(tmp_path / "p.toml"), "--port", "snailsim://", "--camera", "snailsim"],
                  notebook=notebook)
    assert done.exit_code == 1 and "Traceback" not in done.output
    sentence = done.stderr.splitlines()[-1].removeprefix("Error: ")    # after the progress line of trial 1
    assert sentence.startswith(f"cannot write the video of trial 1 to the notebook {notebook}: the disk is full; "
                               f"the video is {video}, and `snailctl experiment track 1 {video}` stores it")
    assert video.is_file()
    db = sqlite3.connect(notebook)
    assert db.execute("SELECT id, measured_mm FROM trials").fetchall() == [(1, None)]   # the trial, not the second
    assert db.execute("SELECT state FROM experiments").fetchall() == [("interrupted",)]
    db.close()
    monkeypatch.undo()
    assert invoke(["experiment", "track", "1", str(video)], notebook=notebook).exit_code == 0


@pytest.mark.parametrize("args", [["track", "v.mp4"], ["experiment", "run", "fig8", "--port", "snailsim://",
                                                       "--camera", "snailsim"]])
def test_without_opencv_one_sentence_says_how_to_get_it(tmp_path, args):
    import subprocess
    import sys
    argv = [*args, "--notebook", str(tmp_path / "nb.sqlite")] if args[0] == "experiment" else args
    code = f"import sys; sys.modules['cv2'] = None\nfrom snailctl.cli import main; sys.argv = ['snailctl', *{argv!r}]; main()"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr == "Error: OpenCV is not installed: install the video extra (pip install 'snailctl[video]').\n"
    assert not (tmp_path / "nb.sqlite").exists()
