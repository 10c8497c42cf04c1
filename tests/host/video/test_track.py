"""The tracker against the painted truth (test_render.py holds the paint to the closed form): sub-pixel centres
over scales, noise, compression, blur and light; a hidden or doubled marker lost, never placed; bad videos
refused in one sentence."""
import numpy as np
import pytest

from snailctl.errors import UsageError
from tests.support import videos

cv2 = pytest.importorskip("cv2")
from snailctl.experiment import tracking  # noqa: E402
from snailctl.video import render, track  # noqa: E402

# (camera options, RMS px, worst px): the goals (docs/video.md) are 0.1 px RMS on clean video and 0.3 px with
# noise and compression; measured here 0.004-0.011 px clean, 0.07-0.17 px with every fault at once.
CASES = [
    ({"codec": "FFV1", "px_per_mm": 2}, 0.1, 0.3),
    ({"codec": "FFV1", "px_per_mm": 8}, 0.1, 0.3),
    ({"codec": "mp4v", "px_per_mm": 2, "noise": 3, "jpeg": 70}, 0.3, 0.6),
    ({"codec": "mp4v", "px_per_mm": 8, "noise": 3, "jpeg": 70}, 0.3, 0.6),
    ({"codec": "MJPG", "px_per_mm": 3, "noise": 3}, 0.3, 0.6),
    ({"codec": "mp4v", "px_per_mm": 2, "blur_px": 2}, 0.3, 0.6),
    ({"codec": "mp4v", "px_per_mm": 4, "exposure": 1.0}, 0.3, 0.6),
    ({"codec": "mp4v", "px_per_mm": 2, "lighting": 0.4}, 0.3, 0.6),
    ({"codec": "mp4v", "px_per_mm": 4, "angle_deg": 10}, 0.3, 0.6),
    ({"codec": "mp4v", "px_per_mm": 2, "noise": 3, "jpeg": 60, "blur_px": 2, "exposure": 1, "lighting": 0.4}, 0.3, 0.8),
]


@pytest.mark.parametrize("camera, rms_px, worst_px", CASES, ids=lambda v: ",".join(f"{k}={x}" for k, x in v.items())
                         if isinstance(v, dict) else None)
def test_the_tracked_feet_are_where_they_were_painted(tmp_path, camera, rms_px, worst_px):
    got = videos.accuracy(tmp_path / f"v{render.CODECS[camera['codec']]}", **camera)
    assert got["lost"] == 0
    assert got["rms_px"] <= rms_px and got["worst_px"] <= worst_px, got
    # the displacement in mm: the centre's error through the fiducials' scale (itself within 0.01 %)
    assert got["rms_mm"] <= rms_px / camera["px_per_mm"] * 1.5, got


def test_positions_grow_from_tail_to_head_in_a_video_filmed_the_other_way(tmp_path):
    rec = videos.small(tmp_path / "v.avi")
    flipped = tmp_path / "flipped.avi"
    read = cv2.VideoCapture(rec.path)
    write = cv2.VideoWriter(str(flipped), cv2.VideoWriter_fourcc(*"MJPG"), rec.fps, (640, 96))
    while (frame := read.read())[0]:
        write.write(cv2.flip(frame[1], 1))
    write.release()
    there, back = track.track(rec.path), track.track(flipped)
    a, b = np.array(there.feet_mm), np.array(back.feet_mm)
    assert (b[:, 0] < b[:, 1]).all() and (b[:, 1] < b[:, 2]).all()
    assert np.allclose(b - b[0], a - a[0], atol=0.2)      # the same displacements, mirrored twice


def frames_of(rec):
    read = cv2.VideoCapture(rec.path)
    out = []
    while (frame := read.read())[0]:
        out.append(frame[1])
    return out


def write_frames(path, frames, fps=10.0):
    h, w = frames[0].shape[:2]
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), fps, (w, h))
    for f in frames:
        out.write(f)
    out.release()
    return str(path)


def test_a_hidden_or_doubled_marker_is_lost_in_that_frame_never_placed(tmp_path):
    rec = videos.small(tmp_path / "v.mkv", codec="FFV1")
    frames = frames_of(rec)
    x, y = (int(v) for v in rec.truth_px[3, 1])
    cv2.circle(frames[3], (x, y), 14, (render.RAIL_BGR,) * 3, -1)          # foot 2 behind something in frame 3
    cv2.circle(frames[6], (int(rec.truth_px[6, 1, 0]) + 40, y - 20), 7, (40, 190, 30), -1)   # a second green in 6
    x3, y3 = (int(v) for v in rec.truth_px[8, 2])
    cv2.rectangle(frames[8], (x3 - 20, y3), (x3 + 20, y3 + 20), (render.RAIL_BGR,) * 3, -1)   # half of foot 3
    found = track.track(write_frames(tmp_path / "edited.mkv", frames))
    assert found.lost == [3, 6, 8]
    assert found.feet_mm[3][1] is None and found.feet_mm[6][1] is None and found.feet_mm[8][2] is None
    assert found.feet_mm[3][0] is not None and found.feet_mm[8][1] is not None   # the others still placed


def test_the_tracker_and_csv_exports_read_back_as_a_tracking_file(tmp_path):
    found = track.track(videos.small(tmp_path / "v.avi").path)
    for name, text in (("feet.txt", track.tracker_text(found)), ("feet.csv", track.csv_text(found))):
        head = ["feet", "t\tx1\tx2\tx3"] if name.endswith("txt") else ["t,x1,x2,x3"]
        assert text.splitlines()[:len(head)] == head
        back = tracking.parse(text, name, foot_columns={1: "x1", 2: "x2", 3: "x3"})
        assert back.t_s == pytest.approx(found.t_s)
        for foot in (1, 2, 3):
            assert back.x_mm[foot] == pytest.approx([row[foot - 1] for row in found.feet_mm], abs=1e-4)


def painted(tmp_path, name, edit, frames_count=4):
    """A video of `frames_count` frames of the clean small scene, each edited by `edit(frame, rec)`."""
    rec = videos.small(tmp_path / "v.mkv", codec="FFV1")
    frames = frames_of(rec)[:frames_count]
    for f in frames:
        edit(f, rec)
    return write_frames(tmp_path / name, frames)


def no_markers(frame, rec):
    frame[:] = render.BACKGROUND_BGR


def fiducials_gone(frame, rec):
    for x, y in rec.fiducials_px:
        cv2.circle(frame, (int(x), int(y)), 12, (render.BACKGROUND_BGR,) * 3, -1)


def fiducials_merged(frame, rec):
    fiducials_gone(frame, rec)
    (ax, ay), (bx, by) = rec.fiducials_px
    for dx in (-6, 6):     # two discs that touch: one component
        cv2.circle(frame, (int((ax + bx) / 2) + dx, int(ay)), 7, (0, 215, 225), -1)


def red_background(frame, rec):
    frame[frame[..., 0] == render.BACKGROUND_BGR] = (30, 30, 225)


@pytest.mark.parametrize("edit, sentence", [
    (no_markers, "{} shows no single red marker of foot 1 in any frame."),
    (fiducials_gone, "{} shows two separate yellow fiducials in none of its frames (missing, or merged into one): "
                     "film both, apart, or give --mm-per-px."),
    (fiducials_merged, "{} shows two separate yellow fiducials in none of its frames (missing, or merged into one): "
                       "film both, apart, or give --mm-per-px."),
    (red_background, "foot 1's red marker cannot be told from the background of {}: 79% of its first frame is red "
                     "(a marker covers under 2%); choose another colour."),
])
def test_a_video_the_tracker_cannot_measure_is_one_sentence(tmp_path, edit, sentence):
    path = painted(tmp_path, "bad.mkv", edit)
    with pytest.raises(UsageError) as e:
        track.track(path)
    assert str(e.value) == sentence.format(path)


def test_a_file_that_is_no_video_is_one_sentence(tmp_path):
    path = tmp_path / "notes.mp4"
    path.write_text("not a video\n" * 100)
    with pytest.raises(UsageError) as e:
        track.track(path)
    assert str(e.value) == f"{path} is not a video OpenCV can read here (mp4v, MJPG and the codecs of its FFmpeg)."
    with pytest.raises(UsageError, match="there is no video file"):
        track.track(tmp_path / "missing.mp4")


def test_a_given_scale_needs_no_fiducials(tmp_path):
    path = painted(tmp_path, "nofid.mkv", fiducials_gone)
    found = track.track(path, mm_per_px=1 / 1.5)
    x = np.array(found.feet_mm)
    assert x[-1] - x[0] == pytest.approx(videos.feet_mm([0.3])[0] - videos.feet_mm([0.0])[0], abs=0.05)
