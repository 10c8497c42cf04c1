"""The snailctl click group and its one error handler: every error is `Error: <sentence>` and an exit code."""
import sys

import click

from snailctl import __version__
from snailctl.cli.board_commands import info, ports_cmd, run, status, stop
from snailctl.cli.flash_commands import flash_cmd
from snailctl.cli.model_commands import calibration_cmd, predict, sweep
from snailctl.cli.store_commands import forget, save
from snailctl.errors import EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, SnailError
from snailctl.wire.defs import VERSION as PROTOCOL_VERSION

CONTEXT = {"auto_envvar_prefix": "SNAILCTL", "help_option_names": ["-h", "--help"]}


def _sentence(text):
    text = " ".join(str(text).split())
    return text if text.endswith((".", "?", "!")) else text + "."


class OneErrorHandler(click.Group):
    """A group whose every error, click's usage errors and snailctl's SnailErrors alike, ends the
    process here: one line `Error: <sentence>` on stderr and the error's exit code (snailctl.errors)."""

    def main(self, args=None, prog_name=None, **kwargs):
        kwargs["standalone_mode"] = False
        try:
            code = super().main(args, prog_name, **kwargs)
        except SnailError as e:
            click.echo(f"Error: {_sentence(e)}", err=True)
            sys.exit(e.exit_code)
        except click.UsageError as e:
            click.echo(f"Error: {_sentence(e.format_message())}", err=True)
            sys.exit(EXIT_USAGE)
        except click.ClickException as e:   # click's file errors: bad input too
            click.echo(f"Error: {_sentence(e.format_message())}", err=True)
            sys.exit(EXIT_USAGE)
        except (click.Abort, KeyboardInterrupt):
            click.echo("Aborted.", err=True)
            sys.exit(EXIT_INTERRUPTED)
        sys.exit(code if isinstance(code, int) else EXIT_OK)


@click.group(cls=OneErrorHandler, context_settings=CONTEXT)
@click.version_option(__version__, prog_name="snailctl",
                      message=f"%(prog)s %(version)s (wire protocol v{PROTOCOL_VERSION})")
def cli():
    """Plan, predict, upload and run gaits on the friction-driven three-foot snail robot.

    Options also come from SNAILCTL_* environment variables (SNAILCTL_PORT,
    SNAILCTL_CALIBRATION, SNAILCTL_RUN_CYCLES, ...).

    \b
    Example:
      snailctl run --phase T/2 --dry-run
    """


for command in (run, save, forget, predict, sweep, ports_cmd, info, status, stop, calibration_cmd, flash_cmd):
    cli.add_command(command)


def main():
    """Console entry point: errors print `Error: <sentence>` and exit 1 (board) or 2 (usage)."""
    cli.main(prog_name="snailctl")
