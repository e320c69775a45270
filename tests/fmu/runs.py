"""What the FMU tests share: the engine's traces of a case, the FMU's by fmpy, their
comparison, and FEEL's D/A words replayed through the Python port."""

from __future__ import annotations

import numpy as np

from hydroservo.computer import feel
from hydroservo.computer.interface import adc_count, adrb_word

#: The Real outputs and how the engine's Simulation gives each.
REAL_SIGNALS = {"angle": ("state", "th"), "rate": ("state", "th_dot"),
                "load_pressure": ("state", "dP"), "force": ("output", "F"),
                "valve_current": ("output", "i")}


def engine_traces(sim, controller: bool) -> dict[str, np.ndarray]:
    """The engine's record of every FMU output it has, by the FMU's names."""
    out = {name: getattr(sim, how)(signal) for name, (how, signal) in REAL_SIGNALS.items()}
    out["mode"] = sim.mode
    out["in_contact"] = sim.in_contact()
    if controller:
        out["position_command"] = sim.state("thc")
    return out


def largest_differences(fmu: np.ndarray, engine: dict[str, np.ndarray], rows=slice(None)
                        ) -> dict[str, float]:
    """max |FMU - engine| / range of the engine's signal, per Real signal."""
    out = {}
    for name, b in engine.items():
        if b.dtype.kind != "f":
            continue
        a = np.asarray(fmu[name], dtype=float)
        b = b[rows]
        scale = float(np.ptp(b)) or max(float(np.max(np.abs(b))), 1.0)
        out[name] = float(np.max(np.abs(a - b)) / scale)
    return out


def replayed_da_words(sim, interface, memory: np.ndarray, hum: bool = False) -> np.ndarray:
    """FEEL's I/O words after every update, from the Python port fed the A/D words of the
    engine's forces (``sim`` records after each update; the force row reads no ``thc``, so
    the recorded state gives the force FEEL read; ``hum``: with the interface's hum added
    as :func:`~hydroservo.computer.interface.feel_update` adds it)."""
    force = sim.output("F")
    if hum:
        i = interface
        force = force + (i.hum_lb * np.sin(2.0 * np.pi * i.hum_hz * (np.arange(len(force))
                                                                     * i.period_s)) + 0.0)
    words = np.array([adrb_word(adc_count(f, interface.lb_per_count,
                                          interface.adc_offset_counts, interface.adc_bits),
                                interface.read_shift) for f in force], dtype=np.int64)
    mem = np.array(memory, dtype=np.int64)
    io = feel.initial_io()
    feel.feel_start(mem, io)
    return feel.feel_run(mem, io, words, 0, interface.force_shift, interface.read_shift,
                         interface.shftp, True)


#: The FMU's Integer outputs of FEEL's I/O words, by their slot.
DA_OUTPUTS = {"da0_word": feel.IO_DA0, "da2_word": feel.IO_DA2, "da3_word": feel.IO_DA3,
              "da4_word": feel.IO_DA4, "da4_pulse_word": feel.IO_DA4_PULSE,
              "relay_word": feel.IO_RELAY, "cycles": feel.IO_CYCLE}
