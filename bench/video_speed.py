#!/usr/bin/env python3
"""Print how long the tracker takes for a 1080p frame on one core (OpenCV's threads set to 1): a 1920 x 1080
mp4v video of the virtual camera (30 frames, 4.5 px/mm, sensor noise), decoded and tracked, best of 3 runs, against a
frame's time at 30 frames/s (33.3 ms); and the decoding alone, side by side. The last line is JSON rows
{"figure", "measured", "unit", "limit"} for bench/report.py.

    .venv/bin/python bench/video_speed.py
"""
import json
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from snailctl.video import render, track  # noqa: E402
from tests.support import videos  # noqa: E402

FRAMES = 30
FRAME_MS_30FPS = 1000 / 30


def best_ms_per_frame(work, runs=3):
    best = None
    for _ in range(runs):
        t0 = time.perf_counter()
        frames = work()
        ms = (time.perf_counter() - t0) * 1000 / frames
        best = ms if best is None else min(best, ms)
    return best


def decode_only(path):
    capture, n = cv2.VideoCapture(str(path)), 0
    while capture.read()[0]:
        n += 1
    return n


def main():
    cv2.setNumThreads(1)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "1080p.mp4"
        t = np.linspace(0, (FRAMES - 1) / 30, FRAMES)
        cam = render.Camera(width=1920, height=1080, px_per_mm=4.5, fps=30, noise=2, codec="mp4v")
        render.write(path, cam, t, videos.feet_mm(t))
        decode_ms = best_ms_per_frame(lambda: decode_only(path))
        track_ms = best_ms_per_frame(lambda: len(track.track(path).t_s))
    rows = [{"figure": "track a 1080p frame on one core (decoded and tracked), vs a frame at 30 frames/s",
             "measured": track_ms, "unit": "ms", "limit": FRAME_MS_30FPS},
            {"figure": "of which decoding the 1080p mp4v frame alone", "measured": decode_ms, "unit": "ms",
             "limit": FRAME_MS_30FPS}]
    for r in rows:
        print(f"{r['figure']:<84} {r['measured']:8.2f} {r['unit']:<3} limit {r['limit']:.1f}")
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
