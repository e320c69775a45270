"""Simulate one case: :func:`simulate`, the :class:`Simulation` it returns, :class:`Scenario`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..computer import feel
from ..computer.interface import FeelController
from ..errors import LimitError, PhysicalRangeError, SettingError, SimulationDivergedError
from .arm_nonlinear import arm_servo_substeps, arm_servo_violation
from .arm_plant import arm_step_tables
from .blocks import (
    CONTROLLER_FEEL,
    CONTROLLER_FEEL2,
    CONTROLLER_HAND,
    CONTROLLER_NONE,
    PLANT_ARM,
    PLANT_ARM_SERVO,
    PLANT_LINEAR,
    PLANT_SERVO,
    Controller,
    Coupling,
    Guards,
    LinearPart,
    Plant,
    Recorder,
    Schedule,
)
from .faults import Feel2Controller
from .hand_controller import HandController
from .hybrid import CONTACT, FREE, HybridModel, Mode
from .kernel import DIVERGED, RK4_NORM, plant_tables, run_steps
from .servo import (
    RK4_RATE_STEP,
    TRAVEL,
    describe_violation,
    floored_pressures,
    physical_records,
    servo_rate,
    servo_violation,
)

__all__ = ["MAX_NONLINEAR_SUBSTEPS", "MAX_RUN_SUBSTEPS", "MAX_STEP_SUBSTEPS", "ModelBlocks",
           "Scenario", "Simulation", "check_engine_work", "check_schedule", "plant_block",
           "simulate"]


@dataclass
class Scenario:
    """What to simulate: a model, where it starts, what drives it, for how long.

    The scenario builders of :mod:`hydroservo.sim.scenarios` return these;
    :func:`simulate` runs one and :func:`hydroservo.simulate_batch` many.

    Attributes
    ----------
    model : HybridModel
    t_end : float
        Duration, s.
    dt : float or None
        Output step, s; None with a controller (its update period).
    z0 : np.ndarray
        Initial augmented state.
    schedule : list of (time_s, input_name, value)
        Held inputs changed at given times.
    controller : FeelController or None
        The digital computer in the loop.
    mode : Mode or None
        Initial mode (default: the one ``z0`` is in).
    """

    model: HybridModel
    t_end: float
    dt: float | None
    z0: np.ndarray
    schedule: list = field(default_factory=list)
    controller: FeelController | None = None
    mode: Mode | None = None

    @property
    def step_s(self) -> float:
        """The step the engine takes: the controller's period, else ``dt``."""
        return self.controller.period_s if self.controller is not None else self.dt

    def simulate(self, **options) -> Simulation:
        """:func:`simulate` of this scenario (``options``: record_every, method, ...)."""
        return simulate(self, **options)


@dataclass
class Simulation:
    """What :func:`simulate` returns: time, the recorded ``z``, modes and outputs."""

    model: HybridModel
    t: np.ndarray
    z: np.ndarray
    mode: np.ndarray
    memory: np.ndarray | None = None
    io: np.ndarray | None = None

    def state(self, name: str) -> np.ndarray:
        return self.z[:, self.model.index(name)]

    def output(self, name: str) -> np.ndarray:
        rows = self.model.output_rows(name)[self.mode]
        return np.einsum("ij,ij->i", rows, self.z)

    def signal(self, name: str) -> np.ndarray:
        """A state, an input or an output by name."""
        if name in self.model.outputs:
            return self.output(name)
        return self.z[:, self.model.index(name)]

    def in_contact(self) -> np.ndarray:
        """Whether each record is in contact with the barrier."""
        return np.array([self.model.modes[m].contact == CONTACT for m in self.mode])

    def trace(self, columns: dict[str, str]) -> dict[str, np.ndarray]:
        """Named columns, time first: ``{"t_s": t, column: signal(name), ...}``.

        Parameters
        ----------
        columns : dict of str to str
            Column name (with its unit, ``"force_lb"``) to signal name (``"F"``), or to
            ``"contact"`` (1.0 in contact, else 0.0).
        """
        out = {"t_s": self.t}
        for column, name in columns.items():
            out[column] = (self.in_contact().astype(float) if name == "contact"
                           else self.signal(name))
        return out

    def to_pandas(self):
        """Every state, input and output against time, as a pandas DataFrame."""
        import pandas as pd

        names = self.model.states + self.model.inputs
        data = {"t_s": self.t, **{n: self.signal(n) for n in names},
                **{n: self.output(n) for n in self.model.outputs if n not in names}}
        return pd.DataFrame(data)


#: The most memory a run's recorded traces may take, bytes: the machine's share for one run
#: (the arrays are copied again into traces, tables and plots afterwards).
MAX_TRACE_BYTES = 512 * 2**20


def check_trace_memory(n_records: int, n_columns: int, extra_values: int = 0) -> None:
    """Refuse a run whose recorded traces would not fit :data:`MAX_TRACE_BYTES`.

    The one place the size of a run is checked, before anything is allocated.

    Raises
    ------
    LimitError
        With the size asked for, the limit and the most records that fit.
    """
    size = 8 * (n_records * n_columns + extra_values)
    if size > MAX_TRACE_BYTES:
        most = max(1, (MAX_TRACE_BYTES // 8 - extra_values) // n_columns)
        raise LimitError(
            f"the run would record {n_records:,} steps of {n_columns} signals, "
            f"{size / 2**30:.2f} GiB; the limit is {MAX_TRACE_BYTES / 2**30:.2f} GiB, about "
            f"{most:,} steps: give a larger dt_s or a shorter duration_s")


#: The most sub-steps one step of the engine may take: the exact transitions' sub-steps (a
#: guard's crossing is located on them) or RK4's. A step needs ``h |lambda| / c`` of them
#: for its fastest rate ``lambda``. Measured on a collision: with 2**15 sub-steps a step
#: (a lag pole at 1e8 rad/s, dt 1e-4 s) the contact is found as at any slower rate; with
#: 2**18 (a pole at 1e9 rad/s: update_hz = 1e9, or an oil column of 7e8 rad/s) the run
#: missed its contact, after 40 s. Beyond 2**16 the step is taken not to resolve the plant.
MAX_STEP_SUBSTEPS = 2**16
#: The most RK4 sub-steps one integrated run of the linear plant may take in all (steps x
#: sub-steps): about 12 s of the engine (1.2 us a sub-step, measured). The gross step at its
#: finest ``rk4_step_s`` (1e-7 s) over its 0.5 s takes 5,000,000.
MAX_RUN_SUBSTEPS = 10_000_000
#: The same for the nonlinear plant, whose sub-step costs about 2.9 us: about 12 s too.
MAX_NONLINEAR_SUBSTEPS = 4_000_000


def check_engine_work(model: HybridModel, blocks: ModelBlocks, n_steps: int, dt: float,
                      z0: np.ndarray, rk4: bool) -> None:
    """Refuse a run whose step does not resolve the plant, or whose integration would take
    more than :data:`MAX_RUN_SUBSTEPS`, before it starts.

    The one place a run's work is bounded (beside :func:`check_trace_memory`, its memory):
    the exact transitions' sub-steps per step (``n_sub``) within
    :data:`MAX_STEP_SUBSTEPS`; where the run is integrated (RK4: ``method="rk4"``, a
    non-linear force law, the nonlinear plant), the sub-steps of a step within it too and
    their total within :data:`MAX_RUN_SUBSTEPS` (:data:`MAX_NONLINEAR_SUBSTEPS` on the
    nonlinear plant, whose sub-step costs more). On the nonlinear plant the sub-steps are
    counted at the run's start (:func:`~hydroservo.sim.servo.servo_rate`): its stick band
    ``Ts / (w_stick I)`` does not change with the state, so a friction torque beyond what
    the step resolves (``Ts = 1e6`` lbf in: 35,000 sub-steps a step) is refused here.

    Parameters
    ----------
    model : HybridModel
    blocks : ModelBlocks
        The model's blocks from :func:`kernel_arguments` (its ``n_sub`` and ``n_rk``).
    n_steps : int
    dt : float
        The step, s.
    z0 : np.ndarray
        The initial state.
    rk4 : bool
        ``method == "rk4"``.

    Raises
    ------
    LimitError
        With the sub-steps asked for, the fastest rate and what sets it, and the limit.
    """
    n_sub, n_rk = blocks.linear_part.n_sub, blocks.linear_part.n_rk
    law, phys_idx, phys_par = blocks.coupling.law, blocks.plant.idx, blocks.plant.par
    physics = blocks.plant.kind != PLANT_LINEAR
    servo = blocks.plant.kind == PLANT_SERVO
    integrated = rk4 or physics or law[4] != 0.0
    where = "the exact transitions"
    per_step = n_sub
    if integrated:
        where = "RK4"
        per_step = n_rk
        if servo:
            per_step = max(n_rk, int(math.ceil(dt * servo_rate(z0, phys_idx, phys_par)
                                               / RK4_RATE_STEP)))
        elif blocks.plant.kind == PLANT_ARM_SERVO:  # every joint's rule, as the run's
            per_step = max(n_rk, arm_servo_substeps(z0, phys_idx, phys_par, dt))
    rate = model.norm  # the balanced matrix's norm: its fastest rate, 1/s
    cause = ""
    if physics:
        rate = per_step / dt * RK4_RATE_STEP
    if servo:
        p = model.physics.params
        stick = p.Ts / (p.w_stick * p.I) if p.Ts > 0 else 0.0
        if stick >= 0.5 * rate:
            cause = (f" (the seal's stick band Ts / (w_stick I) = {stick:.3g} 1/s: Ts = "
                     f"{p.Ts:g} lbf in, w_stick = {p.w_stick:g} rad/s)")
    fix = "a smaller step (dt_s), or parameters with slower dynamics"
    if per_step > MAX_STEP_SUBSTEPS:
        raise LimitError(
            f"the step of {dt:g} s does not resolve the plant: {where} would need "
            f"{per_step:,} sub-steps a step for its fastest rate, about {rate:.3g} 1/s"
            f"{cause}; the engine takes at "
            f"most {MAX_STEP_SUBSTEPS:,} (2**16): {fix}")
    total = n_steps * per_step
    limit = MAX_NONLINEAR_SUBSTEPS if physics else MAX_RUN_SUBSTEPS
    if integrated and total > limit:
        hint = ""
        if cause:
            p = model.physics.params
            most = p.Ts * limit / total
            hint = f"; with these steps Ts up to about {most:.3g} lbf in fits"
        raise LimitError(
            f"the run would take {total:,} RK4 sub-steps ({n_steps:,} steps of {dt:g} s, "
            f"{per_step:,} each for the plant's fastest rate, about {rate:.3g} 1/s{cause}); "
            f"a run takes at most "
            f"{limit:,}: a shorter duration_s, a coarser RK4 step or slower dynamics{hint}")


def simulate(model: HybridModel | Scenario, t_end: float | None = None,
             dt: float | None = None, z0: np.ndarray | None = None,
             mode: Mode | None = None, schedule: Sequence[tuple[float, str, float]] | None = None,
             controller: FeelController | None = None, record_every: int = 1,
             method: str = "exact", rk4_step_s: float | None = None) -> Simulation:
    """Simulate one case.

    Parameters
    ----------
    model : HybridModel or Scenario
        From :func:`~hydroservo.sim.hybrid.build_model`, or a whole :class:`Scenario`:
        its fields then give ``z0``, ``mode``, ``schedule`` and ``controller`` (passing them
        too is an error), and ``t_end`` and ``dt`` unless given.
    t_end : float
        Duration, s.
    dt : float, optional
        Output step, s (the engine is exact between steps, so ``dt`` sets only where
        results are seen). With a controller the step is its update period and ``dt`` may
        be left out.
    z0 : np.ndarray, optional
        Initial augmented state (:meth:`HybridModel.initial_z`); default all zero.
    mode : Mode, optional
        Initial mode; default: from the sign of the contact gap at ``z0``.
    schedule : list of (time_s, input_name, value)
        Held inputs changed at given times (rounded to the step grid).
    controller : FeelController, optional
        The digital computer; it sets ``thc`` at every update.
    record_every : int
        Keep every n-th step (0: keep nothing but the end).
    method : {"exact", "rk4"}
        ``"exact"``: matrix-exponential transitions (the default; a non-linear force law
        forces RK4). ``"rk4"``: fixed-step 4th-order Runge-Kutta inside each step, as the
        thesis integrated (sub-steps keep ``||M|| h`` below 0.05).
    rk4_step_s : float, optional
        The RK4 step instead of that automatic one (rounded to divide ``dt``): to see what
        a coarser fixed step, such as the thesis's, does to the answer.

    Returns
    -------
    Simulation

    Raises
    ------
    SimulationDivergedError
        When the state leaves the physical range (an unstable loop).
    """
    if isinstance(model, Scenario):
        given = [k for k, v in (("z0", z0), ("mode", mode), ("schedule", schedule),
                                ("controller", controller)) if v is not None]
        if given:
            raise ValueError(f"simulate(scenario, ...): {', '.join(given)} come from the "
                             "scenario; change the scenario instead")
        s = model
        model, t_end, z0 = s.model, s.t_end if t_end is None else t_end, s.z0
        dt = s.dt if dt is None else dt
        schedule, controller, mode = s.schedule, s.controller, s.mode
    dt = step_of(controller, dt)
    if t_end is None:
        raise ValueError("simulate needs t_end")
    if not (dt > 0 and t_end > 0):
        raise ValueError("t_end and dt must be positive")
    if method not in ("exact", "rk4"):
        raise ValueError(f"method must be 'exact' or 'rk4', not {method!r}")
    if record_every < 0:
        raise ValueError(f"record_every = {record_every}: 0 (the end only) or more")
    if controller is not None and getattr(controller, "da_input", "thc") not in model.inputs:
        raise ValueError(f"the controller's D/A drives {controller.da_input}: it needs "
                         f"build_model(p, {controller.model_loop!r})")
    if controller is not None and not hasattr(controller, "da_input") \
            and "thc" not in model.inputs:
        raise ValueError("the digital controller sets the position command thc: it needs the "
                         "analog servo model, build_model(p, 'servo')")
    n_steps = int(round(t_end / dt))
    z = model.initial_z() if z0 is None else np.array(z0, dtype=float)
    m0 = initial_mode(model, z, mode)
    if rk4_step_s is not None and not 0 < rk4_step_s <= dt:
        raise ValueError(f"rk4_step_s = {rk4_step_s}: must lie in (0, dt = {dt}]")
    blocks, sched = kernel_arguments(model, dt, schedule, rk4_step_s)
    check_engine_work(model, blocks, n_steps, dt, z, method == "rk4")
    rec_every = max(record_every, 0)
    n_rec = n_steps // rec_every + 1 if rec_every else 1
    check_trace_memory(n_rec, model.nz + 1, n_steps + 1 if controller else 0)
    rec_z = np.zeros((n_rec, model.nz))
    rec_mode = np.zeros(n_rec, dtype=np.int64)
    ctrl_int, ctrl_real, mem, io, noise = controller_arrays(model, controller, n_steps)
    ctrl = Controller(controller_kind(controller), ctrl_int, ctrl_real, mem, io, noise)
    done, mode_end, n_got = run_steps(z, m0, n_steps, dt, *blocks, sched, ctrl,
                                      Recorder(rec_every, rec_z, rec_mode, *NO_SIGNALS),
                                      method == "rk4")
    if done < n_steps:
        check_physical(model, z, done * dt)
        raise SimulationDivergedError(
            f"the simulation diverged at t = {done * dt:.4g} s (a state passed "
            f"{DIVERGED:.0e}): the loop is unstable with these parameters")
    if not rec_every:
        rec_z[0], rec_mode[0] = z, mode_end
        if model.physics is not None:  # as every record: the chambers' floored pressures
            physical_records(rec_z, model.phys_idx, model.phys_par)
    t = np.arange(n_got) * dt * rec_every if rec_every else np.array([n_steps * dt])
    return Simulation(model, t, rec_z[:n_got] if rec_every else rec_z, rec_mode[:len(t)],
                      memory=mem if controller else None, io=io if controller else None)


def check_physical(model: HybridModel, z: np.ndarray, t_s: float) -> None:
    """Raise :class:`~hydroservo.errors.PhysicalRangeError` if the nonlinear plant's state
    ``z`` (where a run stopped, at ``t_s``) has left its physical range."""
    if model.plant_kind == PLANT_ARM_SERVO:
        code = arm_servo_violation(z, model.phys_idx, model.phys_par)
        if code == TRAVEL:
            at = {n[:-3]: z[model.index(n)] for n in model.states if n.endswith(".th")}
            raise PhysicalRangeError(
                f"the arm's nonlinear joints stopped at t = {t_s:.4g} s: "
                f"{describe_violation(code)} at a joint; the joints' angles (rad): "
                + ", ".join(f"{n} {v:.4g}" for n, v in at.items()))
        return
    if model.physics is None:
        return
    code = servo_violation(z, model.phys_idx, model.phys_par)
    if code:
        p1, p2 = floored_pressures(z, model.phys_idx, model.phys_par)
        raise PhysicalRangeError(
            f"the nonlinear plant stopped at t = {t_s:.4g} s: {describe_violation(code)}; "
            f"P1 = {p1:.5g} psi, P2 = {p2:.5g} psi (supply {model.physics.params.Ps:g}, "
            f"return {model.physics.params.Pr:g}), th = {z[model.index('th')]:.4g} rad "
            f"(stops at +-{model.physics.params.vane_stop_rad:g})")


def initial_mode(model: HybridModel, z: np.ndarray, mode: Mode | None = None) -> int:
    """Index of the initial mode: ``mode``, or the one the state ``z`` is in.

    Contact from the sign of the gap; the pressure and current limits from the initial
    pressure and the loops' initial current command (a step command saturates at once).
    A pressure beyond its limit is clamped to it in ``z``.
    """
    if mode is None and len(model.modes) == 1:
        return 0  # one mode (the arm): nothing to decide
    if mode is None:
        gap = z[model.index("th")] - z[model.index("thB")]
        contact = CONTACT if gap > 0 else FREE
        pressure = current = 0
        p = model.params
        if p is not None and p.pressure_limit_psi is not None:
            dP = model.index("dP")
            if abs(z[dP]) >= p.pressure_limit_psi:
                pressure = 1 if z[dP] > 0 else -1
                z[dP] = pressure * p.pressure_limit_psi
        if p is not None and p.current_limit_mA is not None:
            row = model.output_rows("i_cmd")[model.mode_index(Mode(contact))]
            i_cmd = float(row @ z)
            if abs(i_cmd) > p.current_limit_mA:
                current = 1 if i_cmd > 0 else -1
        mode = Mode(contact, pressure, current)
    return model.mode_index(mode)


class ModelBlocks(NamedTuple):
    """The blocks of :func:`~hydroservo.sim.kernel.run_steps` a model gives for one step,
    in its argument order (``run_steps(z, mode, n, h, *blocks, schedule, ...)``)."""

    linear_part: LinearPart
    guards: Guards
    plant: Plant
    coupling: Coupling


def plant_block(model: HybridModel) -> Plant:
    """The plant block of a model: the linear plant (none), the nonlinear servo's
    indices and parameters (:mod:`hydroservo.sim.servo`), or the arm's
    (:mod:`hydroservo.sim.arm_plant`)."""
    return Plant(model.plant_kind, model.phys_idx, model.phys_par)


def kernel_arguments(model: HybridModel, dt: float, schedule=None,
                     rk4_step_s: float | None = None) -> tuple[ModelBlocks, Schedule]:
    """The arguments of :func:`~hydroservo.sim.kernel.run_steps` that depend on the model,
    the step and the schedule.

    Shared by :func:`simulate` and :func:`hydroservo.sim.batch.simulate_batch`, so that both
    hand the one stepping loop the same arrays.

    Returns
    -------
    blocks : ModelBlocks
        The linear part, guards, plant block and coupling
        (:mod:`hydroservo.sim.blocks`); the coupling's ``read_rows`` are the force output
        row of every mode (what the controller's A/D converts).
    sched : Schedule
    """
    model.check_stable()
    check_schedule(schedule, model)
    # Built once per model and step (a run's set-up was a tenth of a 0.5 s run's time); the
    # kernel only reads these arrays.
    blocks = model.cached(("kernel arguments", round(dt, 15), rk4_step_s),
                          lambda: _model_blocks(model, dt, rk4_step_s))
    if not schedule:
        return blocks, NO_SCHEDULE
    events = sorted(schedule, key=lambda e: e[0])
    sched = Schedule(np.array([int(round(t / dt)) for t, _, _ in events], dtype=np.int64),
                     np.array([model.index(name) for _, name, _ in events], dtype=np.int64),
                     np.array([v for _, _, v in events], dtype=float))
    return blocks, sched


def check_schedule(schedule, model: HybridModel) -> None:
    """Refuse a schedule the engine would misread, naming the event.

    The engine applies the events in order as its step count reaches each one's step: an
    event at a negative time was never reached, and with it every event after it (the
    loop waits for it), silently. So a schedule lists ``(time_s, name, value)`` events in
    time order (equal times keep their order), each time finite and at least 0 (an event
    after the run's end is allowed and never applied), each name a state or input of the
    model, each value finite.

    Parameters
    ----------
    schedule : sequence of (float, str, float) or None
    model : HybridModel

    Raises
    ------
    SettingError
        Naming the event (counted from 1) and the rule it breaks.
    """
    names = model.states + model.inputs
    known = set(names)
    previous = 0.0
    for k, event in enumerate(schedule or (), start=1):
        if not isinstance(event, tuple | list) or len(event) != 3:
            raise SettingError(f"schedule event {k} = {event!r}: must be (time_s, name, value)")
        t, name, value = event
        # (the event's description is made only for an error: for every event it took
        # most of a 0.5 s arm run's set-up)
        if not isinstance(name, str) or name not in known:
            raise SettingError(f"{_event(k, event)}: {name!r} is neither a state nor an input "
                               f"of the model ({', '.join(names)})")
        for label, x in (("time", t), ("value", value)):
            if isinstance(x, bool) or not isinstance(x, _NUMBER) or not math.isfinite(x):
                raise SettingError(f"{_event(k, event)}: its {label} must be a finite number")
        if t < 0:
            raise SettingError(f"{_event(k, event)}: an event must come at t >= 0 (the run "
                               "starts at 0)")
        if t < previous:
            raise SettingError(f"{_event(k, event)}: comes before the event listed ahead of it "
                               f"(at t = {previous:g} s): list the events in time order")
        previous = t


_NUMBER = (int, float, np.integer, np.floating)


def _event(k: int, event) -> str:
    t, name, value = event
    return f"schedule event {k} ({name!r} = {value!r} at t = {t!r} s)"


#: The schedule of a run without one.
NO_SCHEDULE = Schedule(np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0))
#: The signal fields of the :class:`~hydroservo.sim.blocks.Recorder` of a run that records
#: none (``sig_rows, sig_code, sig_coef, sig_out, case``).
NO_SIGNALS = (np.zeros((0, 1, 1)), np.zeros(0, dtype=np.uint64), np.zeros(0),
              np.zeros((0, 1, 0)), 0)


def _model_blocks(model: HybridModel, dt: float, rk4_step_s: float | None) -> ModelBlocks:
    """The blocks of :func:`kernel_arguments`, for one step."""
    if model.plant_kind == PLANT_LINEAR:
        Estep, Esub, n_sub = model.tables(dt)
    else:  # integrated only: zeros hold the transitions' place, which the kernel never reads
        Estep = Esub = np.zeros_like(model.M)
        n_sub = 1
    if rk4_step_s is not None:
        n_rk = max(1, round(dt / rk4_step_s))
    elif model.plant_kind == PLANT_ARM:
        # The arm's step takes its joint loops exactly (arm_plant.arm_advance): no step rule
        # from their rates; one integrating-factor RK4 step an update.
        n_rk = 1
    elif model.plant_kind == PLANT_LINEAR:
        n_rk = max(1, math.ceil(dt * model.norm / RK4_NORM))
    else:
        # The nonlinear plant's step rule (docs/nonlinear.md): h |lambda| <= RK4_RATE_STEP
        # for the loop's stiffest mode here, and for the plant's own rates step by step
        # (servo_substeps).
        n_rk = max(1, math.ceil(dt * model.stiffest_rate / RK4_RATE_STEP))
    # the A/D's row (the rig's force); a model without one (the arm) reads zeros
    F_row = (model.output_rows("F").copy() if "F" in model.outputs
             else np.zeros((len(model.modes), model.nz)))
    ET, width, g_code, g_coef, f_code, f_coef = plant_tables(Estep, model.guards,
                                                             model.guard_slopes, F_row)
    return ModelBlocks(
        LinearPart(Estep, Esub, n_sub, n_rk, model.M, model.M_balanced, model.scale, ET,
                   width),
        Guards(model.guards, model.guard_slopes, model.n_guards, model.guard_target,
               model.guard_clamp, model.guard_value, g_code, g_coef),
        # The arm's own step (exact joint loops) has no guards: an arm with modes (a
        # surface at the hand) goes by the loop's RK4, which locates their crossings.
        (Plant(model.plant_kind, *arm_step_tables(model.M[0], model.phys_idx,
                                                  model.phys_par, dt, n_rk))
         if model.plant_kind == PLANT_ARM and len(model.modes) == 1
         else plant_block(model)),
        Coupling(model.nl_b, model.nl_c, np.array(model.nl_law, dtype=float), F_row, f_code,
                 f_coef))


def controller_arrays(model: HybridModel, controller: FeelController | None, n_steps: int
                      ) -> tuple[np.ndarray, ...]:
    """``ctrl_int, ctrl_real, mem, io, noise`` of a controller for ``run_steps``.

    FEEL's memory and I/O words come back after START, the noise drawn for every update.
    Without a controller, placeholders of the right types.
    """
    if controller is None:
        return (np.zeros(7, dtype=np.int64), np.zeros(5), np.zeros(1, dtype=np.int64),
                np.zeros(feel.IO_SIZE, dtype=np.int64), np.zeros(n_steps + 1))
    if isinstance(controller, Feel2Controller | HandController):
        return controller.engine_arrays(model, n_steps)
    mem, io = controller.started()
    return (controller.int_row(model.index("thc")), controller.real_row(), mem, io,
            controller.noise(n_steps + 1))


def controller_kind(controller: FeelController | None) -> int:
    """The kernel's controller kind for a controller (none, FEEL or FEEL2)."""
    if controller is None:
        return CONTROLLER_NONE
    if isinstance(controller, HandController):
        return CONTROLLER_HAND
    return CONTROLLER_FEEL2 if isinstance(controller, Feel2Controller) else CONTROLLER_FEEL


def step_of(controller: FeelController | None, dt: float | None) -> float:
    """The engine's step: the controller's update period, else ``dt``.

    Raises
    ------
    ValueError
        Without either, or when ``dt`` disagrees with the controller's period.
    """
    if controller is None:
        if dt is None:
            raise ValueError("dt is needed without a controller (the output step)")
        return dt
    if dt is not None and not math.isclose(dt, controller.period_s, rel_tol=1e-9):
        raise ValueError(f"dt = {dt:g} s disagrees with the controller's update period "
                         f"{controller.period_s:g} s (1/update_hz): leave dt out")
    return controller.period_s
