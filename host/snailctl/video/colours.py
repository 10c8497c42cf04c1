"""The marker colours the camera paints and the tracker looks for, by name: no OpenCV here.

A colour is a hue band in OpenCV's HSV (H from 0 to 179, so red wraps round 0) and a BGR value to paint it.
The tracker takes a pixel as a marker's when its hue is in the band and it is saturated and bright enough
(SATURATION_MIN, VALUE_MIN): grey backgrounds, shadows and highlights are not colours.
"""
from snailctl.errors import UsageError

# name: (BGR painted, [(hue from, hue to), ...] as OpenCV's HSV counts hue, 0-179)
COLOURS = {
    "red": ((30, 30, 225), [(0, 8), (172, 179)]),
    "orange": ((0, 130, 235), [(11, 19)]),
    "yellow": ((0, 215, 225), [(24, 36)]),
    "green": ((40, 190, 30), [(45, 80)]),
    "cyan": ((210, 200, 0), [(86, 96)]),
    "blue": ((225, 60, 20), [(104, 124)]),
    "magenta": ((200, 30, 200), [(142, 165)]),
}
SATURATION_MIN = 90    # of 255: a marker's pixels are at least this saturated (grey is 0)
VALUE_MIN = 60         # of 255: and this bright (a black pixel has no hue to speak of)
DEFAULT_FEET = ("red", "green", "blue")      # as the paper draws feet 1, 2, 3
DEFAULT_FIDUCIALS = "yellow"


def check(name, what):
    """The colour `name` (a key of COLOURS), else UsageError naming `what` wanted it."""
    key = str(name).strip().lower()
    if key not in COLOURS:
        raise UsageError(f"{what} has no colour {str(name)[:40]!r}: use one of {', '.join(COLOURS)}.", what)
    return key


def feet(names):
    """Three distinct colours for feet 1, 2, 3 (a list of names, or text 'red,green,blue')."""
    if isinstance(names, str):
        names = names.split(",")
    names = [check(n, "feet") for n in names]
    if len(names) != 3:
        raise UsageError(f"give three colours for the feet, tail first (red,green,blue), not {len(names)}.", "feet")
    if len(set(names)) != 3:
        raise UsageError(f"the three feet need three different colours, not {','.join(names)}.", "feet")
    return tuple(names)
