"""A frequency response measured as the rig measured it: a sine command through the engine.

For the nonlinear plant, whose response depends on the amplitude (docs/nonlinear.md).
"""

from __future__ import annotations

import math

import numpy as np

from ..model.plant import NO_BARRIER_RAD
from ..params import ParameterSet
from ..progress import track
from ..sim.hybrid import build_model
from ..sim.simulate import simulate
from .response import frequency_metrics

__all__ = ["SAMPLES_PER_CYCLE", "measured_position_response"]

#: Command samples per cycle of the sine (held between them, as the engine holds inputs).
SAMPLES_PER_CYCLE = 256
#: Cycles fitted after the transient, and the least settling time before them, s.
MEASURED_CYCLES = 3
SETTLE_S = 1.5


def _fundamental(t, y, omega):
    """Complex amplitude ``a`` of ``Re(a exp(j omega t))`` in a least-squares fit with an
    offset."""
    A = np.column_stack([np.cos(omega * t), -np.sin(omega * t), np.ones_like(t)])
    c, *_ = np.linalg.lstsq(A, y, rcond=None)
    return c[0] + 1j * c[1]


def measured_position_response(p: ParameterSet, f_hz, amplitude_rad: float,
                               plant: str | None = None):
    """``th/thc`` of the analog servo measured with a sine command of ``amplitude_rad``.

    At each frequency the engine runs the servo (free space) with ``thc = A sin(w t)``,
    sampled ``SAMPLES_PER_CYCLE`` times a cycle and held; after the transient (at least
    ``SETTLE_S`` and two cycles) the fundamental of ``th`` over ``MEASURED_CYCLES`` cycles,
    by least squares, over the command's fundamental (the held samples' own lag and gain
    ``sinc(w h/2) exp(-j w h/2)`` taken out) is the response.

    Parameters
    ----------
    p : ParameterSet
    f_hz : array_like of float
        Frequencies, Hz, increasing.
    amplitude_rad : float
        The command's amplitude, rad.
    plant : {"linear", "nonlinear"}, optional
        Default ``p.plant``.

    Returns
    -------
    mag, phase_rad : ndarray
        The measured ratio's magnitude and (unwrapped) phase.
    metrics : dict
        :func:`~hydroservo.analysis.response.frequency_metrics` (``errors="nan"``).

    Raises
    ------
    PhysicalRangeError
        When the nonlinear plant leaves its physical range at some frequency (the amplitude
        is too large for the supply there).
    """
    f = np.asarray(f_hz, dtype=float)
    model = build_model(p, "servo", plant=plant)
    z0 = model.initial_z(inputs={"thB": NO_BARRIER_RAD})
    ratio = np.empty(f.shape, dtype=complex)
    for k, fk in track(enumerate(f), "measured response", len(f), "frequency"):
        omega = 2.0 * math.pi * fk
        h = 1.0 / (fk * SAMPLES_PER_CYCLE)
        settle = max(SETTLE_S, 2.0 / fk)
        n_settle = int(math.ceil(settle * fk)) * SAMPLES_PER_CYCLE
        n_steps = n_settle + MEASURED_CYCLES * SAMPLES_PER_CYCLE
        steps = np.arange(n_steps)
        command = amplitude_rad * np.sin(omega * steps * h)
        schedule = [(i * h, "thc", float(v)) for i, v in zip(steps, command, strict=True)]
        sim = simulate(model, n_steps * h, h, z0, schedule=schedule)
        t = sim.t[n_settle:n_steps + 1]
        y = _fundamental(t, sim.state("th")[n_settle:n_steps + 1], omega)
        u = _fundamental(t[:-1], command[n_settle:], omega)
        half = 0.5 * omega * h
        held = u * math.sin(half) / half * np.exp(-1j * half)
        ratio[k] = y / held
    mag, phase = np.abs(ratio), np.unwrap(np.angle(ratio))
    fm = frequency_metrics(2 * np.pi * f, mag, phase, errors="nan")
    return mag, phase, fm
