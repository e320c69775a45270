"""Scenario builders: the thesis's runs as typed descriptions the engine simulates.

Each builder takes a parameter set and typed arguments (no settings dicts) and returns a
:class:`~hydroservo.sim.simulate.Scenario`; :func:`hydroservo.simulate` runs it.
"""

from __future__ import annotations

import functools

import numpy as np

from ..computer.interface import FeelController, RigInterface
from ..computer.scaling import feel_memory, shift_for_fg
from ..errors import SettingError
from ..model.control_laws import ForceLaw
from ..model.plant import NO_BARRIER_RAD
from ..params import ParameterSet
from .hybrid import build_model
from .simulate import Scenario, Simulation, simulate

__all__ = ["FAILURES", "approach", "computer_failure", "digital_interface", "rig", "servo_params",
           "step"]

#: The computer failures :func:`computer_failure` runs.
FAILURES = ("frozen", "lost")


@functools.lru_cache(maxsize=256)
def servo_params(p: ParameterSet) -> ParameterSet:
    """``p`` with FG at 0: the analog servo under the digital computer.

    The servo's model does not hold FG (FEEL applies it), so cases that differ only in FG
    share one model and one static stiffness.
    """
    return p if p.FG == 0.0 else p.replace(FG=0.0)


@functools.lru_cache(maxsize=1024)
def digital_interface(p: ParameterSet, FG: float | None = None) -> RigInterface:
    """``p.interface`` with FEEL's force shift set from FG: the digital computer over the
    analog servo (:func:`servo_params`).

    The one place a parameter set's force gain becomes the interface's force shift: the
    shift whose FG is nearest (:func:`~hydroservo.computer.scaling.shift_for_fg`), at the
    interface's own update rate. A run at another rate passes
    ``p.replace(update_hz=...)``.

    Parameters
    ----------
    p : ParameterSet
        Its interface (update rate, scales, SHFTP) and, by default, its FG.
    FG : float, optional
        The requested force gain, rad/(s lbf) (default ``p.FG``).

    Returns
    -------
    RigInterface
        Its ``force_shift`` the nearest shift; ``physical_fg(interface)`` is the FG it
        realises.

    Raises
    ------
    SettingError
        When FG is not a finite number > 0.
    """
    q = shift_for_fg(p.FG if FG is None else FG, p.interface)
    return p.interface.replace(force_shift=q.setting)


def step(p: ParameterSet, amplitude_rad: float, t_end: float, dt: float,
         limits: bool = False, allow_unstable: bool = False, plant: str | None = None
         ) -> Scenario:
    """A step of the position command through the analog servo in free space.

    Parameters
    ----------
    p : ParameterSet
    amplitude_rad : float
        Command step, rad.
    t_end, dt : float
        Duration and output step, s.
    limits : bool
        Keep the set's pressure and current limits (default: the thesis's linear model).
    allow_unstable : bool
        Skip the engine's stability check (a strategy whose contact mode, never entered
        here, is unstable).
    plant : {"linear", "nonlinear"}, optional
        The plant (default ``p.plant``; :func:`~hydroservo.sim.hybrid.build_model`);
        ``limits`` keeps the
        nonlinear plant's spool travel limit (``current_limit_mA``).

    Returns
    -------
    Scenario
    """
    q = p if limits else p.replace(pressure_limit_psi=None, current_limit_mA=None)
    model = build_model(q, "servo", allow_unstable=allow_unstable, plant=plant)
    z0 = model.initial_z(inputs={"thc": amplitude_rad, "thB": NO_BARRIER_RAD})
    return Scenario(model, t_end, dt, z0)


def approach(p: ParameterSet, rate: float, barrier_rad: float | None, t_end: float,
             dt: float, breakaway_lb: float | None = None, load_lb: float = 0.0,
             load_on_s: float = 0.0, load_off_s: float | None = None,
             force_setpoint_lb: float = 0.0, force_law: ForceLaw | None = None,
             plant: str | None = None) -> Scenario:
    """A fine-motion run with the thesis's continuous computer model (9 states).

    The computer integrates ``rate - FG phi(F - F_set)``; the arm meets a barrier (or
    none), a load may act on the sensor.

    Parameters
    ----------
    p : ParameterSet
    rate : float
        Commanded rate ``thc_rate``, rad/s.
    barrier_rad : float or None
        Barrier angle; None: no barrier.
    t_end, dt : float
        Duration and output step, s.
    breakaway_lb : float, optional
        The barrier falls away above this contact force.
    load_lb, load_on_s, load_off_s : float
        A load on the sensor from ``load_on_s`` until ``load_off_s`` (None: to the end).
    force_setpoint_lb : float
        Force setpoint ``F_set``, lbf.
    force_law : ForceLaw, optional
        The force-feedback law (default linear).
    plant : {"linear", "nonlinear"}, optional
        The plant (default ``p.plant``; :func:`~hydroservo.sim.hybrid.build_model`).

    Returns
    -------
    Scenario
    """
    model = build_model(p, "fine", breakaway_lb=breakaway_lb, force_law=force_law,
                        plant=plant)
    barrier = NO_BARRIER_RAD if barrier_rad is None else barrier_rad
    z0 = model.initial_z(inputs={"thc_rate": rate, "thB": barrier, "F_set": force_setpoint_lb})
    schedule = []
    if load_lb:
        schedule.append((load_on_s, "F_load", load_lb))
        if load_off_s is not None and load_off_s < load_on_s:
            raise SettingError(f"load_off_s = {load_off_s:g} s comes before load_on_s = "
                               f"{load_on_s:g} s: the load is removed after it is applied "
                               "(the other way round, the load stayed on to the end)")
        if load_off_s is not None:
            schedule.append((load_off_s, "F_load", 0.0))
    return Scenario(model, t_end, dt, z0, schedule)


def computer_failure(p: ParameterSet, failure: str, fail_s: float, scenario: Scenario,
                     ) -> tuple[Simulation, Simulation]:
    """An :func:`approach` in which the computer fails at ``fail_s``.

    Parameters
    ----------
    p : ParameterSet
        The set as it runs (its FG1 and pressure limit apply before and after).
    failure : {"frozen", "lost"}
        ``"frozen"``: the computer stops updating, the command ``thc`` holds.
        ``"lost"``: the force reading is lost (read as 0), the integrator drives on at
        ``thc_rate``.
    fail_s : float
        Failure time, s (within the scenario's ``t_end``).
    scenario : Scenario
        The :func:`approach` of ``p`` that fails.

    Returns
    -------
    before, after : Simulation
        The run up to the failure, and from it to ``t_end`` (its time from the failure).
    """
    if failure not in FAILURES:
        raise ValueError(f"failure must be one of {FAILURES}, not {failure!r}")
    before = simulate(scenario, t_end=fail_s)
    # After the failure the computer no longer sees the force (FG = 0); the integrator
    # either stops (thc_rate = 0: thc holds) or drives on at the commanded rate.
    model = build_model(p.replace(FG=0.0), "fine", breakaway_lb=scenario.model.breakaway_lb,
                        plant=scenario.model.plant)
    z = before.z[-1].copy()
    if failure == "frozen":
        z[model.index("thc_rate")] = 0.0
    after = simulate(model, scenario.t_end - before.t[-1], scenario.dt, z,
                     mode=before.model.modes[before.mode[-1]])
    return before, after


def rig(p: ParameterSet, comrat: int, duration_s: float, barrier_rad: float | None = None,
        load_lb: float = 0.0, load_on_s: float = 0.0, force_shift: int | None = None,
        seed: int = 0, interface: RigInterface | None = None,
        memory: np.ndarray | None = None, plant: str | None = None) -> Scenario:
    """The digital rig: FEEL at ``interface.update_hz`` driving the analog servo.

    Parameters
    ----------
    p : ParameterSet
        The servo (its FG is FEEL's business: the model uses :func:`servo_params`).
    comrat : int
        Constant COMRAT word (:func:`hydroservo.computer.scaling.feel_memory`).
    duration_s : float
    barrier_rad : float, optional
        None: no barrier.
    load_lb, load_on_s : float
        Constant load on the sensor from ``load_on_s``.
    force_shift : int, optional
        FEEL's force shift. Default: with ``interface`` given, its own; else the shift
        whose FG is nearest to ``p.FG`` (:func:`digital_interface`).
    seed : int
        Noise seed.
    interface : RigInterface, optional
        Default ``p.interface``.
    memory : np.ndarray, optional
        FEEL's memory (default :func:`feel_memory` of ``comrat``, checked against the run).
    plant : {"linear", "nonlinear"}, optional
        The servo's plant (default ``p.plant``; :func:`~hydroservo.sim.hybrid.build_model`).

    Returns
    -------
    Scenario
    """
    iface = p.interface if interface is None else interface
    if force_shift is None and interface is None and p.FG > 0:
        iface = digital_interface(p)
    if force_shift is not None and force_shift != iface.force_shift:
        iface = iface.replace(force_shift=force_shift)
    model = build_model(servo_params(p), plant=plant)
    barrier = NO_BARRIER_RAD if barrier_rad is None else barrier_rad
    z0 = model.initial_z(inputs={"thB": barrier})
    schedule = [(load_on_s, "F_load", load_lb)] if load_lb else []
    mem = feel_memory(comrat, duration_s, iface) if memory is None else memory
    return Scenario(model, duration_s, None, z0, schedule,
                    FeelController(iface, mem, seed=seed))
