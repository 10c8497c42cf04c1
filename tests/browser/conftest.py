"""The bench page in a real browser: Playwright driving Debian's chromium-headless-shell (no browser downloads),
against `snailctl serve` run as a person runs it. Each test carries the `browser` marker: skipped with the reason
where the browser is missing, failed under `make test` (REQUIRE_BROWSER=1), which installs it first."""
import os
import pathlib
import re
import subprocess
import sys
import time

import pytest

HERE = pathlib.Path(__file__).resolve().parent
CHROMIUM = "/usr/bin/chromium-headless-shell"


def pytest_collection_modifyitems(items):
    for item in items:
        if HERE in item.path.resolve().parents:
            item.add_marker(pytest.mark.browser)
            item.add_marker(pytest.mark.xdist_group("browser"))


@pytest.fixture(scope="session")
def browser():
    if not os.path.exists(CHROMIUM):
        why = f"needs {CHROMIUM} (Debian's chromium-headless-shell: `make deps`)"
        if os.environ.get("REQUIRE_BROWSER") == "1":
            pytest.fail(why, pytrace=False)
        pytest.skip(why)
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM)
        yield chromium
        chromium.close()


class Server:
    """`snailctl serve --port URL --http 127.0.0.1:0` in a process of its own; `url` is the page it printed."""

    def __init__(self, port_url, runtime_dir, *args):
        env = dict(os.environ, SNAILCTL_RUNTIME_DIR=str(runtime_dir),
                   SNAILCTL_NOTEBOOK=str(runtime_dir / "notebook.sqlite"))
        self.proc = subprocess.Popen([sys.executable, "-m", "snailctl", "serve", "--port", port_url, "--http",
                                      "127.0.0.1:0", *args], stderr=subprocess.PIPE, text=True, env=env)
        deadline = time.monotonic() + 60
        line = ""
        while "serving" not in line:
            line = self.proc.stderr.readline()
            assert line or self.proc.poll() is None, "snailctl serve ended before serving"
            assert time.monotonic() < deadline, "snailctl serve did not start within 60 s"
        self.url = re.search(r"on (http://\S+)", line).group(1)

    def close(self):
        self.proc.terminate()
        self.proc.wait(timeout=30)


@pytest.fixture
def serve(tmp_path):
    servers = []

    def start(port_url, *args):
        servers.append(Server(port_url, tmp_path, *args))
        return servers[-1]
    yield start
    for server in servers:
        server.close()
