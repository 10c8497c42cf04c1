"""One owner of a port (snailctl.board.served): the registry, the relay, stale entries, a second owner."""
import json
import os
import subprocess
import sys

import pytest

from snailctl.board import served, session
from snailctl.errors import BoardError
from snailctl.wire.defs import State

URL = "snailsim://"


@pytest.fixture
def runtime(tmp_path, monkeypatch):
    directory = tmp_path / "run"
    directory.mkdir(mode=0o700)
    monkeypatch.setenv(served.RUNTIME_ENV, str(directory))
    return directory


@pytest.fixture
def owner(runtime):
    """A board on snailsim:// opened once, and its relay registered."""
    with session.connected(URL) as board:
        lock = served.LinkLock()
        relay = served.LinkRelay(board, URL, lock, http="http://127.0.0.1:1/").start()
        try:
            yield board, relay
        finally:
            relay.close()


def test_a_served_port_is_not_opened_again_and_answers_as_the_board(owner, runtime):
    board, relay = owner
    sim = board.port.board                      # the one simulated board the owner opened
    with session.connected(URL) as client:
        assert isinstance(client.port, served.ServedPort)
        through = client.status()
        assert client.info["magic"] == board.info["magic"]
    direct = board.status()
    assert board.port.board is sim               # still the board the owner opened
    # The owner's board counted the relayed frames: STATUS direct sees those the client made (connect, status).
    assert direct["frames_ok"] >= through["frames_ok"] + 1 > 1
    assert relay.requests >= 2


def test_a_command_through_the_owner_changes_the_owners_board(owner):
    board, _ = owner
    from snailctl.table import build, calibration
    from snailctl.gait.schedule import Gait
    plan = build.make_plan(Gait("cosine-line", 2.0, phase_s=1.0), calibration.DEFAULT, cycles=None, saved=True)
    with session.connected(URL) as client:
        client.upload(plan.table)
        client.start(0)
    board.sleep(1.0)
    assert board.status()["state"] in (State.RAMP, State.RUN)
    assert board.status()["table_crc32"] == plan.table.crc32


def test_a_stale_entry_is_removed_and_the_port_opened(runtime):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    entry, sock = served._paths(URL, str(runtime))
    with open(entry, "w") as f:
        json.dump({"url": URL, "pid": int(dead.stdout), "socket": sock, "http": None}, f)
    assert served.find(URL) is None
    assert not os.path.exists(entry)
    with session.connected(URL) as board:           # opened as usual
        assert not isinstance(board.port, served.ServedPort)


def test_a_damaged_entry_is_stale(runtime):
    entry, _ = served._paths(URL, str(runtime))
    with open(entry, "w") as f:
        f.write("{not json")
    assert served.read_entry(URL) is None and not os.path.exists(entry)


def test_a_second_owner_is_refused_naming_the_first(owner):
    board, _ = owner
    with pytest.raises(BoardError, match=rf"snailsim:// is served already by snailctl serve \(pid {os.getpid()}, "
                                         r"http://127.0.0.1:1/\): use that one, or stop it first"):
        served.LinkRelay(board, URL, served.LinkLock()).start()


def test_an_owner_that_does_not_answer_is_named(runtime):
    entry, sock = served._paths(URL, str(runtime))
    with open(entry, "w") as f:
        json.dump({"url": URL, "pid": os.getpid(), "socket": sock, "http": None}, f)   # alive, no socket
    with pytest.raises(BoardError, match=rf"snailctl serve \(pid {os.getpid()}\) owns snailsim:// but does not "
                                         "answer on its socket"):
        served.find(URL)


def test_a_runtime_directory_open_to_others_is_refused(tmp_path, monkeypatch):
    directory = tmp_path / "open"
    directory.mkdir()
    directory.chmod(0o777)
    monkeypatch.setenv(served.RUNTIME_ENV, str(directory))
    with pytest.raises(BoardError, match="belongs to another user or others may write to it"):
        served.read_entry(URL)


def test_a_device_path_and_its_symlink_are_one_port(tmp_path):
    device = tmp_path / "ttyACM0"
    device.touch()
    (tmp_path / "by-id").symlink_to(device)
    assert served.port_key(str(tmp_path / "by-id")) == served.port_key(str(device))
    assert served.port_key("snailsim://") != served.port_key("snailsim://?seed=1")


def test_a_retransmitted_request_is_answered_again_not_made_twice(owner):
    board, relay = owner
    from snailctl.wire.codec import FrameDecoder, encode_frame
    from snailctl.wire.defs import Msg
    port = served.ServedPort(relay.socket_path, URL)
    port.timeout = 2.0
    wire = encode_frame(7, Msg.STOP)
    port.write(wire)
    port.write(wire)                              # the same seq again: a retransmission
    decoder, frames = FrameDecoder(), []
    while len(frames) < 2:
        frames += decoder.feed(port.read(1))
    port.close()
    assert [f.seq for f in frames] == [7, 7] and frames[0].payload == frames[1].payload
    assert relay.requests == 1


def test_the_cli_says_it_talks_through_the_owner(owner, runtime):
    done = subprocess.run([sys.executable, "-m", "snailctl", "-v", "status", "--port", URL, "--json"],
                          capture_output=True, text=True, timeout=60, env=dict(os.environ))
    assert done.returncode == 0, done.stderr
    assert f"talking to the board on snailsim:// through snailctl serve (pid {os.getpid()}, http://127.0.0.1:1/) " \
           "instead of opening the port" in done.stderr
    assert json.loads(done.stdout)["state"] == "IDLE"
