"""Small videos for the tests: the virtual camera's pictures of feet that move as a closed form says, with the
truth the renderer painted (snailctl.video.render.Recording), and videos that are wrong on purpose."""
import numpy as np

BASE_MM = np.array([-130.0, 0.0, 130.0])   # where the feet start: tail, middle, head


def feet_mm(t_s, speed_mm_s=3.0, swing_mm=20.0, period_s=4.0):
    """(len(t), 3) foot positions: a steady walk plus a swing of the outer feet against each other, so the
    feet move at different speeds and directions (a closed form: the test's truth does not come from snailctl)."""
    t = np.asarray(t_s, dtype=float)[:, None]
    return BASE_MM + swing_mm * np.sin(2 * np.pi * t / period_s) * np.array([1.0, 0.5, -1.0]) + speed_mm_s * t


def small(path, seconds=1.0, **camera):
    """A short clean video at `path`: 640 x 96 px, 1.5 px/mm, 10 frames/s (the Recording)."""
    from snailctl.video import render
    options = dict(width=640, height=96, px_per_mm=1.5, fps=10.0, codec="MJPG" if str(path).endswith(".avi")
                   else "mp4v", marker_mm=10.0)
    options.update(camera)
    t = np.linspace(0.0, seconds, 11)
    return render.write(path, render.Camera(**options), t, feet_mm(t))


def accuracy(path, seconds=4.0, **camera):
    """Render the closed-form feet (feet_mm) over `seconds` into `path` with a camera of these options (10
    frames/s, a frame wide enough for the scale), track the video, and compare: {"rms_px", "worst_px" (the
    centres against the painted truth), "rms_mm", "worst_mm" (each foot's displacement from the first frame
    against the painted truth's), "lost" (frames), "frames", "px_per_mm"}."""
    from snailctl.video import render, track
    px_per_mm = camera.get("px_per_mm", 3.0)
    tilt = abs(np.sin(np.radians(camera.get("angle_deg", 0.0))))
    options = dict(width=int(min(4096, 360 * px_per_mm + 80)),
                   height=int(min(2160, max(160, 16 * px_per_mm + 60) + 360 * px_per_mm * tilt)), fps=10.0)
    options.update(camera)
    t = np.linspace(0.0, seconds, int(seconds * 50) + 1)
    rec = render.write(path, render.Camera(**options), t, feet_mm(t))
    found = track.track(rec.path, fiducial_mm=rec.camera.fiducial_mm)
    centres = np.array([[c if c is not None else (np.nan, np.nan) for c in row] for row in found.centres_px])
    px = np.hypot(*(centres - rec.truth_px).transpose(2, 0, 1))
    tracked = np.array(found.feet_mm, dtype=float)
    truth = rec.truth_mm        # the closed form at each frame's time, averaged over its exposure if it has one
    mm = np.abs((tracked - tracked[0]) - (truth - truth[0]))[1:]
    return {"rms_px": float(np.sqrt(np.nanmean(px ** 2))), "worst_px": float(np.nanmax(px)),
            "rms_mm": float(np.sqrt(np.nanmean(mm ** 2))), "worst_mm": float(np.nanmax(mm)),
            "lost": len(found.lost), "frames": rec.frames, "px_per_mm": px_per_mm}
