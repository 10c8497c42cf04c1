"""The virtual camera's pictures: the robot's three feet as coloured discs on a grey rail, two fiducial discs a
known distance apart above it, and the faults of a real camera (defocus, motion blur, a slow change of light,
sensor noise, JPEG and the codec's compression), written as a video OpenCV reads.

A disc is painted by its coverage of each pixel (1 inside, 0 outside, linear over the pixel at the edge), so its
centre is where the feet are to a small fraction of a pixel, and `Recording.truth_px` says where that is: the
tracker is measured against it (docs/video.md). Frame k shows the feet at t = k / fps from the first sample, and
the last frame the feet at the last sample (a frame's time after the one before it or less: the robot holds
still then); with an exposure, each disc is the mean of its coverage at EXPOSURE_SAMPLES times spread over the
exposure, centred on t.
"""
import hashlib
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from snailctl.errors import UsageError
from snailctl.video import colours

EXPOSURE_SAMPLES = 7
BACKGROUND_BGR = 120        # the grey of the scene and the darker grey of the rail: no hue, no saturation
RAIL_BGR = 80
CODECS = {"mp4v": ".mp4", "MJPG": ".avi", "FFV1": ".mkv"}   # what the opencv-python-headless wheel writes and reads
# (docs/video.md): MPEG-4 part 2, motion JPEG, and FFV1, lossless; not H.264, which it cannot write
FRAMES_MAX = 100_000        # a video the camera writes: 55 min at 30 frames/s
PIXELS_MAX = 4096 * 2160    # a frame: 4K
BOUNDS = {"width": (64, 4096), "height": (48, 2160), "px_per_mm": (0.5, 50.0), "fps": (1.0, 240.0),
          "angle_deg": (-45.0, 45.0), "noise": (0.0, 50.0), "jpeg": (0, 100), "blur_px": (0.0, 20.0),
          "exposure": (0.0, 1.0), "lighting": (0.0, 0.5), "marker_mm": (1.0, 50.0), "fiducial_mm": (1.0, 10_000.0),
          "seed": (0, 2 ** 32 - 1)}


@dataclass(frozen=True)
class Camera:
    """What the virtual camera is: its frame, its scale, and what it does to the picture."""

    width: int = 1280
    height: int = 160
    px_per_mm: float = 3.0
    fps: float = 10.0
    angle_deg: float = 0.0      # the rail's tilt in the picture, clockwise
    noise: float = 0.0          # sensor noise: its standard deviation in 8-bit levels
    jpeg: int = 0               # each frame through JPEG at this quality before the codec (0: not)
    blur_px: float = 0.0        # defocus: a Gaussian of this standard deviation in pixels
    exposure: float = 0.0       # the shutter open for this fraction of a frame's time (motion blur)
    lighting: float = 0.0       # the light swings by +- this fraction over the video, and across the frame
    marker_mm: float = 8.0      # each disc's diameter
    fiducial_mm: float = 200.0  # the fiducials' distance apart
    codec: str = "mp4v"
    seed: int = 0
    feet: tuple = colours.DEFAULT_FEET
    fiducials: str = colours.DEFAULT_FIDUCIALS

    def checked(self):
        """This camera, every number within BOUNDS (UsageError naming the one that is not)."""
        for name, (lo, hi) in BOUNDS.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or not lo <= value <= hi:
                raise UsageError(f"the camera's {name} is from {lo:g} to {hi:g}, not {value}.", "camera")
        if self.width * self.height > PIXELS_MAX:
            raise UsageError(f"a camera frame is at most {PIXELS_MAX} pixels, not {self.width} x {self.height}.",
                             "camera")
        if self.codec not in CODECS:
            raise UsageError(f"the camera's codec is one of {', '.join(CODECS)}, not {self.codec!r}.", "camera")
        colours.feet(self.feet)
        colours.check(self.fiducials, "fiducials")
        return self

    @property
    def radius_px(self):
        return self.marker_mm / 2 * self.px_per_mm


@dataclass
class Scene:
    """Where the camera puts things: the rail's world position `centre_mm` at the picture's centre (the rail
    half of `above_px` below it), mm along the rail to pixels along `axis`, the fiducials `above_px` above the
    rail."""

    camera: Camera
    centre_mm: float
    axis: np.ndarray = field(init=False)
    normal: np.ndarray = field(init=False)
    above_px: float = field(init=False)

    def __post_init__(self):
        a = math.radians(self.camera.angle_deg)
        self.axis = np.array([math.cos(a), math.sin(a)])
        self.normal = np.array([-math.sin(a), math.cos(a)])
        self.above_px = 3 * self.camera.radius_px + 6

    def foot_px(self, x_mm):
        """Pixel (x, y) of the point of the rail at x_mm (an array of shape (..., 2) for an array)."""
        centre = np.array([(self.camera.width - 1) / 2, (self.camera.height - 1) / 2]) + self.above_px / 2 * self.normal
        offset = (np.asarray(x_mm, dtype=float) - self.centre_mm) * self.camera.px_per_mm
        return centre + offset[..., None] * self.axis

    def fiducials_px(self):
        half = self.camera.fiducial_mm / 2
        return self.foot_px(np.array([self.centre_mm - half, self.centre_mm + half])) - self.above_px * self.normal


@dataclass
class Recording:
    """A video the camera wrote: its file, SHA-256, frames and the truth it shows (pixel centres of the feet
    and fiducials, the feet in mm)."""

    path: str
    sha256: str
    frames: int
    fps: float
    camera: Camera
    truth_mm: np.ndarray        # (frames, 3): the feet along the rail at each frame's time (the mean over its exposure)
    truth_px: np.ndarray        # (frames, 3, 2): their discs' centres (the mean over the exposure)
    fiducials_px: np.ndarray    # (2, 2)

    def as_dict(self):
        return {"path": self.path, "sha256": self.sha256, "frames": self.frames, "fps": self.fps}


def _fits(scene, feet_px):
    cam = scene.camera
    r = cam.radius_px + 2
    points = np.concatenate([feet_px.reshape(-1, 2), scene.fiducials_px()])
    lo, hi = points.min(axis=0) - r, points.max(axis=0) + r
    if lo[0] < 0 or lo[1] < 0 or hi[0] > cam.width - 1 or hi[1] > cam.height - 1:
        raise UsageError(f"the feet and fiducials span {hi[0] - lo[0]:.0f} x {hi[1] - lo[1]:.0f} px at "
                         f"{cam.px_per_mm:g} px/mm, more than the camera's {cam.width} x {cam.height} frame: "
                         "lower px_per_mm or widen the frame.", "camera")


def _background(scene):
    cam = scene.camera
    img = np.full((cam.height, cam.width, 3), BACKGROUND_BGR, np.uint8)
    ends = scene.foot_px(np.array([scene.centre_mm - 1e5, scene.centre_mm + 1e5]))
    thickness = max(1, int(round(2.4 * cam.radius_px)))
    cv2.line(img, tuple(int(v) for v in ends[0]), tuple(int(v) for v in ends[1]), (RAIL_BGR,) * 3, thickness)
    return img


def _paint(img, centres, radius, bgr):
    """Paint a disc of `radius` px in colour `bgr` onto `img` (uint8 BGR), its coverage the mean over `centres`
    (one centre, or the exposure's), blended in floating point and rounded to 8 bits as a sensor does."""
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    h, w = img.shape[:2]
    x0 = max(0, int(math.floor(centres[:, 0].min() - radius - 2)))
    x1 = min(w, int(math.ceil(centres[:, 0].max() + radius + 3)))
    y0 = max(0, int(math.floor(centres[:, 1].min() - radius - 2)))
    y1 = min(h, int(math.ceil(centres[:, 1].max() + radius + 3)))
    if x0 >= x1 or y0 >= y1:
        return
    ys, xs = np.mgrid[y0:y1, x0:x1]
    alpha = np.zeros(xs.shape, dtype=np.float32)
    for cx, cy in centres:
        alpha += np.clip(radius + 0.5 - np.hypot(xs - cx, ys - cy), 0.0, 1.0).astype(np.float32)
    alpha = (alpha / len(centres))[..., None]
    patch = img[y0:y1, x0:x1].astype(np.float32) * (1.0 - alpha) + alpha * np.asarray(bgr, dtype=np.float32)
    img[y0:y1, x0:x1] = np.clip(patch + 0.5, 0, 255).astype(np.uint8)


def _interpolate(t_s, feet_mm, times):
    """The feet (len(times), 3) at `times`, linear between the samples (t_s, feet_mm), held past the ends."""
    return np.stack([np.interp(times, t_s, feet_mm[:, i]) for i in range(3)], axis=-1)


def frames(camera, t_s, feet_mm, scene=None):
    """Render: yield (frame BGR uint8, the feet in mm at its time, their disc centres in px) for each frame of a
    video at camera.fps over the samples `t_s` (s, increasing), `feet_mm` ((samples, 3), positions along the
    rail, tail to head)."""
    camera = camera.checked()
    t_s, feet_mm = np.asarray(t_s, dtype=float), np.asarray(feet_mm, dtype=float).reshape(-1, 3)
    count = int(math.ceil((t_s[-1] - t_s[0]) * camera.fps - 1e-9)) + 1
    if count > FRAMES_MAX:
        raise UsageError(f"a camera video is at most {FRAMES_MAX} frames, not {count}.", "camera")
    times = np.minimum(t_s[0] + np.arange(count) / camera.fps, t_s[-1])   # the last frame: the feet at the end
    if scene is None:
        scene = Scene(camera, float((feet_mm.min() + feet_mm.max()) / 2))
    samples = EXPOSURE_SAMPLES if camera.exposure else 1
    spread = (np.arange(samples) / max(1, samples - 1) - 0.5) * camera.exposure / camera.fps
    sub_mm = _interpolate(t_s, feet_mm, (times[:, None] + spread[None, :]).ravel()).reshape(count, samples, 3)
    truth_mm = sub_mm.mean(axis=1)                    # over the exposure (at the frame's time without one)
    sub_px = scene.foot_px(sub_mm)                    # (frames, samples, 3, 2)
    _fits(scene, sub_px)
    background, fid = _background(scene), scene.fiducials_px()
    cv2.setRNGSeed(int(camera.seed))
    noise = np.zeros((camera.height, camera.width, 3), np.int16)
    cols = [colours.COLOURS[c][0] for c in camera.feet]
    fid_bgr = colours.COLOURS[camera.fiducials][0]
    if camera.lighting:
        across = 1 + camera.lighting * (np.arange(camera.width, dtype=np.float32) / camera.width - 0.5)
    for k in range(count):
        img = background.copy()
        for centre in fid:
            _paint(img, centre, camera.radius_px, fid_bgr)
        for foot in range(3):
            _paint(img, sub_px[k, :, foot], camera.radius_px, cols[foot])
        if camera.blur_px:
            img = cv2.GaussianBlur(img, (0, 0), camera.blur_px)
        if camera.lighting:
            gain = (1 + camera.lighting * math.sin(2 * math.pi * k / max(1, count - 1))) * across[None, :, None]
            img = np.clip(img * gain + 0.5, 0, 255).astype(np.uint8)
        if camera.noise:
            cv2.randn(noise, 0, camera.noise)
            img = cv2.add(img, noise, dtype=cv2.CV_8U)
        out = img
        if camera.jpeg:
            out = cv2.imdecode(cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(camera.jpeg)])[1],
                               cv2.IMREAD_COLOR)
        yield out, truth_mm[k], sub_px[k].mean(axis=0)


def sha256_of(path):
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write(path, camera, t_s, feet_mm):
    """Render the feet (as frames()) into a video file at `path` with camera.codec; the Recording."""
    camera = camera.checked()
    path = str(path)
    writer = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*camera.codec), camera.fps,
                             (camera.width, camera.height))
    if not writer.isOpened():
        raise UsageError(f"OpenCV cannot write {camera.codec} video to {path} here.", "camera")
    truth_mm, truth_px = [], []
    t_s = np.asarray(t_s, dtype=float)
    feet_mm = np.asarray(feet_mm, dtype=float).reshape(-1, 3)
    scene = Scene(camera, float((feet_mm.min() + feet_mm.max()) / 2))
    try:
        for img, mm, px in frames(camera, t_s, feet_mm, scene):
            writer.write(img)
            truth_mm.append(mm)
            truth_px.append(px)
    finally:
        writer.release()
    return Recording(path, sha256_of(path), len(truth_mm), camera.fps, camera, np.array(truth_mm),
                     np.array(truth_px), scene.fiducials_px())
