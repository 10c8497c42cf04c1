"""A real camera for `experiment run --camera N|URL`: an OpenCV capture device (its index, as
cv2.VideoCapture takes it: 0 is /dev/video0) or a stream OpenCV's FFmpeg opens (http://host/stream.mjpg,
rtsp://...). It is opened before the board's port, so a camera that is not there is refused before anything is
sent; a thread then reads its pictures the whole experiment long, as a camera's driver delivers them, and writes
them to a trial's video only between begin() (just before the trial starts) and end() (just after it stops): a
stream's pictures from before the trial are read and dropped, never written late into the trial's video.

What it films is then tracked like any video (snailctl.video.track): the feet's markers and the two fiducials
in the tracker's default colours and distance, which the robot's markers must match (docs/video.md).
"""
import dataclasses
import os
import threading
import urllib.parse

from snailctl.errors import CameraError, UsageError

STREAM_SCHEMES = ("http", "https", "rtsp", "rtsps", "rtmp", "udp", "tcp")
DEVICE_MAX = 63                  # /dev/video0 to /dev/video63
CODEC, EXTENSION = "mp4v", ".mp4"
FPS_DEFAULT = 30.0               # when the device does not say (CAP_PROP_FPS 0)
FPS_RANGE = (1.0, 240.0)
OPEN_TIMEOUT_S = 10.0            # FFmpeg's wait for a stream to answer (CAP_PROP_OPEN_TIMEOUT_MSEC)
READ_TIMEOUT_S = 10.0            # and for each picture (CAP_PROP_READ_TIMEOUT_MSEC); the thread's join
FRAMES_MAX = 100_000             # a trial's video, as the virtual camera's


@dataclasses.dataclass(frozen=True)
class DeviceCamera:
    """`--camera 0` or `--camera http://...`: where OpenCV finds the pictures."""

    spec: str
    source: object               # an int (a device index) or the stream's URL

    extension = EXTENSION

    def checked(self):
        """This camera, with OpenCV there to read it (UsageError otherwise)."""
        from snailctl.video import require_opencv
        require_opencv()
        return self

    def open(self):
        """Start reading the camera: a Grabber, or CameraError (one sentence) if it gives no picture."""
        return Grabber(self)


def parse(text):
    """A DeviceCamera for a device index or a stream URL, else None (not a real camera's spec)."""
    if text.isdigit():
        index = int(text)
        if index > DEVICE_MAX:
            raise UsageError(f"a camera device index is 0 to {DEVICE_MAX}, not {index}.", "camera")
        return DeviceCamera(text, index)
    url = urllib.parse.urlsplit(text)
    if url.scheme in STREAM_SCHEMES and url.netloc:
        return DeviceCamera(text, text)
    return None


class Grabber:
    """Reads the camera's pictures on its own thread; writes them to a video between begin() and end()."""

    def __init__(self, camera):
        os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")   # FFmpeg's own lines (AV_LOG_QUIET) before it loads
        import cv2  # OpenCV: only for an experiment filmed by a real camera
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)   # its own warnings: the sentence says it
        self._cv2, self.camera = cv2, camera
        params = [cv2.CAP_PROP_OPEN_TIMEOUT_MSEC, int(OPEN_TIMEOUT_S * 1000),
                  cv2.CAP_PROP_READ_TIMEOUT_MSEC, int(READ_TIMEOUT_S * 1000)]
        backend = cv2.CAP_ANY if isinstance(camera.source, int) else cv2.CAP_FFMPEG
        self.capture = cv2.VideoCapture(camera.source, backend, params)
        ok, first = self.capture.read() if self.capture.isOpened() else (False, None)
        if not ok:
            self.capture.release()
            raise CameraError(f"the camera {camera.spec} gives no picture: check that it is connected and that "
                              "OpenCV can open it.")
        fps = self.capture.get(cv2.CAP_PROP_FPS)
        self.fps = fps if FPS_RANGE[0] <= fps <= FPS_RANGE[1] else FPS_DEFAULT
        self.size = (first.shape[1], first.shape[0])
        self._lock = threading.Lock()
        self._writer, self._path, self._frames, self._failed = None, None, 0, None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read, name="camera", daemon=True)
        self._thread.start()

    def _read(self):
        while not self._stop.is_set():
            ok, picture = self.capture.read()
            with self._lock:
                if not ok:
                    self._failed = "it stopped giving pictures"
                    return
                if self._writer is not None and self._frames < FRAMES_MAX:
                    if (picture.shape[1], picture.shape[0]) != self.size:
                        picture = self._cv2.resize(picture, self.size)
                    self._writer.write(picture)
                    self._frames += 1

    def begin(self, path):
        """Write the pictures from now on into the video file `path` (mp4v)."""
        cv2 = self._cv2
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*CODEC), self.fps, self.size)
        if not writer.isOpened():
            raise CameraError(f"OpenCV cannot write {CODEC} video to {path} here.")
        with self._lock:
            if self._failed:
                writer.release()
                raise CameraError(f"the camera {self.camera.spec} failed: {self._failed}.")
            self._writer, self._path, self._frames = writer, str(path), 0

    def end(self):
        """Stop writing; the trial's Recording. CameraError if the camera failed or gave under 2 pictures."""
        with self._lock:
            writer, path, frames, failed = self._writer, self._path, self._frames, self._failed
            self._writer = None
        if writer is None:
            raise CameraError("the camera was not filming.")
        writer.release()
        if failed or frames < 2:
            why = failed or f"it gave {frames} picture{'s' * (frames != 1)} during the trial, and a displacement needs 2"
            raise CameraError(f"the camera {self.camera.spec} filmed no usable video: {why}.")
        from snailctl.video.render import sha256_of
        return Recording(path, sha256_of(path), frames, self.fps)

    def abandon(self):
        """Stop writing and delete the video begun (a trial that did not end)."""
        with self._lock:
            writer, path, self._writer = self._writer, self._path, None
        if writer is not None:
            writer.release()
            try:
                os.unlink(path)
            except OSError:
                pass

    def close(self):
        self._stop.set()
        self._thread.join(READ_TIMEOUT_S + 1)
        with self._lock:
            if self._writer is not None:
                self._writer.release()
                self._writer = None
        self.capture.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@dataclasses.dataclass(frozen=True)
class Recording:
    """A trial's video from a real camera: its file, SHA-256, pictures and their rate."""

    path: str
    sha256: str
    frames: int
    fps: float

    def moved_to(self, path):
        os.replace(self.path, path)
        return dataclasses.replace(self, path=str(path))
