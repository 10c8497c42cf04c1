"""Tests for `snailctl save`, `forget`, `run --autorun` and the saved-table lines of `status`, on snailsim://."""
import json

import numpy as np
import pytest
from click.testing import CliRunner

from snailctl.cli import cli
from snailctl.gait.schedule import Gait
from snailctl.table import calibration, build
from snailctl.wire import eeprom as wire_eeprom
from snailctl.wire.codec import FrameDecoder
from snailctl.wire.defs import Fault, Msg, State


def invoke(*args, env=None):
    return CliRunner().invoke(cli, list(args), env=env)


@pytest.fixture
def url(tmp_path):
    return f"snailsim://?eeprom={tmp_path / 'eeprom.bin'}&speed=0"


def requests(sim):
    """The requests the board got, the IDENTIFY polls while it booted counted once."""
    msgs = [f.msg for f in FrameDecoder().feed(sim.received_bytes())]
    while msgs[1:2] == [Msg.IDENTIFY]:
        msgs.pop(0)
    return msgs


def test_save_uploads_verifies_and_saves(sims, url):
    result = invoke("save", "--phase", "3T/4", "--autorun", "--cycles", "4", "--port", url, "--json")
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    t = build.build_table(Gait("cosine-line", phase_s=7.5), calibration.DEFAULT)
    assert out["saved_crc32"] == f"{t.crc32:08x}" and out["autorun"] is True and out["cycles"] == 4
    (sim,) = sims()
    sent = requests(sim)
    assert sent[:3] == [Msg.IDENTIFY, Msg.STATUS, Msg.BEGIN] and Msg.COMMIT in sent
    assert sent[-2:] == [Msg.SAVE, Msg.STATUS]
    assert sim.board.eeprom.image()[:516] == wire_eeprom.record_bytes(t, True, 4)


def test_the_saved_table_autoruns_at_the_next_power_up(url, sims):
    assert invoke("save", "--phase", "T/2", "--autorun", "--cycles", "1", "--port", url).exit_code == 0
    text = invoke("status", "--port", url)
    assert text.exit_code == 0, text.output
    lines = text.stdout.splitlines()
    t = build.build_table(Gait("cosine-line"), calibration.DEFAULT)
    assert f"saved table: CRC-32 {t.crc32:08x}, played at power-up (autorun)" in lines
    assert "last power-up: AUTORUN (the saved table was loaded and started)" in lines
    assert lines[0].startswith("board on ") and (" RAMP " in lines[0] or " RUN " in lines[0])


def test_save_without_autorun_loads_at_power_up(url):
    result = invoke("save", "--port", url)
    assert result.exit_code == 0, result.output
    assert result.stdout.splitlines()[0].endswith(": loaded at every power-up, not played (no --autorun)")
    st = json.loads(invoke("status", "--port", url, "--json").stdout)
    assert (st["boot"], st["autorun"], st["state"]) == ("LOADED", False, "IDLE")
    assert st["saved_crc32"] == st["table_crc32"] != None


def test_save_over_an_autorunning_board_stops_it_first(url, sims):
    assert invoke("save", "--autorun", "--port", url).exit_code == 0
    result = invoke("save", "--phase", "T", "--autorun", "--cycles", "2", "--port", url)
    assert result.exit_code == 0, result.output
    sim = sims()[-1]
    assert requests(sim)[:3] == [Msg.IDENTIFY, Msg.STATUS, Msg.STOP]
    assert "plays 2 cycles at every power-up" in result.stdout


def test_forget_then_the_board_boots_with_nothing(url, sims):
    assert invoke("save", "--autorun", "--port", url).exit_code == 0
    result = invoke("forget", "--port", url, "--json")
    assert result.exit_code == 0, result.output
    st = json.loads(result.stdout)
    assert st["saved_crc32"] is None and st["state"] == "HOLD"   # the autorun it met was stopped
    after = json.loads(invoke("status", "--port", url, "--json").stdout)
    assert (after["boot"], after["table_crc32"], after["state"]) == ("NONE", None, "IDLE")
    assert "saved table: none" in invoke("status", "--port", url).stdout


def test_run_autorun_saves_then_plays(url, sims):
    result = invoke("run", "--phase", "T/2", "--autorun", "--cycles", "1", "--port", url, "--json")
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert out["autorun"] is True and out["cycles"] == 1
    assert out["simulated_mm"] == pytest.approx(58.0, rel=0.02)
    (sim,) = sims()
    sent = requests(sim)
    assert sent.index(Msg.SAVE) < sent.index(Msg.START)
    text = invoke("run", "--phase", "T/2", "--autorun", "--port", url).stdout
    assert "saved: CRC-32 " in text and "plays 1 cycle at every power-up" in text
    st = json.loads(invoke("status", "--port", url, "--json").stdout)
    assert st["boot"] == "AUTORUN" and st["autorun"] is True


def test_an_autorun_board_plays_from_home_untethered(url, sims):
    assert invoke("save", "--phase", "T/2", "--autorun", "--cycles", "1", "--port", url).exit_code == 0
    port = __import__("tests.support.simboard", fromlist=["open_sim"]).open_sim(url.split("?", 1)[1], boot=False)
    port.sleep(20.0)
    t = build.build_table(Gait("cosine-line"), calibration.DEFAULT)
    pulses = port.pulses()
    assert np.array_equal(pulses, build.predicted_pulses(t, len(pulses), cycles=1))
    assert port.board.player.state == State.HOLD
    assert port.simulated_feet()[1] == pytest.approx(58.0, rel=0.03)


def test_status_names_faults_in_words():
    from snailctl.cli import render as cli_text
    fields = dict(state=0, faults=int(Fault.WATCHDOG | Fault.CLAMPED) | 0x80, cycles_done=0, frame_in_cycle=0,
                  ch0_ticks=0, ch1_ticks=0, frames_ok=1, crc_errors=0, resyncs=0, duplicates=0, table_crc32=0,
                  saved_crc32=0x12345678, autorun=0, boot=9, imu=0, slip_events=0,
                  slip_um=0, port="x")
    text = cli_text.status(fields)
    assert ("faults: CLAMPED (a pulse was clamped to the table's limits since the last start), "
            "WATCHDOG (the device restarted after its watchdog fired), unknown bits 0x80") in text
    assert "saved table: CRC-32 12345678, loaded at power-up, not played" in text
    assert "last power-up: unknown boot code 9" in text


def test_an_underrun_is_a_fault_named_in_words_and_in_json():
    from snailctl.cli import json_out, render as cli_text
    fields = dict(state=2, faults=int(Fault.UNDERRUN), cycles_done=0, frame_in_cycle=0, ch0_ticks=3000,
                  ch1_ticks=3000, frames_ok=1, crc_errors=0, resyncs=0, duplicates=0, table_crc32=0, saved_crc32=0,
                  autorun=0, boot=0, imu=0, slip_events=0, slip_um=0, port="x")
    assert Fault.UNDERRUN == 1 << 3
    assert ("faults: UNDERRUN (a frame was not computed in time and the last frame's pulses repeated)"
            in cli_text.status(fields))
    assert json_out.status(fields)["faults"] == ["UNDERRUN"]


def test_a_reset_during_an_autorun_run_is_noticed_though_the_same_table_reloads(url, sims, monkeypatch):
    from snailctl.urlhandler.protocol_snailsim import Serial as SnailsimSerial
    sleep, calls = SnailsimSerial.sleep, []

    def sleep_then_reset(self, seconds):
        sleep(self, seconds)
        calls.append(seconds)
        if len(calls) == 3:        # a brown-out: the board reboots into its autorun table
            self.board.power_off(keep_pending=True)
            self.board._watchdog_reset(self.board.now_ns)
    monkeypatch.setattr(SnailsimSerial, "sleep", sleep_then_reset)
    result = invoke("run", "--autorun", "--port", url)
    assert result.exit_code == 1
    assert result.stderr.splitlines()[-1] == f"Error: the board on {url} reset during the run (servo power dip?)."
    (sim,) = sims()
    assert sim.board.link.dispatcher.table_crc32 == build.build_table(Gait("cosine-line"), calibration.DEFAULT).crc32
