"""The conformance suite runs every test on each board: the simulated one and the emulated firmware."""
import pytest

from tests.support.boards import KINDS, opened_board


@pytest.fixture(params=KINDS)
def board(request):
    with opened_board(request.param) as b:
        yield b
