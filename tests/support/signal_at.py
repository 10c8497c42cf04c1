"""snailctl in a child process that sends itself a signal at a chosen point of a run, on the board's own
clock, so that the tests of a kill, a Ctrl-C or a SIGTERM mid-run hold on a loaded machine as on an idle one
(no sleep on the wall clock, no snailsim://?realtime=1):

    python -m tests.support.signal_at SIGNAL N PHASE snailctl-args...

runs `snailctl snailctl-args...` and sends itself SIGNAL (SIGKILL, SIGINT, SIGTERM) at the first progress
event of PHASE ("ramping" or "playing") with some of it done, in its N-th board.session.run (1-based: an
experiment runs one a trial). Run it with the checkout on PYTHONPATH (command() does).
"""
import os
import signal
import sys

from tests.support.paths import ROOT


def command(signal_name, nth_run, phase, *args):
    """(argv, environment additions) to start snailctl with the signal armed."""
    return ([sys.executable, "-m", "tests.support.signal_at", signal_name, str(nth_run), phase, *map(str, args)],
            {"PYTHONPATH": str(ROOT)})


def arm(signum, nth_run, phase):
    """Wrap snailctl.board.session.run so that its nth_run-th call signals this process at `phase`."""
    from snailctl.board import session
    real_run, calls = session.run, []

    def run(*args, **kwargs):
        calls.append(None)
        if len(calls) != nth_run:
            return real_run(*args, **kwargs)
        progress, sent = kwargs.pop("progress", None), []

        def signalling(event):
            if progress is not None:
                progress(event)
            if event.phase == phase and event.done > 0 and not sent:
                sent.append(signum)
                os.kill(os.getpid(), signum)
        return real_run(*args, progress=signalling, **kwargs)

    session.run = run


def main(argv):
    signal_name, nth_run, phase, *args = argv
    arm(getattr(signal, signal_name), int(nth_run), phase)
    from snailctl.cli import main as snailctl_main
    sys.argv = ["snailctl", *args]
    snailctl_main()


if __name__ == "__main__":
    main(sys.argv[1:])
