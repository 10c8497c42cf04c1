"""The feet from video: a virtual camera that films the simulated robot (render, camera) and a tracker that
finds coloured markers in a video and turns them into millimetres along the rail (colours, track). OpenCV
(`opencv-python-headless`, the `video` extra) is imported by the modules that use it, never at the top here."""
from snailctl.errors import UsageError

INSTALL = "OpenCV is not installed: install the video extra (pip install 'snailctl[video]')."


def require_opencv():
    """Import OpenCV now, or UsageError (one sentence: how to install it) where it is missing."""
    try:
        import cv2  # noqa: F401
    except ImportError:
        raise UsageError(INSTALL) from None
