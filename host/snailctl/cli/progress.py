"""The progress of a run on stderr: a bar a phase on a terminal, one line a phase elsewhere (logs, CI); and of a
long computation (a fit, a dynamic sweep, an optimisation): one line rewritten in place, on a terminal only."""
import sys
import time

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
        self.cycle_shown = None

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
        fb = event.feedback
        if fb is not None and fb.cycle != self.cycle_shown:   # slip feedback: the period and slip of each cycle
            self.cycle_shown = fb.cycle
            line = (f"feedback cycle {fb.cycle}: period {fb.period_s:.3f} s, slip {fb.slip_mm:+.2f} mm"
                    f"{' (slip event)' if fb.event else ''}")
            if self.bar is not None:
                self.bar.label = line
            else:
                click.echo(line, file=self.stream)
        if self.bar is not None:
            if event.phase == "playing" and fb is None:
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


def duration(seconds):
    """`12 s`, `3 min 5 s`, `1 h 2 min`: a time left as a person reads it."""
    seconds = max(0, int(round(seconds)))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60} min"


class StatusLine:
    """One line on stderr, rewritten in place (a carriage return, then the text padded over the last), at most
    every `every_s` seconds; on a terminal only (a log or a pipe gets nothing); cleared at the end."""

    def __init__(self, stream=None, every_s=0.2, clock=time.monotonic):
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.every_s, self.clock, self.last, self.width = every_s, clock, None, 0

    def show(self, text, force=False):
        if not self.tty:
            return
        now = self.clock()
        if not force and self.last is not None and now - self.last < self.every_s:
            return
        self.last = now
        self.stream.write("\r" + text.ljust(self.width))
        self.stream.flush()
        self.width = len(text)

    def clear(self):
        if self.tty and self.width:
            self.stream.write("\r" + " " * self.width + "\r")
            self.stream.flush()
            self.width = 0

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.clear()


class FitProgress(StatusLine):
    """snailctl fit's evaluations (snailctl.experiment.fit.Evaluation) on the status line."""

    def __call__(self, e):
        if e.stage == "fitting":
            text = (f"fit: evaluation {e.evaluation}, residual RMS {e.rms_mm:.4g} mm (best {e.best_rms_mm:.4g}), "
                    f"{duration(e.elapsed_s)} so far, {e.elapsed_s / e.evaluation:.1f} s an evaluation; "
                    f"Ctrl-C keeps the best")
        else:
            what = "uncertainties" if e.stage == "uncertainty" else "bootstrap"
            text = (f"fit: {what}, evaluation {e.evaluation} of about {e.evaluations_max}, "
                    f"about {duration(e.left_s)} left; Ctrl-C keeps the fitted values")
        self.show(text)


class IterationProgress(StatusLine):
    """An iterative computation's steps (k of n, optionally a figure of merit) on the status line, with the time
    left from the mean time a step."""

    def __init__(self, what, stream=None, every_s=0.2, clock=time.monotonic):
        super().__init__(stream, every_s, clock)
        self.what, self.t0 = what, clock()

    def __call__(self, done, total, note=""):
        elapsed = self.clock() - self.t0
        left = elapsed / done * (total - done) if done else 0.0
        self.show(f"{self.what}: {done} of {total}{', ' + note if note else ''}, {duration(left)} left; "
                  "Ctrl-C stops", force=done == total)
