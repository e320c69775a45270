"""The servo as a hybrid system: affine modes (free, contact, limits) and their guards.

How the kernel advances it exactly is in ``docs/engine.md``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ..computer.interface import DEFAULT_INTERFACE, RigInterface
from ..errors import SettingError, UnstableDesignError
from ..model.control_laws import ForceLaw
from ..model.loops import loop_matrices
from ..model.matrix_cache import cached_arrays
from ..model.physics import PhysicsCoefficients, physics_coefficients
from ..params import ParameterSet
from .blocks import PLANT_LINEAR, PLANT_SERVO
from .servo import PHYSICS_STATES, VANE_STATES, empty_physics

__all__ = ["BROKEN", "CONTACT", "FREE", "PLANTS", "HybridModel", "Mode", "build_model"]

#: The plants :func:`build_model` builds: the thesis's linear one, or the servo's own physics.
PLANTS = ("linear", "nonlinear")

FREE, CONTACT, BROKEN = 0, 1, 2
SUBSTEP_NORM = 0.5  # ||M_balanced|| * substep: the Taylor series then converges fast


@dataclass(frozen=True)
class Mode:
    """One linear regime of the servo.

    Attributes
    ----------
    contact : int
        0 free, 1 in contact with the barrier, 2 barrier broken away (free for good).
    pressure : int
        -1, 0, +1: load pressure at its negative limit, free, at its positive limit.
    current : int
        -1, 0, +1: valve current saturated low, free, saturated high.
    """

    contact: int = FREE
    pressure: int = 0
    current: int = 0


@dataclass
class HybridModel:
    """The servo as a set of affine modes with guards, ready for the compiled loop.

    Build it with :func:`build_model`. ``z = [states; inputs; 1]``.
    """

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    modes: tuple[Mode, ...]
    M: np.ndarray  # (modes, nz, nz)
    C: np.ndarray  # (modes, outputs, nz)
    guards: np.ndarray  # (modes, max_guards, nz)
    n_guards: np.ndarray  # (modes,)
    guard_target: np.ndarray  # (modes, max_guards) mode index after the crossing
    guard_clamp: np.ndarray  # (modes, max_guards) state index set on crossing, or -1
    guard_value: np.ndarray  # (modes, max_guards) value it is set to
    nl_b: np.ndarray  # (nz,) where the non-linear term enters (zeros: linear model)
    nl_c: np.ndarray  # (nz,) the law's argument c . z
    nl_law: tuple[int, float, float, float, float]  # code, ref, deadband, limit, gain
    scale: np.ndarray  # (modes, nz) diagonal balancing for the Taylor series
    M_balanced: np.ndarray
    norm: float  # max over modes of ||M_balanced||_1
    params: ParameterSet | None = None
    allow_unstable: bool = False
    loop: str = "servo"
    breakaway_lb: float | None = None
    #: The nonlinear plant (None: the linear one): its coefficients, the indices of
    #: ``PHYSICS_STATES`` in ``z`` and the kernel's parameter array.
    physics: PhysicsCoefficients | None = None
    #: The plant block's kind (:mod:`hydroservo.sim.blocks`): ``PLANT_LINEAR`` (none),
    #: ``PLANT_SERVO`` (``physics``), ``PLANT_ARM`` (:mod:`hydroservo.sim.arm_model`).
    plant_kind: int = PLANT_LINEAR
    phys_idx: np.ndarray = field(default_factory=lambda: empty_physics()[0])
    phys_par: np.ndarray = field(default_factory=lambda: empty_physics()[1])
    #: The nonlinear plant's step rule reads the loop's stiffest mode, 1/s: the largest
    #: |eigenvalue| of the linear model's modes (the plant's own rates are added per step).
    stiffest_rate: float = 0.0
    _tables: dict = field(default_factory=dict, repr=False)

    @property
    def plant(self) -> str:
        """``"linear"`` or ``"nonlinear"`` (:data:`PLANTS`), or ``"arm"``."""
        return {PLANT_LINEAR: "linear", PLANT_SERVO: "nonlinear"}.get(self.plant_kind, "arm")

    @property
    def nz(self) -> int:
        return self.M.shape[1]

    @property
    def is_linear(self) -> bool:
        return not np.any(self.nl_b) and self.plant_kind == PLANT_LINEAR

    def index(self, name: str) -> int:
        """Position of a state or input in ``z``."""
        names = self.states + self.inputs
        if name not in names:
            raise KeyError(f"{name!r} is neither a state nor an input ({', '.join(names)})")
        return names.index(name)

    def mode_index(self, mode: Mode) -> int:
        return self.modes.index(mode)

    def tables(self, h: float) -> tuple[np.ndarray, np.ndarray, int]:
        """Exact transitions over a step ``h`` and its sub-step ``h/N``, cached by ``h``.

        Raises
        ------
        SettingError
            For the nonlinear plant: its ``M`` leaves the chambers' flow balance to the
            right-hand side, so ``expm(M h)`` is no transition of it.
        """
        if self.plant_kind != PLANT_LINEAR:
            raise SettingError(f"the {self.plant} plant has no exact transitions: the engine "
                             "integrates it (RK4 by the step rule of docs/nonlinear.md)")
        key = round(h, 15)
        if key not in self._tables:
            n_sub = max(1, 2 ** math.ceil(math.log2(max(h * self.norm / SUBSTEP_NORM, 1.0))))
            got = cached_arrays(
                "transitions", {"M": self.M, "h": h, "n_sub": n_sub},
                lambda: {"step": np.stack([scipy.linalg.expm(m * h) for m in self.M]),
                         "sub": np.stack([scipy.linalg.expm(m * (h / n_sub))
                                          for m in self.M])},
                {"step": self.M.shape, "sub": self.M.shape})
            self._tables[key] = (got["step"], got["sub"], n_sub)
        return self._tables[key]

    def cached(self, key, build):
        """``build()``, computed once per model and ``key`` (what the engine derives from
        the model for a step: :func:`hydroservo.sim.simulate.kernel_arguments`)."""
        if key not in self._tables:
            self._tables[key] = build()
        return self._tables[key]

    @property
    def guard_slopes(self) -> np.ndarray:
        """Rows ``G M`` per mode: a guard's time derivative is ``guard_slopes . z``."""
        if "guard_slopes" not in self._tables:
            self._tables["guard_slopes"] = np.einsum("mgk,mkl->mgl", self.guards, self.M)
        return self._tables["guard_slopes"]

    def unstable_poles(self) -> dict[Mode, np.ndarray]:
        """Poles with positive real part of each unsaturated mode (free, contact).

        Saturated modes are left out: there the clamped state gives a zero pole and the arm
        may ring undamped on the sensor spring, which is the physics of an ideal limit.
        The nonlinear plant has no linear modes to check (none: its runs are checked as they
        go, for divergence and the travel).
        """
        if self.plant_kind != PLANT_LINEAR:
            return {}
        n = len(self.states)
        found = {}
        for k, mode in enumerate(self.modes):
            if mode.pressure or mode.current or mode.contact == BROKEN:
                continue
            poles = np.linalg.eigvals(self.M[k][:n, :n])
            tol = 1e-7 * max(1.0, float(np.max(np.abs(poles))))
            bad = poles[poles.real > tol]
            if bad.size:
                found[mode] = bad
        return found

    def check_stable(self) -> None:
        """Raise :class:`UnstableDesignError` if a linear mode of the loop is unstable."""
        if self.allow_unstable or self._tables.get("stable"):
            return
        bad = self.unstable_poles()
        if bad:
            words = "; ".join(
                f"{'in contact' if m.contact == CONTACT else 'in free space'}: "
                + ", ".join(f"{p.real:.3g}{p.imag:+.3g}j" for p in poles)
                for m, poles in bad.items())
            name = self.params.name if self.params is not None else "these parameters"
            raise UnstableDesignError(
                f"the closed loop with {name} is unstable ({words} rad/s): its simulation "
                "would only show a growing oscillation. Change the gains or the parameter "
                "set (for the worn seal, 'worn' is the set made consistent by the stated "
                "rule). In the Python API, build_model(..., allow_unstable=True) simulates it "
                "anyway")
        self._tables["stable"] = True

    def initial_z(self, states: dict[str, float] | None = None,
                  inputs: dict[str, float] | None = None) -> np.ndarray:
        z = np.zeros(self.nz)
        z[-1] = 1.0
        for name, value in {**(states or {}), **(inputs or {})}.items():
            z[self.index(name)] = value
        return z

    def equilibrium(self, mode: Mode, inputs: dict[str, float] | None = None) -> np.ndarray:
        """The augmented state at rest in ``mode`` with the inputs held.

        Parameters
        ----------
        mode : Mode
        inputs : dict of str to float, optional
            Held inputs by name (default zero).

        Returns
        -------
        np.ndarray
            ``z`` with the states solving ``A x + B u = 0`` in that mode.
        """
        if self.physics is not None:
            raise SettingError("plant = nonlinear: this starts from the linear modes' "
                               "equilibrium (equilibrium() solves A x + B u = 0), which the "
                               "nonlinear plant does not have in closed form; run it with "
                               "plant=linear, or simulate the nonlinear plant from rest")
        M = self.M[self.mode_index(mode)]
        n = len(self.states)
        z = self.initial_z(inputs=inputs)
        z[:n] = np.linalg.solve(M[:n, :n], -M[:n, n:] @ z[n:])
        return z

    def output_rows(self, name: str) -> np.ndarray:
        """The rows (one per mode) that give output ``name`` from ``z``."""
        return self.C[:, self.outputs.index(name), :]


def build_model(p: ParameterSet, loop: str = "servo", breakaway_lb: float | None = None,
                force_law: ForceLaw | None = None, allow_unstable: bool = False,
                plant: str | None = None) -> HybridModel:
    """The hybrid servo model for the engine, built once per distinct set of arguments.

    Equal parameter sets (whatever their names) give the same :class:`HybridModel`, so its
    transition tables are computed once per process.

    Parameters
    ----------
    p : ParameterSet
        ``pressure_limit_psi`` and ``current_limit_mA`` (None: no limit) enable those modes.
    loop : {"servo", "fine", "valve"}
        ``"servo"``: the analog servo with input ``thc`` (the digital rig: the computer
        sets ``thc`` through the D/A). ``"fine"``: the servo plus the continuous model of
        the computer (inputs ``thc_rate, thB, F_load, F_set``). ``"valve"``: no analog loops,
        the valve current ``i_da`` an input (FEEL2 with its loops in software; the
        impulse test of identification records).
    breakaway_lb : float, optional
        The barrier falls away when the contact force exceeds it.
    force_law : ForceLaw, optional
        Non-linear force law of the continuous computer model (``loop="fine"`` only).
    allow_unstable : bool
        Simulate even when a linear mode is unstable (default: refuse, with the poles).
    plant : {"linear", "nonlinear"}, optional
        Default ``p.plant`` (``--set plant=nonlinear``). ``"linear"``: the thesis's
        linearized plant with the set's ideal pressure and current
        limits. ``"nonlinear"``: the servo's own physics (``docs/nonlinear.md``): orifices
        between ``Ps`` and ``Pr``, two chambers, leakage, seal friction, stops, relief; the
        pressure limit then emerges from the supply (no ideal clamp) and ``current_limit_mA``
        limits the spool's opening. It adds the state ``P_mean`` and the outputs ``P1, P2``
        (and, with ``backlash_rad > 0``, the vane's states ``th_vane, w_vane``).

    Returns
    -------
    HybridModel

    Raises
    ------
    ParameterError
        For a nonlinear plant that is not physical (a chamber volume negative in the travel).
    """
    plant = p.plant if plant is None else plant
    if plant not in PLANTS:
        raise ValueError(f"plant must be one of {', '.join(PLANTS)}, not {plant!r}")
    # The loops' matrices do not depend on the computer's converters and shifts (the fine
    # loop only on its update rate, through wUP): models of sets that differ only there
    # are one model, so a sweep over the interface builds one.
    computer = RigInterface(update_hz=p.update_hz) if loop == "fine" else DEFAULT_INTERFACE
    q = p if p.interface == computer else p.replace(interface=computer)
    if plant == "nonlinear":
        return _nonlinear(q, loop, breakaway_lb, force_law)
    return _built(q, loop, breakaway_lb, force_law, allow_unstable)


def _balanced(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per mode the diagonal balancing of ``M`` (scipy's, no permutation) and the balanced
    matrix ``M s / s^T``; the scales from the cache when the same ``M`` gave them before."""
    def scales():
        out = np.ones(M.shape[:2])
        for k in range(M.shape[0]):
            _, (s, _perm) = scipy.linalg.matrix_balance(M[k], permute=False, separate=True)
            out[k] = s
        return {"scale": out}

    scale = cached_arrays("balancing", {"M": M}, scales, {"scale": M.shape[:2]})["scale"]
    Mb = np.empty_like(M)
    for k in range(M.shape[0]):
        Mb[k] = M[k] * scale[k][None, :] / scale[k][:, None]
    return scale, Mb


@functools.lru_cache(maxsize=64)
def _nonlinear(p: ParameterSet, loop: str, breakaway_lb: float | None,
               force_law: ForceLaw | None) -> HybridModel:
    """The nonlinear plant: the linear model's loop with its ``dP`` row handed to
    :func:`hydroservo.sim.servo.servo_rhs` and the state ``P_mean`` added after the others.

    The loop around the plant (valve, tachometer, controllers, sensor, computer model) and
    the guards stay the linear model's; the ideal limits go (the physics has its own).
    With backlash the vane's states ``th_vane, w_vane`` follow ``P_mean``.
    """
    coefficients = physics_coefficients(p)
    base = _built(p.replace(pressure_limit_psi=None, current_limit_mA=None), loop, breakaway_lb,
                  force_law, True)
    n = len(base.states)
    # Backlash: the vane's angle and rate after P_mean (th, th_dot are then the bar's).
    added = ("P_mean",) + (VANE_STATES if p.backlash_rad > 0.0 else ())
    nz = base.nz + len(added)
    old = np.r_[np.arange(n), np.arange(n + len(added), nz)]  # where each old z entry goes

    def widen(a):  # insert zero entries for the added states along the last axis
        out = np.zeros(a.shape[:-1] + (nz,))
        out[..., old] = a
        return out

    M = np.zeros((len(base.modes), nz, nz))
    M[:, old[:, None], old[None, :]] = base.M
    dP = base.index("dP")
    M[:, dP, :] = 0.0  # the chambers' flow balance is servo_rhs's
    if p.backlash_rad > 0.0:
        M[:, base.index("th_dot"), dP] = 0.0  # D dP drives the vane (servo_rhs)
    states = base.states + added
    C = widen(base.C)
    mid = 0.5 * (p.Ps + p.Pr)
    pressures = np.zeros((len(base.modes), 2, nz))
    for row, sign in ((0, 1.0), (1, -1.0)):
        pressures[:, row, dP] = 0.5 * sign
        pressures[:, row, n] = 1.0
        pressures[:, row, -1] = mid
    C = np.concatenate([C, pressures], axis=1)
    scale, Mb = _balanced(M)
    names = states + base.inputs
    idx = np.array([names.index(name) for name in PHYSICS_STATES + added[1:]],
                   dtype=np.int64)
    # The step rule: the loop's stiffest mode is the linear model's (its hydraulic rows
    # included); the plant's own rates are added step by step (servo_substeps).
    stiffest = max(float(np.max(np.abs(np.linalg.eigvals(m[:n, :n])))) for m in base.M)
    # The rows of M that read the dP state (the torque D dP / I, a pressure feedback PF),
    # after the physics' fields: servo_rhs corrects them to the floored load pressure while
    # a chamber cavitates. The same in every mode (contact and the limits act elsewhere).
    reads_dP = M[0, :, dP].copy()
    if not np.all(M[:, :, dP] == reads_dP):
        raise AssertionError("the loop's rows that read dP differ between modes")
    return HybridModel(states, base.inputs, base.outputs + ("P1", "P2"), base.modes, M, C,
                       widen(base.guards), base.n_guards, base.guard_target,
                       np.where(base.guard_clamp >= n, base.guard_clamp + len(added),
                                base.guard_clamp),
                       base.guard_value, widen(base.nl_b), widen(base.nl_c), base.nl_law, scale,
                       Mb, base.norm, params=base.params, allow_unstable=True, loop=loop,
                       breakaway_lb=breakaway_lb, physics=coefficients,
                       plant_kind=PLANT_SERVO, phys_idx=idx,
                       phys_par=np.concatenate([coefficients.array, reads_dP]),
                       stiffest_rate=stiffest)


@functools.lru_cache(maxsize=64)
def _built(p: ParameterSet, loop: str, breakaway_lb: float | None, force_law: ForceLaw | None,
           allow_unstable: bool) -> HybridModel:
    """:func:`build_model`, cached on its arguments in one order (equal sets share one)."""
    systems = {c: loop_matrices(p, loop, contact=bool(c == CONTACT)) for c in (FREE, CONTACT)}
    base = systems[FREE]
    states, inputs = base.states, base.inputs
    outputs = base.outputs + ("i_cmd",)
    n, m = len(states), len(inputs)
    nz = n + m + 1
    one = nz - 1
    idx = {name: k for k, name in enumerate(states + inputs)}

    def augmented(sys):
        M = np.zeros((nz, nz))
        M[:n, :n] = sys.A
        M[:n, n:n + m] = sys.B
        C = np.zeros((len(outputs), nz))
        C[:-1, :n] = sys.C
        C[:-1, n:n + m] = sys.D
        C[-1] = C[outputs.index("i")]
        return M, C

    pressure_levels = (0, 1, -1) if p.pressure_limit_psi is not None else (0,)
    current_levels = (0, 1, -1) if p.current_limit_mA is not None else (0,)
    contact_levels = (FREE, CONTACT, BROKEN) if breakaway_lb is not None else (FREE, CONTACT)
    modes = tuple(Mode(c, pr, cu) for c in contact_levels for pr in pressure_levels
                  for cu in current_levels)
    i_out = outputs.index("i")
    F_out = outputs.index("F")
    v_row, dP = idx["xs_dot"], idx["dP"]
    wV2 = p.wV**2

    Ms, Cs = [], []
    for mode in modes:
        M, C = augmented(systems[CONTACT if mode.contact == CONTACT else FREE])
        if mode.current:
            # Saturated valve current: the valve sees +-limit instead of the loops' command.
            c_i = C[i_out].copy()
            M[v_row] -= wV2 * c_i
            M[v_row, one] += wV2 * mode.current * p.current_limit_mA
            C[i_out] = 0.0
            C[i_out, one] = mode.current * p.current_limit_mA
        if mode.pressure:
            # Pressure at the hardware maximum: the excess flow goes over relief, dP' = 0.
            M[dP] = 0.0
        Ms.append(M)
        Cs.append(C)

    raw_dP = augmented(systems[FREE])[0][dP]  # flow balance, the same in every mode
    guard_lists = []
    for mode in modes:
        C = Cs[modes.index(mode)]
        g = []  # (row, target mode, clamp index, clamp value)
        gap = np.zeros(nz)
        gap[idx["th"]], gap[idx["thB"]] = 1.0, -1.0
        if mode.contact == FREE:
            g.append((gap, Mode(CONTACT, mode.pressure, mode.current), -1, 0.0))
        elif mode.contact == CONTACT:
            g.append((-gap, Mode(FREE, mode.pressure, mode.current), -1, 0.0))
            if breakaway_lb is not None:
                row = C[F_out].copy()
                row[one] -= breakaway_lb
                g.append((row, Mode(BROKEN, mode.pressure, mode.current), -1, 0.0))
        if p.pressure_limit_psi is not None:
            P = p.pressure_limit_psi
            if mode.pressure == 0:
                for sign in (1, -1):
                    row = np.zeros(nz)
                    row[dP], row[one] = sign, -P
                    g.append((row, Mode(mode.contact, sign, mode.current), dP, sign * P))
            else:
                g.append((-mode.pressure * raw_dP, Mode(mode.contact, 0, mode.current), -1, 0.0))
        if p.current_limit_mA is not None:
            lim = p.current_limit_mA
            c_i = Cs[modes.index(Mode(mode.contact, mode.pressure, 0))][i_out]
            if mode.current == 0:
                for sign in (1, -1):
                    row = sign * c_i
                    row = row.copy()
                    row[one] -= lim
                    g.append((row, Mode(mode.contact, mode.pressure, sign), -1, 0.0))
            else:
                row = -mode.current * c_i
                row = row.copy()
                row[one] += lim
                g.append((row, Mode(mode.contact, mode.pressure, 0), -1, 0.0))
        guard_lists.append(g)

    max_g = max(len(g) for g in guard_lists)
    guards = np.zeros((len(modes), max_g, nz))
    n_guards = np.zeros(len(modes), dtype=np.int64)
    target = np.zeros((len(modes), max_g), dtype=np.int64)
    clamp = -np.ones((len(modes), max_g), dtype=np.int64)
    value = np.zeros((len(modes), max_g))
    for k, g in enumerate(guard_lists):
        n_guards[k] = len(g)
        for j, (row, tgt, ci, cv) in enumerate(g):
            guards[k, j], target[k, j], clamp[k, j], value[k, j] = row, modes.index(tgt), ci, cv

    nl_b, nl_c = np.zeros(nz), np.zeros(nz)
    law = (0, 1.0, 0.0, math.inf, 0.0)
    if force_law is not None and not force_law.is_linear:
        if loop != "fine":
            raise ValueError("a non-linear force law in the analog loop needs loop='fine'; "
                             "the digital computer applies its own law")
        nl_b[idx["thc"]] = 1.0
        nl_c[idx["iF"]], nl_c[idx["F_set"]] = 1.0, -1.0
        law = (force_law.code, force_law.ref_lb, force_law.deadband_lb,
               math.inf if force_law.limit_lb is None else force_law.limit_lb, p.FG)

    M = np.stack(Ms)
    scale, Mb = _balanced(M)
    norm = float(max(np.abs(mb).sum(axis=0).max() for mb in Mb))
    return HybridModel(states, inputs, outputs, modes, M, np.stack(Cs), guards, n_guards,
                       target, clamp, value, nl_b, nl_c, law, scale, Mb, norm, params=p,
                       allow_unstable=allow_unstable, loop=loop, breakaway_lb=breakaway_lb)


# ----------------------------------------------------------------------------- compiled core


# ----------------------------------------------------------------------------- Python API


