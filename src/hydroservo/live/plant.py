"""The plant's process: the servo stepped through the one engine, one update at a time.

:class:`PlantStepper` advances the rig's analog servo (or, under the twin, the valve and
actuator without the analog loops) by :func:`hydroservo.sim.kernel.run_steps` (one
held-input step per call, no controller: the D/A word it is handed is the held input), in
the order the engine's FEEL and FEEL2 branches take within an update: scheduled inputs,
the A/D samples, the D/A write (and the safety relay's dump) and the mode it settles, the
record, the step. :func:`serve_plant` is the process's loop over UDP
(``python -m hydroservo.live.plant CONFIG``).
"""

from __future__ import annotations

import json
import math
import os
import pickle
import socket
import sys

import numpy as np

from ..computer.interface import adc_count, adc_reading
from ..computer.pdp9 import da_field_to_count
from ..files import atomic_path
from ..sim.blocks import CONTROLLER_NONE, Controller, Recorder
from ..sim.kernel import run_steps, settle_mode
from ..sim.simulate import (
    NO_SCHEDULE,
    NO_SIGNALS,
    controller_arrays,
    initial_mode,
    kernel_arguments,
)
from . import words
from .clock import make_realtime
from .scenarios import LiveSetup

__all__ = ["PlantStepper", "serve_plant"]

#: How long the plant waits for the computer's D/A word before it takes the computer as
#: gone and ends (its record written): no orphan process.
COMPUTER_TIMEOUT_S = 5.0


class PlantStepper:
    """The servo of a :class:`LiveSetup`, one update at a time through the engine.

    Parameters
    ----------
    setup : LiveSetup
    """

    def __init__(self, setup: LiveSetup):
        self.setup = setup
        sc = setup.scenario_object()
        self.model = m = sc.model
        self.h = sc.step_s
        self.n_steps = int(round(sc.t_end / self.h))
        self.z = np.array(sc.z0, dtype=float)
        self.mode = initial_mode(m, self.z, sc.mode)
        self.blocks, sched = kernel_arguments(m, self.h, sc.schedule)
        self.F_row = self.blocks.coupling.read_rows
        self.events = {}
        for step, index, value in zip(*sched, strict=True):
            self.events.setdefault(int(step), []).append((int(index), float(value)))
        ci, cr, mem, io, _ = controller_arrays(m, None, 1)
        self.ctrl = Controller(CONTROLLER_NONE, ci, cr, mem, io, np.zeros(2))
        self.recorder = Recorder(0, np.zeros((0, m.nz)), np.zeros(0, dtype=np.int64),
                                 *NO_SIGNALS)
        c = sc.controller
        self.noise = c.noise(self.n_steps + 1)
        i = c.interface
        self.iface = i
        # FEEL2 sums the force's hum and noise first (feel2_engine_update), FEEL adds them
        # as feel_update does: each computer's A/D sees its engine branch's sum, bitwise
        self.feel2 = setup.computer != "feel"
        self.loops = setup.computer == "twin"
        if self.loops:  # the D/A drives the valve; the position and tach A/Ds are read
            succ = c.successor
            self.da_scale = succ.valve_mA_per_count
            self.per_count = (i.rad_per_upcom, succ.tach_rad_s_per_count)
            self.read = (m.index("th"), m.index("th_dot"))
            self.dump = (m.index("xs"), m.index("xs_dot"), m.index("dP"))
        else:
            self.da_scale = i.rad_per_count
        self.thc = m.index(getattr(c, "da_input", "thc"))
        self.dumped = 0
        self.pending = 0.0
        self.guards = self._settle_arguments(self.blocks)
        self.rows = {n: m.output_rows(n) for n in ("th", "F", "dP", "i")}
        self.contact = np.array([md.contact for md in m.modes])
        self.rec_z = np.zeros((self.n_steps + 1, m.nz))
        self.rec_mode = np.zeros(self.n_steps + 1, dtype=np.int64)
        self.k = 0
        self.swaps: list[int] = []
        self.warm_up()

    def swap(self, setup: LiveSetup) -> None:
        """Take the servo of another setup (its parameters changed while running) from
        this update on, the state carried over. The states and the modes must be those of
        the running model (the limits and the plant kind are its structure: a change of
        those waits for the next start), else nothing changes. Built here, between two
        updates (about 4 ms with the model's tables in the disk caches, which the server
        fills when it checks the change: updates missed, and said so; a thread building it
        beside the updates missed more, by the interpreter lock, ``docs/live.md``)."""
        sc = setup.scenario_object()
        m = sc.model
        if m.states + m.inputs != self.model.states + self.model.inputs \
                or len(m.modes) != len(self.model.modes):
            return
        blocks, _ = kernel_arguments(m, self.h, sc.schedule)
        self.setup, self.model, self.blocks = setup, m, blocks
        self.F_row = blocks.coupling.read_rows
        self.guards = self._settle_arguments(blocks)
        self.rows = {n: m.output_rows(n) for n in ("th", "F", "dP", "i")}
        self.swaps.append(self.k)

    @staticmethod
    def _settle_arguments(blocks) -> tuple:
        """The guard arrays :func:`~hydroservo.sim.kernel.settle_mode` reads."""
        g = blocks.guards
        return g.G, g.n, g.target, g.clamp, g.value

    def warm_up(self) -> None:
        """One step on a copy of the state: the engine's compiled code is loaded from
        numba's cache at its first call (a second or more), not at the first update."""
        z = self.z.copy()
        mode = settle_mode(z, self.mode, *self.guards)
        run_steps(z, mode, 1, self.h, *self.blocks, NO_SCHEDULE, self.ctrl, self.recorder,
                  False)
        i = self.iface
        adc_reading(0.0, i.lb_per_count, i.adc_offset_counts, i.adc_bits)
        adc_count(0.0, 1.0, 0.0, 12)
        da_field_to_count(0)

    def sample(self) -> tuple[int, bool, int, int]:
        """Update ``k``'s scheduled inputs, then the A/Ds: ``(count, finite, position,
        tach)`` (the position and tach counts 0 but with the loops in software).

        The force is the mode's force row dotted with ``z`` from +0.0 in column order: the
        engine's sum over its non-zero terms, bitwise, for a finite ``z``
        (``docs/engine.md``), and FEEL2's own dense sum; noise and hum are added as
        :func:`hydroservo.computer.interface.feel_update` (FEEL) or
        :func:`hydroservo.sim.faults.feel2_engine_update` (FEEL2) adds them. The position
        and tach converters are that function's: 12 bits, no offset.
        """
        z, k = self.z, self.k
        for index, value in self.events.get(k, ()):
            z[index] = value
        if k in self.events:
            self.mode = settle_mode(z, self.mode, *self.guards)
        row = self.F_row[self.mode]
        force = 0.0
        for c in range(z.shape[0]):
            force += row[c] * z[c]
        i = self.iface
        if self.feel2:
            signal = force + (i.hum_lb * math.sin(2.0 * math.pi * i.hum_hz * (k * self.h))
                              + self.noise[k])
        elif i.hum_lb == 0.0:
            signal = force + self.noise[k]
        else:
            signal = force + (i.hum_lb * math.sin(2.0 * math.pi * i.hum_hz * (k * self.h))
                              + self.noise[k])
        count, finite = adc_reading(signal, i.lb_per_count, i.adc_offset_counts, i.adc_bits)
        s = self.setup
        if k >= s.fault_update:
            if s.fault == "A/D zero":
                count = 0
            elif s.fault == "broken wire":
                count, finite = 0, False
            elif s.fault == "A/D full scale":
                count = (1 << (i.adc_bits - 1)) - 1
        position = tach = 0
        if self.loops:
            position = int(adc_count(z[self.read[0]], self.per_count[0], 0.0, 12))
            tach = int(adc_count(z[self.read[1]], self.per_count[1], 0.0, 12))
        return count, finite, position, tach

    def telemetry(self) -> tuple[float, ...]:
        """The monitor's view: t, angle, force, load pressure, valve current, contact."""
        z, m = self.z, self.mode
        return (self.k * self.h, *(float(self.rows[n][m] @ z) for n in ("th", "F", "dP",
                                                                        "i")),
                float(self.contact[m]))

    def write(self, word: int, valve_off: bool = False) -> bool:
        """The D/A word of update ``k`` as the held input, the record, then one engine step
        (none after the last update). Returns False once the run is over (the last
        update, or the state diverged: :attr:`diverged`).

        ``valve_off`` (the twin's safety relay, :data:`~hydroservo.live.words.DA_VALVE_OFF`):
        no valve current, and once the supply cut (the spool at null) and the actuator's
        lines dumped (``dP = 0``), as :func:`hydroservo.sim.faults.feel2_engine_update`
        does it."""
        value = da_field_to_count(word) * self.da_scale
        if self.iface.delay:  # the computation delay: the word reaches the servo a step late
            value, self.pending = self.pending, value
        z, k = self.z, self.k
        if valve_off and self.loops:
            if self.dumped == 0:
                z[self.dump[0]] = 0.0
                z[self.dump[1]] = 0.0
                self.dumped = 1
            if self.dumped == 1:
                z[self.dump[2]] = 0.0
                self.dumped = 2
            value = 0.0
        z[self.thc] = value
        self.mode = settle_mode(z, self.mode, *self.guards)
        self.rec_z[k] = z
        self.rec_mode[k] = self.mode
        if k == self.n_steps:
            self.k += 1
            return False
        done, self.mode, _ = run_steps(z, self.mode, 1, self.h, *self.blocks, NO_SCHEDULE,
                                       self.ctrl, self.recorder, False)
        self.k += 1
        self.diverged = done < 1
        return not self.diverged

    diverged = False

    def save(self, path: str, counts, words_in, ran) -> None:
        """The record (``z``, mode and the words of each update) as an ``.npz``, atomically."""
        n = self.k
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, z=self.rec_z[:n], mode=self.rec_mode[:n],
                         counts=np.asarray(counts[:n], dtype=np.int64),
                         words=np.asarray(words_in[:n], dtype=np.int64),
                         ran=np.asarray(ran[:n], dtype=bool),
                         diverged=np.array(self.diverged),
                         swaps=np.asarray(self.swaps, dtype=np.int64))


def serve_plant(config: dict) -> int:
    """The plant process: build the setup, then answer the computer until the run ends.

    ``config``: the setup's :meth:`LiveSetup.config`, ``computer_port``, ``record`` (the
    ``.npz`` to write) and ``telemetry_every``. Sends update ``k``'s A/D message, waits for
    its D/A message (stale ones are dropped), applies it and steps. Ends on the last update,
    a stop, a divergence, or no D/A word for :data:`COMPUTER_TIMEOUT_S`.
    """
    with open(config["setup"], "rb") as f:
        setup = pickle.load(f)  # written by this package's computer process for this run
    stepper = PlantStepper(setup)
    make_realtime(config.get("priority", 40))
    every = int(config.get("telemetry_every", 1))
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(COMPUTER_TIMEOUT_S)
    peer = ("127.0.0.1", int(config["computer_port"]))
    n = stepper.n_steps + 1
    counts, got, ran = [0] * n, [0] * n, [False] * n
    big = bytearray(4096)
    nothing = (math.nan,) * len(words.TELEMETRY)
    stepper.telemetry()  # compiles nothing; warms the rows' first use
    try:
        while True:
            k = stepper.k
            count, finite, position, tach = stepper.sample()
            counts[k] = count
            flags = words.AD_FINITE if finite else 0
            tele = stepper.telemetry() if k % every == 0 else nothing
            sock.sendto(words.pack_ad(k, count, flags, tele, position, tach), peer)
            while True:
                size = sock.recv_into(big)
                view = memoryview(big)[:size]
                if bytes(view[:4]) == words.MAGIC_PLANT:  # new parameters, at this update
                    with open(bytes(view[4:]).decode(), "rb") as f:
                        stepper.swap(pickle.load(f))  # this package's server wrote it
                    continue
                msg = words.unpack_da(view)
                if msg is not None and msg[0] >= k:
                    break
            _, word, dflags = msg
            if dflags & words.DA_STOP:
                break
            got[k], ran[k] = word, bool(dflags & words.DA_RAN)
            if not stepper.write(word, bool(dflags & words.DA_VALVE_OFF)):
                end = words.AD_END
                sock.sendto(words.pack_ad(stepper.k, 0, end, stepper.telemetry()), peer)
                break
    except TimeoutError:
        pass
    finally:
        stepper.save(config["record"], counts, got, ran)
        sock.close()
    return 0


if __name__ == "__main__":
    os.environ.setdefault("MPLBACKEND", "Agg")
    sys.exit(serve_plant(json.loads(sys.argv[1])))
