"""Every test: the golden-vector generators (protocol/golden) importable, avrsim:// finding this
checkout's snail-emu the way a user's PATH or $SNAILCTL_EMU would, and the tests marked `avr` skipped
(with the reason) where the AVR build is missing, or failed under `make test`, which builds it first."""
import os
import sys

import pytest

from tests.support.paths import ROOT, avr_build_missing, use_checkout_emulator

sys.path.insert(0, str(ROOT / "protocol"))
use_checkout_emulator()


def pytest_runtest_setup(item):
    if item.get_closest_marker("avr") is None:
        return
    missing = avr_build_missing()
    if missing:
        why = f"needs the AVR build ({', '.join(missing)} missing: `make firmware firmware-test-elf harness`)"
        if os.environ.get("REQUIRE_AVR_BUILD") == "1":
            pytest.fail(why, pytrace=False)
        pytest.skip(why)
