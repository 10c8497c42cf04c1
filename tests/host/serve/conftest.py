"""A bench on snailsim:// stepped by the test (virtual time), its app and a Starlette TestClient."""
import json
import re

import jsonschema
import pytest

from snailctl.board import session
from snailctl.gait.schedule import Gait
from snailctl.table import calibration

from tests.support.paths import ROOT

starlette_testclient = pytest.importorskip("starlette.testclient")
DOC = ROOT / "docs" / "live.md"
BASE = "http://127.0.0.1:8765"
ORIGIN = {"origin": BASE}
WS = "ws://127.0.0.1:8765/websocket"


def schemas():
    """{name: validator} of the ```json <name> blocks of docs/live.md, {"$ref": name} resolved."""
    blocks = {name: json.loads(text) for name, text in re.findall(r"```json (\w+)\n(.*?)```", DOC.read_text(),
                                                                  flags=re.S)}

    def resolve(node):
        if isinstance(node, dict):
            if set(node) == {"$ref"}:
                return resolve(blocks[node["$ref"]])
            return {k: resolve(v) for k, v in node.items()}
        if isinstance(node, list):
            return [resolve(v) for v in node]
        return node
    return {name: jsonschema.Draft202012Validator(resolve(schema)) for name, schema in blocks.items()}


SCHEMAS = schemas()


def check(name, doc):
    SCHEMAS[name].validate(doc)
    return doc


@pytest.fixture
def bench():
    from snailctl.serve.bench import Bench
    from snailctl.serve.motion import DriverMotion
    gait = Gait("cosine-line", 2.0, phase_s=1.0)
    with session.connected("snailsim://", calibration.DEFAULT) as board:
        yield Bench(board, calibration.DEFAULT, lambda b: DriverMotion(b, gait), paced=False)


def make_client(bench, rate_hz=25, **kwargs):
    from snailctl.serve import app as apps
    from snailctl.serve.hub import Hub
    hub = Hub(rate_hz)
    bench.listeners.append(hub.on_bench)
    app = apps.make_app(bench, hub, {"port": "snailsim://", "board": {}, "calibration": {}}, **kwargs)
    return starlette_testclient.TestClient(app, base_url=BASE), hub


class Rpc:
    """JSON-RPC over a TestClient websocket: call() skips notifications (kept in .notes) until its reply."""

    def __init__(self, ws):
        self.ws, self.notes, self.next_id = ws, [], 0

    def call(self, method, **params):
        self.next_id += 1
        self.ws.send_json({"jsonrpc": "2.0", "method": method, "params": params, "id": self.next_id})
        while True:
            msg = self.ws.receive_json()
            if msg.get("id") == self.next_id:
                return msg
            self.notes.append(check("notification", msg))

    def note_at(self, board_time_s):
        """Notifications until one at `board_time_s` or later."""
        while not self.notes or self.notes[-1]["params"][1] < board_time_s - 1e-9:
            self.notes.append(check("notification", self.ws.receive_json()))
        return self.notes
