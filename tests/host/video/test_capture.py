"""experiment run --camera URL: a real camera, here an MJPEG stream over HTTP from a server in the test (as an IP
camera or `ffmpeg -f mjpeg` serves one), read by OpenCV's FFmpeg while each trial plays. The stream shows feet that
move as a closed form says (tests/support/videos.feet_mm) and stamps each picture's number in a strip of grey
squares, so the test knows which pictures the trial's video holds and what they show, whatever the machine's
speed: the displacement the notebook stores must be the closed form's between the video's first and last
picture."""
import http.server
import socketserver
import sqlite3
import threading

import numpy as np
import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from tests.support import videos

cv2 = pytest.importorskip("cv2")

FPS = 25.0
BITS, SQUARE = 16, 8          # the picture's number, in 16 squares of 8 x 8 px along the top-left edge
HOLD_S = 60.0                 # the feet move for a minute of pictures, then hold still


def stamp(img, k):
    for bit in range(BITS):
        img[:SQUARE, bit * SQUARE:(bit + 1) * SQUARE] = 255 if (k >> bit) & 1 else 0


def number_of(img):
    grey = img[:SQUARE, :BITS * SQUARE].reshape(SQUARE, BITS, SQUARE, 3).mean(axis=(0, 2, 3))
    return sum(1 << bit for bit in range(BITS) if grey[bit] > 127)


def truth_mm(k):
    return videos.feet_mm([min(k / FPS, HOLD_S)])[0]


class Stream(socketserver.ThreadingMixIn, http.server.HTTPServer):
    daemon_threads = True
    allow_reuse_address = True


def serve():
    from snailctl.video import render
    camera = render.Camera(width=1280, height=160, px_per_mm=3.0, fps=FPS, marker_mm=8.0, codec="mp4v")
    scene = render.Scene(camera, 45.0)   # the feet walk 3 mm/s from -130..130 mm: a minute stays in the picture

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            self.send_response(200)
            self.send_header("Content-Type", "multipart/x-mixed-replace; boundary=frame")
            self.end_headers()
            k = 0
            while True:
                t = np.arange(k, k + 25) / FPS
                for img, _, _ in render.frames(camera, t, np.array([truth_mm(i) for i in range(k, k + 25)]), scene):
                    stamp(img, k)
                    jpg = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 95])[1].tobytes()
                    try:
                        self.wfile.write(b"--frame\r\nContent-Type: image/jpeg\r\nContent-Length: %d\r\n\r\n"
                                         % len(jpg) + jpg + b"\r\n")
                    except (BrokenPipeError, ConnectionResetError):
                        return
                    k += 1
                    self.server.served = k
                    if self.server.stopping.wait(1 / FPS):   # a camera's pace; the test needs none
                        return

        def log_message(self, *args):
            pass

    server = Stream(("127.0.0.1", 0), Handler)
    server.stopping, server.served = threading.Event(), 0
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


@pytest.fixture
def stream():
    server = serve()
    yield f"http://127.0.0.1:{server.server_address[1]}/stream.mjpg"
    server.stopping.set()
    server.shutdown()
    server.server_close()


def invoke(args, notebook):
    return CliRunner().invoke(cli, args, env={"SNAILCTL_PORT": None, "SNAILCTL_NOTEBOOK": str(notebook)})


def test_a_stream_films_each_trial_while_it_plays_and_measures_it(tmp_path, stream):
    (tmp_path / "p.toml").write_text('waveform = "cosine-line"\nperiods_s = [1]\nphases = ["T/2", "T"]\ncycles = 1\n')
    notebook = tmp_path / "nb.sqlite"
    # realtime: the simulated board plays each trial in its wall time (1.5 s a cycle), so the camera films it
    done = invoke(["experiment", "run", str(tmp_path / "p.toml"), "--port", "snailsim://?realtime=1",
                   "--camera", stream], notebook)
    assert done.exit_code == 0, done.output
    with sqlite3.connect(notebook) as db:
        rows = db.execute("SELECT t.id, t.measured_mm, t.measured_source, v.path, v.sha256, v.camera, v.frames "
                          "FROM trials t JOIN trial_videos v ON v.trial_id = t.id ORDER BY t.id").fetchall()
    assert len(rows) == 2
    for trial_id, measured_mm, source, path, sha256, camera, frames in rows:
        assert source == "tracked-video" and camera == stream
        video = cv2.VideoCapture(str(tmp_path / path))
        numbers = []
        while True:
            ok, img = video.read()
            if not ok:
                break
            numbers.append(number_of(img))
        assert len(numbers) == frames >= 2
        assert numbers == sorted(numbers) and numbers[-1] - numbers[0] + 1 >= frames   # in order, as served
        moved = truth_mm(numbers[-1]) - truth_mm(numbers[0])      # the closed form, between the first and last
        assert moved.mean() > 1.0                                 # the feet moved while it filmed
        assert measured_mm == pytest.approx(float(moved.mean()), abs=0.2), (trial_id, numbers[0], numbers[-1])
    folder = tmp_path / "nb.videos"
    assert sorted(p.name for p in folder.iterdir()) == ["experiment-1-trial-1.mp4", "experiment-1-trial-2.mp4"]


def test_a_camera_that_gives_no_picture_is_refused_before_the_port_opens(tmp_path):
    import socket
    with socket.socket() as s:       # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        url = f"http://127.0.0.1:{s.getsockname()[1]}/stream.mjpg"
    (tmp_path / "p.toml").write_text('waveform = "cosine-line"\nperiods_s = [1]\nphases = ["T/2"]\ncycles = 1\n')
    notebook = tmp_path / "nb.sqlite"
    done = invoke(["experiment", "run", str(tmp_path / "p.toml"), "--port", "snailsim://", "--camera", url],
                  notebook)
    assert done.exit_code == 1, done.output
    (line,) = done.stderr.splitlines()
    assert line == f"Error: the camera {url} gives no picture: check that it is connected and that OpenCV can open it."
    if notebook.exists():
        with sqlite3.connect(notebook) as db:
            assert db.execute("SELECT count(*) FROM experiments").fetchone() == (0,)


@pytest.mark.parametrize("spec, sentence", [
    ("64", "a camera device index is 0 to 63, not 64 (--camera)."),
    ("ftp://host/x", "the camera 'ftp://host/x' is not one snailctl films with"),
])
def test_a_camera_that_is_no_camera(tmp_path, spec, sentence):
    done = invoke(["experiment", "run", "fig8", "--port", "snailsim://", "--camera", spec], tmp_path / "nb.sqlite")
    assert done.exit_code == 2 and "Traceback" not in done.output
    assert done.stderr.splitlines()[-1].startswith("Error: " + sentence), done.stderr
