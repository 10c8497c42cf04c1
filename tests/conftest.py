"""Every test: the golden-vector generators (protocol/golden) importable, avrsim:// finding this
checkout's snail-emu the way a user's PATH or $SNAILCTL_EMU would, and the tests marked `avr` skipped
(with the reason) where the AVR build is missing, or failed under `make test`, which builds it first.

Under pytest-xdist (`make test`: -n <cores + 1> --dist loadgroup --no-loadscope-reorder) the tests of one group
run on one worker, in order; the groups go first, the longest (the make-driven one) before all, so that
no long group is left for the end while the other workers wait (loadgroup would otherwise order them by size)."""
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


FIRST_GROUPS = ("make", "readme", "packaging")   # the longest groups, longest first


def _rank(item):
    marker = item.get_closest_marker("xdist_group")
    if marker is None:
        return len(FIRST_GROUPS) + 1
    name = marker.args[0] if marker.args else marker.kwargs.get("name")
    return FIRST_GROUPS.index(name) if name in FIRST_GROUPS else len(FIRST_GROUPS)


def pytest_collection_modifyitems(items):
    items.sort(key=_rank)   # stable: within a rank, the collection's order


@pytest.fixture(autouse=True)
def _own_data_home(tmp_path_factory, monkeypatch):
    """No test writes the user's own lab notebook: the default one ($XDG_DATA_HOME/snailctl/notebook.sqlite, which
    `drive`, `serve` and the experiments record into) lies in a fresh folder for each test and its children."""
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path_factory.mktemp("data-home")))
