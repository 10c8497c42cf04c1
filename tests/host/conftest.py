"""Shared fixtures of tests/host: a registry of the simulated boards a test opened."""
import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # the helpers simhelp.py, vecfile.py
import simhelp  # noqa: E402


@pytest.fixture
def sims():
    """The list of snailsim:// ports opened during the test (cleared before it)."""
    simhelp.clear_sims()
    yield simhelp.opened_sims
    simhelp.clear_sims()
