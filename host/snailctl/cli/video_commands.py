"""snailctl track: the feet's coloured markers tracked in a video, in mm along the rail (OpenCV: the video extra)."""
import click

from snailctl.cli import json_out
from snailctl.cli.options import json_option, option
from snailctl.errors import UsageError

VIDEO_EXTENSIONS = (".mp4", ".avi", ".mkv", ".mov", ".m4v", ".webm", ".mpg", ".mpeg", ".wmv")


def video_options(f):
    """--feet, --fiducials, --fiducial-mm and --mm-per-px, shared by `track` and `experiment track`."""
    for decorator in reversed([
            option("--feet", "feet_text", default="red,green,blue", show_default=True, metavar="C1,C2,C3",
                   help="The markers' colours of foot 1 (tail), 2 and 3 (head): red, orange, yellow, green, cyan, "
                        "blue or magenta."),
            option("--fiducials", "fiducials", default="yellow", show_default=True, metavar="COLOUR",
                   help="The colour of the two fiducial markers that set the scale and the rail's axis."),
            option("--fiducial-mm", "fiducial_mm", type=float, default=200.0, show_default=True,
                   help="The fiducials' distance apart in mm."),
            option("--mm-per-px", "mm_per_px", type=float, default=None,
                   help="The scale, without fiducials: mm per pixel along the picture's x axis.")]):
        f = decorator(f)
    return f


def tracked_video(video_path, feet_text, fiducials, fiducial_mm, mm_per_px):
    """The Tracked feet of a video, with the options as given (OpenCV loaded here)."""
    ctx = click.get_current_context()
    if mm_per_px is not None and any(ctx.get_parameter_source(p) == click.core.ParameterSource.COMMANDLINE
                                     for p in ("fiducials", "fiducial_mm")):
        raise UsageError("give either --mm-per-px or the fiducials (--fiducials, --fiducial-mm), not both.")
    from snailctl.video import colours, require_opencv
    require_opencv()
    from snailctl.video import track
    return track.track(video_path, colours.feet(feet_text), fiducials, fiducial_mm, mm_per_px)


def moved(tracked):
    """Each foot's displacement from its first to its last tracked frame, in mm (None if seen in under 2)."""
    out = []
    for foot in range(3):
        seen = [row[foot] for row in tracked.feet_mm if row[foot] is not None]
        out.append(seen[-1] - seen[0] if len(seen) >= 2 else None)
    return out


@click.command("track")
@click.argument("video_path", metavar="VIDEO")
@video_options
@option("--output", "-o", "output_path", default=None, metavar="FILE",
        help="Write the positions: a Tracker data file (tab-separated, its two header lines), or CSV for a .csv.")
@json_option
def track_cmd(video_path, feet_text, fiducials, fiducial_mm, mm_per_px, output_path, as_json):
    """Track the feet's coloured markers in a video and give their positions along the rail in mm.

    One marker a foot (foot 1 red, 2 green, 3 blue by default) in every frame; two fiducial markers
    a known distance apart (yellow, 200 mm) give the scale and the rail's axis, or --mm-per-px
    gives the scale along the picture's x. Positions grow from tail to head; a frame where a
    marker is hidden or ambiguous is reported lost, never given a position.

    \b
    Example:
      snailctl track trial.mp4 --json
      snailctl track trial.mp4 --fiducial-mm 150 -o trial.txt
    """
    if output_path is not None:
        from snailctl.textfile import check_path
        check_path(output_path, "output file", "output_path")
    tracked = tracked_video(video_path, feet_text, fiducials, fiducial_mm, mm_per_px)
    if output_path is not None:
        from snailctl.video import track
        text = track.csv_text(tracked) if output_path.lower().endswith(".csv") else track.tracker_text(tracked)
        try:
            with open(output_path, "w", encoding="utf-8") as f:
                f.write(text)
        except OSError as e:
            raise UsageError(f"cannot write {output_path}: {e.strerror or e}.", "output_path") from None
    if as_json:
        click.echo(json_out.dumps(tracked.as_dict()))
        return
    feet = moved(tracked)
    words = ", ".join(f"foot {i + 1} {'not tracked' if d is None else f'{d:+.2f} mm'}" for i, d in enumerate(feet))
    click.echo(f"{video_path}: {len(tracked.t_s)} frames at {tracked.fps:g} frames/s, {len(tracked.lost)} lost; "
               f"{tracked.mm_per_px:.4f} mm/px")
    click.echo(f"moved: {words}")
    if output_path is not None:
        click.echo(f"written to {output_path}")
