"""The virtual camera's pictures: each disc where the feet are (its painted coverage's centroid, computed here in
numpy, against the position the closed form gives), its frames over the whole series, its bounds."""
import math

import numpy as np
import pytest

from snailctl.errors import UsageError
from tests.support import videos

cv2 = pytest.importorskip("cv2")
from snailctl.video import colours, render  # noqa: E402  (OpenCV first: the video extra)


def coverage_centroid(frame, colour_bgr, near_px, radius_px):
    """The centroid of how much of each pixel near `near_px` has the disc's colour: the colour's weight solved from
    the pixel as a mix of the grey scene and the colour (independent of the tracker's chroma and masks)."""
    x0, y0 = (int(v - radius_px - 3) for v in near_px)
    size = int(2 * radius_px + 7)
    patch = frame[y0:y0 + size, x0:x0 + size].astype(float)
    colour = np.asarray(colour_bgr, dtype=float)
    grey = np.where(np.abs(patch - render.RAIL_BGR).sum(axis=2, keepdims=True) <
                    np.abs(patch - render.BACKGROUND_BGR).sum(axis=2, keepdims=True), render.RAIL_BGR,
                    render.BACKGROUND_BGR)
    alpha = np.clip(((patch - grey) * (colour - grey)).sum(axis=2) / ((colour - grey) ** 2).sum(axis=2), 0, 1)
    ys, xs = np.mgrid[y0:y0 + size, x0:x0 + size]
    return (alpha * xs).sum() / alpha.sum(), (alpha * ys).sum() / alpha.sum()


@pytest.mark.parametrize("px_per_mm", [2.0, 3.3, 8.0])
def test_each_disc_is_painted_where_the_closed_form_puts_its_foot(px_per_mm):
    cam = render.Camera(width=2600, height=300, px_per_mm=px_per_mm, fps=5)
    t = np.linspace(0, 2, 11)
    count = 0
    for frame, mm, px in render.frames(cam, t, videos.feet_mm(t)):
        assert np.allclose(mm, videos.feet_mm([count / cam.fps])[0], atol=1e-9)
        for foot in range(3):
            found = coverage_centroid(frame, colours.COLOURS[cam.feet[foot]][0], px[foot], cam.radius_px)
            assert math.dist(found, px[foot]) < 0.02    # 8-bit rounding of the soft edge: a few thousandths
        count += 1
    assert count == 11
    # mm along the rail to px: the feet 260 mm apart are 260 * scale px apart
    assert np.allclose(np.diff(px[:, 0]), np.diff(mm) * px_per_mm)


def test_the_last_frame_shows_the_end_of_a_series_that_is_not_a_whole_number_of_frames():
    cam = render.Camera(width=1280, height=160, fps=10)
    t = np.arange(0, 151) * 0.02                   # 3.00 s at 50 samples a second: 31 frames at 10 frames/s
    t = np.append(t, 3.06)                         # and one more sample 60 ms later: a 32nd frame, at 3.06 s
    feet = videos.feet_mm(t)
    out = list(render.frames(cam, t, feet))
    assert len(out) == 32
    assert np.allclose(out[-1][1], feet[-1]) and np.allclose(out[-2][1], videos.feet_mm([3.0])[0])


def test_the_recording_names_its_file_and_its_sha256(tmp_path):
    import hashlib
    rec = videos.small(tmp_path / "v.avi")
    assert rec.frames == 11 and rec.fps == 10.0
    assert rec.sha256 == hashlib.sha256((tmp_path / "v.avi").read_bytes()).hexdigest()


@pytest.mark.parametrize("change, sentence", [
    ({"px_per_mm": 0.1}, "the camera's px_per_mm is from 0.5 to 50, not 0.1."),
    ({"noise": float("nan")}, "the camera's noise is from 0 to 50, not nan."),
    ({"width": 5000}, "the camera's width is from 64 to 4096, not 5000."),
    ({"codec": "H264"}, "the camera's codec is one of mp4v, MJPG, FFV1, not 'H264'."),
    ({"feet": ("red", "red", "blue")}, "the three feet need three different colours, not red,red,blue."),
])
def test_a_camera_out_of_bounds_is_one_sentence(change, sentence):
    with pytest.raises(UsageError) as e:
        render.Camera(**change).checked()
    assert str(e.value) == sentence


def test_feet_that_leave_the_frame_are_refused_before_a_frame_is_written(tmp_path):
    t = np.linspace(0, 1, 3)
    with pytest.raises(UsageError, match=r"more than the camera's 640 x 96 frame: lower px_per_mm"):
        render.write(tmp_path / "v.mp4", render.Camera(width=640, height=96, px_per_mm=3), t, videos.feet_mm(t))
