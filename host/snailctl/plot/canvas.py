"""matplotlib, imported only here and only when a figure is drawn: the optional extra snailctl[plot].

Figures are plain matplotlib.figure.Figure objects (no pyplot, no GUI) until --show asks for a window.
"""
import pathlib

from snailctl.errors import UsageError
from snailctl.textfile import check_path

FORMATS = (".png", ".svg", ".pdf")
FEET_COLOURS = ("red", "green", "blue")      # foot 1 (tail), foot 2 (middle), foot 3 (head), as the paper
# Series that are not feet (periods, Va and Pa, L1 and L2): black, then Okabe and Ito's colour-blind-safe orange,
# reddish purple and an olive brown, none of them near the feet's red, green or blue.
SERIES_COLOURS = ("black", "#E69F00", "#CC79A7", "#8C6D31")
SERIES_MARKERS = ("o", "s", "^", "D")
SERIES_LINESTYLES = ("-", "--", "-.", ":")
ZERO_LINE = {"color": "0.35", "linewidth": 1.0, "zorder": 1}
INSTALL = "matplotlib is not installed: install the plot extra (pip install 'snailctl[plot]')."


def figure(**kwargs):
    """A new Figure; UsageError with the install hint when matplotlib is missing."""
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise UsageError(INSTALL) from None
    return Figure(**kwargs)


def series_style(k, count):
    """Line keyword arguments of series k of `count` drawn over each other: its colour, its line style, and a width
    that shrinks with k, so that a series drawn later on the same values leaves the earlier one showing round it."""
    return {"color": SERIES_COLOURS[k % len(SERIES_COLOURS)], "linestyle": SERIES_LINESTYLES[k % len(SERIES_LINESTYLES)],
            "linewidth": 1.2 + 1.6 * (count - 1 - k), "zorder": 2 + k}


def legend_outside(ax, **kwargs):
    """The axes' legend to the right of its data area (never over a curve)."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize="small", **kwargs)


def check_output(path, show):
    """The output path (PNG, SVG or PDF by its extension), or None with --show; UsageError otherwise."""
    if path is None:
        if not show:
            raise UsageError("say where the figure goes with -o FILE (.png, .svg or .pdf), or add --show.")
        return None
    path = pathlib.Path(check_path(path, "figure file", "output_path"))
    if path.suffix.lower() not in FORMATS:
        raise UsageError(f"the figure file {path} must end in .png, .svg or .pdf.")
    if path.parent and not path.parent.is_dir():
        raise UsageError(f"the folder {path.parent} of the figure file does not exist.")
    return path


def check_matplotlib():
    """UsageError with the install hint when matplotlib is missing (before any work is done)."""
    figure()


def save(fig, path, show=False):
    """Write the figure to `path` (its format by the extension) and, with `show`, open it in a window."""
    if path is not None:
        try:
            fig.savefig(path, dpi=120)
        except OSError as e:
            raise UsageError(f"cannot write the figure {path}: {e.strerror or e}.") from None
    if show:
        import matplotlib.pyplot as plt
        manager = plt.figure().canvas.manager
        manager.canvas.figure = fig
        fig.set_canvas(manager.canvas)
        plt.show()
