"""Tests for snailctl.live.commands: every drive line, and a bad one as one sentence."""
import pytest

from snailctl.errors import UsageError
from snailctl.live.commands import Command, parse_line


@pytest.mark.parametrize("line, command", [
    ("phase T/2", Command("phase", phase_text="T/2")),
    ("  PHASE 3T/4  ", Command("phase", phase_text="3T/4")),
    ("phase 2.5s", Command("phase", phase_text="2.5s")),
    ("period 5s", Command("period", seconds=5.0)),
    ("period 500ms", Command("period", seconds=0.5)),
    ("speed -3mm/s", Command("speed", mm_s=-3.0)),
    ("speed 2.5 mm/s", Command("speed", mm_s=2.5)),
    ("speed 0.1cm/s", Command("speed", mm_s=1.0)),
    ("speed 4", Command("speed", mm_s=4.0)),
    ("wait 20s", Command("wait", seconds=20.0)),
    ("wait 0", Command("wait", seconds=0.0)),
    ("stop", Command("stop")), ("release", Command("release")), ("quit", Command("quit")),
])
def test_each_line(line, command):
    assert parse_line(line) == command


def test_a_phase_is_read_against_the_period_in_effect():
    assert parse_line("phase 3T/4").phase_s(8.0) == 6.0


@pytest.mark.parametrize("line", ["", "   ", "# a comment"])
def test_blank_lines_and_comments_are_nothing(line):
    assert parse_line(line) is None


@pytest.mark.parametrize("line, sentence", [
    ("walk", "cannot read the drive line 'walk': write phase PHI, period S, speed MM_S, wait S, stop, release or "
             "quit."),
    ("stop now", "cannot read the drive line 'stop now': stop takes nothing after it."),
    ("phase", "cannot read the drive line 'phase': phase needs a value."),
    ("phase half", "cannot read the drive line 'phase half': cannot read the phase 'half': write it like T/2, 3T/4, "
                   "0.5T, 1.25*T, T, or a time like 2.5s, 2.5 or 500ms."),
    ("period -5s", "cannot read the drive line 'period -5s': the period must be above 0 s, not -5 s."),
    ("period fast", "cannot read the drive line 'period fast': period takes a time such as 5, 5s or 500ms, not "
                    "'fast'."),
    ("speed 3km/h", "cannot read the drive line 'speed 3km/h': speed takes mm/s such as -3, -3mm/s or 2.5 mm/s, "
                    "not '3km/h'."),
    ("speed 1e999", "cannot read the drive line 'speed 1e999': the speed must be a finite number."),
    ("wait 2d", "cannot read the drive line 'wait 2d': wait takes a time such as 5, 5s or 500ms, not '2d'."),
    ("wait 1e9", "cannot read the drive line 'wait 1e9': a wait is from 0 s to 86400 s, not 1e+09 s."),
    ("wait -1", "cannot read the drive line 'wait -1': a wait is from 0 s to 86400 s, not -1 s."),
])
def test_a_bad_line_is_one_sentence(line, sentence):
    with pytest.raises(UsageError) as e:
        parse_line(line)
    assert str(e.value) == sentence


def test_a_line_is_bounded():
    with pytest.raises(UsageError, match="is 201 characters: a line is at most 200"):
        parse_line("x" * 201)
