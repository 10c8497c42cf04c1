"""The snailctl click group and its one error handler: every error is `Error: <sentence>` and an exit code.

The group is lazy: `snailctl --help` lists the commands from COMMANDS without importing one, and a command's
module is imported when it runs (or shows its own help), so that start-up costs click and little more.
"""
import io
import os
import re
import signal
import sys

import click

from snailctl import __version__
from snailctl.errors import (EXIT_OK, EXIT_USAGE, SnailError, Terminated, UsageError, exit_code_stopped_by,
                             stopped_by)

# Every command: its module, its attribute there, and the first paragraph of its help (the line `snailctl --help`
# shows; tests/host/cli/test_cli.py holds each equal to the command's own).
COMMANDS = {
    "calibrate": ("snailctl.cli.calibrate_commands", "calibrate",
                  "Calibrate the servos without a text editor: jog each, measure L at three or more pulses, write "
                  "the file."),
    "calibration": ("snailctl.cli.model_commands", "calibration_cmd",
                    "Print the servo calibration in effect (from --calibration, $SNAILCTL_CALIBRATION or built in)."),
    "drive": ("snailctl.cli.live_commands", "drive",
              "Steer the robot live: speed and direction while it walks, without stopping it."),
    "experiment": ("snailctl.cli.experiment_commands", "experiment",
                   "Run the paper's experiments (protocols of trials) and record them in the lab notebook."),
    "fit": ("snailctl.cli.fit_commands", "fit",
            "Fit robot and servo parameters to the measured trials of an experiment, by least squares."),
    "flash": ("snailctl.cli.flash_commands", "flash_cmd",
              "Write snailfw to the UNO through its bootloader (avrdude), verify it, then identify it."),
    "forget": ("snailctl.cli.store_commands", "forget",
               "Invalidate the table saved in the board's EEPROM: it boots with no table from then on."),
    "gait": ("snailctl.cli.design_commands", "gait_group",
             "Gait files: L1 and L2 at knots over one cycle (docs/gaits.md), for --gait FILE."),
    "info": ("snailctl.cli.board_commands", "info",
             "Identify the board: protocol version, firmware build, table capacity, timing."),
    "notebook": ("snailctl.cli.notebook_commands", "notebook_group",
                 "Read the lab notebook: its experiments and their trials; note, tag, export, delete."),
    "optimize": ("snailctl.cli.design_commands", "optimize",
                 "Find the fastest gait, or the most efficient one, that the servos allow, and write it as a gait "
                 "file."),
    "plot": ("snailctl.cli.plot_commands", "plot", "Draw the paper's figures from the model and the lab notebook."),
    "ports": ("snailctl.cli.board_commands", "ports_cmd",
              "List the serial ports and mark the ones whose USB ids look like an Arduino UNO."),
    "predict": ("snailctl.cli.model_commands", "predict",
                "Predict the motion of one gait: the quasi-static friction model, or the dynamic one."),
    "release": ("snailctl.cli.board_commands", "release",
                "Stop sending pulses: the servos go limp, as after power-up."),
    "robots": ("snailctl.cli.model_commands", "robots_cmd",
               "List the robot files snailctl ships, each usable by its name: --robot slippery."),
    "run": ("snailctl.cli.board_commands", "run",
            "Plan a gait, check it, upload it, play it and summarise the motion."),
    "save": ("snailctl.cli.store_commands", "save",
             "Plan a gait, check it, upload it and save it in the board's EEPROM."),
    "serve": ("snailctl.cli.serve_commands", "serve",
              "Open the board once and keep it: serve the bench page, and let every other snailctl talk through it."),
    "status": ("snailctl.cli.board_commands", "status",
               "Show the board's state, progress, pulses, faults, saved table and link counters."),
    "stop": ("snailctl.cli.board_commands", "stop", "Stop playing: the servos hold their current pulses."),
    "sweep": ("snailctl.cli.model_commands", "sweep",
              "Predict the motion at N equidistant phases over one cycle, or at several periods for one phase."),
    "track": ("snailctl.cli.video_commands", "track_cmd",
              "Track the feet's coloured markers in a video and give their positions along the rail in mm."),
}

CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}
# A core error's field -> the click parameter that carries it, where their names differ.
_PARAMETER_OF_FIELD = {"phase_s": "phase_text", "periods": "periods_text", "params": "params_text",
                      "experiment_id": "resume_id", "target_speed_mm_s": "speed_text", "camera": "camera_spec",
                      "feet": "feet_text", "video": "video_path"}


# The signals that end snailctl as Ctrl-C does: the board is stopped (the servos hold), then exit 128 + the
# signal. SIGHUP is a closed terminal or a dropped SSH session; SIGQUIT is Ctrl-\\.
STOPPING_SIGNALS = tuple(signal.Signals[name] for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT")
                         if name in signal.Signals.__members__)   # Windows has neither SIGHUP nor SIGQUIT
_stopping = []   # the signal being handled: a second one must not cut the board's STOP short


def _on_signal(signum, frame):
    if _stopping:
        return
    _stopping.append(signum)
    raise KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum)


def _stopped(interrupt):
    """The sentence and exit code after Ctrl-C or a terminating signal (`interrupt`), or click's own Abort (None)."""
    if interrupt is None:
        return "Aborted.", exit_code_stopped_by("Ctrl-C")
    what = stopped_by(interrupt)
    return f"Stopped by {what}.", exit_code_stopped_by(what)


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
                from snailctl.cli.options import source_of
                e.source = source_of(ctx, _PARAMETER_OF_FIELD.get(e.field, e.field))
            raise

    def main(self, args=None, prog_name=None, **kwargs):
        args = sys.argv[1:] if args is None else list(args)
        as_json = "--json" in args or os.environ.get("SNAILCTL_JSON", "").lower() in ("1", "true", "yes")
        kwargs["standalone_mode"] = False
        _bytes_as_given(sys.stdout)
        _stopping.clear()
        previous = {signum: signal.signal(signum, _on_signal) for signum in STOPPING_SIGNALS}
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
        except (click.Abort, KeyboardInterrupt) as e:   # click turns a KeyboardInterrupt in a command into Abort
            interrupt = e if isinstance(e, KeyboardInterrupt) else e.__context__
            sentence, code = _stopped(interrupt if isinstance(interrupt, KeyboardInterrupt) else None)
            click.echo(sentence, err=True)
            sys.exit(code)
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
            _tear_down_logging()
        sys.exit(code if isinstance(code, int) else EXIT_OK)

    @staticmethod
    def _fail(sentence, exit_code, as_json):
        if as_json:
            import json
            click.echo(json.dumps({"error": sentence, "exit_code": exit_code}))
        else:
            click.echo(f"Error: {sentence}", err=True)
        sys.exit(exit_code)


class LazyGroup(OneErrorHandler):
    """The top group: the commands of COMMANDS, each imported the first time it is looked up."""

    def make_context(self, info_name, args, parent=None, **extra):
        if parent is None and click.formatting.FORCED_WIDTH is None:   # (CliRunner forces its own)
            extra.setdefault("terminal_width", _help_width(self.context_settings.get("max_content_width", 80)))
        return super().make_context(info_name, args, parent, **extra)

    def list_commands(self, ctx):
        return sorted(set(self.commands) | set(COMMANDS))

    def get_command(self, ctx, name):
        if name not in self.commands and name in COMMANDS:
            import importlib
            module, attribute, _ = COMMANDS[name]
            self.add_command(getattr(importlib.import_module(module), attribute), name)
        return self.commands.get(name)

    def format_commands(self, ctx, formatter):
        """The Commands section as click writes it, from COMMANDS' help lines: no command is imported."""
        names = self.list_commands(ctx)
        limit = formatter.width - 6 - max(len(name) for name in names)
        rows = [(name, click.Command(name, help=self._help_line(name)).get_short_help_str(limit)) for name in names]
        with formatter.section("Commands"):
            formatter.write_dl(rows)

    def _help_line(self, name):
        if name in COMMANDS:
            return COMMANDS[name][2]
        return self.commands[name].help or ""


def _bytes_as_given(stream):
    """Let `stream` (stdout) write a path's bytes back as they were given: a file name that is not UTF-8 reaches
    Python as lone surrogates (surrogateescape), which a strict stream refuses with a UnicodeEncodeError; stderr
    already writes them escaped."""
    if isinstance(stream, io.TextIOWrapper) and stream.errors == "strict":
        try:
            stream.reconfigure(errors="surrogateescape")
        except (ValueError, OSError):   # a closed or detached stream: leave it be
            pass


def _help_width(max_width):
    """The width click's help takes (min(terminal, max_width) - 2, at least 50), found as shutil.get_terminal_size
    finds the terminal's: $COLUMNS, else the terminal on stdout, else 80. click would import shutil for it, and
    shutil its archive modules: a tenth of what `snailctl --help` costs beyond click."""
    try:
        columns = int(os.environ["COLUMNS"])
    except (KeyError, ValueError):
        columns = 0
    if columns <= 0:
        try:
            columns = os.get_terminal_size(sys.__stdout__.fileno()).columns
        except (AttributeError, ValueError, OSError):
            columns = 0
    return max(min(columns or 80, max_width) - 2, 50)


LOG_LEVELS = ("debug", "info", "warning", "error")


def _set_up_logging(verbose, level_name):
    """-v: info (retransmissions), -vv: debug (every frame); SNAILCTL_LOG=debug|info|warning|error. logging is
    imported only when asked for."""
    if level_name and level_name.lower() not in LOG_LEVELS:
        raise UsageError(f"SNAILCTL_LOG must be one of {', '.join(LOG_LEVELS)}, not {level_name!r}.")
    if not (verbose or level_name):
        return
    import logging
    level = getattr(logging, level_name.upper()) if level_name else None
    if verbose:
        level = min(level or logging.WARNING, logging.INFO if verbose == 1 else logging.DEBUG)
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
    logging = sys.modules.get("logging")
    if logging is None:
        return
    logger = logging.getLogger("snailctl")
    for old in [h for h in logger.handlers if getattr(h, "snailctl_cli", False)]:
        logger.removeHandler(old)
        logger.setLevel(logging.NOTSET)
        logger.propagate = True


def _print_version(ctx, param, value):
    if not value or ctx.resilient_parsing:
        return
    from snailctl.wire.defs import VERSION as PROTOCOL_VERSION
    click.echo(f"snailctl {__version__} (wire protocol v{PROTOCOL_VERSION})")
    ctx.exit()


@click.group(cls=LazyGroup, context_settings=CONTEXT)
@click.option("--version", is_flag=True, expose_value=False, is_eager=True, callback=_print_version,
              help="Show the version and exit.")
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


def main():
    """Console entry point: errors print `Error: <sentence>` and exit 1 (board) or 2 (usage)."""
    # numpy's OpenBLAS starts a thread per core when it loads, each spinning a while before it sleeps: CPU
    # (on a 2-core machine, a whole core for the first ~0.1 s) that snailctl's small arrays never use. A
    # user's own setting wins; the variable is read when numpy loads, which every command does after this.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    cli.main(prog_name="snailctl")
