"""Many cases through the one engine at once: :func:`simulate_batch`.

A second compiled function loops over the cases in parallel (``numba.prange``; serially for
one case or one thread) and calls the kernel's :func:`~hydroservo.sim.kernel.run_steps` for
each, in bounded chunks that keep only the signals asked for, or only a ``metric``'s
per-case numbers. As Drake's ``MonteCarloSimulation``: scenarios in, an output function per
chunk, a table out.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numba
import numpy as np

from ..computer.interface import FeelController
from ..errors import (
    PhysicalRangeError,
    SettingError,
    SimulationDivergedError,
    UnstableDesignError,
)
from ..params import ParameterSet
from .blocks import Controller, Recorder
from .hybrid import CONTACT, HybridModel, Mode, build_model
from .kernel import row_terms, run_steps
from .servo import servo_violation
from .simulate import (
    Scenario,
    Simulation,
    check_engine_work,
    check_physical,
    controller_arrays,
    controller_kind,
    initial_mode,
    kernel_arguments,
    step_of,
)

__all__ = ["PARALLEL_LAUNCH", "BatchChunk", "BatchResult", "signal_rows", "simulate_batch"]

#: Memory a chunk's recorded signals (and noise sequences) may take, bytes.
CHUNK_BYTES = 64 * 2**20
#: Pseudo-signals besides the model's states, inputs and outputs.
PSEUDO_SIGNALS = ("contact", "mode")
#: One parallel launch at a time: numba's workqueue threading layer must not be entered by
#: two threads at once (a threaded dask worker, say); each launch uses every core anyway.
#: Every compiled ``prange`` loop of the package (the batch, the limit-cycle classifier)
#: runs under it.
PARALLEL_LAUNCH = threading.Lock()


# ----------------------------------------------------------------------------- compiled

@numba.njit(cache=True, error_model="numpy")
def _run_case(i, z0s, m0s, n_steps, h, linear_part, guards, plant, coupling, schedule,
              controller, ctrl_int, ctrl_real, mem, io, noise, ctrl_pick, noise_pick,
              rec_every, n_rec, use_rk4, sig_rows, sig_code, sig_coef, sig_out, keep_full,
              full_z, full_mode, z_end, mode_end, done):
    """Run ``run_steps`` for case ``i``, recording the signals ``sig_rows`` as it goes.

    The model's blocks (``linear_part`` ... ``schedule``) are the cases' own; the
    controller (kind ``controller``) and recorder blocks are built here from the case's
    rows.

    ``z0s[i]``, ``m0s[i]``, the controller rows ``ctrl_pick[i]`` of ``ctrl_int`` ... ``io``
    and the noise row ``noise_pick[i]``. ``sig_out[s, i, r]`` is signal ``s`` (row
    ``sig_rows[s, mode]``, its non-zero terms ``sig_code``, ``sig_coef``:
    :func:`~hydroservo.sim.kernel.row_terms`) at record ``r``, which
    ``run_steps`` writes; records after a divergence are NaN (``sig_out`` comes
    uninitialised: a fill of the whole chunk first was a second pass over its memory).
    """
    nz = z0s.shape[1]
    ci = ctrl_pick[i]
    ni = noise_pick[i]
    z = z0s[i].copy()
    if keep_full:
        rec_z = full_z[i]
        rec_mode = full_mode[i]
    else:  # the signals only, written by run_steps: no trace of z to keep and reduce
        rec_z = np.zeros((0, nz))
        rec_mode = np.zeros(0, dtype=np.int64)
    steps, m_end, n_got = run_steps(
        z, m0s[i], n_steps, h, linear_part, guards, plant, coupling, schedule,
        Controller(controller, ctrl_int[ci], ctrl_real[ci], mem[ci], io[ci], noise[ni]),
        Recorder(rec_every, rec_z, rec_mode, sig_rows, sig_code, sig_coef, sig_out, i),
        use_rk4)
    done[i] = steps
    mode_end[i] = m_end
    for c in range(nz):
        z_end[i, c] = z[c]
    for s in range(sig_out.shape[0]):  # records after a divergence: none
        for r in range(n_got, sig_out.shape[2]):
            sig_out[s, i, r] = np.nan


@numba.njit(parallel=True, cache=True, error_model="numpy")
def _run_cases_parallel(z0s, m0s, n_steps, h, linear_part, guards, plant, coupling, schedule,
                        controller, ctrl_int, ctrl_real, mem, io, noise, ctrl_pick,
                        noise_pick, rec_every, n_rec, use_rk4, sig_rows, sig_code, sig_coef,
                        sig_out, keep_full, full_z, full_mode, z_end, mode_end, done):
    """:func:`_run_case` for every case, on numba's threads (``prange``).

    ``prange``'s index is unsigned; cast to the serial loop's signed one, the two loops
    share one compiled :func:`_run_case` (and one ``run_steps``): two were half the
    batch's compile time (``docs/engine.md``).
    """
    for i in numba.prange(z0s.shape[0]):
        _run_case(numba.int64(i), z0s, m0s, n_steps, h, linear_part, guards, plant,
                  coupling, schedule, controller, ctrl_int, ctrl_real, mem, io, noise,
                  ctrl_pick, noise_pick, rec_every, n_rec, use_rk4, sig_rows, sig_code,
                  sig_coef, sig_out, keep_full, full_z, full_mode, z_end, mode_end, done)


@numba.njit(cache=True, error_model="numpy")
def _run_cases_serial(z0s, m0s, n_steps, h, linear_part, guards, plant, coupling, schedule,
                      controller, ctrl_int, ctrl_real, mem, io, noise, ctrl_pick, noise_pick,
                      rec_every, n_rec, use_rk4, sig_rows, sig_code, sig_coef, sig_out,
                      keep_full, full_z, full_mode, z_end, mode_end, done):
    """:func:`_run_case` for every case, in this thread.

    A parallel launch costs more than a whole short run (the other threads must wake and
    meet again): a chunk of one case, or a process with one numba thread (a dask worker),
    runs here. Both loops call the same :func:`_run_case`, so the results are the same.
    """
    for i in range(z0s.shape[0]):
        _run_case(i, z0s, m0s, n_steps, h, linear_part, guards, plant, coupling, schedule,
                  controller, ctrl_int, ctrl_real, mem, io, noise, ctrl_pick, noise_pick,
                  rec_every, n_rec, use_rk4, sig_rows, sig_code, sig_coef, sig_out,
                  keep_full, full_z, full_mode, z_end, mode_end, done)


# ----------------------------------------------------------------------------- results

@dataclass
class BatchChunk:
    """One chunk of a batch, as a ``metric`` sees it.

    Attributes
    ----------
    model : HybridModel
        The model of the chunk's cases.
    t : np.ndarray
        Times of the records, s, shape ``(n_rec,)``.
    signals : dict of str to np.ndarray
        Each recorded signal, shape ``(n_chunk, n_rec)``; NaN after a divergence.
    cases : np.ndarray
        The chunk's case numbers in the batch (positions in ``z0s``).
    z_end : np.ndarray
        Final augmented states, ``(n_chunk, nz)``.
    mode_end : np.ndarray
        Final mode indices, ``(n_chunk,)``.
    diverged : np.ndarray
        Whether each case left the physical range (its records stop there).
    memory_end : np.ndarray or None
        FEEL memory at the end, ``(n_chunk, words)``, with a controller.
    """

    model: HybridModel
    t: np.ndarray
    signals: dict[str, np.ndarray]
    cases: np.ndarray
    z_end: np.ndarray
    mode_end: np.ndarray
    diverged: np.ndarray
    memory_end: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.cases)


@dataclass
class BatchResult:
    """What :func:`simulate_batch` returns, every array in case order.

    Attributes
    ----------
    t : np.ndarray
        Times of the records, s.
    signals : dict of str to np.ndarray
        Recorded signals, ``(n_cases, n_rec)`` each; empty when a ``metric`` reduced them.
    metrics : dict of str to np.ndarray
        The ``metric``'s per-case values, ``(n_cases,)`` each; empty without a metric.
    z_end : np.ndarray
        Final augmented states, ``(n_cases, nz)``.
    mode_end : np.ndarray
        Final mode index of each case (in its own model's ``modes``).
    steps : np.ndarray
        Steps done; fewer than ``n_steps`` for a case that diverged.
    n_steps : int
        Steps of every case.
    unstable : np.ndarray
        Cases not run because their model has an unstable linear mode (flagged as
        diverged too).
    memory_end : np.ndarray or None
        FEEL memory at the end, ``(n_cases, words)``, with controllers.
    z, mode : np.ndarray or None
        With ``record="full"``: every recorded ``z`` ``(n_cases, n_rec, nz)`` and mode
        ``(n_cases, n_rec)``.
    models : list of HybridModel
        The model of each case.
    """

    t: np.ndarray
    signals: dict[str, np.ndarray]
    metrics: dict[str, np.ndarray]
    z_end: np.ndarray
    mode_end: np.ndarray
    steps: np.ndarray
    n_steps: int
    unstable: np.ndarray
    memory_end: np.ndarray | None = None
    z: np.ndarray | None = None
    mode: np.ndarray | None = None
    models: list[HybridModel] = field(default_factory=list, repr=False)

    @property
    def diverged(self) -> np.ndarray:
        """Whether each case left the physical range (an unstable loop, or a nonlinear
        plant's chamber or vane out of its range: :attr:`violation` tells which)."""
        return self.steps < self.n_steps

    @property
    def violation(self) -> np.ndarray:
        """Per case, the nonlinear plant's :func:`~hydroservo.sim.servo.servo_violation`
        code where the case stopped (0: none, or a linear plant)."""
        return np.array([servo_violation(z, m.phys_idx, m.phys_par) if m.physics is not None
                         and done else 0 for z, m, done in
                         zip(self.z_end, self.models, self.diverged, strict=True)],
                        dtype=np.int64)

    def __len__(self) -> int:
        return len(self.steps)

    def simulation(self, case: int) -> Simulation:
        """Case ``case`` as a :class:`~hydroservo.sim.simulate.Simulation` (``record="full"``).

        Raises
        ------
        ValueError
            If the batch did not keep full traces.
        """
        if self.z is None or self.mode is None:
            raise ValueError("simulation() needs the full traces: run with record='full'")
        n = int(np.sum(~np.isnan(self.z[case, :, -1])))
        return Simulation(self.models[case], self.t[:n], self.z[case, :n],
                          self.mode[case, :n],
                          memory=None if self.memory_end is None else self.memory_end[case])

    def to_frame(self):
        """The metrics (and a ``diverged`` column) as a pandas DataFrame, one row a case."""
        import pandas as pd

        return pd.DataFrame({**self.metrics, "diverged": self.diverged})


# ----------------------------------------------------------------------------- models

def signal_rows(model: HybridModel, names: Sequence[str]) -> np.ndarray:
    """Per-mode rows giving each named signal from ``z``: ``(len(names), modes, nz)``.

    A name is a state, an input, an output of the model, ``"contact"`` (1 in contact,
    else 0) or ``"mode"`` (the mode index).

    Raises
    ------
    KeyError
        On a name that is none of these (the message lists them).
    """
    n_modes = len(model.modes)
    rows = np.zeros((len(names), n_modes, model.nz))
    for s, name in enumerate(names):
        if name in model.outputs:
            rows[s] = model.output_rows(name)
        elif name in model.states + model.inputs:
            rows[s, :, model.index(name)] = 1.0
        elif name == "contact":
            rows[s, :, -1] = [float(m.contact == CONTACT) for m in model.modes]
        elif name == "mode":
            rows[s, :, -1] = np.arange(n_modes)
        else:
            known = ", ".join(model.states + model.inputs + model.outputs + PSEUDO_SIGNALS)
            raise KeyError(f"no signal {name!r} to record (signals: {known})")
    return rows


# ----------------------------------------------------------------------------- batch

def simulate_batch(model: HybridModel | Sequence[HybridModel | ParameterSet | Scenario],
                   t_end: float | None = None, dt: float | None = None,
                   z0s: np.ndarray | None = None,
                   controllers: FeelController | Sequence[FeelController] | None = None,
                   metric: Callable[[BatchChunk], object] | None = None,
                   record: str | Sequence[str] = ("F",), record_every: int = 1,
                   mode: Mode | None = None,
                   schedule: list[tuple[float, str, float]] | None = None,
                   method: str = "exact", chunk_size: int | None = None,
                   threads: int | None = None, loop: str = "servo",
                   on_divergence: str = "flag",
                   controller_index: np.ndarray | None = None) -> BatchResult:
    """Simulate many cases through the engine's one compiled loop, in parallel.

    Each case is exactly what :func:`hydroservo.sim.simulate.simulate` computes for it (the
    same loop on the same arrays: bit for bit).

    Parameters
    ----------
    model : HybridModel or sequence of HybridModel, ParameterSet or Scenario
        One model for every case, or one per case. Cases are grouped by model (by value
        for parameter sets, built with :func:`~hydroservo.sim.hybrid.build_model` and
        ``loop``); each group's transition tables are computed once. A sequence of
        :class:`~hydroservo.sim.simulate.Scenario` gives everything per case (they must
        share ``t_end``, the step and the schedule).
    t_end, dt : float
        Duration and output step, s. With controllers the step is their update period
        and ``dt`` may be left out.
    z0s : np.ndarray, optional
        Initial augmented states, ``(n_cases, nz)``; default all zero. With
        ``z0s=None`` the number of cases comes from ``controllers`` or ``model``.
    controllers : FeelController or sequence of FeelController, optional
        One per case, or one for all (each case starts from its own copy of the memory).
        Their memories must have the same length.
    metric : callable, optional
        ``metric(chunk: BatchChunk)`` returns a mapping of metric name to ``n_chunk``
        values (or a list of ``n_chunk`` dicts). The chunk's signals are then dropped:
        only the metrics are kept.
    record : str or sequence of str
        Signals kept per case at every ``record_every``-th step: states, inputs, outputs,
        ``"contact"``, ``"mode"`` (see :func:`signal_rows`); ``()`` keeps none, only the
        end state; ``"full"`` keeps every ``z`` and mode (memory grows with the batch).
    record_every : int
        Record every n-th step (>= 1).
    mode : Mode, optional
        Initial mode of every case; default the mode each ``z0`` is in (as
        :func:`~hydroservo.sim.simulate.simulate` decides it).
    schedule : list of (time_s, input_name, value), optional
        Held inputs changed at given times, the same for every case.
    method : {"exact", "rk4"}
        As for :func:`~hydroservo.sim.simulate.simulate`.
    chunk_size : int, optional
        Cases per chunk; default so that a chunk's records take about
        :data:`CHUNK_BYTES`.
    threads : int, optional
        Numba threads (default: numba's, one per core).
    loop : {"servo", "fine"}
        Loop of the models built from parameter sets.
    on_divergence : {"flag", "raise"}
        ``"flag"``: a case that diverges is marked in :attr:`BatchResult.diverged` and its
        records after the divergence are NaN; a case whose model has an unstable linear
        mode (which :func:`~hydroservo.sim.simulate.simulate` refuses) is not run and is marked
        in :attr:`BatchResult.unstable` (and ``diverged``). ``"raise"``: raise the error
        ``simulate`` would, naming the first such case.
    controller_index : np.ndarray of int, optional
        Per case, the controller it runs (an index into ``controllers``, which then holds
        the distinct controllers): cases that share a controller are set up from it once
        (each still starts from its own copy of the memory).

    Returns
    -------
    BatchResult

    Raises
    ------
    ValueError
        On inconsistent shapes, an unknown option or a signal name that does not exist.
    SettingError
        When the cases' models differ in their number of states (a fine-loop model with
        a servo one, the linear plant with the nonlinear one): the message names them.
    SimulationDivergedError, UnstableDesignError
        With ``on_divergence="raise"``.

    Examples
    --------
    >>> from hydroservo.computer import feel
    >>> from hydroservo.computer.interface import FeelController
    >>> from hydroservo.catalog import load_parameters
    >>> p = load_parameters("worn")
    >>> m = build_model(p)
    >>> z0 = m.initial_z(inputs={"thB": 0.01})
    >>> ctrls = [FeelController(p.interface, feel.initial_memory(BIAS=b)) for b in (-20, -50)]
    >>> res = simulate_batch(m, 0.5, z0s=[z0, z0], controllers=ctrls)
    >>> res.signals["F"].shape
    (2, 1001)
    """
    if not isinstance(model, HybridModel) and any(isinstance(s, Scenario) for s in model):
        given = [k for k, v in (("dt", dt), ("z0s", z0s), ("controllers", controllers),
                                ("schedule", schedule), ("mode", mode)) if v is not None]
        if given:
            raise ValueError(f"simulate_batch(scenarios, ...): {', '.join(given)} come from "
                             "the scenarios; change the scenarios instead")
        model, t_end, dt, z0s, controllers, schedule, mode = _unpack_scenarios(
            list(model), t_end)
    ctrl_one = controllers if isinstance(controllers, FeelController) or controllers is None \
        else (controllers[0] if len(controllers) else None)
    dt = step_of(ctrl_one, dt)
    if t_end is None or not (dt > 0 and t_end > 0):
        raise ValueError("t_end and dt must be positive")
    if method not in ("exact", "rk4"):
        raise ValueError(f"method must be 'exact' or 'rk4', not {method!r}")
    if on_divergence not in ("flag", "raise"):
        raise ValueError(f"on_divergence must be 'flag' or 'raise', not {on_divergence!r}")
    if not (isinstance(record_every, int | np.integer) and record_every >= 1):
        raise ValueError(f"record_every must be an integer >= 1, not {record_every!r}")
    full = isinstance(record, str) and record == "full"
    names: tuple[str, ...] = () if full else ((record,) if isinstance(record, str)
                                              else tuple(record))

    models, n_cases = _case_models(model, loop, z0s, controllers)
    _check_state_counts(models)
    if z0s is None:
        z0s = np.stack([m.initial_z() for m in models]) if n_cases else np.zeros((0, 1))
    z0s = np.array(z0s, dtype=float, ndmin=2)
    if z0s.shape[0] != n_cases:
        raise ValueError(f"z0s has {z0s.shape[0]} rows for {n_cases} cases")
    if controller_index is not None:
        case_ctrl = np.asarray(controller_index, dtype=np.int64)
        ctrl_list = list(controllers) if controllers is not None else []
        if case_ctrl.shape != (n_cases,) or n_cases and not (
                0 <= case_ctrl.min() and case_ctrl.max() < len(ctrl_list)):
            raise ValueError(f"controller_index must hold {n_cases} indices into the "
                             f"{len(ctrl_list)} controllers")
        if any(c is None for c in ctrl_list):
            raise ValueError("controllers: with controller_index, give every controller")
        if any(c.period_s != dt for c in ctrl_list):
            raise ValueError("the controllers' update rates differ: batch cases of one rate")
    elif isinstance(controllers, FeelController) or controllers is None:
        ctrl_list = [controllers] * n_cases
    else:
        ctrl_list = list(controllers)
        if len(ctrl_list) != n_cases:
            raise ValueError(f"{len(ctrl_list)} controllers for {n_cases} cases")
        if any(c is None for c in ctrl_list) and any(c is not None for c in ctrl_list):
            raise ValueError("controllers: give one for every case or none at all")
        if any(c is not None and c.period_s != dt for c in ctrl_list):
            raise ValueError("the controllers' update rates differ: batch cases of one rate")
    if controller_index is None:
        case_ctrl = np.arange(n_cases, dtype=np.int64)
    with_ctrl = n_cases > 0 and ctrl_list[0] is not None
    if with_ctrl and len({len(c.memory) for c in ctrl_list}) > 1:
        raise ValueError("the controllers' FEEL memories differ in length")
    if with_ctrl and len({controller_kind(c) for c in ctrl_list}) > 1:
        raise ValueError("the controllers run different programs (FEEL, FEEL2): batch "
                         "cases of one program")

    n_steps = int(round(t_end / dt))
    n_rec = n_steps // record_every + 1 if (names or full) else 0
    rec_every = record_every if n_rec else 0
    t = np.arange(n_rec) * dt * record_every

    # Group the cases by model, keeping the batch order inside each group.
    groups: dict[int, list[int]] = {}
    for i, m in enumerate(models):
        groups.setdefault(id(m), []).append(i)

    nz = z0s.shape[1] if n_cases else 0
    steps = np.zeros(n_cases, dtype=np.int64)
    mode_end = np.zeros(n_cases, dtype=np.int64)
    z_end = np.zeros((n_cases, nz))
    memory_end = (np.zeros((n_cases, len(ctrl_list[0].memory)), dtype=np.int64)
                  if with_ctrl else None)
    signals = {name: np.full((n_cases, n_rec), np.nan) for name in names} \
        if metric is None else {}
    metric_parts: list[tuple[np.ndarray, dict[str, np.ndarray]]] = []
    full_z = np.full((n_cases, n_rec, nz), np.nan) if full else None
    full_mode = np.zeros((n_cases, n_rec), dtype=np.int64) if full else None

    noisy = with_ctrl and any(c.interface.noise_lb > 0 or getattr(c, "fault", None) is not None
                              for c in ctrl_list)
    per_case = 8 * (len(names) * n_rec + (n_steps + 1 if noisy else 0) + nz + 64)
    if chunk_size is not None and not (isinstance(chunk_size, int | np.integer)
                                       and chunk_size >= 1):
        raise ValueError(f"chunk_size must be an integer >= 1, not {chunk_size!r}")
    size = int(chunk_size) if chunk_size is not None else max(1, CHUNK_BYTES // per_case)

    saved_threads = numba.get_num_threads() if threads is not None else None
    if threads is not None:
        numba.set_num_threads(int(threads))
    unstable = np.zeros(n_cases, dtype=bool)
    try:
        for members in groups.values():
            m = models[members[0]]
            if m.nz != nz:
                raise ValueError(f"z0s has {nz} columns; the model has nz = {m.nz}")
            try:
                blocks, sched = kernel_arguments(m, dt, schedule)
            except UnstableDesignError as exc:
                if on_divergence == "raise":
                    raise UnstableDesignError(f"case {members[0]}: {exc}") from None
                unstable[members] = True
                if metric is not None:
                    metric_parts.append((np.array(members), {}))
                continue
            for i in members:  # the nonlinear plant's work depends on where a case starts
                check_engine_work(m, blocks, n_steps, dt, z0s[i], method == "rk4")
                if m.physics is None:
                    break
            rows = signal_rows(m, names)
            # the signals' terms, once per model, mode by mode (the loop reads a mode's in turn)
            terms = row_terms(np.ascontiguousarray(rows.transpose(1, 0, 2)))
            for start in range(0, len(members), size):
                idx = np.array(members[start:start + size], dtype=np.int64)
                chunk = _run_chunk(m, idx, z0s, ctrl_list, with_ctrl, noisy, mode, n_steps,
                                   dt, blocks, sched, rec_every, n_rec, method, rows,
                                   terms, full, case_ctrl)
                c_sig, c_z, c_mode, c_zend, c_mend, c_done, c_mem = chunk
                steps[idx], mode_end[idx], z_end[idx] = c_done, c_mend, c_zend
                if memory_end is not None:
                    memory_end[idx] = c_mem[:, :memory_end.shape[1]]
                if full:
                    full_z[idx], full_mode[idx] = c_z, c_mode
                chunk_signals = {name: c_sig[s] for s, name in enumerate(names)}
                if metric is None:
                    for name, values in chunk_signals.items():
                        signals[name][idx] = values
                else:
                    view = BatchChunk(m, t, chunk_signals, idx, c_zend, c_mend,
                                      c_done < n_steps, c_mem)
                    metric_parts.append((idx, _metric_arrays(metric(view), len(idx))))
    finally:
        if threads is not None:
            numba.set_num_threads(saved_threads)

    if on_divergence == "raise" and np.any(steps < n_steps):
        first = int(np.argmax(steps < n_steps))
        try:
            check_physical(models[first], z_end[first], steps[first] * dt)
        except PhysicalRangeError as exc:
            raise PhysicalRangeError(f"case {first}: {exc}") from None
        raise SimulationDivergedError(
            f"case {first} diverged at t = {steps[first] * dt:.4g} s: the loop is unstable "
            "with its parameters")
    metrics = _gather_metrics(metric_parts, n_cases)
    return BatchResult(t, signals, metrics, z_end, mode_end, steps, n_steps, unstable,
                       memory_end, full_z, full_mode, models)


def _unpack_scenarios(scenarios: list, t_end):
    """The per-case arrays of a list of scenarios, checked to share what a batch shares."""
    if not all(isinstance(s, Scenario) for s in scenarios):
        raise TypeError("simulate_batch: a list of scenarios must hold only Scenario objects")
    first = scenarios[0]
    for k, s in enumerate(scenarios):
        if s.t_end != first.t_end or s.step_s != first.step_s \
                or list(s.schedule) != list(first.schedule) or s.mode != first.mode:
            raise ValueError(f"scenario {k}: a batch's scenarios share t_end, the step, the "
                             "schedule and the initial mode")
    ctrls = [s.controller for s in scenarios]
    dt = None if first.controller is not None else first.dt
    return ([s.model for s in scenarios], first.t_end if t_end is None else t_end, dt,
            np.stack([s.z0 for s in scenarios]), None if ctrls[0] is None else ctrls,
            list(first.schedule), first.mode)


def _case_models(model, loop, z0s, controllers):
    """One model per case, and the number of cases."""
    if isinstance(model, HybridModel):
        if z0s is not None:
            n = len(z0s)
        elif controllers is not None and not isinstance(controllers, FeelController):
            n = len(controllers)
        else:
            raise ValueError("give z0s or a list of controllers: the number of cases "
                             "cannot be told from one model")
        return [model] * n, n
    built: dict[object, HybridModel] = {}
    models = []
    for item in model:
        if isinstance(item, HybridModel):
            models.append(item)
        elif isinstance(item, ParameterSet):
            if item not in built:
                built[item] = build_model(item, loop)
            models.append(built[item])
        else:
            raise TypeError(f"model: expected a HybridModel or ParameterSet, got "
                            f"{type(item).__name__}")
    return models, len(models)


def _check_state_counts(models: list[HybridModel]) -> None:
    """Refuse a batch whose models differ in their state count (one array of states for
    all the cases), naming the first case of each count and its loop and plant."""
    first: dict[int, int] = {}
    for i, m in enumerate(models):
        first.setdefault(m.nz, i)
    if len(first) > 1:
        kinds = "; ".join(f"case {i}: nz = {nz} ({models[i].loop} loop, "
                          f"{models[i].plant} plant)" for nz, i in first.items())
        raise SettingError(f"a batch's cases must share one state vector, but their models "
                           f"differ: {kinds}; batch each kind of model separately")


def _run_chunk(model, idx, z0s, ctrl_list, with_ctrl, noisy, mode, n_steps, dt, blocks, sched,
               rec_every, n_rec, method, rows, terms, full, case_ctrl):
    n = len(idx)
    nz = model.nz
    z0 = np.ascontiguousarray(z0s[idx])
    m0 = _initial_modes(model, z0, mode)
    if with_ctrl:
        # each distinct controller packed once, its rows copied to the cases that run it
        if n == 1:  # a one-case chunk (simulate's case as a batch): nothing to share
            used, pick = case_ctrl[idx], np.zeros(1, dtype=np.int64)
        else:
            used, pick = np.unique(case_ctrl[idx], return_inverse=True)
            pick = pick.ravel()
        packed = [controller_arrays(model, ctrl_list[i], n_steps) for i in used]
        ctrl_int, ctrl_real, mem, io = (_gathered([p[j] for p in packed], pick)
                                        for j in range(4))
        noise = _gathered([p[4] for p in packed], pick) if noisy else packed[0][4][None, :]
    else:
        ctrl_int, ctrl_real, mem, io, noise = (a[None] for a in controller_arrays(
            model, None, n_steps))
    # signal-major: each signal of the chunk is one contiguous block, which a metric
    # (the compiled classifier) reads without copying it
    sig_out = np.empty((rows.shape[0], n, n_rec))  # every record written by _run_case
    full_z = np.full((n, n_rec, nz), np.nan) if full else np.zeros((0, 0, nz))
    full_mode = np.zeros((n, n_rec), dtype=np.int64) if full else np.zeros((0, 0), np.int64)
    z_end = np.zeros((n, nz))
    mode_end = np.zeros(n, dtype=np.int64)
    done = np.zeros(n, dtype=np.int64)
    controller = controller_kind(ctrl_list[case_ctrl[idx[0]]]) if with_ctrl \
        else controller_kind(None)
    cases = np.arange(n, dtype=np.int64)
    ctrl_pick = cases if with_ctrl else np.zeros(n, dtype=np.int64)
    noise_pick = cases if noisy else np.zeros(n, dtype=np.int64)
    if n < 2 or numba.get_num_threads() < 2:
        run = _run_cases_serial
    else:
        run = _run_cases_parallel
    with PARALLEL_LAUNCH:
        run(z0, m0, n_steps, dt, *blocks, sched, controller, ctrl_int, ctrl_real, mem, io,
            noise, ctrl_pick, noise_pick, rec_every, n_rec, method == "rk4", rows, *terms,
            sig_out, full, full_z, full_mode, z_end, mode_end, done)
    return (sig_out, full_z if full else None, full_mode if full else None, z_end, mode_end,
            done, mem if with_ctrl else None)


def _initial_modes(model, z0: np.ndarray, mode) -> np.ndarray:
    """:func:`initial_mode` of each row of ``z0`` (clamping it in place), once per
    bitwise-distinct row."""
    if len(z0) < 2:
        return np.array([initial_mode(model, z, mode) for z in z0], dtype=np.int64)
    rows = np.ascontiguousarray(z0).view(np.dtype((np.void, z0.dtype.itemsize * z0.shape[1])))
    _, first, inverse = np.unique(rows.ravel(), return_index=True, return_inverse=True)
    distinct = z0[first]
    modes = np.array([initial_mode(model, z, mode) for z in distinct], dtype=np.int64)
    z0[:] = distinct[inverse.ravel()]
    return modes[inverse.ravel()]


def _gathered(arrays: list[np.ndarray], pick: np.ndarray) -> np.ndarray:
    """``np.stack(arrays)[pick]``; a one-case chunk's one array as a view (a one-case
    batch's set-up was a third of simulate's cost: the arrays are fresh, the kernel may
    write them)."""
    if len(pick) == 1:
        return arrays[0][None]
    stacked = np.stack(arrays)
    # every case its own controller, in order (a sweep without shared controllers): the
    # stack is already the chunk's, no second copy
    if len(arrays) == len(pick) and np.array_equal(pick, np.arange(len(pick))):
        return stacked
    return stacked[pick]


def _metric_arrays(values, n: int) -> dict[str, np.ndarray]:
    """A metric's chunk output as ``{name: array of n}``."""
    if isinstance(values, Mapping):
        out = {str(k): np.asarray(v) for k, v in values.items()}
    else:
        rows = list(values)
        if len(rows) != n:
            raise ValueError(f"the metric returned {len(rows)} rows for a chunk of {n} cases")
        keys = list(dict.fromkeys(k for row in rows for k in row))
        out = {k: np.asarray([row.get(k, np.nan) for row in rows]) for k in keys}
    for k, v in out.items():
        if v.shape != (n,):
            raise ValueError(f"metric {k!r} has shape {v.shape} for a chunk of {n} cases")
    return out


def _gather_metrics(parts, n_cases):
    if not parts:
        return {}
    keys = list(dict.fromkeys(k for _, values in parts for k in values))
    metrics = {}
    for k in keys:
        dtype = np.result_type(*[v[k].dtype for _, v in parts if k in v])
        if dtype.kind in "iub":
            dtype = np.result_type(dtype, np.float64) if any(k not in v for _, v in parts) \
                else dtype
        column = np.full(n_cases, np.nan if dtype.kind == "f" else 0, dtype=dtype) \
            if dtype.kind in "fiub" else np.empty(n_cases, dtype=object)
        for idx, values in parts:
            if k in values:
                column[idx] = values[k]
        metrics[k] = column
    return metrics


# ----------------------------------------------------------------------------- reference


