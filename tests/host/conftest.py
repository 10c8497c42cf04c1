"""Fixtures of the host tests: the simulated boards a test opened."""
import pytest

from tests.support.simboard import recording_opens


@pytest.fixture
def sims(monkeypatch):
    """A callable: the snailsim:// ports opened during the test so far."""
    with recording_opens(monkeypatch) as opened:
        yield opened
