"""snailctl notebook: list, show and export what the lab notebook holds; notes, tags, deleting; check its file."""
import sys

import click

from snailctl.cli import json_out, notebook_render
from snailctl.cli.experiment_commands import notebook_option, open_book
from snailctl.cli.options import json_option, option
from snailctl.errors import EXIT_BOARD
from snailctl.experiment import notebook


@click.group("notebook")
def notebook_group():
    """Read the lab notebook: its experiments and their trials; note, tag, export, delete.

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
@json_option
def show_cmd(experiment_id, notebook_path, as_json):
    """Show one experiment and its trials in the order played, with their notes and tags.

    \b
    Example:
      snailctl notebook show 1
    """
    with open_book(notebook_path) as book:
        row = book.experiment(experiment_id)
        trials = book.trials(experiment_id)
        notes, tags = book.notes(row["id"]), book.tags(row["id"])
    if as_json:
        click.echo(json_out.dumps(notebook_render.experiment_json(row, trials, notes, tags)))
    else:
        click.echo(notebook_render.experiment(row, [dict(t.row, trial_id=t.id) for t in trials], notes, tags))


@notebook_group.command("export")
@click.argument("experiment_id", metavar="[ID]", required=False)
@option("--format", "fmt", type=click.Choice(["csv", "json", "parquet"]), default="csv", show_default=True,
        help="CSV, JSON (a list of row objects) or Parquet (-o FILE; the parquet extra).")
@option("--output", "-o", "output_path", metavar="FILE", default=None,
        help="Write the export here  [default: stdout; Parquet needs a file].")
@option("--trajectories", is_flag=True,
        help="The tracked trajectories instead of the trials: a row a foot a frame (trial, t_s, foot, x_mm).")
@notebook_option
def export_cmd(experiment_id, fmt, output_path, trajectories, notebook_path):
    """Export the trials of one experiment (or of all) as tidy data: one row a trial, flat columns.

    Columns: experiment, experiment_name, trial, repeat, order, waveform, period_s, phase_s, phase_T
    (phase/T), cycle_s, cycles, predicted_mm, predicted_va_mm_s, device_mm, measured_mm, measured_source
    (hand, tracked, tracked-video, none), port, firmware_build, started_at, notes, tags. pandas reads
    each in one call: read_csv, read_json, read_parquet.

    \b
    Example:
      snailctl notebook export 1 -o trials.csv
      snailctl notebook export --format parquet -o trials.parquet
      snailctl notebook export 1 --trajectories -o feet.csv
    """
    from snailctl.experiment import export
    from snailctl.textfile import check_path
    export.check(fmt, output_path)
    if output_path is not None:
        check_path(output_path, "export file", "output_path")
    with open_book(notebook_path) as book:
        ids = [book.experiment(experiment_id)["id"]] if experiment_id else [e["id"] for e in book.experiments()]
        if trajectories:
            rows, columns = export.trajectory_rows(book, ids), export.TRAJECTORY_COLUMNS
        else:
            rows, columns = export.trial_rows(book, ids), export.TRIAL_COLUMNS
    if fmt == "parquet":
        _written(lambda: export.write_parquet(rows, columns, output_path), output_path)
    elif output_path is None:
        click.echo(export.text(rows, columns, fmt), nl=False)
    else:
        data = export.text(rows, columns, fmt)
        _written(lambda: open(output_path, "w", encoding="utf-8", newline="").write(data), output_path)
    if output_path is not None:
        click.echo(f"wrote {len(rows)} {'points' if trajectories else 'trials'} to {output_path}", err=True)


def _written(write, path):
    """Run `write`; a file that cannot be written is one sentence (exit 2)."""
    from snailctl.errors import UsageError
    try:
        write()
    except OSError as e:
        raise UsageError(f"cannot write {path}: {e.strerror or e}.", "output_path") from None


@notebook_group.command("note")
@click.argument("target_id", metavar="ID")
@click.argument("text")
@option("--trial", "on_trial", is_flag=True, help="ID is a trial's id: note that trial, not an experiment.")
@notebook_option
@json_option
def note_cmd(target_id, text, on_trial, notebook_path, as_json):
    """Add a note to an experiment (or, with --trial, to one trial): shown by show, exported with it.

    \b
    Example:
      snailctl notebook note 2 "new rubber feet; floor mopped"
      snailctl notebook note 14 --trial "the tail servo stalled at the end"
    """
    with open_book(notebook_path) as book:
        eid, tid = book.add_note(target_id, text, trial=on_trial)
    if as_json:
        click.echo(json_out.dumps({"experiment_id": eid, "trial_id": tid, "note": text.strip()}))
    else:
        click.echo(f"noted on {'trial ' + str(tid) if tid else 'experiment ' + str(eid)}")


@notebook_group.command("tag")
@click.argument("target_id", metavar="ID")
@click.argument("tag")
@option("--trial", "on_trial", is_flag=True, help="ID is a trial's id: tag that trial, not an experiment.")
@option("--remove", is_flag=True, help="Remove the tag.")
@notebook_option
@json_option
def tag_cmd(target_id, tag, on_trial, remove, notebook_path, as_json):
    """Tag an experiment (or, with --trial, one trial): a word, shown by show and exported.

    \b
    Example:
      snailctl notebook tag 2 new-feet
      snailctl notebook tag 14 --trial outlier
    """
    with open_book(notebook_path) as book:
        eid, tid, changed = book.set_tag(target_id, tag, trial=on_trial, remove=remove)
        tags = book.tags(eid).get(tid, [])
    what = f"trial {tid}" if tid else f"experiment {eid}"
    if as_json:
        click.echo(json_out.dumps({"experiment_id": eid, "trial_id": tid, "tags": tags, "changed": changed}))
    else:
        click.echo(f"{what}: tags {', '.join(tags) or 'none'}" + ("" if changed else " (unchanged)"))


@notebook_group.command("delete")
@click.argument("experiment_id", metavar="ID")
@option("--yes", is_flag=True, help="Delete without asking.")
@notebook_option
@json_option
def delete_cmd(experiment_id, yes, notebook_path, as_json):
    """Delete an experiment whole: its trials, trajectories, notes and tags (asks first, unless --yes).

    \b
    Example:
      snailctl notebook delete 3
      snailctl notebook delete 3 --yes
    """
    from snailctl.errors import UsageError
    with open_book(notebook_path) as book:
        row = book.experiment(experiment_id)
        if not yes:
            question = (f"delete experiment {row['id']} ({row['name']}, {len(book.trials(row['id']))} trials) from "
                        f"{book.path}?")
            try:
                answer = click.confirm(question, default=False, err=True)
            except click.Abort as e:
                if isinstance(e.__context__, EOFError):
                    click.echo(err=True)   # the question's line ends, the error has its own
                    raise UsageError("no answer to the question: nothing deleted (--yes deletes without asking).",
                                     "yes") from None
                raise
            if not answer:
                click.echo("nothing deleted", err=True)
                return
        counts = book.delete_experiment(row["id"])
    if as_json:
        click.echo(json_out.dumps({"experiment_id": row["id"], "deleted": counts}))
    else:
        click.echo(f"deleted experiment {row['id']} ({counts['trials']} trials, {counts['trajectories']} "
                   f"trajectories, {counts['notes']} notes, {counts['tags']} tags)")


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


@notebook_group.command("feedback")
@click.argument("run_id", metavar="[ID]", required=False)
@notebook_option
@json_option
def feedback_cmd(run_id, notebook_path, as_json):
    """List the runs with slip feedback (snailctl run --feedback), or show one run's cycles: the period the board
    played and the slip it estimated, cycle by cycle.

    \b
    Example:
      snailctl notebook feedback
      snailctl notebook feedback 1 --json
    """
    from snailctl.experiment import feedback_record
    with open_book(notebook_path) as book:
        if run_id is None:
            rows = feedback_record.runs(book)
        else:
            row, cycles = feedback_record.run(book, run_id)
    if run_id is None:
        if as_json:
            click.echo(json_out.dumps(rows))
            return
        for r in rows:
            period = "-" if r["period_s"] is None else f"{r['period_s']:.3f} s"
            click.echo(f"{r['id']:>4}  {r['cycles']:>4} cycles  {r['slip_events'] or 0:>3} slip events  "
                       f"{r['slip_mm'] or 0:7.2f} mm slipped  period {period} at the end  {r['started_at']}  {r['port']}")
        return
    if as_json:
        click.echo(json_out.dumps(dict(row, per_cycle=cycles)))
        return
    click.echo(f"feedback run {row['id']} on {row['port']}, {row['started_at']}: {row['cycles']} cycles evaluated")
    for c in cycles:
        click.echo(f"  cycle {c['cycle']:>4}: period {c['period_s']:.3f} s, slip {c['slip_mm']:+.2f} mm"
                   f"{'  slip event' if c['event'] else ''}")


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
