"""Both virtual boards give the host one observer, with the same methods and the same types."""
import numpy as np

from snailctl.observer import BoardObserver
from tests.support.tables import TABLE_A


def test_the_observer_is_a_board_observer_with_one_clock(board):
    assert isinstance(board.observer, BoardObserver)
    t0 = board.observer.clock_s()
    board.observer.sleep(0.25)
    assert isinstance(t0, float) and abs(board.observer.clock_s() - t0 - 0.25) < 0.002


def test_pulses_are_one_array_type_on_both_boards(board):
    empty = board.observer.pulses()
    assert empty.dtype == np.int64 and empty.shape == (0, 2)
    board.dev.upload(TABLE_A)
    board.observer.clear_pulses()
    board.dev.start(1)
    board.observer.sleep(0.5)
    pulses = board.observer.pulses()
    assert pulses.dtype == np.int64 and pulses.ndim == 2 and pulses.shape[1] == 2 and len(pulses) >= 20
    board.observer.clear_pulses()
    assert board.observer.pulses().shape == (0, 2)


def test_only_the_simulated_board_has_feet(board):
    feet = board.observer.feet_mm()
    if board.kind == "snailsim":
        assert len(feet) == 3
    else:
        assert feet is None and board.observer.playback_start_feet_mm() is None
