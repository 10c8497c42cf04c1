"""The bench page as a person uses it, in chromium-headless-shell, against `snailctl serve` on the simulated board
and on the firmware in the emulator: the page loads, the feet move, the slider reverses the robot without
stopping it, and EMERGENCY STOP holds the board within two frames. The browser needs real time: the assertions
are on the board's frames and clock as the page received them, never on wall-clock durations."""
import pytest

from tests.support.paths import ELF

FRAME_S = 0.02
PERIOD_S = 2.0
CYCLE_S = 1.5 * PERIOD_S
BOARDS = [pytest.param("snailsim://", id="snailsim"),
          pytest.param(f"avrsim://{ELF}", id="avrsim", marks=pytest.mark.avr)]


def board_time(page):
    return page.evaluate("bench.state.board_time_s")


def wait_board_s(page, seconds, timeout_ms=60_000):
    """Until `seconds` more have passed on the board's clock, as the page heard it."""
    t = board_time(page)
    page.wait_for_function(f"bench.state.board_time_s >= {t + seconds}", timeout=timeout_ms)


def x2(page):
    return page.evaluate("bench.state.feet_mm[1]")


@pytest.mark.parametrize("port_url", BOARDS)
def test_the_page_walks_reverses_and_stops_the_robot(browser, serve, port_url):
    server = serve(port_url, "--period", str(PERIOD_S))
    page = browser.new_page()
    page.goto(server.url)
    page.wait_for_function("bench.state.state === 'IDLE'", timeout=30_000)
    assert page.get_by_role("button", name="EMERGENCY STOP").is_visible()
    assert page.locator("#state").text_content() == "IDLE"

    # Forward: the button plays the slider's fastest forward speed; the feet move forward.
    page.locator("[data-test-id=forward]").click()
    page.wait_for_function("bench.state.state === 'RUN'", timeout=30_000)
    wait_board_s(page, CYCLE_S)                     # a cycle into the walk
    start = x2(page)
    wait_board_s(page, 2 * CYCLE_S)
    forward = x2(page) - start
    assert forward > 10, forward                    # the model: 4A/3T = 19 mm/s, 116 mm in 2 cycles of 3 s

    # The slider to -10 mm/s: the robot walks backward, and the board never leaves RUN on the way.
    changes_before = page.evaluate("bench.states.length")
    page.locator("[data-test-id=speed]").fill("-10")
    page.wait_for_function("bench.state.motion.target_phase_s > 1.5", timeout=30_000)
    wait_board_s(page, CYCLE_S)                     # the phase slews there
    start = x2(page)
    wait_board_s(page, 2 * CYCLE_S)
    backward = x2(page) - start
    assert backward < -10, backward                 # -10 mm/s for 6 s: -60 mm by the model
    assert page.evaluate(f"bench.states.slice({changes_before})") == []     # no state change: RUN throughout

    # EMERGENCY STOP: held within two frames of the stop reaching the board, and held from then on.
    page.locator("[data-test-id=estop]").click()
    page.wait_for_function("bench.lastEstop !== null", timeout=10_000)
    stop = page.evaluate("bench.lastEstop")
    assert stop["state"] == "HOLD"
    assert (stop["held_board_time_s"] - stop["asked_board_time_s"]) / FRAME_S <= 2, stop
    wait_board_s(page, 0.5)
    after = page.evaluate(f"bench.frames.filter((f) => f[0] > {stop['held_board_time_s']} + {FRAME_S})")
    assert len(after) >= 10 and len({(f[1], f[2]) for f in after}) == 1     # the pulses do not move
    assert page.locator("#state").text_content() == "HOLD"


def test_keys_jog_and_escape_stops(browser, serve):
    server = serve("snailsim://", "--period", str(PERIOD_S))
    page = browser.new_page()
    page.goto(server.url)
    page.wait_for_function("bench.state.state === 'IDLE'", timeout=30_000)
    page.keyboard.press("ArrowLeft")                # backward at the slider's fastest
    page.wait_for_function("bench.state.state === 'RUN' && bench.state.motion.target_phase_s > 1.5",
                           timeout=30_000)
    assert float(page.locator("#speed-out").text_content()) < 0
    page.keyboard.press("Escape")
    page.wait_for_function("bench.lastEstop !== null && bench.state.state === 'HOLD'", timeout=10_000)
    page.keyboard.press("r")                        # RELEASE
    page.wait_for_function("bench.state.state === 'IDLE' && bench.state.pulses_us === null", timeout=10_000)
