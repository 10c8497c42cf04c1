"""The page's websocket (snailctl.serve.app, rpc, hub) on snailsim://, the bench stepped in virtual time: the
subscription, changes only and throttled on the board's clock, the commands, the safety rules, docs/live.md."""
import asyncio
import concurrent.futures
import time

import pytest

from snailctl.errors import UsageError
from snailctl.serve import app as apps
from snailctl.serve.hub import FRAMES_QUEUED_MAX, Client
from snailctl.wire.defs import FRAME_S

from tests.host.serve.conftest import ORIGIN, WS, Rpc, check, make_client


def test_subscribe_gives_the_full_state_then_only_changes_with_the_board_time(bench):
    client, hub = make_client(bench, rate_hz=25)
    with client, client.websocket_connect(WS, headers=ORIGIN) as ws:
        rpc = Rpc(ws)
        bench.tick()
        full = check("state", check("reply", rpc.call("bench.subscribe"))["result"])
        assert full["state"] == "IDLE" and full["feet_source"] == "simulated" and full["motion"]["playing"] is False
        start = full["board_time_s"]
        times = [bench.tick()["board_time_s"] for _ in range(51)]
        notes = rpc.note_at(times[-1] - 2 * FRAME_S)
        stamps = [n["params"][1] for n in notes]
        # 25 Hz on the board's clock: never closer than 40 ms of board time (each the latest state when sent).
        assert all(b - a >= 2 * FRAME_S - 1e-9 for a, b in zip([start] + stamps, stamps))
        assert len(notes) <= 26
        changed = set().union(*(n["params"][0] for n in notes))
        assert "faults" not in changed and "motion" not in changed and "board_time_s" in changed
        # every frame came, in the frames of the notifications
        rows = [row[0] for n in notes for row in n["params"][0]["frames"]]
        assert rows == [t for t in times if t <= stamps[-1]]


def _walked_mm(bench, cycles, seen):
    """How far foot 2 of the simulated robot walks in `cycles` whole cycles once the board plays (after the ramp);
    the state of every frame is added to `seen`."""
    while seen.add(bench.tick()["state"]) or bench.state["state"] != "RUN":
        pass
    first = bench.state["cycles_done"] + 1
    while seen.add(bench.tick()["state"]) or bench.state["cycles_done"] < first:
        pass
    x0 = bench.state["feet_mm"][1]
    while seen.add(bench.tick()["state"]) or bench.state["cycles_done"] < first + cycles:
        pass
    return bench.state["feet_mm"][1] - x0


def test_a_speed_walks_the_robot_and_its_opposite_walks_it_back(bench):
    client, _ = make_client(bench)
    with client, client.websocket_connect(WS, headers=ORIGIN) as ws:
        rpc = Rpc(ws)
        point = check("operating_point", check("reply", rpc.call("motion.set_speed", speed_mm_s=5.0))["result"])
        assert 1.0 <= point["phase_s"] < 1.5 and point["va_mm_s"] == pytest.approx(5.0, abs=0.05)
        forward = _walked_mm(bench, 2, set())
        point = rpc.call("motion.set_speed", speed_mm_s=-5.0)["result"]
        assert 1.5 < point["phase_s"] <= 2.0 and point["va_mm_s"] == pytest.approx(-5.0, abs=0.05)
        between = set()
        backward = _walked_mm(bench, 2, between)
        assert between == {"RUN"}              # reversed while it walks: no stop, no ramp
    # The simulated robot (a second implementation: its servos and feet) walks 5 mm/s for 6 s each way.
    assert forward == pytest.approx(30, rel=0.05) and backward == pytest.approx(-30, rel=0.05), (forward, backward)


def test_a_speed_beyond_reach_is_refused_in_one_sentence_and_nothing_is_sent(bench):
    client, _ = make_client(bench)
    with client, client.websocket_connect(WS, headers=ORIGIN) as ws:
        rpc = Rpc(ws)
        frames = bench.board.status()["frames_ok"]
        error = check("error", rpc.call("motion.set_speed", speed_mm_s=50.0))["error"]
        assert error["code"] == -32602
        reach = 4 * 29 / (3 * 2)           # the paper's 4A/3T at T = 2 s
        assert error["message"] == (f"+50 mm/s is beyond this gait's reach: at T = 2 s the cosine-line drive walks "
                                    f"from -{reach:.2f} mm/s to +{reach:.2f} mm/s over the phases T/2 to T.")
        assert bench.board.status()["frames_ok"] == frames + 1      # only this STATUS: nothing was sent
        for bad in ({"speed_mm_s": "fast"}, {"speed_mm_s": 1e308}, {}):
            assert check("error", rpc.call("motion.set_speed", **bad))["error"]["code"] == -32602
        assert check("error", rpc.call("motion.fly"))["error"]["code"] == -32601
        ws.send_text("not json")
        assert check("error", ws.receive_json())["error"]["code"] == -32700
        ws.send_text("x" * 5000)
        assert check("error", ws.receive_json())["error"]["code"] == -32600


def test_emergency_stop_holds_at_once_and_cancels_what_was_queued(bench):
    client, _ = make_client(bench)
    bench.start()          # frames as fast as the board runs, on the bench's thread
    try:
        with client, client.websocket_connect(WS, headers=ORIGIN) as ws:
            rpc = Rpc(ws)
            rpc.call("motion.set_speed", speed_mm_s=5.0)
            queued = [bench.submit("motion.set_speed", bench.motion.set_speed, -5.0) for _ in range(5)]
            stop = check("estop", check("reply", rpc.call("bench.emergency_stop"))["result"])
            assert stop["state"] == "HOLD"
            assert (stop["held_board_time_s"] - stop["asked_board_time_s"]) / FRAME_S <= 2
            outcomes = [type(f.exception()).__name__ if f.exception() else "ran" for f in queued]
            assert set(outcomes) <= {"Cancelled", "ran"} and outcomes[-1] == "Cancelled"
            held = bench.locked(bench.board.status)
            frames = bench.frames
            while bench.frames < frames + 25:       # half a second of board time more, the queue drained
                time.sleep(0.01)
    finally:
        bench.close()
    status = bench.board.status()
    assert status["state"] == 3 and (status["ch0_ticks"], status["ch1_ticks"]) == (held["ch0_ticks"],
                                                                                   held["ch1_ticks"])


def test_release_and_stop(bench):
    client, _ = make_client(bench)
    with client, client.websocket_connect(WS, headers=ORIGIN) as ws:
        rpc = Rpc(ws)
        rpc.call("motion.set_speed", speed_mm_s=3.0)
        assert rpc.call("motion.stop")["result"] == {"state": "HOLD"}
        assert rpc.call("motion.release")["result"] == {"state": "IDLE"}
        assert bench.tick()["pulses_us"] is None


def test_a_websocket_from_another_origin_is_refused(bench):
    from starlette.websockets import WebSocketDisconnect
    client, _ = make_client(bench)
    with client:
        for origin in ("http://evil.example", "http://127.0.0.1:9999", "null"):
            with pytest.raises(WebSocketDisconnect) as refused:
                with client.websocket_connect(WS, headers={"origin": origin}):
                    pass
            assert refused.value.code == 1008
        assert client.get("/", headers={"host": "evil.example"}).status_code == 400     # DNS rebinding


def test_a_token_is_needed_on_every_request(bench):
    from starlette.websockets import WebSocketDisconnect
    token = "s3cret-token-0123456789"
    client, _ = make_client(bench, token=token)
    with client:
        assert client.get("/").status_code == 401
        assert client.get("/", params={"token": "wrong-token-0123456789"}).status_code == 401
        assert client.get("/", params={"token": token}).status_code == 200
        assert client.get("/page.js", headers={"authorization": f"Bearer {token}"}).status_code == 200
        with pytest.raises(WebSocketDisconnect):
            with client.websocket_connect(WS, headers=ORIGIN):
                pass
        with client.websocket_connect(f"{WS}?token={token}", headers=ORIGIN) as ws:
            assert check("reply", Rpc(ws).call("server.info"))["result"]["port"] == "snailsim://"


@pytest.mark.parametrize("host, token, sentence", [
    ("0.0.0.0", None, "serving on 0.0.0.0, beyond this machine, needs --token"),
    ("192.168.1.5", None, "serving on 192.168.1.5, beyond this machine, needs --token"),
    ("0.0.0.0", "short", "a token is 16 to 256 printable characters"),
])
def test_binding_beyond_this_machine_needs_a_token(host, token, sentence):
    with pytest.raises(UsageError, match=sentence):
        apps.check_bind(host, 8765, token, 25)


def test_loopback_needs_no_token():
    assert apps.check_bind("127.0.0.1", 8765, None, 25) == ("127.0.0.1", 8765)
    assert apps.check_bind("::1", 0, None, 50) == ("::1", 0)
    with pytest.raises(UsageError, match="from 20 to 50 Hz"):
        apps.check_bind("127.0.0.1", 8765, None, 100)


def test_a_client_that_stops_reading_blocks_no_one_and_gets_the_latest():
    async def main():
        stuck, never = [], asyncio.Event()

        async def blocked(text):
            stuck.append(text)
            await never.wait()          # a client whose socket no longer drains
        got = []

        async def reading(text):
            got.append(text)
        slow, fast = Client(blocked, 25), Client(reading, 25)
        slow.subscribed = fast.subscribed = True
        tasks = [asyncio.create_task(c.run(lambda doc: doc)) for c in (slow, fast)]
        for k in range(1000):
            fields = {"board_time_s": k * FRAME_S, "state": "RUN", "feet_mm": [k, 0, 0]}
            slow.offer(fields)
            fast.offer(fields)
            await asyncio.sleep(0)
        for task in tasks:
            task.cancel()
        return slow, fast, stuck, got
    # its own thread, so its own event loop: Playwright's sync API (tests/browser, on the same xdist worker) keeps
    # one marked running on the main thread for the whole session
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        slow, fast, stuck, got = pool.submit(asyncio.run, main()).result()
    assert len(stuck) == 1                          # its first notification never finished sending
    assert len(slow.frames) == FRAMES_QUEUED_MAX and slow.frames[-1][0] == 999 * FRAME_S   # bounded, the latest
    assert slow.latest["feet_mm"] == [999, 0, 0]
    assert len(got) == 500                          # the other client got every notification (25 Hz of 50)


def test_the_page_is_served_with_its_controls(bench):
    client, _ = make_client(bench)
    with client:
        page = client.get("/")
        assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
        for test_id in ("estop", "release", "speed", "forward", "backward", "robot", "pulses", "curve"):
            assert f'data-test-id="{test_id}"' in page.text
        assert "EMERGENCY STOP" in page.text
        assert "confirm(" not in client.get("/page.js").text    # the stop asks nothing


@pytest.mark.parametrize("stop_on_disconnect, state_after", [(False, "RUN"), (True, "HOLD")])
def test_when_the_last_client_goes_the_robot_walks_on_or_stops(bench, stop_on_disconnect, state_after):
    client, hub = make_client(bench, stop_on_disconnect=stop_on_disconnect)
    with client:
        with client.websocket_connect(WS, headers=ORIGIN) as ws:
            Rpc(ws).call("motion.set_speed", speed_mm_s=5.0)
            while bench.tick()["state"] != "RUN":
                pass
        while hub.clients:                          # the server has seen it go
            time.sleep(0.01)
        states = {bench.tick()["state"] for _ in range(10)}
    assert states == {state_after}


def test_a_table_another_command_uploaded_is_replaced_before_the_next_change(bench):
    from snailctl.table import build, calibration
    from snailctl.gait.schedule import Gait
    client, _ = make_client(bench)
    with client, client.websocket_connect(WS, headers=ORIGIN) as ws:
        rpc = Rpc(ws)
        rpc.call("motion.set_speed", speed_mm_s=5.0)
        driver_crc = bench.motion.driver.table.crc32
        other = build.make_plan(Gait("cosine", 3.0, phase_s=1.0), calibration.DEFAULT, cycles=1).table
        bench.board.stop()
        bench.board.upload(other)                   # as `snailctl run` through the server would
        assert check("reply", rpc.call("motion.set_speed", speed_mm_s=-5.0))
        assert bench.board.status()["table_crc32"] == driver_crc != other.crc32
        while bench.tick()["state"] != "RUN":
            pass
