"""snailctl commands that design gaits: gait export (a built-in gait as a gait file) and optimize."""
import click

from snailctl.cli import render
from snailctl.cli.model_commands import MODELS
from snailctl.cli.options import calibration_option, gait_options, json_option, json_text, make_gait, option

# snailctl.design.search.OBJECTIVES (a test holds them equal): importing it here would load numpy for --help.
OBJECTIVES = ("speed", "efficiency")


@click.group("gait")
def gait_group():
    """Gait files: L1 and L2 at knots over one cycle (docs/gaits.md), for --gait FILE.

    \b
    Example:
      snailctl gait export --waveform cosine-line --phase T/2 -o cosine-line.toml
    """


@gait_group.command("export")
@gait_options
@option("--output", "-o", "output_path", required=True, metavar="FILE",
        help="The gait file to write: .toml or .csv.")
def export(gait_args, output_path):
    """Write a built-in gait as a gait file: its table's own samples, which build the very same table.

    \b
    Example:
      snailctl gait export --waveform cosine-line --phase T/2 -o cosine-line.toml
      snailctl run --gait cosine-line.toml --dry-run
    """
    from snailctl.gait import gaitfile
    written = gaitfile.save(gaitfile.export(make_gait(gait_args)), output_path)
    click.echo(f"wrote {render.gait_line(written)}")


@click.command()
@option("--objective", type=click.Choice(OBJECTIVES), default="speed", show_default=True,
        help="speed: the fastest forward gait; efficiency: the least friction energy per mm at --speed.")
@option("--speed", "speed_mm_s", type=float, default=None, metavar="MM/S",
        help="Efficiency: the speed to walk at, mm/s  [default: the best cosine-line's].")
@option("--robot", "robot_path", metavar="FILE", default=None,
        help="Robot TOML file ([[foot]] tables); default: the paper's.")
@option("--model", "model_name", type=click.Choice(MODELS), default="quasi-static", show_default=True,
        help="quasi-static (exact) or dynamic (mass, stick-slip, the calibration's servos) to score the gaits.")
@option("--friction-n", "friction_n", type=float, default=None, metavar="N",
        help="The paper's robot: kinetic friction on each moving foot, in N  [default: 1].")
@option("--max-accel", "accel_mm_s2", type=float, default=None, metavar="MM/S2",
        help="An acceleration limit of the servos, mm/s^2 (slope change over the mean of the knot intervals).")
@calibration_option
@option("--output", "-o", "output_path", default=None, metavar="FILE",
        help="The gait file to write (.toml or .csv)  [default: <objective>-gait.toml].")
@json_option
def optimize(objective, speed_mm_s, robot_path, model_name, friction_n, accel_mm_s2, calibration_path,
             output_path, as_json):
    """Find the fastest gait, or the most efficient one, that the servos allow, and write it as a gait file.

    Searches every periodic gait within the calibration's pulse range and servo speed (max_mm_s), and
    reports its Va, Pa and friction energy per mm beside the best cosine-line (best phase, fastest
    period the servos allow) under the same limits, with the ratio and the lower bound on energy per
    mm of any gait.

    \b
    Example:
      snailctl optimize --objective speed -o fastest.toml
      snailctl run --gait fastest.toml --dry-run
      snailctl optimize --objective efficiency --speed 20 --robot my-robot.toml --json
    """
    from snailctl.cli import design_render
    from snailctl.design import search
    from snailctl.gait import gaitfile
    output_path = output_path or f"{objective}-gait.toml"
    gaitfile.check_output(output_path)   # before the search
    from snailctl.cli.progress import IterationProgress
    with IterationProgress("optimize: cycle lengths and orders tried") as shown:
        def progress(done, total, best):
            shown(done, total, "" if best is None else f"best so far {best.va_mm_s:.3g} mm/s")
        result, phys, limits = search.design(objective, robot_path, model_name, calibration_path, friction_n,
                                             accel_mm_s2, speed_mm_s, progress)
    written = gaitfile.save(result.gait, output_path)
    if as_json:
        click.echo(json_text(design_render.as_dict(result, phys, written)))
    else:
        click.echo(design_render.text(result, phys, limits, written))
    if result.stopped_by:
        import sys
        from snailctl.errors import exit_code_stopped_by
        click.echo(f"stopped by {result.stopped_by} after {result.candidates} candidates: the best of them kept and "
                   f"written to {output_path}.", err=True)
        sys.exit(exit_code_stopped_by(result.stopped_by))
