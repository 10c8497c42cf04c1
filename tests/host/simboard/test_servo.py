"""Tests for snailctl.simboard.servo: follow_all, the dry run's batch of frames, is follow() frame by frame, bit
for bit."""
import numpy as np
import pytest

from snailctl.simboard.servo import Servo


def _commands(rng, kind, n):
    if kind == "random":
        return np.round(rng.normal(1500, 300, n) * 2) / 2
    if kind == "walk":
        return 1500 + np.cumsum(rng.integers(-8, 9, n)) / 2
    if kind == "holds":
        return np.repeat(np.round(rng.uniform(800, 2200, n // 10 + 1) * 2) / 2, 10)[:n]
    t = np.arange(n)
    return np.round((1500 + 400 * np.cos(t / rng.uniform(3, 60))) * 2) / 2


@pytest.mark.parametrize("kind", ["random", "walk", "holds", "cosine"])
@pytest.mark.parametrize("s_per_60_degrees, deadband_us", [(0.1, 2.0), (0.0, 0.0), (0.3, 5.0), (0.1, 0.0)])
def test_follow_all_is_follow_frame_by_frame(kind, s_per_60_degrees, deadband_us):
    rng = np.random.default_rng(7)
    for _ in range(50):
        commands = _commands(rng, kind, int(rng.integers(1, 400)))
        start = float(np.round(rng.uniform(900, 2100) * 2) / 2)
        fast, slow = Servo(start, s_per_60_degrees, deadband_us), Servo(start, s_per_60_degrees, deadband_us)
        positions = fast.follow_all(commands)
        one_by_one = []
        for command in commands.tolist():
            slow.follow(command)
            one_by_one.append(slow.position_us)
        assert positions == one_by_one and fast.position_us == slow.position_us
