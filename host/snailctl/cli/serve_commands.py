"""snailctl serve: one owner of the board's port, and the bench in a browser."""
import click

from snailctl.cli import parse
from snailctl.cli.experiment_commands import notebook_option
from snailctl.cli.options import calibration_option, gait_options_optional_phase, make_gait, option, port_option
from snailctl.errors import UsageError

DEFAULT_HTTP = "127.0.0.1:8765"


def host_port(text):
    """HOST:PORT ('127.0.0.1:8765', '[::1]:8765', ':8765' = 127.0.0.1) -> (host, port); UsageError naming --http."""
    host, sep, port = str(text).rpartition(":")
    if not sep or not port.isdigit():
        raise UsageError(f"--http takes HOST:PORT (127.0.0.1:8765), not {text[:80]!r}.", "http")
    return (host.strip("[]") or "127.0.0.1"), int(port)


@click.command()
@port_option
@option("--http", "http", default=DEFAULT_HTTP, show_default=True, metavar="HOST:PORT",
        help="Where the page is served; an address beyond this machine needs --token (port 0: any free one).")
@option("--token", default=None, metavar="TOKEN",
        help="A secret every request must carry (?token= or Authorization: Bearer); needed beyond 127.0.0.1.")
@option("--stop-on-disconnect", is_flag=True,
        help="Stop the robot (hold) when the last page closes while it walks; without it, it keeps walking.")
@option("--rate", "rate_hz", type=float, default=25.0, show_default=True, metavar="HZ",
        help="Notifications a second to each page (20-50), on the board's clock.")
@gait_options_optional_phase
@calibration_option
@notebook_option
def serve(port_url, http, token, stop_on_disconnect, rate_hz, gait_args, calibration_path, notebook_path):
    """Open the board once and keep it: serve the bench page, and let every other snailctl talk through it.

    While it runs, `snailctl status --port URL` (and every other command given the same port) speaks to
    the board through this process instead of opening the port, so an UNO is not reset (`-v` says so).
    The page shows the robot, both pulses and Va(phase), and steers it: a speed slider, direction
    buttons, keys, EMERGENCY STOP and RELEASE (docs/live.md). Ctrl-C stops the robot (hold) and ends it.
    The session is recorded in the lab notebook (every frame and command): `snailctl notebook
    sessions` lists them, `snailctl notebook export-session ID --format mcap` writes one for Foxglove.

    \b
    Example:
      snailctl serve --port snailsim://
      snailctl serve --port /dev/ttyACM0 --http 0.0.0.0:8765 --token "$(cat ~/.snailctl-token)"
    """
    try:
        import starlette  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError:
        raise UsageError("snailctl serve needs starlette and uvicorn: pip install 'snailctl[serve]'.") from None
    from snailctl.serve import server
    from snailctl.table import calibration
    host, port = host_port(http)
    gait = make_gait(gait_args)
    cal = calibration.load(calibration_path)
    settings = server.ServeSettings(port_url, host, port, token, stop_on_disconnect, parse.number(rate_hz, "rate",
                                                                                                  "rate_hz"))

    def ready(url, relay):
        click.echo(f"serving {port_url} on {url} (other snailctl commands given --port {port_url} talk through it; "
                   "Ctrl-C stops)", err=True)

    def recorder(board):
        from snailctl.serve.record import SessionRecorder
        record = SessionRecorder(notebook_path, "serve", board.name, _gait_doc(gait), cal, board.info)
        click.echo(f"recording live session {record.session_id} in {record.path}", err=True)
        return record

    server.serve(settings, cal, gait, on_ready=ready, recorder=recorder)


def _gait_doc(gait):
    """The gait as the notebook keeps a trial's (a built-in Gait's or a KnotGait's fields: gaitfile.from_json)."""
    import dataclasses
    return dataclasses.asdict(gait)
