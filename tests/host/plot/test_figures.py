"""The figures hold the model's and the notebook's numbers, feet coloured as the paper (1 red, 2 green, 3 blue),
axes labelled with units; the files open as images."""
import json
import math
import subprocess
import sys
import xml.etree.ElementTree as ET

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from click.testing import CliRunner  # noqa: E402
from matplotlib import image  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402

from snailctl.cli import cli  # noqa: E402
from snailctl.experiment import notebook, protocols, runner  # noqa: E402
from snailctl.gait.schedule import Gait  # noqa: E402
from snailctl.model import quasistatic as model  # noqa: E402
from snailctl.plot import model_figures, notebook_figures  # noqa: E402
from snailctl.table import calibration  # noqa: E402
from tests.support.paths import ROOT  # noqa: E402

pytestmark = pytest.mark.xdist_group("plot-figures")   # one notebook of experiments for the module

CAL = calibration.DEFAULT
EXAMPLE_CSV = ROOT / "docs/examples/tracker-fig8-half-period.csv"


def lines(fig):
    return {line.get_gid(): line for ax in fig.axes for line in ax.get_lines() if line.get_gid()}


def invoke(*args, env=None):
    return CliRunner().invoke(cli, [str(a) for a in args], env=env)


@pytest.fixture(scope="module")
def book(tmp_path_factory):
    path = tmp_path_factory.mktemp("nb") / "nb.sqlite"
    with notebook.Notebook(path) as b:
        runner.run(b, protocols.BUILT_IN["fig8"], CAL, "snailsim://")             # experiment 1, trials 1-3
        runner.run(b, protocols.BUILT_IN["fig9-cosine"], CAL, "snailsim://")      # experiment 2, trials 4-21
        b.set_measured(5, 3.25, "manual")
        b.set_measured(20, -0.5, "manual")
        assert invoke("experiment", "track", "1", EXAMPLE_CSV, "--foot1", "x1", "--foot3", "x3", "--unit", "cm",
                      "--notebook", path).exit_code == 0
        yield b


def test_the_schedule_figure_is_the_schedule_and_the_models_feet():
    gait = Gait("cosine-line", 10.0, phase_s=7.5)
    fig = model_figures.schedule(gait, cycles=2)
    got = lines(fig)
    t = got["L1"].get_xdata()
    assert t[0] == 0.0 and t[-1] == 30.0 and len(t) == 1201
    L1, L2 = gait.lengths(t)
    assert np.array_equal(got["L1"].get_ydata(), L1) and np.array_equal(got["L2"].get_ydata(), L2)
    feet = model.feet_from_lengths(L1, L2)
    for i, colour in enumerate(("red", "green", "blue")):
        assert np.array_equal(got[f"foot{i + 1}"].get_ydata(), feet[i])
        assert to_rgba(got[f"foot{i + 1}"].get_color()) == to_rgba(colour)
    assert [ax.get_ylabel() for ax in fig.axes] == ["length (mm)", "foot position (mm)"]
    assert fig.axes[1].get_xlabel() == "time (s)"


@pytest.mark.parametrize("waveform", ["cosine-line", "cosine"])
def test_the_polar_figure_is_va_and_pa_of_the_sweep(waveform):
    gait = Gait(waveform, 5.0)
    fig = model_figures.polar(gait, friction_n=2.0)
    got = lines(fig)
    preds = model.sweep(gait, model_figures.POLAR_POINTS, 2.0)
    theta = got["va"].get_xdata()
    assert np.allclose(theta[:-1], [2 * math.pi * p.phase_s / gait.cycle_s for p in preds], atol=1e-12)
    assert theta[-1] == pytest.approx(2 * math.pi)
    assert list(got["va"].get_ydata()[:-1]) == [p.va_mm_s for p in preds]
    assert list(got["pa"].get_ydata()[:-1]) == [p.pa_mw for p in preds]
    assert fig.axes[0].get_title().startswith("mean velocity Va (mm/s) against phi")
    if waveform == "cosine-line":      # the paper's Fig. 6: +-4A/3T at T/2 and T
        va = dict(zip(np.round(theta / (2 * math.pi) * 1.5, 6), got["va"].get_ydata()))
        assert va[0.5] == pytest.approx(4 * 29 / 15) and va[1.0] == pytest.approx(-4 * 29 / 15)


def test_the_trajectory_figure_is_the_model_and_the_tracked_feet(book):
    trial = book.trial(1)
    fig = notebook_figures.trajectory(trial.row, book.trajectory_points(1))
    got = lines(fig)
    t, _, _, feet = model_figures.schedule_data(Gait(**trial.gait), trial.cycles)
    for i in range(3):
        assert np.array_equal(got[f"predicted{i + 1}"].get_ydata(), feet[i])
        assert got[f"predicted{i + 1}"].get_linestyle() == "-"
    points = book.trajectory_points(1)
    assert "measured2" not in got      # foot 2 was not imported
    for foot in (1, 3):
        line = got[f"measured{foot}"]
        xs = np.array([p[foot] for p in points])
        assert line.get_linestyle() == "--" and to_rgba(line.get_color()) == to_rgba(("red", "green", "blue")[foot - 1])
        assert np.allclose(line.get_ydata(), xs - xs[0] + feet[foot - 1][0], atol=1e-9)
        assert np.array_equal(line.get_xdata(), [p[0] - points[0][0] for p in points])
    device = got["device"].get_ydata()
    assert np.allclose(device, [f[0] + m for f, m in zip(feet, json.loads(trial.device_feet_json))])
    assert fig.axes[0].get_ylabel() == "foot position (mm)" and fig.axes[0].get_xlabel() == "time (s)"


def test_the_sweep_figure_is_the_model_the_boards_and_the_measured_points(book):
    trials = [t.row for t in book.trials(2)]
    fig = notebook_figures.sweep(trials, "Fig. 9(a)")
    got = lines(fig)
    for period in (10.0, 5.0):
        gait = Gait("cosine", period)
        x, va = got[f"analytic T={period:g}"].get_data()
        preds = model.sweep(gait, notebook_figures.SWEEP_POINTS)
        assert list(va[:-1]) == [p.va_mm_s for p in preds] and np.allclose(x[:-1], [p.phase_s / period for p in preds])
        mine = [t for t in trials if t["period_s"] == period]
        dx, dva = got[f"device T={period:g}"].get_data()
        assert list(dx) == [t["phase_s"] / period for t in mine] and len(dx) == 9
        assert list(dva) == [t["device_mm"] / (2 * period) for t in mine]
    mx, mva = got["measured T=10"].get_data()
    assert list(mx) == [book.trial(5).phase_s / 10] and list(mva) == [3.25 / 20]
    mx, mva = got["measured T=5"].get_data()
    assert list(mx) == [book.trial(20).phase_s / 5] and list(mva) == [-0.5 / 10]
    assert fig.axes[0].get_ylabel() == "mean velocity Va (mm/s)"
    assert fig.axes[0].get_xlabel() == "phase difference phi / T"


def opens_as_image(path):
    data = path.read_bytes()
    if path.suffix == ".png":
        pixels = image.imread(path)
        assert pixels.ndim == 3 and pixels.shape[0] > 300 and pixels.shape[1] > 300 and pixels.std() > 0
    elif path.suffix == ".svg":
        assert ET.fromstring(data).tag.endswith("svg")
    else:
        assert data.startswith(b"%PDF-") and data.rstrip().endswith(b"%%EOF")


@pytest.mark.parametrize("args", [["schedule", "--phase", "3T/4", "--cycles", "2"], ["polar", "--waveform", "cosine"],
                                  ["trajectory", "1"], ["sweep", "2"]])
@pytest.mark.parametrize("suffix", [".png", ".svg", ".pdf"])
def test_plot_commands_write_files_that_open_as_images(book, tmp_path, args, suffix):
    out = tmp_path / f"figure{suffix}"
    result = invoke("plot", *args, "-o", out, "--notebook", book.path) if args[0] in ("trajectory", "sweep") else \
        invoke("plot", *args, "-o", out)
    assert result.exit_code == 0, result.output
    opens_as_image(out)


@pytest.mark.parametrize("args, sentence", [
    (["sweep", "1", "-o", "f.gif"], "the figure file f.gif must end in .png, .svg or .pdf."),
    (["sweep", "1"], "say where the figure goes with -o FILE (.png, .svg or .pdf), or add --show."),
    (["sweep", "1", "-o", "/nonexistent/f.png"], "the folder /nonexistent of the figure file does not exist."),
    (["sweep", "9", "-o", "{tmp}/f.png"], "the notebook {nb} has no experiment 9."),
    (["trajectory", "99", "-o", "{tmp}/f.png"], "the notebook {nb} has no trial 99."),
    (["schedule", "--phase", "x", "-o", "{tmp}/f.png"], "cannot read the phase 'x'"),
    (["schedule", "--cycles", "0", "-o", "{tmp}/f.png"], "the number of cycles to draw must be from 1 to 100, not 0 (--cycles)."),
    (["polar", "--friction-n", "0", "-o", "{tmp}/f.png"], "the friction must be a force from 1e-06 N to 1e+06 N, not 0 N (--friction-n)."),
    (["polar", "--phase", "T", "-o", "{tmp}/f.png"], "this command goes through every phase: leave --phase out."),
])
def test_bad_plot_input_is_one_sentence(book, tmp_path, args, sentence):
    args = [a.format(tmp=tmp_path) for a in args]
    result = invoke("plot", *args, "--notebook", book.path) if args[0] in ("trajectory", "sweep") else \
        invoke("plot", *args)
    assert result.exit_code == 2
    assert result.stderr.startswith("Error: " + sentence.format(nb=book.path)) and result.stderr.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_an_experiment_without_trials_has_no_sweep(tmp_path):
    with notebook.Notebook(tmp_path / "nb.sqlite") as b:
        b.add_experiment(protocols.BUILT_IN["fig7"], CAL, 2, "snailsim://", {}, "0.1.0")
    result = invoke("plot", "sweep", "1", "-o", tmp_path / "f.png", "--notebook", tmp_path / "nb.sqlite")
    assert result.exit_code == 2 and result.stderr == "Error: experiment 1 has no recorded trials to plot yet.\n"


def test_show_opens_a_window_through_pyplot(tmp_path):
    result = invoke("plot", "polar", "--show", env={"MPLBACKEND": "Agg"})
    assert result.exit_code == 0, result.output


def test_without_matplotlib_one_sentence_says_how_to_get_it(tmp_path):
    code = ("import sys; sys.modules['matplotlib'] = None; sys.modules['matplotlib.figure'] = None\n"
            "from snailctl.cli import main; sys.argv = ['snailctl', 'plot', 'polar', '-o', sys.argv[1]]; main()")
    done = subprocess.run([sys.executable, "-c", code, str(tmp_path / "f.png")], capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr == "Error: matplotlib is not installed: install the plot extra (pip install 'snailctl[plot]').\n"
    assert not (tmp_path / "f.png").exists()
