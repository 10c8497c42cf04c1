#!/usr/bin/env python3
"""The live bench's figures (`make bench-live`; README "Live"): `snailctl serve --rate 50` run as a user runs it, on
snailsim:// (and the emulated firmware with --avrsim), and websocket clients in this process:

- emergency stop: from the message sent to the reply saying HOLD, in board frames (the board's clock when the stop
  reached the board to when it answered holding) and in ms of wall time, over STOPS stops while the robot walks;
- notification lag with 10 clients: each notification's arrival against the board time it carries, above the
  fastest arrival seen (the server paces the board to the wall clock, so arrival - board time is the lag plus
  one constant), p50 and p99;
- the server process's CPU (utime + stime from /proc) at 50 Hz, with one client and with ten, over WINDOW_S (on
  avrsim:// the emulator is a process of its own, not counted).

Prints a report, then one JSON line of rows {"figure", "measured", "unit", "limit"} for bench/report.py.
"""
import asyncio
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import websockets

ROOT = Path(__file__).resolve().parents[1]
STOPS = 10
WINDOW_S = 10.0
CLIENTS = 10
TICKS_S = os.sysconf("SC_CLK_TCK")


def start_server(port_url, folder):
    env = dict(os.environ, SNAILCTL_RUNTIME_DIR=str(folder), SNAILCTL_NOTEBOOK=str(Path(folder) / "nb.sqlite"),
               SNAILCTL_EMU=str(ROOT / "build" / "emulator" / "snail-emu"))
    proc = subprocess.Popen([sys.executable, "-m", "snailctl", "serve", "--port", port_url, "--http", "127.0.0.1:0",
                             "--rate", "50", "--period", "2"], stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT)
    line = ""
    while "serving" not in line:
        line = proc.stderr.readline()
        if not line and proc.poll() is not None:
            sys.exit("bench/live_bench.py: snailctl serve ended before serving")
    return proc, re.search(r"on (http://\S+)", line).group(1)


def cpu_s(pid):
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS_S


class Client:
    def __init__(self, ws):
        self.ws, self.next_id, self.waiting, self.notes = ws, 0, {}, []

    async def listen(self):
        async for text in self.ws:
            now = time.perf_counter()
            msg = json.loads(text)
            if msg.get("method") == "notify_state_update":
                self.notes.append((now, msg["params"][1]))
            elif msg.get("id") in self.waiting:
                self.waiting.pop(msg["id"]).set_result((now, msg))

    async def call(self, method, **params):
        self.next_id += 1
        future = asyncio.get_running_loop().create_future()
        self.waiting[self.next_id] = future
        await self.ws.send(json.dumps({"jsonrpc": "2.0", "method": method, "params": params, "id": self.next_id}))
        return await future


async def connect(page, count):
    ws_url = page.replace("http://", "ws://").rstrip("/") + "/websocket"
    origin = page.rstrip("/")
    clients = []
    for _ in range(count):
        c = Client(await websockets.connect(ws_url, origin=origin, max_size=2 ** 22))
        asyncio.get_running_loop().create_task(c.listen())
        await c.call("bench.subscribe")
        clients.append(c)
    return clients


async def measure(page, pid):
    one = await connect(page, 1)
    control = one[0]
    await control.call("motion.set_speed", speed_mm_s=10.0)
    await asyncio.sleep(2.0)
    c0, t0 = cpu_s(pid), time.perf_counter()
    await asyncio.sleep(WINDOW_S)
    cpu_one = (cpu_s(pid) - c0) / (time.perf_counter() - t0)
    many = await connect(page, CLIENTS - 1)
    clients = one + many
    for c in clients:
        c.notes.clear()
    c0, t0 = cpu_s(pid), time.perf_counter()
    await asyncio.sleep(WINDOW_S)
    cpu_ten = (cpu_s(pid) - c0) / (time.perf_counter() - t0)
    offsets = [recv - board for c in clients for recv, board in c.notes]
    floor = min(offsets)
    lags_ms = sorted((o - floor) * 1e3 for o in offsets)
    rate_hz = statistics.mean(len(c.notes) for c in clients) / WINDOW_S
    stops = []
    for _ in range(STOPS):
        await control.call("motion.set_speed", speed_mm_s=10.0)
        await asyncio.sleep(1.0)
        sent = time.perf_counter()
        answered, msg = await control.call("bench.emergency_stop")
        r = msg["result"]
        assert r["state"] == "HOLD", r
        stops.append(((r["held_board_time_s"] - r["asked_board_time_s"]) / 0.02, (answered - sent) * 1e3))
    for c in clients:
        await c.ws.close()
    return {"cpu_one": cpu_one, "cpu_ten": cpu_ten, "lag_p50_ms": lags_ms[len(lags_ms) // 2],
            "lag_p99_ms": lags_ms[int(len(lags_ms) * 0.99)], "rate_hz": rate_hz,
            "stop_frames_max": max(f for f, _ in stops), "stop_ms_median": statistics.median(m for _, m in stops),
            "stop_ms_max": max(m for _, m in stops)}


def run(port_url):
    with tempfile.TemporaryDirectory() as folder:
        os.chmod(folder, 0o700)
        proc, page = start_server(port_url, folder)
        try:
            return asyncio.run(measure(page, proc.pid))
        finally:
            proc.terminate()
            proc.wait(timeout=30)


def main():
    boards = [("snailsim", "snailsim://")]
    if "--avrsim" in sys.argv:
        boards.append(("avrsim", f"avrsim://{ROOT / 'build' / 'firmware' / 'snailfw.elf'}"))
    rows = []
    for name, url in boards:
        m = run(url)
        print(f"{name}: e-stop message to HOLD: at most {m['stop_frames_max']:.2f} board frames, "
              f"{m['stop_ms_median']:.1f} ms median, {m['stop_ms_max']:.1f} ms worst of {STOPS}; "
              f"notifications to {CLIENTS} clients at {m['rate_hz']:.1f} Hz each, lag above the fastest "
              f"p50 {m['lag_p50_ms']:.1f} ms, p99 {m['lag_p99_ms']:.1f} ms; server CPU at 50 Hz "
              f"{m['cpu_one'] * 100:.1f}% of a core with 1 client, {m['cpu_ten'] * 100:.1f}% with {CLIENTS}")
        rows += [
            {"figure": f"{name}: e-stop message to HOLD, worst of {STOPS}", "measured": m["stop_frames_max"],
             "unit": "frames", "limit": 2},
            {"figure": f"{name}: e-stop message to reply, worst of {STOPS}", "measured": m["stop_ms_max"],
             "unit": "ms", "limit": 40},
            {"figure": f"{name}: notification lag p99, {CLIENTS} clients at 50 Hz", "measured": m["lag_p99_ms"],
             "unit": "ms", "limit": 50},    # the period of the slowest rate allowed (20 Hz)
            {"figure": f"{name}: serve CPU at 50 Hz, {CLIENTS} clients", "measured": m["cpu_ten"] * 100,
             "unit": "% of a core", "limit": 50}]
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
