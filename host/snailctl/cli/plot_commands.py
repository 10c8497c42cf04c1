"""snailctl plot: the paper's figures (needs the plot extra: pip install 'snailctl[plot]')."""
import click

from snailctl.cli.experiment_commands import notebook_option, open_book
from snailctl.cli.options import gait_options, gait_options_without_phase, make_gait, option
from snailctl.errors import UsageError

output_options = [
    option("--output", "-o", "output_path", metavar="FILE", default=None,
                 help="Write the figure here: PNG, SVG or PDF by the extension."),
    option("--show", is_flag=True, help="Also open the figure in a window."),
]


def _output(fn):
    for option in reversed(output_options):
        fn = option(fn)
    return fn


def _drawable(trial):
    """A trial whose gait and board-reported feet decode (NotebookDamaged naming them otherwise)."""
    trial.decoded("gait_json")
    trial.decoded("device_feet_json")
    return trial


def _prepare(output_path, show):
    """The checked output path, and matplotlib present, before anything is computed."""
    from snailctl.plot import canvas
    path = canvas.check_output(output_path, show)
    canvas.check_matplotlib()
    return canvas, path


@click.group()
def plot():
    """Draw the paper's figures from the model and the lab notebook.

    \b
    Example:
      snailctl plot sweep 1 -o fig9.png
    """


@plot.command()
@gait_options
@option("--cycles", type=int, default=1, show_default=True, metavar="N", help="Cycles to draw.")
@_output
def schedule(gait_args, cycles, output_path, show):
    """L1 and L2 against time and the model's three feet (the paper's Fig. 3, 4, 5), for any gait.

    \b
    Example:
      snailctl plot schedule --phase T/2 -o schedule.png
    """
    canvas, path = _prepare(output_path, show)
    gait = make_gait(gait_args)
    if isinstance(cycles, bool) or not 1 <= cycles <= 100:
        raise UsageError(f"the number of cycles to draw must be from 1 to 100, not {cycles}.", "cycles")
    from snailctl.plot import model_figures
    canvas.save(model_figures.schedule(gait, cycles), path, show)


@plot.command()
@gait_options_without_phase
@option("--friction-n", "friction_n", type=float, default=1.0, show_default=True, metavar="N",
              help="Kinetic friction on each moving foot, in N (scales Pa).")
@_output
def polar(gait_args, friction_n, output_path, show):
    """Va and Pa against the phase on the paper's polar axes (Fig. 6), for either waveform.

    \b
    Example:
      snailctl plot polar --waveform cosine-line -o polar.svg
    """
    canvas, path = _prepare(output_path, show)
    gait = make_gait(gait_args)
    from snailctl.model import quasistatic as model
    from snailctl.plot import model_figures
    canvas.save(model_figures.polar(gait, model.check_friction(friction_n)), path, show)


@plot.command()
@click.argument("trial_id", metavar="TRIAL")
@notebook_option
@_output
def trajectory(trial_id, notebook_path, output_path, show):
    """A trial's feet: the model (solid) and the tracked feet (dashed) against time (Fig. 7, 8).

    \b
    Example:
      snailctl plot trajectory 1 -o trial1.pdf
    """
    canvas, path = _prepare(output_path, show)
    with open_book(notebook_path) as book:
        trial = _drawable(book.trial(trial_id))
        points = book.trajectory_points(trial.id)
    from snailctl.plot import notebook_figures
    canvas.save(notebook_figures.trajectory(trial.row, points), path, show)


@plot.command()
@click.argument("experiment_id", metavar="EXPERIMENT")
@notebook_option
@_output
def sweep(experiment_id, notebook_path, output_path, show):
    """Va against the phase: the model per period, the board's and the measured points (Fig. 9).

    \b
    Example:
      snailctl plot sweep 1 -o fig9.png
    """
    canvas, path = _prepare(output_path, show)
    with open_book(notebook_path) as book:
        row = book.experiment(experiment_id)
        trials = [_drawable(t).row for t in book.trials(experiment_id)]
    if not trials:
        raise UsageError(f"experiment {row['id']} has no recorded trials to plot yet.")
    from snailctl.plot import notebook_figures
    canvas.save(notebook_figures.sweep(trials, f"experiment {row['id']}"), path, show)
