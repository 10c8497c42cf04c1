"""The feet in a video: one coloured marker a foot, found in every frame, turned into mm along the rail.

Each frame goes to HSV (cv2.cvtColor); a colour's pixels are those in its hue band, saturated and bright
enough (cv2.LUT of the hue, cv2.threshold, snailctl.video.colours); its markers are the connected components of them
(cv2.connectedComponentsWithStats, at half resolution: a marker is found there and measured at full) of
AREA_MIN_PX or more (and SPECK_RATIO of the largest). A foot is found in a frame when its colour has
exactly one marker there, and its position is the centroid (cv2.moments) of the chroma (max - min of B, G, R,
less CHROMA_FLOOR) over that marker grown by two pixels: chroma is what a coloured disc adds to a grey scene,
in proportion to how much of each pixel it covers, so the centroid is sub-pixel by construction and does not
move with the light. A frame where a foot's colour shows no marker (hidden) or several (ambiguous), or one
whose area is outside AREA_RATIO of that colour's median (partly hidden, or merged with another), is lost for
that foot: never given a position.

The scale and the rail's axis come from two fiducial markers a known distance apart (their median positions
over the frames that show both), or from a given mm per pixel along the picture's x axis; each foot is
projected onto the axis, and positions grow from tail (foot 1) to head (foot 3).
"""
import math
import os
from dataclasses import dataclass, field

import cv2
import numpy as np

from snailctl.errors import UsageError
from snailctl.textfile import check_path
from snailctl.video import colours

AREA_MIN_PX = 6                 # a smaller component is noise, not a marker
SPECK_RATIO = 0.2               # nor is one under this fraction of the colour's largest (a compression speck)
BACKGROUND_FRACTION = 0.02      # a colour covering more of the first frame is the background's, not a marker's
AREA_RATIO = (0.5, 1.8)         # of the colour's median area: outside it a marker is partly hidden or merged
CHROMA_FLOOR = 20               # of 255: sensor noise and compression give a grey pixel less chroma than this
GROW_PX = 2                     # a marker's chroma is summed this far beyond its mask (its soft edge)
DETECT_SCALE = 2                # markers are found in every other pixel of every other row, measured in all
FRAMES_MAX = 100_000            # frames read: 55 min at 30 frames/s
PIXELS_MAX = 4096 * 2160        # a frame: 4K
VIDEO_BYTES_MAX = 8 << 30       # a video file: 8 GiB
FPS_RANGE = (0.1, 10_000.0)
MM_PER_PX_RANGE = (1e-4, 1e3)
FIDUCIAL_MM_RANGE = (1.0, 10_000.0)
_KERNEL = np.ones((3, 3), np.uint8)


@dataclass
class Tracked:
    """The feet tracked in a video: positions along the rail in mm (None where a foot was lost)."""

    source_name: str
    fps: float
    mm_per_px: float
    t_s: list
    feet_mm: list               # [[x1, x2, x3], ...] a frame, None for a foot lost in it
    lost: list                  # the frames (0-based) where any foot was lost
    feet: tuple                 # the feet's colours
    fiducials: str = None       # the fiducials' colour, None with a given scale
    fiducial_mm: float = None
    centres_px: list = field(default=None, repr=False)   # [[(x, y) or None] * 3] a frame

    def as_dict(self):
        return {"fps": self.fps, "mm_per_px": self.mm_per_px, "t_s": self.t_s, "feet_mm": self.feet_mm,
                "lost": self.lost}

    def columns(self):
        """What the notebook keeps of how the video was tracked."""
        return {"source": "tracked-video", "feet": list(self.feet), "fiducials": self.fiducials,
                "fiducial_mm": self.fiducial_mm, "mm_per_px": self.mm_per_px, "fps": self.fps,
                "frames": len(self.t_s), "lost": len(self.lost), "unit": "mm", "time": "t",
                "foot1": "x1", "foot2": "x2", "foot3": "x3"}


def _finite_in(value, lo, hi, what, field_name):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not lo <= value <= hi:
        raise UsageError(f"{what} is from {lo:g} to {hi:g}, not {value}.", field_name)
    return float(value)


class _Colours:
    """The masks of several colours from one HSV frame: each pixel's hue looked up once (cv2.LUT) into the
    index of the colour whose band holds it, kept where the pixel is saturated and bright enough."""

    def __init__(self, names):
        self.names = list(dict.fromkeys(names))
        table = np.zeros(256, np.uint8)
        for k, name in enumerate(self.names, start=1):
            for lo, hi in colours.COLOURS[name][1]:
                table[lo:hi + 1] = k
        self.table = table

    def masks(self, hsv):
        hue, sat, val = cv2.split(hsv)
        vivid = cv2.bitwise_and(cv2.threshold(sat, colours.SATURATION_MIN - 1, 255, cv2.THRESH_BINARY)[1],
                                cv2.threshold(val, colours.VALUE_MIN - 1, 255, cv2.THRESH_BINARY)[1])
        index = cv2.bitwise_and(cv2.LUT(hue, self.table), vivid)
        return {name: cv2.compare(index, k, cv2.CMP_EQ) for k, name in enumerate(self.names, start=1)}


def _markers(frame, small_mask, lookup, colour):
    """The markers of `colour` in a frame, found in its mask at half resolution and measured at full: [(area px,
    centre (x, y) or None)]. The components are labelled in the mask's bounding box only (a marker is small, a
    frame is not); one under SPECK_RATIO of the largest is a speck."""
    bx, by, bw, bh = cv2.boundingRect(small_mask)
    if bw == 0:
        return []
    n, _, stats, _ = cv2.connectedComponentsWithStats(small_mask[by:by + bh, bx:bx + bw], connectivity=8)
    areas = stats[1:, cv2.CC_STAT_AREA]
    if not len(areas):
        return []
    least = max(AREA_MIN_PX / DETECT_SCALE ** 2, SPECK_RATIO * int(areas.max()))
    h, w = frame.shape[:2]
    pad = GROW_PX + 2 * DETECT_SCALE
    out = []
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] < least:
            continue
        x, y, sw, sh = (int(v) for v in stats[i, :4])
        x0, y0 = max(0, (x + bx) * DETECT_SCALE - pad), max(0, (y + by) * DETECT_SCALE - pad)
        x1, y1 = min(w, (x + bx + sw) * DETECT_SCALE + pad), min(h, (y + by + sh) * DETECT_SCALE + pad)
        out.append(_measure(frame[y0:y1, x0:x1], x0, y0, lookup, colour))
    return out


def _measure(patch, x0, y0, lookup, colour):
    """(area px, sub-pixel centre (x, y) or None) of the marker in `patch` (at x0, y0 in the frame): the chroma's
    centroid over its full-resolution mask grown by GROW_PX."""
    own = lookup.masks(cv2.cvtColor(patch, cv2.COLOR_BGR2HSV))[colour]
    area = cv2.countNonZero(own)
    grown = cv2.dilate(own, _KERNEL, iterations=GROW_PX) // 255
    chroma = cv2.subtract(cv2.subtract(patch.max(axis=2), patch.min(axis=2)), CHROMA_FLOOR)
    m = cv2.moments(chroma * grown)
    if m["m00"] <= 0:
        return area, None
    return area, (x0 + m["m10"] / m["m00"], y0 + m["m01"] / m["m00"])


def _open(path):
    check_path(path, "video", "video")
    name = str(path)
    if not os.path.isfile(name):
        raise UsageError(f"there is no video file {name}.", "video")
    size = os.path.getsize(name)
    if size > VIDEO_BYTES_MAX:
        raise UsageError(f"{name} is {size} bytes: a video is at most {VIDEO_BYTES_MAX} bytes (8 GiB).", "video")
    capture = cv2.VideoCapture(name)
    ok, first = capture.read() if capture.isOpened() else (False, None)
    if not ok or first is None or first.ndim != 3 or first.shape[2] != 3:
        capture.release()
        raise UsageError(f"{name} is not a video OpenCV can read here (mp4v, MJPG and the codecs of its FFmpeg).",
                         "video")
    fps = capture.get(cv2.CAP_PROP_FPS)
    if not (isinstance(fps, float) and math.isfinite(fps) and FPS_RANGE[0] <= fps <= FPS_RANGE[1]):
        capture.release()
        raise UsageError(f"{name} gives no frame rate from {FPS_RANGE[0]:g} to {FPS_RANGE[1]:g} frames/s "
                         f"(it says {fps:g}).", "video")
    if first.shape[0] * first.shape[1] > PIXELS_MAX:
        capture.release()
        raise UsageError(f"{name}'s frames are {first.shape[1]} x {first.shape[0]} px: at most {PIXELS_MAX} "
                         "pixels (4K) a frame.", "video")
    return capture, first, fps


def _frames(capture, first, name):
    yield first
    count = 1
    while True:
        ok, frame = capture.read()
        if not ok:
            return
        count += 1
        if count > FRAMES_MAX:
            raise UsageError(f"{name} has more than {FRAMES_MAX} frames (55 min at 30 frames/s): cut it.", "video")
        yield frame


def _check_background(name, masks, wanted):
    """A colour covering more than BACKGROUND_FRACTION of the first frame cannot mark anything: refuse it."""
    for colour, what in wanted:
        mask = masks[colour]
        share = cv2.countNonZero(mask) / mask.size
        if share > BACKGROUND_FRACTION:
            raise UsageError(f"{what} cannot be told from the background of {name}: {share:.0%} of its first frame "
                             f"is {colour} (a marker covers under {BACKGROUND_FRACTION:.0%}); choose another colour.",
                             "feet" if what.startswith("foot") else "fiducials")


def detect(frames, feet=colours.DEFAULT_FEET, fiducials=colours.DEFAULT_FIDUCIALS, name="the video"):
    """Per frame: the three feet's marker centres [(x, y) or None] and areas, and the fiducials' two centres
    (sorted along x) or None; frames is an iterable of BGR images."""
    feet = colours.feet(feet)
    lookup = _Colours(list(feet) + ([fiducials] if fiducials else []))
    centres, areas, fid = [], [], []
    for k, frame in enumerate(frames):
        small = cv2.resize(frame, None, fx=1 / DETECT_SCALE, fy=1 / DETECT_SCALE, interpolation=cv2.INTER_NEAREST)
        masks = lookup.masks(cv2.cvtColor(small, cv2.COLOR_BGR2HSV))
        if k == 0:
            wanted = [(c, f"foot {i + 1}'s {c} marker") for i, c in enumerate(feet)]
            _check_background(name, masks, wanted + ([(fiducials, f"the {fiducials} fiducials")] if fiducials else []))
        row, row_areas = [], []
        for colour in feet:
            found = _markers(frame, masks[colour], lookup, colour)
            one = len(found) == 1 and found[0][1] is not None
            row.append(found[0][1] if one else None)
            row_areas.append(found[0][0] if one else None)
        centres.append(row)
        areas.append(row_areas)
        if fiducials:
            pair = [c for _, c in _markers(frame, masks[fiducials], lookup, fiducials)]
            fid.append(sorted(pair) if len(pair) == 2 and None not in pair else None)
    return centres, areas, fid


def _drop_odd_areas(centres, areas):
    """Lose the markers whose area is outside AREA_RATIO of their colour's median: partly hidden or merged."""
    for foot in range(3):
        seen = [a[foot] for a in areas if a[foot] is not None]
        if not seen:
            continue
        median = float(np.median(seen))
        for row, a in zip(centres, areas):
            if a[foot] is not None and not AREA_RATIO[0] * median <= a[foot] <= AREA_RATIO[1] * median:
                row[foot] = None


def _axis(name, fid, fiducials, fiducial_mm, mm_per_px):
    """(origin px, unit axis, mm per px) from the fiducials, or from a given scale along the picture's x."""
    if mm_per_px is not None:
        return np.zeros(2), np.array([1.0, 0.0]), mm_per_px
    pairs = np.array([p for p in fid if p is not None], dtype=float)
    if not len(pairs):
        raise UsageError(f"{name} shows two separate {fiducials} fiducials in none of its frames (missing, or "
                         "merged into one): film both, apart, or give --mm-per-px.", "fiducials")
    a, b = np.median(pairs[:, 0], axis=0), np.median(pairs[:, 1], axis=0)
    apart_px = float(np.hypot(*(b - a)))
    return a, (b - a) / apart_px, fiducial_mm / apart_px


def track(path, feet=colours.DEFAULT_FEET, fiducials=colours.DEFAULT_FIDUCIALS, fiducial_mm=200.0, mm_per_px=None):
    """The Tracked feet of the video file at `path`: with `mm_per_px` (mm per pixel along the picture's x) no
    fiducials are looked for; else two `fiducials` markers `fiducial_mm` apart set the scale and the axis."""
    feet = colours.feet(feet)
    if mm_per_px is not None:
        mm_per_px, fiducials, fiducial_mm = _finite_in(mm_per_px, *MM_PER_PX_RANGE, "the scale in mm per pixel",
                                                       "mm_per_px"), None, None
    else:
        fiducials = colours.check(fiducials, "fiducials")
        fiducial_mm = _finite_in(fiducial_mm, *FIDUCIAL_MM_RANGE, "the fiducials' distance in mm", "fiducial_mm")
        if fiducials in feet:
            raise UsageError(f"the fiducials' colour {fiducials} is also a foot's: give them another.", "fiducials")
    capture, first, fps = _open(path)
    name = str(path)
    try:
        centres, areas, fid = detect(_frames(capture, first, name), feet, fiducials, name)
    finally:
        capture.release()
    return tracked_from(name, fps, centres, areas, fid, feet, fiducials, fiducial_mm, mm_per_px)


def tracked_from(name, fps, centres, areas, fid, feet, fiducials=None, fiducial_mm=None, mm_per_px=None):
    """The Tracked feet from detect()'s centres, areas and fiducials (for a video file: track())."""
    _drop_odd_areas(centres, areas)
    for foot, colour in enumerate(feet):
        if all(row[foot] is None for row in centres):
            raise UsageError(f"{name} shows no single {colour} marker of foot {foot + 1} in any frame.", "feet")
    origin, axis, scale = _axis(name, fid, fiducials, fiducial_mm, mm_per_px)
    feet_mm = [[None if c is None else float(np.dot(np.asarray(c) - origin, axis) * scale) for c in row]
               for row in centres]
    spans = [row[2] - row[0] for row in feet_mm if row[0] is not None and row[2] is not None]
    if spans and float(np.median(spans)) < 0:       # filmed head to the left: positions grow from tail to head
        feet_mm = [[None if x is None else -x for x in row] for row in feet_mm]
    lost = [k for k, row in enumerate(feet_mm) if None in row]
    return Tracked(name, float(fps), float(scale), [k / fps for k in range(len(feet_mm))], feet_mm, lost, feet,
                   fiducials, fiducial_mm, centres)


def tracker_text(tracked):
    """The feet as Tracker's data export: the track's name, then t, x1, x2, x3 tab-separated (a lost foot's cell
    empty)."""
    lines = ["feet", "t\tx1\tx2\tx3"]
    for t, row in zip(tracked.t_s, tracked.feet_mm):
        lines.append("\t".join([f"{t:.6g}"] + ["" if x is None else f"{x:.4f}" for x in row]))
    return "\n".join(lines) + "\n"


def csv_text(tracked):
    """The feet as CSV: t, x1, x2, x3 (s and mm; a lost foot's cell empty)."""
    lines = ["t,x1,x2,x3"]
    for t, row in zip(tracked.t_s, tracked.feet_mm):
        lines.append(",".join([f"{t:.6g}"] + ["" if x is None else f"{x:.4f}" for x in row]))
    return "\n".join(lines) + "\n"
