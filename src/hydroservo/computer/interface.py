"""The rig's converters and FEEL's constants: RigInterface, FeelController, one FEEL update.

The reasoning behind the inferred defaults is in ``docs/interface.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from . import feel
from .rig_interface import DEFAULT_INTERFACE, INTERFACE_KEYS, RigInterface

__all__ = ["DEFAULT_INTERFACE", "INTERFACE_KEYS", "FeelController", "RigInterface",
           "adc_count", "adc_reading", "adrb_word", "feel_update"]


@dataclass
class FeelController:
    """The digital computer in the loop: FEEL behind the interface's A/D and D/A.

    A discrete block that carries its period: :func:`hydroservo.simulate` takes the step
    from ``interface.update_hz``. At every update the A/D samples the force (plus hum and
    noise), FEEL runs one cycle and the D/A holds the position command until the next.

    Attributes
    ----------
    interface : RigInterface
        Converters, shifts and update rate.
    memory : np.ndarray
        FEEL's initial memory (:func:`hydroservo.computer.scaling.feel_memory`).
    switches : int
        Console switch register (bit 0 resets the integrator).
    seed : int
        Noise seed (the runs are reproducible).
    """

    interface: RigInterface
    memory: np.ndarray
    switches: int = 0
    seed: int = 0

    def __post_init__(self):
        if not isinstance(self.interface, RigInterface):
            raise TypeError("FeelController.interface must be a RigInterface")
        mem = np.asarray(self.memory)
        if mem.ndim != 1 or mem.shape[0] < feel.N_VARIABLES \
                or not np.issubdtype(mem.dtype, np.integer):
            raise ValueError(f"FeelController.memory must be FEEL's memory, {feel.N_VARIABLES}"
                             " integer words (feel.initial_memory())")
        if np.any((mem < 0) | (mem > 0o777777)):
            raise ValueError("FeelController.memory holds 18-bit words, 0 .. 0o777777")

    @property
    def period_s(self) -> float:
        """The update period, s."""
        return self.interface.period_s

    def int_row(self, thc_index: int) -> np.ndarray:
        """The integer constants :func:`feel_update` takes (see its docstring)."""
        i = self.interface
        return np.array([thc_index, i.force_shift, i.read_shift, i.shftp, self.switches,
                         i.adc_bits, int(i.delay)], dtype=np.int64)

    def real_row(self) -> np.ndarray:
        """The real constants :func:`feel_update` takes (see its docstring)."""
        i = self.interface
        return np.array([i.lb_per_count, i.rad_per_count, i.hum_lb, i.hum_hz,
                         i.adc_offset_counts])

    def noise(self, n: int) -> np.ndarray:
        """The white noise added to the force at each of ``n`` updates, lbf."""
        sigma = self.interface.noise_lb
        return (np.random.default_rng(self.seed).normal(0.0, sigma, n) if sigma > 0
                else np.zeros(n))

    def started(self) -> tuple[np.ndarray, np.ndarray]:
        """FEEL's memory and I/O words after START, ready for the first update."""
        mem = np.array(self.memory, dtype=np.int64)
        io = feel.initial_io()
        feel.feel_start(mem, io)
        return mem, io


@numba.njit(cache=True)
def adc_reading(force_lb, lb_per_count, offset_counts, bits):
    """The A/D converter as the hardware behaves: ``(count, valid)``.

    The force (lbf) becomes a two's complement count, rounded, and saturates at the
    converter's full scale: any force beyond it, up to an infinite one, reads as the
    extreme count of its sign (the comparison is made on the real value, before any
    conversion to an integer, which for a huge or infinite value wrapped to -2048). A NaN
    is no voltage the converter can see: ``(0, False)``, the input's "not a reading" that
    the safety layer's plausibility checks act on (as for a broken wire).

    Returns
    -------
    count : int
        In ``-2**(bits-1) .. 2**(bits-1) - 1``.
    valid : bool
        False for a NaN input.
    """
    x = force_lb / lb_per_count + offset_counts + 0.5
    top = 1 << (bits - 1)  # 2 ** (bits - 1); numba's integer power is a loop
    if x != x:  # NaN
        return 0, False
    if x >= top:
        return top - 1, True
    if x < -top:
        return -top, True
    return int(math.floor(x)), True


@numba.njit(cache=True)
def adc_count(force_lb, lb_per_count, offset_counts, bits):
    """The A/D converter: force (lbf) to a two's complement count, rounded and saturated.

    The one definition of the converter, used by the engine's compiled loop, the
    reference simulation and the static analyses alike (:func:`adc_reading`: +-inf and any
    force beyond full scale read as the extreme count of their sign).

    Raises
    ------
    ValueError
        For a NaN force: not a reading, and no count would say so (the safety layer reads
        :func:`adc_reading`'s flag instead).
    """
    count, valid = adc_reading(force_lb, lb_per_count, offset_counts, bits)
    if not valid:
        raise ValueError("adc_count: the force is NaN, which the A/D cannot read (no count "
                         "stands for it; adc_reading flags it)")
    return count


@numba.njit(cache=True)
def adrb_word(count, read_shift):
    """The 18-bit A/D buffer word READ sees for a count.

    READ negates the buffer and shifts it right by ``read_shift``: the count sits
    left-justified in the 18-bit buffer with the inverted sign READ undoes.
    """
    return (-(count << read_shift)) & 0o777777



@numba.njit(cache=True, inline="always")
def feel_update(mem, io, force_lb, t, noise_lb, ctrl_int, ctrl_real):
    """One computer update: A/D of the force, one FEEL cycle, the D/A's position command.

    The one definition, used by the engine's compiled loop and the reference simulation.
    ``ctrl_int``: thc index, force shift, read shift, SHFTP, switches, A/D bits, delay
    (:meth:`FeelController.int_row`); ``ctrl_real``: lbf per count, rad per D/A count, hum
    lbf, hum Hz, A/D offset counts (:meth:`FeelController.real_row`).

    Returns
    -------
    float
        The position command the D/A writes, rad.
    """
    hum = ctrl_real[2]
    if hum == 0.0:
        # No hum, no sine (a fifth of the update's cost): 0 * sin() adds a signed zero, which
        # changes at most the sign of a zero force, and the A/D rounds both zeros alike.
        force = force_lb + noise_lb
    else:
        # Parenthesised as the engine always summed it (results stay bitwise the same).
        force = force_lb + (hum * math.sin(2.0 * math.pi * ctrl_real[3] * t) + noise_lb)
    count = adc_count(force, ctrl_real[0], ctrl_real[4], ctrl_int[5])
    adrb = adrb_word(count, ctrl_int[2])
    feel.feel_cycle(mem, io, adrb, ctrl_int[4], ctrl_int[1], ctrl_int[2], ctrl_int[3])
    return feel.position_command_count(io) * ctrl_real[1]
