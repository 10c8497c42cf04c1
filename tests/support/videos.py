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
