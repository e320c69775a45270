"""The browser rig in a real browser: Debian's chromium driven by Playwright.

Load the page, start a collision, see the force rise to the engine's value, change FG while
it runs and see the steady force move to rate/FG, stop, download the trace. A screenshot of
each state is kept in ``tests-artifacts/live`` (or ``$HYDROSERVO_ARTIFACTS/live``).
"""

import contextlib
import json
import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from hydroservo.live.scenarios import live_setup

CHROMIUM = Path("/usr/bin/chromium")
if not CHROMIUM.exists():
    pytest.skip("no /usr/bin/chromium (apt-get install chromium): the browser tests skip",
                allow_module_level=True)
pytest.importorskip("playwright.sync_api", reason="playwright is not installed (the test "
                    "extra)")
pytest.importorskip("uvicorn", reason="the live extra (uvicorn) is not installed")

from playwright.sync_api import TimeoutError as PlaywrightTimeout  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402

pytestmark = pytest.mark.slow
ARTIFACTS = Path(os.environ.get("HYDROSERVO_ARTIFACTS",
                                Path(__file__).resolve().parents[2] / "tests-artifacts")) / "live"
FIRST_FG, SECOND_FG = 0.0096, 0.0048  # shifts 2 and 3: each settles within a second


def status(url):
    with urllib.request.urlopen(url + "api/status", timeout=10) as r:
        return json.loads(r.read())


@pytest.fixture(scope="module")
def server():
    """``hydroservo serve`` in a process of its own, as a user starts it."""
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    sock.close()
    proc = subprocess.Popen([sys.executable, "-m", "hydroservo", "serve", "--port", str(port)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            break
        except OSError:
            time.sleep(0.1)
    assert proc.poll() is None, proc.stderr.read().decode()
    yield f"http://127.0.0.1:{port}/"
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def test_the_page_runs_a_collision_takes_a_new_fg_stops_and_saves(server):
    url = server
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    setup = live_setup("collision", sets={"FG": FIRST_FG}, duration_s=1.5)
    engine = setup.scenario_object().simulate()
    engine_force = float(engine.output("F")[-1])  # settled at 1.5 s (shift 2)
    second = live_setup("collision", sets={"FG": SECOND_FG}, duration_s=0.1)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), headless=True,
                                     args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        page.goto(url)
        page.wait_for_function("document.querySelectorAll('#scenario option').length > 0",
                               polling=100)
        page.screenshot(path=ARTIFACTS / "1-loaded.png", timeout=90_000)

        page.select_option("#scenario", "collision")
        page.fill("#fg", str(FIRST_FG))
        # stopped by the test; the longest FEEL holds its rate for (a loaded machine's
        # screenshots took 30 s and a 60 s run ran out before the FG step)
        page.fill("#duration", "65")
        # The shared test machine stalls for milliseconds now and then; the watchdog's
        # 3 missed updates would hold the arm (its own tests are in test_live.py).
        page.fill("#sets", "watchdog_misses=100000")
        page.click("#start")
        page.wait_for_function("window.rig.contact && window.rig.t > 1.5", timeout=30_000,
                               polling=100)
        # A loaded machine misses an update now and then (each reported; FEEL skips it) and
        # the force dips for a moment: wait for it to be back at the engine's value (up to
        # 40 s of the 65 s run: in CI the other test process compiles the engine for
        # minutes, and once the force was still low after 20 s).
        with contextlib.suppress(PlaywrightTimeout):
            page.wait_for_function(f"Math.abs(window.rig.force - {engine_force!r}) < 0.25",
                                   timeout=40_000, polling=50)
        force = page.evaluate("window.rig.force")
        page.screenshot(path=ARTIFACTS / "2-in-contact.png", timeout=90_000)
        assert abs(force - engine_force) < 0.25, (force, engine_force)

        page.fill("#fg", str(SECOND_FG))
        page.click("#setfg")
        expected = second.steady_force_lb(second.interface.force_shift)
        try:
            page.wait_for_function(f"Math.abs(window.rig.steady - {expected}) < 1e-9",
                                   timeout=10_000, polling=100)
        except Exception:
            page.screenshot(path=ARTIFACTS / "failed.png", timeout=90_000)
            seen = page.evaluate("[window.rig.steady, window.rig.messages.slice(-5), "
                                 "document.getElementById('error').textContent]")
            raise AssertionError(f"no new steady force on the page: {seen}") from None
        t_change = page.evaluate("window.rig.t")
        page.wait_for_function(f"window.rig.t > {t_change + 1.2}", timeout=30_000, polling=100)
        with contextlib.suppress(PlaywrightTimeout):  # past a dip of a missed update
            page.wait_for_function(f"Math.abs(window.rig.force - {expected!r}) < "
                                   f"{0.05 * expected!r}", timeout=20_000, polling=50)
        force = page.evaluate("window.rig.force")
        page.screenshot(path=ARTIFACTS / "3-fg-changed.png", timeout=90_000)
        assert abs(force - expected) < 0.05 * expected, (force, expected)

        page.click("#stop")
        page.wait_for_function("window.rig.summary !== undefined", timeout=20_000, polling=100)
        assert page.evaluate("window.rig.status") == "stopped"
        page.screenshot(path=ARTIFACTS / "4-stopped.png", timeout=90_000)
        with page.expect_download() as got:
            page.click("#savecsv")
        path = ARTIFACTS / "live.csv"
        got.value.save_as(path)

        # the page goes away mid-run: the run stops, its processes end
        page.click("#start")
        page.wait_for_function("window.rig.status.startsWith('running')", timeout=60_000,
                               polling=100)
        page.close()
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and status(url)["running"]:
            time.sleep(0.2)
        assert not status(url)["running"]
        browser.close()
    rows = np.genfromtxt(path, delimiter=",", names=True)
    assert rows.dtype.names[:3] == ("t_s", "angle_rad", "force_lb")
    assert len(rows) > 2 * 2000 and np.all(np.diff(rows["t_s"]) > 0)
