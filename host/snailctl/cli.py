"""The snailctl command line: a thin click layer over snailctl.commands (the entry point is main)."""
import sys

import click

from . import __version__
from .cli_device import info, ports_cmd, run, status, stop
from .cli_gait import calibration_cmd, predict, sweep
from .cli_store import forget, save

CONTEXT = {"auto_envvar_prefix": "SNAILCTL", "help_option_names": ["-h", "--help"]}


class OneLineErrors(click.Group):
    """A group whose errors, click's usage errors included, are one line: `Error: <sentence>`."""

    def main(self, args=None, prog_name=None, **kwargs):
        kwargs["standalone_mode"] = False
        try:
            code = super().main(args, prog_name, **kwargs)
        except click.ClickException as e:
            text = " ".join(e.format_message().split())
            text = text if text.endswith((".", "?", "!")) else text + "."
            click.echo(f"Error: {text}", err=True)
            sys.exit(e.exit_code)
        except click.Abort:
            click.echo("Aborted.", err=True)
            sys.exit(130)
        sys.exit(code if isinstance(code, int) else 0)


@click.group(cls=OneLineErrors, context_settings=CONTEXT)
@click.version_option(__version__, prog_name="snailctl")
def cli():
    """Plan, predict, upload and run gaits on the friction-driven three-foot snail robot.

    Options also come from SNAILCTL_* environment variables (SNAILCTL_PORT,
    SNAILCTL_CALIBRATION, SNAILCTL_RUN_CYCLES, ...).

    \b
    Example:
      snailctl run --phase T/2 --dry-run
    """


for command in (run, save, forget, predict, sweep, ports_cmd, info, status, stop, calibration_cmd):
    cli.add_command(command)


def main():
    """Console entry point: errors print `Error: <sentence>` and exit 1 (device) or 2 (usage)."""
    cli.main(prog_name="snailctl")


if __name__ == "__main__":
    main()
