"""Every test in tests/emulator runs the firmware in simavr or the emulated UNO: each carries the avr marker
(skipped with the reason without the build, failed under `make test`), a new file's too."""
import pathlib

import pytest

HERE = pathlib.Path(__file__).resolve().parent


def pytest_collection_modifyitems(items):
    for item in items:
        if HERE in item.path.resolve().parents:
            item.add_marker(pytest.mark.avr)
