"""The conformance suite runs every test on each board: the simulated one and the emulated firmware."""
import pytest

from tests.support.boards import EMULATED, KINDS, opened_board


@pytest.fixture(params=[pytest.param(kind, marks=pytest.mark.avr) if kind in EMULATED else kind for kind in KINDS])
def board(request):
    with opened_board(request.param) as b:
        yield b
