"""The computer's process: FEEL or FEEL2 and the safety layer on the words, paced.

:class:`FeelComputer` is one update of the PDP-9's side: the A/D buffer word READ sees,
one FEEL cycle (:func:`hydroservo.computer.feel.feel_cycle`), then
:func:`hydroservo.computer.safety.safety_update`, whose watchdog counts the updates the
program did not complete (``docs/safety.md``): a missed update leaves the D/A latch on
its last word. :class:`Feel2Computer` is the same for FEEL2, over the analog servo or with
all loops in software (the twin), in the order and the words of the engine's FEEL2 branch
(:func:`hydroservo.sim.faults.feel2_engine_update`, whose plant's part is the plant
process's). :func:`run_live` starts the plant's process, paces the updates and returns a
:class:`LiveResult`.
"""

from __future__ import annotations

import gc
import json
import os
import pickle
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..computer import feel, feel2, safety
from ..computer.interface import adrb_word
from ..computer.pdp9 import negate, tad
from ..computer.scaling import physical_fg
from ..errors import HydroservoError
from ..sim.simulate import Simulation
from . import words
from .clock import make_realtime, percentiles_us, restore_normal, sleep_until_ns, spin_until_ns
from .scenarios import LiveSetup

__all__ = ["Feel2Computer", "FeelComputer", "LiveResult", "PLANT_TIMEOUT_S",
           "STARTUP_TIMEOUT_S", "make_computer", "run_live"]

#: No A/D word for this long: the plant has stopped answering, and the run ends (the
#: watchdog has tripped long before, after ``watchdog_misses`` missed updates).
PLANT_TIMEOUT_S = 0.1
#: The same without pacing, where the computer itself may wait on a loaded machine.
UNPACED_TIMEOUT_S = 2.0
#: The plant's process builds its model and loads the compiled engine before its first
#: word (a cold numba cache compiles it: about a minute).
STARTUP_TIMEOUT_S = 180.0
#: Sleep to this margin before a deadline, then spin.
SPIN_NS = 50_000


class FeelComputer:
    """FEEL behind the A/D and D/A, with the safety layer (its defaults).

    Parameters
    ----------
    setup : LiveSetup
    """

    def __init__(self, setup: LiveSetup):
        self.scenario = setup.scenario_object()
        c = self.scenario.controller
        self.mem, self.io = c.started()
        i = c.interface
        self.iface = i
        self.switches = c.switches
        self.force_shift = i.force_shift
        self.safety_config = safety.SafetyConfig(interface=i,
                                                 watchdog_misses=setup.watchdog_misses)
        self.cfg = self.safety_config.cfg()
        self.state = safety.initial_safety_state()
        self.warm_up()

    def warm_up(self) -> None:
        """One update on copies: numba loads FEEL's and the safety layer's compiled code
        at their first call (tens of ms), not in the first update."""
        i = self.iface
        mem, io, state = self.mem.copy(), self.io.copy(), self.state.copy()
        feel.feel_cycle(mem, io, adrb_word(0, i.read_shift), self.switches, self.force_shift,
                        i.read_shift, i.shftp)
        safety.safety_update(state, self.cfg, True, 0, True, int(io[feel.IO_DA2]))

    #: The safety relay has nulled the valve (FEEL drives only the position command: never).
    valve_off = False

    def update(self, count: int, finite: bool, ran: bool, position: int = 0,
               tach: int = 0) -> int:
        """One update: the D/A word the latch holds after it.

        ``ran`` False: the program missed this update (the watchdog counts it; FEEL does
        not run; the latch keeps its word). A stop of category 1 or 2 sets FEEL's rate
        limit LIMITR to 0, as in the engine (:mod:`hydroservo.sim.faults`). FEEL reads
        no position or tach A/D.
        """
        i = self.iface
        adrb = da = 0
        if ran:
            adrb = adrb_word(count, i.read_shift)
            feel.feel_cycle(self.mem, self.io, adrb, self.switches, self.force_shift,
                            i.read_shift, i.shftp)
            da = int(self.io[feel.IO_DA2])
        word, _ = safety.safety_update(self.state, self.cfg, ran, adrb, finite, da)
        category = self.state[safety.S_CATEGORY]
        if category >= 0 and category != safety.STOP_0:
            self.mem[feel.LIMITR] = 0
        return int(word)

    def safety_status(self) -> dict:
        """The safety layer's verdict: the first fault, its update and stop category."""
        s = self.state
        code = int(s[safety.S_FAULT])
        return {"fault": safety.FAULT_NAMES[code],
                "tripped_at_update": int(s[safety.S_TRIP_UPDATE]) if code else None,
                "stop_category": int(s[safety.S_CATEGORY]) if code else None}


class Feel2Computer(FeelComputer):
    """FEEL2 behind the A/Ds and the D/A, with its safety layer: the computer's part of
    :func:`hydroservo.sim.faults.feel2_engine_update`, step for step.

    Its memory, table and safety configuration are those the engine packs
    (:meth:`~hydroservo.sim.faults.Feel2Controller.engine_arrays`) for the setup's
    scenario. With the loops in software (the twin) it reads the position and tach counts
    too, makes the motion checks, writes the valve word (D/A channel 5) and says when the
    safety layer nulls the valve (:attr:`valve_off`: the plant's relay dumps the supply).

    Parameters
    ----------
    setup : LiveSetup
    """

    def __init__(self, setup: LiveSetup):
        self.scenario = setup.scenario_object()
        c = self.scenario.controller
        self.iface = c.interface
        self.switches = c.switches
        self.force_shift = c.interface.force_shift
        self.loops = c.successor.software_loops
        self.mem, io_feel = c.started()
        self.ext = c.successor.ext()
        self.io = feel2.initial_io()
        self.io[:feel.IO_SIZE] = io_feel
        self.safety_config = c.safety
        self.cfg = c.safety.cfg()
        self.state = safety.initial_safety_state()
        self.valve_off = False
        self.warm_up()

    def warm_up(self) -> None:
        """One update on copies (numba loads the compiled code at its first call)."""
        i = self.iface
        mem, ext, io, state = self.mem.copy(), self.ext.copy(), self.io.copy(), self.state.copy()
        w = adrb_word(0, i.read_shift)
        feel2.feel2_cycle(mem, ext, io, w, w, w, self.switches, self.force_shift,
                          i.read_shift, i.shftp, True)
        safety.motion_check(state, self.cfg, tad(mem[feel.UPCOM], negate(ext[feel2.POS])),
                            ext[feel2.TACH])  # tad and negate too: 4 ms at update 0 else
        safety.safety_update(state, self.cfg, True, w, True, io[feel.IO_DA2])

    def update(self, count: int, finite: bool, ran: bool, position: int = 0,
               tach: int = 0) -> int:
        """One update: the D/A word the latch holds after it (the position command, or
        with the loops in software the valve word); :attr:`valve_off` after it.

        ``ran`` False: missed (FEEL2 does not run, the latch keeps its word, the watchdog
        counts it). A stop of category 1 or 2 sets LIMITR to 0; a nulled valve (category
        0) sets :attr:`valve_off`, as the engine's FEEL2 branch does.
        """
        i = self.iface
        adrb = adrb_word(count, i.read_shift)
        if ran:
            pos_w = tach_w = 0
            if self.loops:
                pos_w = adrb_word(position, feel.DEFAULT_READ_SHIFT)
                tach_w = adrb_word(tach, feel.DEFAULT_READ_SHIFT)
            feel2.feel2_cycle(self.mem, self.ext, self.io, adrb, pos_w, tach_w, self.switches,
                              self.force_shift, i.read_shift, i.shftp, True)
            if self.loops:
                safety.motion_check(self.state, self.cfg,
                                    tad(self.mem[feel.UPCOM], negate(self.ext[feel2.POS])),
                                    self.ext[feel2.TACH])
        word, valve_on = safety.safety_update(self.state, self.cfg, ran, adrb, finite,
                                              self.io[feel.IO_DA2])
        category = self.state[safety.S_CATEGORY]
        if category >= 0 and category != safety.STOP_0:
            self.mem[feel.LIMITR] = 0
        if self.loops:
            self.valve_off = valve_on == 0
            return int(self.io[feel2.IO_DA5])
        return int(word)


def make_computer(setup: LiveSetup) -> FeelComputer:
    """The setup's computer: :class:`FeelComputer` or :class:`Feel2Computer`."""
    return FeelComputer(setup) if setup.computer == "feel" else Feel2Computer(setup)


@dataclass
class LiveResult:
    """What :func:`run_live` returns.

    Attributes
    ----------
    setup : LiveSetup
    simulation : Simulation
        The plant's record: ``z`` and the mode at each update (after its D/A write), as
        :func:`hydroservo.simulate` records them.
    counts, words : numpy.ndarray
        The A/D count the plant sent and the D/A word it applied, each update.
    ran : numpy.ndarray
        Whether the program ran each update the computer went through (False: missed, the
        latch held); the plant's record may be shorter (a plant killed keeps none).
    pacing : dict
        ``updates``, ``missed``, ``lateness_us``, ``round_trip_us``, ``paced``, ``realtime``.
    status : str
        ``"completed"``, ``"stopped"`` or what ended the run (the plant stopped answering,
        diverged).
    safety : dict
        :meth:`FeelComputer.safety_status`.
    force_shifts : list
        ``(update, shift)``: FEEL's force shift from each update on (changed while
        running).
    swaps : list
        The updates from which the plant has new parameters (changed while running: sent
        before the update's D/A word, taken by the plant before it writes it).
    changed_models : list
        ``(update, model)``: the model the plant took at each swap (its outputs, e.g. the
        force row, hold from that update on: :meth:`signal`).
    """

    setup: LiveSetup
    simulation: Simulation
    counts: np.ndarray
    words: np.ndarray
    ran: np.ndarray
    pacing: dict
    status: str
    safety: dict
    force_shifts: list = field(default_factory=list)
    swaps: list = field(default_factory=list)
    changed_models: list = field(default_factory=list)

    def signal(self, name: str) -> np.ndarray:
        """A state, input or output of the record, each update by the model the plant ran
        then (a parameter changed while running changes the output rows from its update
        on)."""
        sim = self.simulation
        out = np.array(sim.signal(name), dtype=float)
        for k, model in self.changed_models:
            if k < len(sim.t):
                out[k:] = Simulation(model, sim.t[k:], sim.z[k:], sim.mode[k:]).signal(name)
        return out

    @property
    def missed_updates(self) -> list[int]:
        """The updates the program did not run."""
        return [int(k) for k in np.flatnonzero(~self.ran)]

    def metrics(self) -> dict:
        """Contact, forces and the angle from the plant's record; the safety verdict."""
        sim = self.simulation
        s = self.setup
        out = {"scenario": s.scenario, "params": s.params.name, "duration_s": s.duration_s,
               "updates_recorded": int(len(sim.t)), "status": self.status,
               "safety": self.safety, "missed_updates": self.missed_updates[:50],
               "plant_changed_at_updates": self.swaps}
        if len(sim.t) == 0:
            return out
        F, th = self.signal("F"), self.signal("th")
        contact = sim.in_contact()
        shift = self.force_shifts[-1][1] if self.force_shifts else s.interface.force_shift
        out.update({
            "contact_time_s": float(sim.t[np.argmax(contact)]) if contact.any() else None,
            "peak_force_lb": float(F.max()), "final_force_lb": float(F[-1]),
            "final_angle_rad": float(th[-1]),
            "fg_realised": physical_fg(s.interface, shift),
            "steady_force_expected_lb": s.steady_force_lb(shift) if s.barrier_rad else None,
        })
        return out

    def trace(self) -> dict[str, np.ndarray]:
        """The record as columns, as ``hydroservo run --csv`` writes them."""
        da = "i_da" if self.setup.computer == "twin" else "thc"
        cols = self.simulation.trace({"contact": "contact"})
        contact = cols.pop("contact")
        for column, name in (("angle_rad", "th"), ("force_lb", "F"),
                             ("load_pressure_psi", "dP"), ("valve_current_mA", "i"),
                             ("command_rad" if da == "thc" else "valve_command_mA", da)):
            cols[column] = self.signal(name)
        cols["contact"] = contact
        cols["ad_count"] = self.counts.astype(float)
        cols["program_ran"] = self.ran[:len(self.simulation.t)].astype(float)
        return cols


def _plant_command(config: dict) -> list[str]:
    return [sys.executable, "-m", "hydroservo.live.plant", json.dumps(config)]


def _receive(sock, buf, k, until_ns, heard):
    """The A/D message of update ``k`` or later, waiting until ``until_ns`` (None: none
    came). Older messages (updates given up as missed) are dropped, but they show the
    plant alive: ``heard[0]`` is the time the last A/D message of any update came."""
    while True:
        left = until_ns - time.monotonic_ns()
        if left <= 0:
            sock.setblocking(False)
        else:
            sock.settimeout(left * 1e-9)
        try:
            size = sock.recv_into(buf)
        except (TimeoutError, BlockingIOError):
            return None
        got = words.unpack_ad(memoryview(buf)[:size])
        if got is not None:
            heard[0] = time.monotonic_ns()
            if got[0] >= k:
                return got


def run_live(setup: LiveSetup, pace: bool = True, missed: set[int] | frozenset = frozenset(),
             control: Callable[[int], object] | None = None,
             telemetry: Callable[[int, tuple, int, float, int], None] | None = None,
             telemetry_every: int = 20, spin_ns: int = SPIN_NS,
             plant_timeout_s: float = PLANT_TIMEOUT_S,
             on_start: Callable[[subprocess.Popen], None] | None = None,
             progress: Callable[[int], None] | None = None) -> LiveResult:
    """Run the computer here and the plant in its own process, word by word.

    Parameters
    ----------
    setup : LiveSetup
    pace : bool
        Pace the updates to ``setup.interface.update_hz`` (False: as fast as the exchange
        goes; no update is then late or missed but those in ``missed``).
    missed : set of int
        Updates to treat as missed (a paced run's :attr:`LiveResult.missed_updates`
        replayed without pacing gives the paced run's record, bit for bit).
    control : callable, optional
        Called every update with the update's index before it runs; may return
        ``"stop"``, ``("force_shift", shift)`` to change FEEL's force shift from this
        update on (the page's FG), or ``("plant", path)``: the plant takes the servo of the
        pickled setup at ``path`` before this update's D/A word (:attr:`LiveResult.swaps`).
    telemetry : callable, optional
        Called every ``telemetry_every`` updates with ``(update, plant telemetry, D/A word,
        lateness_us, missed updates so far)``.
    on_start : callable, optional
        Called with the plant's process once it answers (tests stop or kill it).
    progress : callable, optional
        Called with the updates done: before the first, every twentieth of a second of
        updates after (right after the update's D/A word is sent) and at the end. It must
        be quick (the command's sets a shared counter that its bar's process draws).

    Returns
    -------
    LiveResult
    """
    period = int(round(1e9 / setup.interface.update_hz))
    n = setup.n_steps + 1
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    folder = tempfile.mkdtemp(prefix="hydroservo-live-")
    record = os.path.join(folder, "plant.npz")
    with open(os.path.join(folder, "setup.pickle"), "wb") as f:
        pickle.dump(setup, f)
    config = dict(setup=os.path.join(folder, "setup.pickle"),
                  computer_port=sock.getsockname()[1], record=record,
                  telemetry_every=telemetry_every)
    proc = subprocess.Popen(_plant_command(config), stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        computer = make_computer(setup)  # while the plant's process starts
    except BaseException:
        proc.kill()
        proc.wait()
        raise
    lateness = np.zeros(n, dtype=np.int64)
    round_trip = np.full(n, -1, dtype=np.int64)
    ran = np.zeros(n, dtype=bool)
    buf = bytearray(128)
    status = "completed"
    shifts = [(0, computer.force_shift)]
    plant_changes: list[int] = []
    plant_setups: list[str] = []
    try:
        sock.settimeout(0.2)
        started = time.monotonic()
        first = None
        while first is None:  # the plant's first A/D word, once it has built its model
            try:
                size, peer = sock.recvfrom_into(buf)
                first = words.unpack_ad(memoryview(buf)[:size])
            except TimeoutError:
                pass
            if proc.poll() is not None:
                err = proc.stderr.read().decode(errors="replace").strip().splitlines()
                raise HydroservoError("the plant's process ended before its first word"
                                      + (f": {err[-1]}" if err else ""))
            if time.monotonic() - started > STARTUP_TIMEOUT_S:
                raise HydroservoError(f"the plant's process gave no word in "
                                      f"{STARTUP_TIMEOUT_S:g} s")
        if on_start is not None:
            on_start(proc)
        if progress is not None:
            progress(0)
        realtime = make_realtime() if pace else {}
        pending = first
        heard = [time.monotonic_ns()]
        # Unpaced there is no deadline: a plant that has not answered in seconds is gone
        timeout_ns = int((plant_timeout_s if pace else UNPACED_TIMEOUT_S) * 1e9)
        gc.collect()
        gc.disable()  # a collection is milliseconds: a missed update
        t0 = time.monotonic_ns() + 20 * period  # a lead-in: the first wake-ups are slow
        heard[0] = t0  # the plant's silence counts from the first deadline
        sent_at = 0
        heard_k = 0
        n_missed = 0
        every = max(1, int(setup.interface.update_hz) // 20)
        for k in range(n):
            if control is not None:
                order = control(k)
                if order == "stop":
                    status = "stopped"
                    break
                if isinstance(order, tuple) and order[0] == "force_shift":
                    computer.force_shift = int(order[1])
                    shifts.append((k, int(order[1])))
                if isinstance(order, tuple) and order[0] == "plant":
                    sock.sendto(words.MAGIC_PLANT + str(order[1]).encode(), peer)
                    plant_changes.append(k)
                    plant_setups.append(str(order[1]))
            deadline = t0 + k * period
            if pace:
                if deadline - time.monotonic_ns() > spin_ns:
                    sleep_until_ns(deadline - spin_ns)
                now = spin_until_ns(deadline)
                lateness[k] = now - deadline
                slot_end = deadline + period
            else:
                now = time.monotonic_ns()
                slot_end = now + timeout_ns
            msg = pending if pending is not None and pending[0] == k else None
            pending = None
            on_time = not pace or lateness[k] < period
            if msg is None:  # late: only what has come already (the plant's sign of life)
                msg = _receive(sock, buf, k, slot_end if on_time else 0, heard)
            if msg is not None and msg[2] & words.AD_END:
                status = "the plant ended: its state diverged"
                break
            if msg is not None:
                heard_k = k
            ok = msg is not None and on_time and k not in missed
            if msg is not None:
                count, flags, position, tach = msg[1], msg[2], msg[4], msg[5]
            else:
                count, flags, position, tach = 0, words.AD_FINITE, 0, 0
            word = computer.update(count, bool(flags & words.AD_FINITE), ok, position, tach)
            ran[k] = ok
            n_missed += not ok
            sent_at = time.monotonic_ns()
            sock.sendto(words.pack_da(k, word, (words.DA_RAN if ok else 0)
                                      | (words.DA_VALVE_OFF if computer.valve_off else 0)),
                        peer)
            if progress is not None and k % every == every - 1:
                progress(k + 1)
            if k + 1 < n:  # the next A/D word, as it arrives: the exchange's round trip
                wait_until = t0 + (k + 1) * period - spin_ns if pace else sent_at + timeout_ns
                pending = _receive(sock, buf, k + 1, wait_until, heard)
                if pending is not None:
                    round_trip[k + 1] = time.monotonic_ns() - sent_at
            if telemetry is not None and msg is not None and k % telemetry_every == 0:
                telemetry(k, msg[3], word, lateness[k] * 1e-3, n_missed)
            if msg is None and time.monotonic_ns() - heard[0] > timeout_ns:
                status = (f"the plant stopped answering after update {heard_k}: no A/D word "
                          f"for {timeout_ns * 1e-6:g} ms")
                k += 1
                break
        else:
            k = n
    finally:
        gc.enable()
        if pace:
            restore_normal()
        try:
            sock.sendto(words.pack_da(0xFFFFFFFF, 0, words.DA_STOP), peer)
        except (OSError, NameError, UnboundLocalError):
            pass
        try:  # a plant that stopped answering gets half a second, then is killed
            proc.wait(timeout=5.0 if status in ("completed", "stopped") else 0.5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        sock.close()
    done = k
    if progress is not None:
        progress(done)
    z = mode = counts = got_words = None
    taken: set[int] = set()
    if Path(record).exists():
        with np.load(record) as f:
            z, mode, counts, got_words = f["z"], f["mode"], f["counts"], f["words"]
            taken = set(f["swaps"].tolist())
        os.remove(record)
    shutil.rmtree(folder, ignore_errors=True)
    model = computer.scenario.model
    if z is None:
        z, mode = np.zeros((0, model.nz)), np.zeros(0, dtype=np.int64)
        counts = got_words = np.zeros(0, dtype=np.int64)
    m = len(z)
    sim = Simulation(model, np.arange(m) * setup.interface.period_s, z, mode)
    paced = lateness[:done] if pace else np.zeros(0)
    rt = round_trip[:done]
    pacing = {"updates": int(done), "missed": int((~ran[:done]).sum()),
              "lateness_us": percentiles_us(paced),
              "round_trip_us": percentiles_us(rt[rt >= 0], ("p50", "p99", "max")),
              "paced": pace, "update_hz": setup.interface.update_hz,
              "realtime": realtime if pace else "not paced"}
    changed = []
    for k, path in zip(plant_changes, plant_setups, strict=True):
        if k not in taken:  # the plant refused it (a change of its structure)
            continue
        try:
            with open(path, "rb") as f:  # this package's server (or a test) wrote it
                changed.append((k, pickle.load(f).scenario_object().model))
        except OSError:
            pass
    return LiveResult(setup, sim, counts, got_words, ran[:done].copy(), pacing, status,
                      computer.safety_status(), shifts, plant_changes, changed)
