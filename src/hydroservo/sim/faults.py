"""FEEL2 and the safety layer in the engine, and the faults a campaign injects into them.

:class:`Feel2Controller` packs FEEL2's memory, its table, the safety layer's state and a
:class:`Fault` into the arrays of :func:`hydroservo.sim.kernel.run_steps`;
:func:`feel2_engine_update` is its update inside the compiled loop. ``docs/safety.md``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numba
import numpy as np

from ..computer import feel, feel2, safety
from ..computer.feel2_interface import SuccessorInterface
from ..computer.interface import FeelController, adc_count, adc_reading, adrb_word
from ..computer.pdp9 import da_field_to_count, negate, tad
from ..errors import ParameterError
from ..model.plant import NO_BARRIER_RAD

__all__ = ["FAULTS", "Fault", "Feel2Controller", "feel2_engine_update"]

#: The faults, by name, and their codes in the controller arrays.
FAULTS = ("none", "computer stall", "dropped updates", "A/D stuck", "A/D zero",
          "A/D full scale", "broken wire", "noise burst", "D/A stuck", "valve stuck open",
          "supply lost", "barrier breaks away")
F_NONE, F_STALL, F_DROP, F_AD_STUCK, F_AD_ZERO, F_AD_FULL, F_WIRE, F_NOISE, F_DA_STUCK, \
    F_VALVE_OPEN, F_SUPPLY, F_BARRIER = range(len(FAULTS))
#: Faults of the valve and its supply: they need the valve current as the engine's input.
VALVE_FAULTS = ("valve stuck open", "supply lost")

# ctrl_int: FEEL's 7 words (feel_update's), then these, then the safety layer's cfg.
I_EXT, I_SAFETY, I_SCRATCH, I_TH, I_THDOT, I_LOOPS, I_FAULT, I_FAULT_STEP, I_PERIOD, \
    I_THB, I_XS, I_XS_DOT, I_DP, I_CFG = range(7, 21)
# ctrl_real: FEEL's 5 reals, then these.
R_RAD_PER_UPCOM, R_TACH, R_VALVE_MA = range(5, 8)
# The scratch words after the safety state: the last force count read, and
# whether the supply is dumped.
X_LAST_COUNT, X_DUMPED, X_SIZE = 0, 1, 2


@dataclass(frozen=True)
class Fault:
    """One fault injected at a stated time.

    Attributes
    ----------
    name : str
        One of :data:`FAULTS`.
    at_s : float
        When it starts, s (it lasts to the end; a noise burst lasts ``burst_s``).
    every : int
        Dropped updates: every ``every``-th update from ``at_s`` is dropped.
    burst_s, burst_lb : float
        Noise burst: duration, s, and standard deviation, lbf, of white noise on the force.
    """

    name: str = "none"
    at_s: float = 0.0
    every: int = 3
    burst_s: float = 0.05
    burst_lb: float = 20.0

    def __post_init__(self):
        if self.name not in FAULTS:
            raise ParameterError("fault", self.name, f"must be one of {', '.join(FAULTS)}")
        if not (math.isfinite(self.at_s) and self.at_s >= 0.0):
            raise ParameterError("fault at_s", self.at_s, "must be a time >= 0 s")
        if isinstance(self.every, bool) or not isinstance(self.every, int) or self.every < 1:
            raise ParameterError("fault every", self.every, "must be a whole number >= 1")
        for name in ("burst_s", "burst_lb"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ParameterError(f"fault {name}", v, "must be a finite number >= 0")

    @property
    def code(self) -> int:
        return FAULTS.index(self.name)


@dataclass
class Feel2Controller(FeelController):
    """FEEL2 in the loop, with the safety layer and a fault.

    A :class:`~hydroservo.computer.interface.FeelController` whose program is FEEL2
    (:mod:`hydroservo.computer.feel2`): ``successor``'s switches and words on the same
    interface. With the loops in software the D/A drives the valve current ``i_da`` of the
    ``"valve"`` model (:func:`~hydroservo.sim.hybrid.build_model`), else the position
    command ``thc`` of the analog servo. After every update the safety layer
    (:func:`hydroservo.computer.safety.safety_update`) runs on the same words.

    Attributes
    ----------
    successor : SuccessorInterface
        FEEL2's switches and gains (its ``rig`` is replaced by ``interface``).
    safety : SafetyConfig
        The protection (``SafetyConfig(enabled=False)``: none).
    fault : Fault
        The fault injected (default none).
    """

    successor: SuccessorInterface = field(default_factory=SuccessorInterface)
    safety: safety.SafetyConfig = field(
        default_factory=lambda: safety.SafetyConfig(enabled=False))
    fault: Fault = field(default_factory=Fault)

    def __post_init__(self):
        super().__post_init__()
        if self.interface.delay:
            raise ParameterError("delay", True, "FEEL2 in the engine writes its D/A words at "
                                 "the update (the computation delay is FEEL's option only)")
        if self.fault.name in VALVE_FAULTS and not self.successor.software_loops:
            raise ParameterError("fault", self.fault.name, "acts on the valve current, which "
                                 "the computer drives only with the loops in software")
        self.successor = self.successor.replace(rig=self.interface)
        self.safety = dataclasses.replace(
            self.safety, interface=self.interface,
            tach_rad_s_per_count=self.successor.tach_rad_s_per_count)

    @property
    def da_input(self) -> str:
        """The model input the D/A writes: ``i_da`` (loops in software) or ``thc``."""
        return "i_da" if self.successor.software_loops else "thc"

    @property
    def model_loop(self) -> str:
        """The loop of the model it drives: ``"valve"`` or ``"servo"``."""
        return "valve" if self.successor.software_loops else "servo"

    def fault_step(self) -> int:
        """The update at which the fault starts."""
        return int(round(self.fault.at_s * self.interface.update_hz))

    def noise(self, n: int) -> np.ndarray:
        """FEEL's white noise, plus the fault's noise burst."""
        out = super().noise(n)
        if self.fault.name == "noise burst" and self.fault.burst_lb > 0:
            k0 = self.fault_step()
            k1 = min(n, k0 + max(1, round(self.fault.burst_s * self.interface.update_hz)))
            rng = np.random.default_rng(self.seed + 1)
            if k1 > k0:
                out = out.copy()
                out[k0:k1] += rng.normal(0.0, self.fault.burst_lb, k1 - k0)
        return out

    def engine_arrays(self, model, n_steps: int) -> tuple[np.ndarray, ...]:
        """``ctrl_int, ctrl_real, mem, io, noise`` for :func:`run_steps` (one case).

        ``mem`` holds FEEL's memory after START, FEEL2's table, the safety state and a few
        scratch words; ``ctrl_int`` FEEL's constants, the offsets, the fault, the safety cfg.
        """
        if self.da_input not in model.inputs:
            raise ValueError(f"FEEL2 with software_loops={self.successor.software_loops} "
                             f"drives {self.da_input}: it needs build_model(p, "
                             f"{self.model_loop!r})")
        ext = self.successor.ext()
        mem, io_feel = self.started()
        io = feel2.initial_io()
        io[:feel.IO_SIZE] = io_feel
        state = safety.initial_safety_state()
        n_mem = len(mem)
        e0, s0 = n_mem, n_mem + feel2.N_EXT
        x0 = s0 + safety.STATE_SIZE
        packed = np.concatenate([mem, ext, state, np.zeros(X_SIZE, dtype=np.int64)])
        i = self.interface
        idx = {n: (model.index(n) if n in model.states + model.inputs else -1)
               for n in ("th", "th_dot", "thB", "xs", "xs_dot", "dP")}
        head = [model.index(self.da_input), i.force_shift, i.read_shift, i.shftp,
                self.switches, i.adc_bits, 0]
        tail = [e0, s0, x0, idx["th"], idx["th_dot"], int(self.successor.software_loops),
                self.fault.code, self.fault_step(), self.fault.every, idx["thB"], idx["xs"],
                idx["xs_dot"], idx["dP"]]
        ctrl_int = np.concatenate([np.array(head + tail, dtype=np.int64), self.safety.cfg()])
        ctrl_real = np.concatenate([self.real_row(), [i.rad_per_upcom,
                                                      self.successor.tach_rad_s_per_count,
                                                      self.successor.valve_mA_per_count]])
        return ctrl_int, ctrl_real, packed, io, self.noise(n_steps + 1)


@numba.njit(cache=True)
def _read_count(value, per_count):
    # The position and tach A/Ds: 12 bits, rounded and clipped as the force A/D.
    return adc_count(value, per_count, 0.0, 12)


@numba.njit(cache=True)
def feel2_engine_update(mem, io, z, mode, k, t, noise_k, F_row, ctrl_int, ctrl_real):
    """One update of FEEL2 and the safety layer inside the engine, with the fault applied.

    Reads the force (through FEEL's A/D, as :func:`~hydroservo.computer.interface.
    feel_update`), the position and the tachometer from ``z``, runs
    :func:`~hydroservo.computer.feel2.feel2_cycle` unless the fault stops it, then
    :func:`~hydroservo.computer.safety.safety_update`, and writes the D/A's input
    ``z[ctrl_int[0]]``. A stop of category 1 or 2 zeroes the program's rate limit LIMITR
    (the command holds). A nulled valve (category 0, or the end of category 1) cuts the
    supply and opens a dump valve: the valve passes no flow from then on (its spool at
    null, its current 0) and the actuator's lines are equalised once (``dP = 0``), then
    blocked. A lost supply alone (the fault) stops the flow but leaves ``dP``.

    Returns
    -------
    bool
        Whether the update wrote anything besides the D/A's input (a state or the barrier):
        the caller then re-reads the guards.
    """
    e0, s0, x0 = ctrl_int[I_EXT], ctrl_int[I_SAFETY], ctrl_int[I_SCRATCH]
    fmem = mem[:e0]
    ext = mem[e0:s0]
    state = mem[s0:x0]
    scratch = mem[x0:]
    cfg = ctrl_int[I_CFG:]
    code = ctrl_int[I_FAULT]
    active = code != F_NONE and k >= ctrl_int[I_FAULT_STEP]
    jumped = False
    if active and code == F_BARRIER and k == ctrl_int[I_FAULT_STEP]:
        z[ctrl_int[I_THB]] = NO_BARRIER_RAD
        jumped = True

    force = 0.0
    for c in range(z.shape[0]):
        force += F_row[mode, c] * z[c]
    force = force + (ctrl_real[2] * math.sin(2.0 * math.pi * ctrl_real[3] * t) + noise_k)
    # a NaN force is no reading: the count 0 and the flag the safety layer checks
    count, finite = adc_reading(force, ctrl_real[0], ctrl_real[4], ctrl_int[5])
    if active and code == F_AD_STUCK:
        count = scratch[X_LAST_COUNT]
    elif active and code == F_AD_ZERO:
        count = 0
    elif active and code == F_AD_FULL:
        count = 2 ** (ctrl_int[5] - 1) - 1
    elif active and code == F_WIRE:
        count = 0  # the converter reads an open input as zero ...
        finite = False  # ... and the bridge's wire-break sense says so
    scratch[X_LAST_COUNT] = count
    adrb = adrb_word(count, ctrl_int[2])

    ran = True
    if active and code == F_STALL:
        ran = False
    elif active and code == F_DROP and (k - ctrl_int[I_FAULT_STEP]) % ctrl_int[I_PERIOD] == 0:
        ran = False
    loops = ctrl_int[I_LOOPS] != 0
    if ran:
        pos_w = tach_w = 0
        if loops:
            pos_w = adrb_word(_read_count(z[ctrl_int[I_TH]], ctrl_real[R_RAD_PER_UPCOM]),
                              feel.DEFAULT_READ_SHIFT)
            tach_w = adrb_word(_read_count(z[ctrl_int[I_THDOT]], ctrl_real[R_TACH]),
                               feel.DEFAULT_READ_SHIFT)
        feel2.feel2_cycle(fmem, ext, io, adrb, pos_w, tach_w, ctrl_int[4], ctrl_int[1],
                          ctrl_int[2], ctrl_int[3], True)
        if loops:
            safety.motion_check(state, cfg, tad(fmem[feel.UPCOM], negate(ext[feel2.POS])),
                                ext[feel2.TACH])
    word, valve_on = safety.safety_update(state, cfg, ran, adrb, finite, io[feel.IO_DA2])
    if state[safety.S_CATEGORY] >= 0 and state[safety.S_CATEGORY] != safety.STOP_0:
        fmem[feel.LIMITR] = 0  # the program's controlled stop: no more rate, command held

    if loops:
        value = da_field_to_count(io[feel2.IO_DA5]) * ctrl_real[R_VALVE_MA]
    else:
        value = da_field_to_count(word) * ctrl_real[1]
    if active and code == F_DA_STUCK:
        value = z[ctrl_int[0]]  # the latch keeps what it held before the fault
    if loops:
        if active and code == F_VALVE_OPEN:
            value = 511 * ctrl_real[R_VALVE_MA]  # the spool driven fully open, towards contact
        if (active and code == F_SUPPLY) or valve_on == 0:
            if scratch[X_DUMPED] == 0:
                # No supply (KS -> 0): the valve passes no flow; the spool at null stands
                # for that, as it adds no flow while the current stays 0.
                z[ctrl_int[I_XS]] = 0.0
                z[ctrl_int[I_XS_DOT]] = 0.0
                scratch[X_DUMPED] = 1
                jumped = True
            if valve_on == 0 and scratch[X_DUMPED] == 1:
                # The stop's dump valve: the actuator's lines equalised once, then blocked.
                z[ctrl_int[I_DP]] = 0.0
                scratch[X_DUMPED] = 2
                jumped = True
            value = 0.0
    z[ctrl_int[0]] = value
    return jumped

