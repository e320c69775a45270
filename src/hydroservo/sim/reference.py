"""The engine's answer computed independently, by ``scipy.integrate.solve_ivp``.

The accuracy tests and the benchmarks check the kernel against it.
"""

from __future__ import annotations

import numpy as np
import scipy.integrate

from ..computer.interface import FeelController, feel_update
from ..errors import SimulationDivergedError
from .hybrid import HybridModel, Mode
from .kernel import DIVERGED, plant_rhs, settle_mode
from .servo import physical_records
from .simulate import (
    Simulation,
    check_physical,
    controller_arrays,
    initial_mode,
    plant_block,
    step_of,
)

__all__ = ["simulate_reference"]


def simulate_reference(model: HybridModel, t_end: float, dt: float | None = None,
                       z0: np.ndarray | None = None, mode: Mode | None = None,
                       controller: FeelController | None = None,
                       schedule: list[tuple[float, str, float]] | None = None,
                       method: str = "DOP853", rtol: float = 1e-10,
                       atol: float | None = None) -> Simulation:
    """The engine's answer computed independently, by ``scipy.integrate.solve_ivp``.

    In each mode the reference integrates ``z' = model.M[mode] z`` (the engine's own mode
    matrices) and stops at the first upward zero of one of the mode's guards (a
    ``solve_ivp`` terminal event), switches to the guard's target mode (applying its clamp)
    and carries on. With a controller it restarts at every update and runs FEEL in Python
    between restarts (:func:`hydroservo.computer.interface.feel_update`, the engine's own
    A/D, FEEL and D/A step); without one it integrates straight through and samples at the
    step grid.

    Parameters
    ----------
    model : HybridModel
        A linear model (no non-linear force law), or the nonlinear plant
        (``build_model(..., plant="nonlinear")``): then ``solve_ivp`` integrates the engine's
        own right-hand side (:func:`hydroservo.sim.kernel.plant_rhs`), and a vane past its
        travel stops the run as it stops the engine's; the records show the chambers'
        floored pressures, as the engine's.
    t_end, dt, z0, mode, controller, schedule
        As for :func:`hydroservo.sim.simulate.simulate`.
    method : str
        A ``solve_ivp`` method (``"DOP853"``, ``"Radau"``, ``"RK45"``, ...).
    rtol, atol : float
        Tolerances; ``atol`` defaults to ``1e-3 * rtol``.

    Returns
    -------
    Simulation
        Recorded at every step, as :func:`~hydroservo.sim.simulate.simulate` with
        ``record_every=1``.

    Raises
    ------
    ValueError
        For a non-linear force law.
    SimulationDivergedError
        When the state leaves the physical range.
    PhysicalRangeError
        When the nonlinear plant's vane overruns a stop.
    """
    if np.any(model.nl_b):
        raise ValueError("simulate_reference handles no non-linear force law")
    atol = 1e-3 * rtol if atol is None else atol
    dt = step_of(controller, dt)
    n_steps = int(round(t_end / dt))
    z = model.initial_z() if z0 is None else np.array(z0, dtype=float)
    m = initial_mode(model, z, mode)
    events: dict[int, list[tuple[int, float]]] = {}
    for t_s, name, value in sorted(schedule or [], key=lambda e: e[0]):
        events.setdefault(int(round(t_s / dt)), []).append((model.index(name), value))
    integrator = _ModeIntegrator(model, method, rtol, atol)
    rec_z = np.zeros((n_steps + 1, model.nz))
    rec_mode = np.zeros(n_steps + 1, dtype=np.int64)

    if controller is None and not events:
        grid = np.arange(n_steps + 1) * dt
        rec_z[0], rec_mode[0] = z, m
        integrator.run(m, z, 0.0, n_steps * dt, grid[1:], rec_z[1:], rec_mode[1:])
        for k in range(1, n_steps + 1):
            check_physical(model, rec_z[k], k * dt)
        _show_pressures(model, rec_z)
        return Simulation(model, grid, rec_z, rec_mode)

    feel = _PythonFeel(model, controller, n_steps) if controller is not None else None
    def settle(m):
        # As the engine: a held-input jump that leaves a mode's domain (a guard already
        # positive) takes that guard's transition at once.
        return settle_mode(z, m, model.guards, model.n_guards, model.guard_target,
                                   model.guard_clamp, model.guard_value)

    for k in range(n_steps + 1):
        jumps = events.get(k, ())
        for index, value in jumps:
            z[index] = value
        if jumps:
            m = settle(m)
        if feel is not None:
            feel.update(k, k * dt, z, m)
            m = settle(m)
        rec_z[k], rec_mode[k] = z, m
        if k == n_steps:
            break
        z, m = integrator.run(m, z, k * dt, (k + 1) * dt)
        check_physical(model, z, (k + 1) * dt)
        if not np.all(np.abs(z) < DIVERGED):
            raise SimulationDivergedError(f"the reference diverged at t = {(k + 1) * dt:.4g} s")
    _show_pressures(model, rec_z)
    return Simulation(model, np.arange(n_steps + 1) * dt, rec_z, rec_mode,
                      memory=None if feel is None else feel.mem,
                      io=None if feel is None else feel.io)


def _show_pressures(model: HybridModel, rec_z: np.ndarray) -> None:
    """The records of a nonlinear plant with its chambers' floored pressures, as the
    engine records them (:func:`hydroservo.sim.servo.physical_state`)."""
    if model.physics is not None:
        physical_records(rec_z, model.phys_idx, model.phys_par)


class _ModeIntegrator:
    """solve_ivp in one mode at a time, switching at event-located guard crossings."""

    def __init__(self, model, method, rtol, atol):
        self.model, self.method, self.rtol, self.atol = model, method, rtol, atol
        self._events = {}
        self._jac = method in ("Radau", "BDF", "LSODA") and model.physics is None
        self._law = np.array(model.nl_law, dtype=float)

    def _mode_events(self, m):
        if m not in self._events:
            rows = self.model.guards[m, :self.model.n_guards[m]]
            evs = []
            for row in rows:
                def ev(t, y, row=row):
                    return row @ y
                ev.terminal, ev.direction = True, 1.0
                evs.append(ev)
            self._events[m] = evs
        return self._events[m]

    def _rhs(self, Mm):
        model = self.model
        if model.physics is None:
            return lambda t, y: Mm @ y

        plant = plant_block(model)

        def rhs(t, y):
            out = np.empty_like(y)
            plant_rhs(Mm, np.ascontiguousarray(y), model.nl_b, model.nl_c, self._law,
                      plant, out)
            return out
        return rhs

    def run(self, m, z, t0, t1, t_eval=None, out_z=None, out_mode=None):
        """Advance from ``t0`` to ``t1``; fill ``out_z``/``out_mode`` at ``t_eval``."""
        model = self.model
        z = np.array(z, dtype=float)
        filled = 0
        while t1 - t0 > 1e-15 * max(1.0, abs(t1)):
            Mm = model.M[m]
            evs = self._mode_events(m)
            te_eval = None if t_eval is None else t_eval[filled:]
            kwargs = {"jac": Mm} if self._jac else {}
            sol = scipy.integrate.solve_ivp(
                self._rhs(Mm), (t0, t1), z, method=self.method,
                t_eval=te_eval, events=evs or None, rtol=self.rtol, atol=self.atol, **kwargs)
            if sol.status < 0:
                raise SimulationDivergedError(f"the reference failed: {sol.message}")
            if t_eval is not None:
                n_new = sol.t.shape[0]
                out_z[filled:filled + n_new] = sol.y.T
                out_mode[filled:filled + n_new] = m
                filled += n_new
            if sol.status != 1:
                if sol.y.shape[1]:
                    z = sol.y[:, -1]
                break
            j = min((j for j in range(len(evs)) if sol.t_events[j].size),
                    key=lambda j: sol.t_events[j][0])
            t0 = float(sol.t_events[j][0])
            z = np.array(sol.y_events[j][0])
            ci = model.guard_clamp[m, j]
            if ci >= 0:
                z[ci] = model.guard_value[m, j]
            m = int(model.guard_target[m, j])
        return z, m


class _PythonFeel:
    """The controller of :func:`simulate_reference`: the engine's FEEL step, between restarts."""

    def __init__(self, model, c: FeelController, n_steps: int):
        self.thc = model.index("thc")
        self.F_row = model.output_rows("F")
        self.ctrl_int, self.ctrl_real, self.mem, self.io, self.noise = controller_arrays(
            model, c, n_steps)
        self.pending = 0.0

    def update(self, k, t, z, m):
        value = feel_update(self.mem, self.io, float(self.F_row[m] @ z), t, self.noise[k],
                            self.ctrl_int, self.ctrl_real)
        if self.ctrl_int[6] > 0:
            z[self.thc], self.pending = self.pending, value
        else:
            z[self.thc] = value
