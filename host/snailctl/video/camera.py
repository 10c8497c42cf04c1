"""The camera an experiment films its trials with: `snailsim` (or `snailsim://?noise=2&codec=mp4v&...`), a virtual
camera that renders what a virtual board's feet did during a trial (snailctl.video.render).

What it films: on snailsim:// the simulated feet after every 20 ms frame (the board's own, observer.feet_frames_mm),
on the emulated firmware (avrsim://) the feet the measured pulses give through the calibration and the quasi-static
model, as `run` turns them into motion (snailctl.model.measure); from the end of the ramp (the first frame of
playback) to the end of the trial, so the video's first and last frames are the displacement the board reports.
The picture is centred on the trial's feet, at the camera's px_per_mm or less where the feet would leave the
frame. No module here imports OpenCV: render does, when a trial is filmed.
"""
import dataclasses
import math
import urllib.parse

import numpy as np

from snailctl.errors import UsageError
from snailctl.model import measure
from snailctl.model import quasistatic as model
from snailctl.video import colours
from snailctl.wire.defs import FRAME_S

VIRTUAL = "snailsim"
# The virtual camera an experiment uses unless its URL says otherwise: sensor noise and MPEG-4 compression.
DEFAULTS = {"noise": 2.0, "codec": "mp4v"}
_INTS = ("width", "height", "jpeg", "seed")
_TEXTS = ("codec", "fiducials")
SPEC_CHARS_MAX = 1000


@dataclasses.dataclass(frozen=True)
class VirtualCamera:
    """`--camera snailsim...`: the render.Camera's fields it sets (the rest at render's defaults)."""

    spec: str
    options: dict

    def camera(self):
        from snailctl.video import require_opencv
        require_opencv()
        from snailctl.video import render   # OpenCV: only when a trial is filmed
        return render.Camera(**self.options).checked()

    @property
    def extension(self):
        from snailctl.video import render
        return render.CODECS[self.options.get("codec", "mp4v")]

    def checked(self):
        """This camera, its options checked and OpenCV there (UsageError otherwise)."""
        self.camera()
        return self


def parse(spec):
    """The camera named by `--camera` text: 'snailsim' or 'snailsim://?key=value&...' (render.Camera's fields), a
    VirtualCamera; a device index (0) or a stream's URL (http://host/stream.mjpg), a capture.DeviceCamera;
    UsageError (one sentence) for anything else."""
    text = str(spec).strip()
    if len(text) > SPEC_CHARS_MAX:
        raise UsageError(f"a camera is at most {SPEC_CHARS_MAX} characters, not {len(text)}.", "camera")
    url = urllib.parse.urlsplit(text)
    if text != VIRTUAL and not (url.scheme == VIRTUAL and not url.netloc and url.path in ("", "/")):
        from snailctl.video import capture
        device = capture.parse(text)
        if device is not None:
            return device
        raise UsageError(f"the camera {text[:60]!r} is not one snailctl films with: give a device index (0), a "
                         "stream's URL (http://host/stream.mjpg, rtsp://...), snailsim (the virtual camera, on "
                         "snailsim:// or avrsim://), or snailsim://?noise=2&codec=mp4v&... (docs/video.md).", "camera")
    options = dict(DEFAULTS)
    fields = {f.name: f for f in dataclasses.fields(_camera_fields())}
    for key, value in urllib.parse.parse_qsl(url.query, keep_blank_values=True):
        if key not in fields or key in ("feet",):
            raise UsageError(f"the virtual camera has no option {key[:40]!r}: it takes "
                             f"{', '.join(k for k in fields if k != 'feet')}.", "camera")
        options[key] = _value(key, value)
    return VirtualCamera(text, options)


def _camera_fields():
    from snailctl.video import require_opencv
    require_opencv()
    from snailctl.video import render
    return render.Camera


def _value(key, text):
    if key in _TEXTS:
        return text
    try:
        number = float(text)
    except ValueError:
        raise UsageError(f"the virtual camera's {key} must be a number, not {text[:40]!r}.", "camera") from None
    if key in _INTS:
        if not math.isfinite(number) or number != int(number):
            raise UsageError(f"the virtual camera's {key} must be a whole number, not {text[:40]!r}.", "camera")
        return int(number)
    return number


def check_board(camera, url, scheme):
    """A virtual camera films a virtual board only: UsageError before anything is sent to another. A real camera
    films any board."""
    if isinstance(camera, VirtualCamera) and scheme not in ("snailsim", "avrsim"):
        raise UsageError(f"the virtual camera films a virtual board's feet, and {url} has none: use --port "
                         "snailsim:// or avrsim://..., or leave --camera out.", "camera")


def trial_feet(plan, record):
    """(t_s, feet_mm (frames, 3)) of a trial from the first frame of playback to its end, from what the board
    showed (a RunRecord); UsageError if it showed no feet and no pulses (a real board)."""
    if record.pulses is None or not len(record.pulses):
        raise UsageError("the virtual camera has nothing to film: the board showed no pulses.", "camera")
    first = measure.playback_start(record.pulses, plan.table)
    if first is None:
        raise UsageError("the virtual camera has nothing to film: the trial never reached its first setpoint.",
                         "camera")
    if record.feet_frames_mm is not None and len(record.feet_frames_mm) == len(record.pulses):
        feet = np.asarray(record.feet_frames_mm, dtype=float)[first:]
    else:
        feet = np.stack(model.feet_from_lengths(*measure.lengths_mm(record.pulses[first:], plan.calibration)),
                        axis=-1)
    if len(feet) < 2:
        raise UsageError("the virtual camera has nothing to film: the trial played fewer than 2 frames.", "camera")
    return np.arange(len(feet)) * FRAME_S, feet


def film(virtual, plan, record, path):
    """Film a trial into the video file `path` with the VirtualCamera `virtual`: the render.Recording."""
    from snailctl.video import render
    t_s, feet = trial_feet(plan, record)
    cam = virtual.camera()
    span_mm = float(feet.max() - feet.min()) + cam.marker_mm + 4 / cam.px_per_mm
    fit = min((cam.width - 8) / max(span_mm, cam.fiducial_mm + cam.marker_mm),   # the feet and fiducials across,
              (cam.height - 14) / (2.5 * cam.marker_mm))                         # a disc, 3 radii, a disc down
    if fit < cam.px_per_mm:
        cam = dataclasses.replace(cam, px_per_mm=max(render.BOUNDS["px_per_mm"][0], math.floor(fit * 100) / 100))
    return render.write(path, cam, t_s, feet)


def tracking_options(virtual):
    """What the tracker needs to know of the camera: its feet's and fiducials' colours and their distance."""
    cam = virtual.camera()
    return {"feet": tuple(cam.feet), "fiducials": colours.check(cam.fiducials, "fiducials"),
            "fiducial_mm": cam.fiducial_mm}
