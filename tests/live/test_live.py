"""The rig live: two processes word by word, against the engine's own run.

Each test starts a plant process (about two seconds); they are marked slow.
"""

import dataclasses
import json
import os
import pickle
import signal
import threading
import time

import numpy as np
import pytest
from typer.testing import CliRunner

from hydroservo.cli import app
from hydroservo.computer import safety
from hydroservo.live.computer import PLANT_TIMEOUT_S, run_live
from hydroservo.live.scenarios import live_setup
from hydroservo.sim.faults import Fault, Feel2Controller
from hydroservo.sim.simulate import Scenario

pytestmark = pytest.mark.slow


def same_bits(a, b):
    """Equal bit for bit (signed zeros and NaNs included)."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.fixture(scope="module")
def collision():
    setup = live_setup("collision", duration_s=0.4)
    return setup, setup.scenario_object().simulate()


def test_unpaced_two_process_collision_is_the_engines_trace_bit_for_bit(collision):
    setup, engine = collision
    live = run_live(setup, pace=False)
    assert live.status == "completed" and live.pacing["missed"] == 0
    assert live.safety["fault"] == "none"
    assert engine.in_contact().any()  # the run collides: contact is part of what is compared
    assert same_bits(live.simulation.z, engine.z)
    assert np.array_equal(live.simulation.mode, engine.mode)
    # the D/A word the plant applied is the one FEEL wrote in the engine, each update
    thc = live.simulation.state("thc")
    assert same_bits(thc, engine.state("thc"))


def test_missed_updates_are_the_only_difference(collision):
    setup, engine = collision
    miss = {300, 301}
    live = run_live(setup, pace=False, missed=miss)
    assert live.missed_updates == sorted(miss)
    z = live.simulation.z
    assert same_bits(z[:300], engine.z[:300])  # identical until the first missed update
    assert not same_bits(z, engine.z)  # FEEL skipped two cycles: the run differs after
    # the latch held its word through the missed updates
    thc = live.simulation.state("thc")
    assert thc[300] == thc[301] == thc[299]
    # a paced run is its missed updates: replayed without the clock, the same bits
    paced = run_live(setup, pace=True)
    replay = run_live(setup, pace=False, missed=set(paced.missed_updates))
    assert same_bits(paced.simulation.z, replay.simulation.z)
    assert paced.pacing["missed"] == len(paced.missed_updates)
    if not paced.missed_updates:
        assert same_bits(paced.simulation.z, engine.z)


@pytest.mark.parametrize("how", ["dies", "stops answering"])
def test_a_plant_that_dies_or_stops_trips_the_watchdog_and_nothing_hangs(how):
    setup = live_setup("collision", duration_s=5.0)
    procs, killed = [], []

    def kill_soon(proc):
        procs.append(proc)
        killed.append(time.monotonic() + 0.1)
        sig = signal.SIGKILL if how == "dies" else signal.SIGSTOP
        threading.Timer(0.1, os.kill, (proc.pid, sig)).start()

    try:
        live = run_live(setup, pace=True, on_start=kill_soon)
    finally:
        for p in procs:  # a stopped plant: let it go on and end (it is killed after 5 s)
            if p.poll() is None:
                os.kill(p.pid, signal.SIGCONT)
    took = time.monotonic() - killed[0]
    assert "stopped answering" in live.status
    assert live.safety["fault"] == "watchdog"
    assert live.safety["stop_category"] == safety.STOP_0
    assert took < 2.0  # the run's 5 s were not waited out, nor a word that never came
    assert live.pacing["updates"] < 0.5 * (setup.n_steps + 1)
    assert all(p.poll() is not None for p in procs)
    assert PLANT_TIMEOUT_S < 1.0


def test_the_command_prints_the_pacing_and_metrics_json(tmp_path):
    out = tmp_path / "live.csv"
    r = CliRunner().invoke(app, ["live", "--scenario", "touch", "--duration-s", "0.2",
                                 "--no-pace", "--json", "--csv", str(out)])
    assert r.exit_code == 0, r.output
    got = json.loads(r.stdout)
    assert set(got["pacing"]) >= {"updates", "missed", "lateness_us", "round_trip_us"}
    assert set(got["pacing"]["lateness_us"]) == {"p50", "p99", "p999", "max"}
    assert set(got["pacing"]["round_trip_us"]) == {"p50", "p99", "max"}
    assert got["pacing"]["updates"] == 401 and got["pacing"]["missed"] == 0
    assert got["metrics"]["status"] == "completed"
    assert out.read_text().splitlines()[0].startswith("t_s,angle_rad,force_lb")


@pytest.mark.parametrize("args, message", [
    (["--scenario", "nope"], "unknown scenario 'nope'"),
    (["--set", "FG=-1"], "'FG' = -1.0: must be from 0 to 10"),
    (["--set", "fault=melted"], "fault = 'melted': the faults are"),
])
def test_bad_input_is_refused_with_its_message(args, message):
    r = CliRunner().invoke(app, ["live", *args])
    assert r.exit_code == 2
    assert message in r.output


def test_the_fault_scenario_is_the_engines_feel2_with_its_safety_layer_bit_for_bit():
    """The reading lost in contact: the safety layer's jump check holds the command; and the
    engine's own model of that fault (FEEL2 with its switches off, which is FEEL, with the
    safety layer and the A/D reading 0) gives the live run's trace bit for bit."""
    setup = live_setup("fault", duration_s=1.0)  # the A/D reads 0 from 0.4 s, in contact
    live = run_live(setup, pace=False)
    assert live.status == "completed"
    assert live.counts[setup.fault_update:].max() == 0
    assert live.safety["fault"] == "jump"  # the reading fell by more than jump_lb at once
    assert live.safety["tripped_at_update"] == setup.fault_update + 1  # (counted from 1)
    assert live.safety["stop_category"] == safety.STOP_1
    thc = live.simulation.state("thc")
    assert np.all(thc[setup.fault_update + 1:] == thc[setup.fault_update + 1])  # held
    sc = setup.scenario_object()
    c = sc.controller
    ctrl = Feel2Controller(c.interface, c.memory, seed=c.seed,
                           safety=safety.SafetyConfig(interface=c.interface),
                           fault=Fault("A/D zero", at_s=setup.fault_at_s))
    engine = Scenario(sc.model, sc.t_end, None, sc.z0, sc.schedule, ctrl).simulate()
    assert same_bits(live.simulation.z, engine.z)
    assert np.array_equal(live.simulation.mode, engine.mode)


@pytest.mark.parametrize("computer, sets", [
    ("feel2", {"force_setpoint_lb": 1.0}),  # FEEL2's linear law on F - 1 lbf
    ("twin", {}),  # FEEL2 with all loops in software, driving the valve
])
def test_unpaced_feel2_and_the_twin_are_the_engines_feel2_bit_for_bit(computer, sets):
    """Each live computer against the engine's FEEL2 branch (CONTROLLER_FEEL2) with the same
    safety layer and A/D fault: the collision, then the force A/D reading 0 in contact,
    which the jump check stops (the twin nulls its valve: category 0, the relay dumps)."""
    setup = live_setup("fault", sets=sets, duration_s=1.0, computer=computer)
    engine = setup.scenario_object().simulate()
    seen = []  # the progress the command's bar draws: updates done, from 0 to all
    live = run_live(setup, pace=False, progress=seen.append)
    assert live.status == "completed" and live.pacing["missed"] == 0
    assert seen[0] == 0 and seen[-1] == setup.n_steps + 1 and seen == sorted(seen)
    assert engine.in_contact().any()
    assert live.safety["fault"] == "jump"
    assert live.safety["tripped_at_update"] == setup.fault_update + 1
    assert same_bits(live.simulation.z, engine.z)
    assert np.array_equal(live.simulation.mode, engine.mode)
    trip = setup.fault_update
    if computer == "twin":
        assert live.safety["stop_category"] == safety.STOP_0
        assert np.all(live.simulation.state("i_da")[trip:] == 0.0)  # the valve nulled
        assert live.simulation.state("dP")[trip] == 0.0  # the lines dumped at the stop
    else:
        assert live.safety["stop_category"] == safety.STOP_1
        # FEEL2's setpoint acts: the run is not FEEL's
        feel_run = live_setup("fault", duration_s=1.0).scenario_object().simulate()
        assert not np.array_equal(feel_run.z[:trip], live.simulation.z[:trip])


def test_a_plant_parameter_changed_while_running_takes_effect_and_its_misses_are_reported(
        tmp_path):
    """The barrier's stiffness KC lowered by a tenth mid-collision (the reading's step, 1.4
    lbf, stays below the safety layer's jump limit): the contact's limit cycle moves to the
    one a run with the new KC from the start computes, with the same missed updates, to
    within an A/D count of force over KC; the old KC's lies further off. (With the same
    misses: a loaded machine misses updates late in the run too, and each one moves the
    cycle.) The paced run's misses (the plant rebuilds its model between two updates:
    milliseconds, slots of 0.5 ms) are all reported: the run replayed unpaced with them
    and the same change is the paced run bit for bit."""
    base = {"watchdog_misses": 10**6}
    old = live_setup("collision", sets=base, duration_s=1.0)
    new = live_setup("collision", sets={**base, "KC": 0.9 * old.params.KC}, duration_s=1.0)
    path = tmp_path / "new.pickle"
    path.write_bytes(pickle.dumps(new))
    change = 800  # 0.4 s: in contact, settled
    # the engine with the new KC from the start; building it fills the disk caches the
    # plant's rebuild reads, as the server's check of a change does (else the rebuild
    # takes longer than the plant may stay silent)
    new.scenario_object().simulate()

    def control(k):
        return ("plant", str(path)) if k == change else None

    paced = run_live(old, pace=True, control=control)
    assert paced.swaps == [change] and paced.status == "completed"
    assert paced.safety["fault"] == "none"
    late = slice(-400, None)  # the last 0.2 s
    band = lambda th: np.array([th[late].min(), th[late].max()])  # noqa: E731
    got = band(paced.signal("th"))
    misses = set(paced.missed_updates)  # never empty: the rebuild's (asserted below)
    want = band(run_live(new, pace=False, missed=misses).signal("th"))
    before = band(run_live(old, pace=False, missed=misses).signal("th"))
    tol = old.interface.lb_per_count / new.params.KC
    assert np.all(np.abs(got - want) < tol), (got, want, tol)
    assert np.all(np.abs(before - want) > 2 * tol)
    assert paced.pacing["missed"] == len(paced.missed_updates)
    assert any(change < k <= change + 40 for k in paced.missed_updates)  # the rebuild's
    replay = run_live(old, pace=False, missed=misses, control=control)
    assert same_bits(paced.simulation.z, replay.simulation.z)
    assert same_bits(paced.signal("F"), replay.signal("F"))


def test_a_paced_run_on_a_terminal_shows_its_progress_on_stderr_only():
    """``hydroservo live`` with stderr a terminal (a pseudo-terminal here) draws the one
    progress bar there; stdout keeps to its JSON."""
    import pty
    import subprocess
    import sys

    leader, follower = pty.openpty()
    drawn = []

    def read_terminal():  # as it comes: a full terminal buffer would block the bar
        while True:
            try:
                chunk = os.read(leader, 65536)
            except OSError:  # the terminal's other end closed: all read
                return
            if not chunk:
                return
            drawn.append(chunk)

    reader = threading.Thread(target=read_terminal, daemon=True)
    reader.start()
    try:
        proc = subprocess.run([sys.executable, "-m", "hydroservo", "live", "--duration-s",
                               "0.3", "--json", "--set", "watchdog_misses=1000000"],
                              stdout=subprocess.PIPE, stderr=follower,
                              env={**os.environ, "COLUMNS": "80"}, timeout=120)
    finally:
        os.close(follower)
        reader.join(5)
        os.close(leader)
    assert proc.returncode == 0
    got = json.loads(proc.stdout)  # nothing but the JSON on stdout
    assert got["pacing"]["paced"] and got["pacing"]["updates"] == 601
    text = b"".join(drawn).decode(errors="replace")
    assert "live collision (feel)" in text and "/601" in text


@pytest.mark.parametrize("computer, fault, every", [
    ("feel2", "dropped updates", 3),  # every third update from 0.5 s: never 3 in a row
    ("twin", "computer stall", 1),  # none from 0.5 s: the watchdog nulls the valve
])
def test_missed_updates_are_the_engines_dropped_updates_and_stall_bit_for_bit(
        computer, fault, every):
    """The live computer's handling of a missed update (FEEL2 does not run, the latch
    holds, the safety layer's watchdog counts) is the engine's model of a computer that
    skips those updates (the fault campaign's "dropped updates" and "computer stall"):
    the same run bit for bit, the watchdog tripping at the same update."""
    setup = live_setup("collision", duration_s=0.8, computer=computer)
    sc = setup.scenario_object()
    ctrl = dataclasses.replace(sc.controller, fault=Fault(fault, 0.5, every=every))
    engine = Scenario(sc.model, sc.t_end, None, sc.z0, sc.schedule, ctrl).simulate()
    k0 = ctrl.fault_step()
    live = run_live(setup, pace=False, missed=set(range(k0, setup.n_steps + 1, every)))
    assert same_bits(live.simulation.z, engine.z)
    assert np.array_equal(live.simulation.mode, engine.mode)
    if every == 1:
        assert live.safety["fault"] == "watchdog" and live.safety["stop_category"] == 0
        misses = setup.safety_config().watchdog_misses
        assert live.safety["tripped_at_update"] == k0 + misses  # (counted from 1)
        assert np.all(live.simulation.state("i_da")[k0 + misses - 1:] == 0.0)
    else:
        assert live.safety["fault"] == "none"
