"""Every test: the golden-vector generators (protocol/golden) importable, and avrsim:// finding this
checkout's snail-emu the way a user's PATH or $SNAILCTL_EMU would."""
import sys

from tests.support.paths import ROOT, use_checkout_emulator

sys.path.insert(0, str(ROOT / "protocol"))
use_checkout_emulator()
