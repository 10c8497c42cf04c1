"""The progress of a run on stderr: a bar a phase on a terminal, one line a phase elsewhere (logs, CI)."""
import sys

import click

from snailctl.wire.defs import FRAME_S


class ProgressDisplay:
    """Shows a run's Progress events on stderr: a bar a phase on a terminal, else one line a phase."""

    LINES = {"connecting": "connecting to the board", "uploading": "uploading the table ({total} chunks)",
             "ramping": "ramping to the first setpoint", "playing": "playing {cycles} cycle{s} ({seconds:.1f} s)"}

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.phase, self.bar, self.shown = None, None, 0

    def __call__(self, event):
        if event.phase != self.phase:
            self._end_bar()
            self.phase = event.phase
            text = self.LINES[event.phase].format(total=event.total, cycles=event.cycles,
                                                  s="" if event.cycles == 1 else "s", seconds=event.total * FRAME_S)
            if self.tty and event.total:
                self.bar = click.progressbar(length=event.total, label=text, file=self.stream,
                                             show_eta=False, show_pos=event.phase == "uploading").__enter__()
                self.shown = 0
            else:
                click.echo(text, file=self.stream)
        if self.bar is not None:
            if event.phase == "playing":
                self.bar.label = (f"cycle {event.cycle} of {event.cycles}, "
                                  f"{event.seconds_left or 0:.0f} s left")
            self.bar.update(max(0, event.done - self.shown))
            self.shown = max(self.shown, event.done)

    def _end_bar(self):
        if self.bar is not None:
            self.bar.__exit__(None, None, None)
            self.bar = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._end_bar()
