"""The snailctl click group and its one error handler: every error is `Error: <sentence>` and an exit code."""
import json
import logging
import os
import re
import signal
import sys

import click

from snailctl import __version__
from snailctl.cli.board_commands import info, ports_cmd, release, run, status, stop
from snailctl.cli.design_commands import gait_group, optimize
from snailctl.cli.experiment_commands import experiment
from snailctl.cli.fit_commands import fit
from snailctl.cli.flash_commands import flash_cmd
from snailctl.cli.model_commands import calibration_cmd, predict, sweep
from snailctl.cli.notebook_commands import notebook_group
from snailctl.cli.options import source_of
from snailctl.cli.plot_commands import plot
from snailctl.cli.store_commands import forget, save
from snailctl.errors import (EXIT_INTERRUPTED, EXIT_OK, EXIT_TERMINATED, EXIT_USAGE, SnailError, Terminated,
                             UsageError)
from snailctl.wire.defs import VERSION as PROTOCOL_VERSION

CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}
# A core error's field -> the click parameter that carries it, where their names differ.
_PARAMETER_OF_FIELD = {"phase_s": "phase_text", "periods": "periods_text", "params": "params_text",
                      "experiment_id": "resume_id"}


def _on_sigterm(signum, frame):
    raise Terminated()


def _sentence(text):
    """One line that ends as a sentence does: a full stop added unless it ends with one already, or with a
    parenthesis that is a sentence of its own ("No such option. (Did you mean --phase?)")."""
    text = " ".join(str(text).split())
    if text.endswith((".", "?", "!")):
        return text
    if text.endswith((".)", "?)", "!)")) and text[:text.rfind("(")].rstrip().endswith((".", "?", "!")):
        return text
    return text + "."


def _with_source(text, source):
    """The sentence naming where the refused value came from: "(from $SNAILCTL_PERIOD)", or "(--period)" unless
    the sentence names the option already."""
    if source is None:
        return text
    if source.startswith("$"):
        return f"{text.rstrip('.')} (from {source})."
    if re.search(rf"(?<![\w-]){re.escape(source)}(?![\w-])", text):
        return text
    return f"{text.rstrip('.')} ({source})."


class OneErrorHandler(click.Group):
    """A group whose every error, click's usage errors and snailctl's SnailErrors alike, ends the
    process here: one line `Error: <sentence>` on stderr (or, with --json, {"error", "exit_code"} on
    stdout) and the error's exit code (snailctl.errors). A value the core refuses (a UsageError with
    its field) is named by the option it came from, or by its SNAILCTL_* variable."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except UsageError as e:
            if e.field and getattr(e, "source", None) is None:
                e.source = source_of(ctx, _PARAMETER_OF_FIELD.get(e.field, e.field))
            raise

    def main(self, args=None, prog_name=None, **kwargs):
        args = sys.argv[1:] if args is None else list(args)
        as_json = "--json" in args or os.environ.get("SNAILCTL_JSON", "").lower() in ("1", "true", "yes")
        kwargs["standalone_mode"] = False
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
        try:
            code = super().main(args, prog_name, **kwargs)
        except click.exceptions.NoArgsIsHelpError as e:   # bare `snailctl`: the help, as --help shows it
            click.echo(e.ctx.get_help())
            sys.exit(EXIT_OK)
        except SnailError as e:
            self._fail(_with_source(_sentence(e), getattr(e, "source", None)), e.exit_code, as_json)
        except click.UsageError as e:
            self._fail(_sentence(e.format_message()), EXIT_USAGE, as_json)
        except click.ClickException as e:   # click's file errors: bad input too
            self._fail(_sentence(e.format_message()), EXIT_USAGE, as_json)
        except Terminated:
            click.echo("Terminated.", err=True)
            sys.exit(EXIT_TERMINATED)
        except (click.Abort, KeyboardInterrupt):
            click.echo("Aborted.", err=True)
            sys.exit(EXIT_INTERRUPTED)
        finally:
            signal.signal(signal.SIGTERM, previous)
            _tear_down_logging()
        sys.exit(code if isinstance(code, int) else EXIT_OK)

    @staticmethod
    def _fail(sentence, exit_code, as_json):
        if as_json:
            click.echo(json.dumps({"error": sentence, "exit_code": exit_code}))
        else:
            click.echo(f"Error: {sentence}", err=True)
        sys.exit(exit_code)


LOG_LEVELS = {"debug": logging.DEBUG, "info": logging.INFO, "warning": logging.WARNING, "error": logging.ERROR}


def _set_up_logging(verbose, level_name):
    """-v: info (retransmissions), -vv: debug (every frame); SNAILCTL_LOG=debug|info|warning|error."""
    level = LOG_LEVELS.get((level_name or "").lower())
    if level_name and level is None:
        raise UsageError(f"SNAILCTL_LOG must be one of {', '.join(LOG_LEVELS)}, not {level_name!r}.")
    if verbose:
        level = min(level or logging.WARNING, logging.INFO if verbose == 1 else logging.DEBUG)
    if level is not None:
        _tear_down_logging()
        logger = logging.getLogger("snailctl")
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(relativeCreated)8.1f ms %(name)s: %(message)s"))
        handler.snailctl_cli = True
        logger.addHandler(handler)
        logger.setLevel(level)
        logger.propagate = False


def _tear_down_logging():
    """Remove the handler -v added (a process that runs the CLI twice, a test, starts clean)."""
    logger = logging.getLogger("snailctl")
    for old in [h for h in logger.handlers if getattr(h, "snailctl_cli", False)]:
        logger.removeHandler(old)
        logger.setLevel(logging.NOTSET)
        logger.propagate = True


@click.group(cls=OneErrorHandler, context_settings=CONTEXT)
@click.version_option(__version__, prog_name="snailctl",
                      message=f"%(prog)s %(version)s (wire protocol v{PROTOCOL_VERSION})")
@click.option("-v", "--verbose", count=True,
              help="Log the link to stderr: -v retransmissions, -vv every frame (or SNAILCTL_LOG=debug).")
def cli(verbose):
    """Plan, predict, upload and run gaits on the friction-driven three-foot snail robot.

    Every option also reads the environment variable named after it (SNAILCTL_PORT,
    SNAILCTL_PHASE, SNAILCTL_CYCLES, SNAILCTL_CALIBRATION, ...); each command's --help lists them.

    \b
    Example:
      snailctl run --phase T/2 --dry-run
    """
    _set_up_logging(verbose, os.environ.get("SNAILCTL_LOG"))


for command in (run, save, forget, predict, sweep, ports_cmd, info, status, stop, release, calibration_cmd, flash_cmd,
                experiment, notebook_group, plot, fit, gait_group, optimize):
    cli.add_command(command)


def main():
    """Console entry point: errors print `Error: <sentence>` and exit 1 (board) or 2 (usage)."""
    cli.main(prog_name="snailctl")
