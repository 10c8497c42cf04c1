"""What a reviewer asks of a figure (issue 19, defect 12), read off the matplotlib objects, not the pixels: series
coloured apart from the feet's red, green and blue where they are not feet; every series visible where two agree;
a zero line (a zero ring on the polar axes, whose centre is a round speed and whose labels stay off the curve);
legends beside the data, never over it; titles that say what is drawn; "position" where a position is drawn."""
import math

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from click.testing import CliRunner  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402

from snailctl.cli import cli  # noqa: E402
from snailctl.experiment import notebook, protocols, runner  # noqa: E402
from snailctl.gait.schedule import Gait  # noqa: E402
from snailctl.plot import canvas, model_figures, notebook_figures  # noqa: E402
from snailctl.table import calibration  # noqa: E402

pytestmark = pytest.mark.xdist_group("plot-review")
FEET_RGB = [np.array(to_rgb(c)) for c in ("red", "green", "blue")]   # the paper's feet, written out here


def lines(fig):
    return {line.get_gid(): line for ax in fig.axes for line in ax.get_lines() if line.get_gid()}


def far_from_the_feet(colour):
    """Not one of the feet's colours nor close to it (RGB distance above 0.35 from each)."""
    return all(np.linalg.norm(np.array(to_rgb(colour)) - foot) > 0.35 for foot in FEET_RGB)


def drawn(fig):
    FigureCanvasAgg(fig).draw()
    return fig


def overlaps(a, b):
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def legends_beside_the_data(fig):
    renderer = drawn(fig).canvas.get_renderer()
    legends = [(ax, ax.get_legend()) for ax in fig.axes if ax.get_legend() is not None]
    assert legends
    for ax, legend in legends:
        for other in fig.axes:
            assert not overlaps(legend.get_window_extent(renderer), other.get_window_extent(renderer)), \
                f"the legend of {ax.get_title()!r} covers the data of {other.get_title()!r}"


@pytest.fixture(scope="module")
def book(tmp_path_factory):
    path = tmp_path_factory.mktemp("nb") / "nb.sqlite"
    with notebook.Notebook(path) as b:
        runner.run(b, protocols.BUILT_IN["fig8"], calibration.DEFAULT, "snailsim://")          # experiment 1
        runner.run(b, protocols.BUILT_IN["fig9-cosine"], calibration.DEFAULT, "snailsim://")   # experiment 2
        b.set_measured(5, 3.25, "manual")
        yield b, path


def test_the_sweeps_periods_are_coloured_apart_from_the_feet_and_from_each_other(book):
    fig = notebook_figures.sweep([t.row for t in book[0].trials(2)], "experiment 2")
    got = lines(fig)
    series = [gid for gid in got if gid != "zero"]
    assert {"analytic T=10", "analytic T=5", "device T=10", "device T=5", "measured T=10"} <= set(series)
    for gid in series:
        assert far_from_the_feet(got[gid].get_color()), gid
        assert far_from_the_feet(got[gid].get_markeredgecolor()), gid
    colours = {p: to_rgb(got[f"analytic T={p}"].get_color()) for p in (10, 5)}
    assert colours[10] != colours[5]
    for kind in ("device", "measured"):         # a period's points in its model's colour
        for p in (10, 5):
            if f"{kind} T={p}" in got:
                assert to_rgb(got[f"{kind} T={p}"].get_markeredgecolor()) == colours[p]


def test_where_two_periods_agree_both_show(book):
    """Pure cosine goes nowhere at either period: the two model lines and the two sets of points lie on each other,
    so the one drawn first must be the wider (the larger) or the one drawn over it dashed."""
    got = lines(notebook_figures.sweep([t.row for t in book[0].trials(2)], "experiment 2"))
    below, above = sorted((got["analytic T=10"], got["analytic T=5"]), key=lambda line: line.get_zorder())
    assert np.allclose(below.get_ydata(), above.get_ydata())
    assert below.get_linewidth() > above.get_linewidth() + 1.0 or above.get_linestyle() != "-"
    below, above = sorted((got["device T=10"], got["device T=5"]), key=lambda line: line.get_zorder())
    assert below.get_markersize() > above.get_markersize() + 2 and below.get_marker() != above.get_marker()
    assert below.get_markerfacecolor() in ("white", "w") or to_rgb(below.get_markerfacecolor()) == (1.0, 1.0, 1.0)


def test_the_sweep_has_a_zero_line_and_a_title_that_says_what_is_drawn(book):
    _, path = book
    figures = []
    original = canvas.save
    canvas.save = lambda fig, *a, **k: figures.append(fig)
    try:
        done = CliRunner().invoke(cli, ["plot", "sweep", "1", "--notebook", str(path), "-o", "/tmp/unused.png"])
    finally:
        canvas.save = original
    assert done.exit_code == 0, done.output
    (fig,) = figures
    title = fig.axes[0].get_title()
    assert title.startswith("mean velocity Va against phi / T: cosine-line, T = 10 s") and "trajector" not in title
    zero = lines(fig)["zero"]
    assert list(zero.get_ydata()) == [0, 0] and fig.axes[0].get_ylim()[0] < 0 < fig.axes[0].get_ylim()[1]
    legends_beside_the_data(fig)


@pytest.mark.parametrize("waveform", ["cosine-line", "cosine"])
def test_the_polar_figure_has_a_zero_ring_a_round_centre_and_labels_off_the_curve(waveform):
    gait = Gait(waveform, 10.0)
    fig = model_figures.polar(gait)
    ax_va, ax_pa = fig.axes
    got = lines(fig)
    low, high = ax_va.get_ylim()
    ticks = list(ax_va.get_yticks())
    step = ticks[1] - ticks[0]
    assert low < 0 < high and low == -high and (low / step) == round(low / step)   # the centre: a round speed
    assert 0 in [round(t, 9) for t in ticks]
    ring = got["zero"]
    assert np.all(ring.get_ydata() == 0) and np.ptp(ring.get_xdata()) == pytest.approx(2 * math.pi)
    assert ring.get_linewidth() > ax_va.yaxis.get_gridlines()[0].get_linewidth()   # bolder than the grid
    for ax, gid in ((ax_va, "va"), (ax_pa, "pa")):
        theta, r = got[gid].get_data()
        angle = math.radians(ax.get_rlabel_position())
        near = np.abs((theta - angle + math.pi) % (2 * math.pi) - math.pi) < math.radians(10)
        step = np.diff(ax.get_yticks())[0]
        labelled = [t for t in ax.get_yticks() if t != 0]     # 0 is on the zero ring, where a curve of 0 lies
        gap = np.min(np.abs(r[near][:, None] - np.asarray(labelled)[None, :]))
        assert gap > step / 8, f"a radial label of {gid} sits on the curve"
        assert far_from_the_feet(got[gid].get_color())
    assert ax_va.get_title().startswith("mean velocity Va (mm/s) against phi")


def test_the_schedules_legends_are_beside_its_data_and_its_lengths_not_the_feets_colours():
    fig = model_figures.schedule(Gait("cosine-line", 10.0, phase_s=7.5), cycles=2)
    got = lines(fig)
    for gid in ("L1", "L2"):
        assert far_from_the_feet(got[gid].get_color())
    assert fig.axes[0].get_title().startswith("servo lengths and foot positions (model)")
    legends_beside_the_data(fig)


def test_the_trajectory_draws_positions_so_says_position(book):
    b, _ = book
    trial = b.trial(1)
    fig = notebook_figures.trajectory(trial.row, b.trajectory_points(1))
    got = lines(fig)
    assert got["predicted1"].get_ydata()[0] < -100        # positions (foot 1 starts near -142 mm), not displacements
    assert fig.axes[0].get_ylabel() == "foot position (mm)"
    assert fig.axes[0].get_title().startswith("foot positions against time, trial 1")
    legends_beside_the_data(fig)


def test_every_figure_make_figures_draws_is_in_the_readme():
    from tests.support.paths import ROOT
    drawn_by_make = set(__import__("re").findall(r"\$\(FIGURES\)/([\w.-]+\.png)",
                                                 (ROOT / "docs/figures/figures.mk").read_text()))
    readme = (ROOT / "README.md").read_text()
    assert drawn_by_make == {p.name for p in (ROOT / "docs/figures").glob("*.png")}
    assert all(f"docs/figures/{name}" in readme for name in drawn_by_make)
