"""The browser rig's server without a browser: its websocket's answers, its stops.

A run starts a session process and a plant process (seconds); marked slow.
"""

import os
import signal
import socket
import time

import pytest
from typer.testing import CliRunner

from hydroservo.cli import app

pytest.importorskip("fastapi", reason="the live extra (fastapi) is not installed")
pytest.importorskip("httpx", reason="starlette's test client needs httpx")

from fastapi.testclient import TestClient  # noqa: E402

from hydroservo.live.server import Rig, create_app  # noqa: E402

pytestmark = pytest.mark.slow


def cli_message(args):
    r = CliRunner().invoke(app, ["live", *args])
    assert r.exit_code == 2
    return r.output.strip().removeprefix("error: ")


def receive_until(ws, kind, limit=400):
    seen = []
    for _ in range(limit):
        msg = ws.receive_json()
        seen.append(msg)
        if msg["type"] == kind:
            return msg, seen
    raise AssertionError(f"no {kind!r} message in {[m['type'] for m in seen]}")


@pytest.mark.parametrize("request_, args", [
    ({"scenario": "nope"}, ["--scenario", "nope"]),
    ({"scenario": "collision", "FG": -1}, ["--set", "FG=-1"]),
    ({"scenario": "collision", "sets": {"rate": 99}}, ["--set", "rate=99"]),
    ({"scenario": "collision", "computer": "pdp11"}, ["--computer", "pdp11"]),
    ({"scenario": "collision", "duration_s": 70}, ["--duration-s", "70"]),
    ({"scenario": "collision", "computer": "twin", "sets": {"update_hz": 2000}},
     ["--computer", "twin", "--set", "update_hz=2000"]),
])
def test_bad_start_requests_get_the_command_lines_message(request_, args):
    with TestClient(create_app()) as client, client.websocket_connect("/ws") as ws:
        ws.send_json({"type": "start", **request_})
        msg = ws.receive_json()
    assert msg["type"] == "error"
    assert msg["message"] == cli_message(args)


def test_a_dead_plant_is_reported_on_the_socket_and_a_closed_page_stops_the_run():
    rig = Rig()
    with TestClient(create_app(rig)) as client:
        with client.websocket_connect("/ws") as ws:
            ws.send_json({"type": "start", "scenario": "collision", "duration_s": 30})
            started, _ = receive_until(ws, "started")
            assert started["steady_force_expected_lb"] > 0
            plant, _ = receive_until(ws, "plant")
            receive_until(ws, "data")
            # a gain out of range while it runs: the same message as at the start
            ws.send_json({"type": "set", "FG": 99})
            err, _ = receive_until(ws, "error")
            assert err["message"] == cli_message(["--set", "FG=99"])
            # new plant parameters while it runs: checked as the CLI checks them, then the
            # plant takes them between two updates
            ws.send_json({"type": "set", "sets": {"PG": -5}})
            err, _ = receive_until(ws, "error")
            assert err["message"] == cli_message(["--set", "PG=-5"])
            ws.send_json({"type": "set", "sets": {"PG": 20}})
            receive_until(ws, "plant_sent")
            changed, _ = receive_until(ws, "plant_changed")
            os.kill(plant["pid"], signal.SIGKILL)
            stopped, _ = receive_until(ws, "stopped", limit=2000)
            assert "stopped answering" in stopped["metrics"]["status"]
            assert stopped["metrics"]["safety"]["fault"] == "watchdog"
            assert stopped["metrics"]["plant_changed_at_updates"] == [changed["update"]]
            # a second run, then the page goes away mid-run
            ws.send_json({"type": "start", "scenario": "step", "duration_s": 30})
            receive_until(ws, "plant")
            session = rig.session
        deadline = time.monotonic() + 30
        while session.process.is_alive() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not session.process.is_alive()
        assert not client.get("/api/status").json()["running"]
        assert client.get("/api/trace.csv").status_code == 200


def test_a_port_in_use_is_refused_with_its_number():
    holder = socket.socket()
    holder.bind(("127.0.0.1", 0))
    holder.listen()
    port = holder.getsockname()[1]
    try:
        r = CliRunner().invoke(app, ["serve", "--port", str(port)])
    finally:
        holder.close()
    assert r.exit_code == 2
    assert f"port {port} on 127.0.0.1 is in use" in r.output


def test_the_twins_loop_gains_are_not_taken_as_plant_parameters_while_running():
    """With the twin, PG and TG are FEEL2's words: a change while running is refused with
    the reason, not sent to a plant that has no such term (it would change nothing)."""
    from types import SimpleNamespace

    from hydroservo.errors import HydroservoError
    from hydroservo.live.scenarios import live_setup

    rig, sent = Rig(), []
    rig.session = SimpleNamespace(running=True, send=sent.append,
                                  setup=live_setup("collision", computer="twin"))
    with pytest.raises(HydroservoError, match="PG, TG are the computer's words"):
        rig.change_plant({"TG": 3, "PG": 20})
    assert not sent
