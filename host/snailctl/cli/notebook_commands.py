"""snailctl notebook: list, show and export what the lab notebook holds; check its file."""
import csv
import io
import sys

import click

from snailctl.cli import json_out, notebook_render
from snailctl.cli.experiment_commands import notebook_option, open_book
from snailctl.cli.options import json_option, option
from snailctl.errors import EXIT_BOARD
from snailctl.experiment import notebook


@click.group("notebook")
def notebook_group():
    """Read the lab notebook: its experiments and their trials.

    \b
    Example:
      snailctl notebook list
    """


@notebook_group.command("list")
@notebook_option
@json_option
def list_cmd(notebook_path, as_json):
    """List the experiments: id, state, trials done of planned, when, where.

    \b
    Example:
      snailctl notebook list --json
    """
    with open_book(notebook_path) as book:
        rows = book.experiments()
    if as_json:
        keys = ("id", "name", "state", "trials_done", "trials_planned", "port", "started_at", "finished_at")
        click.echo(json_out.dumps([{k: r[k] for k in keys} for r in rows]))
    else:
        click.echo(notebook_render.experiments(rows))


@notebook_group.command("show")
@click.argument("experiment_id", metavar="ID")
@notebook_option
def show_cmd(experiment_id, notebook_path):
    """Show one experiment and its trials.

    \b
    Example:
      snailctl notebook show 1
    """
    with open_book(notebook_path) as book:
        row = book.experiment(experiment_id)
        trials = [dict(t.row, trial_id=t.id) for t in book.trials(experiment_id)]
    click.echo(notebook_render.experiment(row, trials))


def _experiment_json(book, experiment_id):
    return {"experiment_id": experiment_id, "trials": [t.as_dict() for t in book.trials(experiment_id)]}


@notebook_group.command("export")
@click.argument("experiment_id", metavar="[ID]", required=False)
@option("--format", "fmt", type=click.Choice(["csv", "json"]), default="csv", show_default=True,
              help="CSV (one row a trial, the --json keys as its header) or JSON.")
@notebook_option
def export_cmd(experiment_id, fmt, notebook_path):
    """Print the trials of one experiment (or of all) as CSV or JSON, for pandas or a spreadsheet.

    \b
    Example:
      snailctl notebook export 1 --format csv > trials.csv
      snailctl notebook export --format json
    """
    with open_book(notebook_path) as book:
        ids = [book.experiment(experiment_id)["id"]] if experiment_id else [e["id"] for e in book.experiments()]
        experiments = [_experiment_json(book, i) for i in ids]
    if fmt == "json":
        click.echo(json_out.dumps(experiments[0] if experiment_id else experiments))
        return
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(("experiment_id", *notebook.TRIAL_KEYS))
    for e in experiments:
        for t in e["trials"]:
            writer.writerow((e["experiment_id"], *("" if t[k] is None else t[k] for k in notebook.TRIAL_KEYS)))
    click.echo(out.getvalue(), nl=False)


@notebook_group.command("sessions")
@notebook_option
@json_option
def sessions_cmd(notebook_path, as_json):
    """List the live sessions (snailctl serve): id, frames kept and dropped, when, where.

    \b
    Example:
      snailctl notebook sessions --json
    """
    from snailctl.experiment import live_record
    with open_book(notebook_path) as book:
        rows = live_record.sessions(book)
    if as_json:
        click.echo(json_out.dumps(rows))
        return
    for r in rows:
        click.echo(f"{r['id']:>4}  {r['kind']:<5}  {r['frames']:>7} frames ({r['frames_dropped']} dropped)  "
                   f"{r['started_at']} - {r['finished_at'] or 'running'}  {r['port']}")


@notebook_group.command("export-session")
@click.argument("session_id", metavar="ID")
@option("--format", "fmt", type=click.Choice(["csv", "json", "mcap"]), default="csv", show_default=True,
        help="CSV (one row a 20 ms frame), JSON (the session, its frames and commands) or MCAP (Foxglove Studio).")
@option("-o", "--output", "output_path", metavar="FILE", default=None,
        help="Write to FILE (needed for MCAP); default: standard output.")
@notebook_option
def export_session_cmd(session_id, fmt, output_path, notebook_path):
    """Export one live session: every frame (pulses, feet, phase) and every command, as CSV, JSON or MCAP.

    \b
    Example:
      snailctl notebook export-session 1 --format mcap -o session.mcap
      snailctl notebook export-session 1 --format csv > frames.csv
    """
    from snailctl.errors import UsageError
    from snailctl.experiment import live_export, live_record
    from snailctl.textfile import check_path
    if fmt == "mcap" and output_path is None:
        raise UsageError("MCAP is binary: give the file to write with -o FILE.", "output_path")
    if output_path is not None:
        check_path(output_path, "output file", "output_path")
    with open_book(notebook_path) as book:
        row, frames, events = live_record.session(book, session_id)
    if fmt == "mcap":
        try:
            import mcap  # noqa: F401
        except ImportError:
            raise UsageError("MCAP needs the mcap package: pip install 'snailctl[record]'.") from None
        try:
            count = live_export.write_mcap(output_path, row, frames, events)
        except OSError as e:
            raise UsageError(f"cannot write {output_path}: {e.strerror or e}.", "output_path") from None
        click.echo(f"wrote {count} messages of live session {row['id']} to {output_path}", err=True)
        return
    text = live_export.csv_text(frames) if fmt == "csv" else json_out.dumps(live_export.document(row, frames, events))
    if output_path is None:
        click.echo(text, nl=fmt != "csv")
        return
    try:
        with open(output_path, "w", encoding="utf-8") as f:
            f.write(text if fmt == "csv" else text + "\n")
    except OSError as e:
        raise UsageError(f"cannot write {output_path}: {e.strerror or e}.", "output_path") from None


@notebook_group.command("check")
@notebook_option
@json_option
def check_cmd(notebook_path, as_json):
    """Check the notebook's file: SQLite's integrity check, its schema, every stored value; exit 1 if damaged.

    Changes nothing, and says where writes kept beside the notebook wait to be taken in.

    \b
    Example:
      snailctl notebook check
    """
    from snailctl.experiment import notebook_check
    with notebook.open_notebook(notebook_path, create=False, checks=False) as book:
        report = notebook_check.check(book)
    click.echo(json_out.dumps(report.as_dict()) if as_json else notebook_render.check(report))
    if not report.ok:
        sys.exit(EXIT_BOARD)
