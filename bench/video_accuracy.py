#!/usr/bin/env python3
"""Print docs/video.md's accuracy table: the tracker against the virtual camera's painted truth over rendered
videos (tests/support/videos.accuracy: 4 s of the closed-form feet at 10 frames/s) that vary the scale, noise,
compression, blur, exposure, light and tilt. Centres in px against the painted centres; displacements in mm
from the first frame against the painted feet's.

    .venv/bin/python bench/video_accuracy.py     (--tables: the same; tests/docs/test_video_doc.py passes it)
"""
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from snailctl.video import render  # noqa: E402
from tests.support import videos  # noqa: E402

NOISY = {"noise": 3, "jpeg": 70}
CASES = [(f"clean (FFV1, lossless), {s} px/mm", {"codec": "FFV1", "px_per_mm": s}) for s in (2, 4, 8)] + \
    [(f"mp4v, {s} px/mm", {"codec": "mp4v", "px_per_mm": s}) for s in (2, 4, 8)] + \
    [(f"noise 3 + JPEG 70 + mp4v, {s} px/mm", dict(NOISY, codec="mp4v", px_per_mm=s)) for s in (2, 4, 8)] + [
    ("noise 3 + MJPG, 3 px/mm", {"codec": "MJPG", "noise": 3, "px_per_mm": 3}),
    ("defocus 2 px + mp4v, 2 px/mm", {"codec": "mp4v", "blur_px": 2, "px_per_mm": 2}),
    ("motion blur (shutter open the whole frame) + mp4v, 4 px/mm", {"codec": "mp4v", "exposure": 1.0, "px_per_mm": 4}),
    ("light +-40 % over the video and across + mp4v, 2 px/mm", {"codec": "mp4v", "lighting": 0.4, "px_per_mm": 2}),
    ("rail tilted 10 degrees + mp4v, 4 px/mm", {"codec": "mp4v", "angle_deg": 10, "px_per_mm": 4}),
    ("all of them at once, 2 px/mm", dict(NOISY, codec="mp4v", jpeg=60, blur_px=2, exposure=1, lighting=0.4,
                                          px_per_mm=2)),
]


def main():
    print("| video | RMS px | worst px | RMS mm | worst mm | lost |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        for name, camera in CASES:
            got = videos.accuracy(Path(folder) / f"v{render.CODECS[camera['codec']]}", **camera)
            print(f"| {name} | {got['rms_px']:.3f} | {got['worst_px']:.3f} | {got['rms_mm']:.3f} | "
                  f"{got['worst_mm']:.3f} | {got['lost']} of {got['frames']} |")


if __name__ == "__main__":
    main()
