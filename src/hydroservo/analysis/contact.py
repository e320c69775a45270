"""Contact studies: a collision and its force error, KC and FG1 sweeps, computer failures.

Each study simulates the scenario ``scenario_of(p)`` (a :class:`~hydroservo.sim.simulate.Scenario`
builder) at the parameter sets it sweeps.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

# scipy loads its submodules when first read (scipy.optimize.brentq): importing the
# package alone costs nothing here (docs/sweeps.md).
import scipy

from ..errors import SimulationDivergedError, UnstableDesignError
from ..lazy import lazy_import
from ..model.control_laws import ForceLaw
from ..model.loops import fine_loop
from ..params import ParameterSet
from ..sim import scenarios
from ..sim.simulate import Scenario, Simulation, simulate
from .poles import (
    contact_poles,
    least_damped_pair,
    min_damping,
    pole_hz,
    pole_zeta,
    track_contact_mode,
)
from .response import contact_metrics, ringing_hz, settling_time, time_to_reach
from .statics import static_contact_stiffness, static_force

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")

__all__ = ["FG1Failures", "FG1Sweep", "FailureRun", "IAEOptimum", "KCSweep", "collision_study",
           "damping_plateau", "exceeds_pressure_limit", "failure_outcome", "failure_study",
           "fg1_sweep", "first_contact", "gain_at_margin", "iae_optimum", "join_runs",
           "kc_sweep", "pressure_limited_force", "stability_limit_kc"]

#: ``scenario_of(p)``: the scenario a study simulates for the parameter set ``p``.
ScenarioOf = Callable[[ParameterSet], Scenario]


def gain_at_margin(gain: float, margin_db: float) -> float:
    """The gain ``margin_db`` above ``gain``: ``gain 10^(margin_db/20)``.

    Parameters
    ----------
    gain : float
    margin_db : float

    Returns
    -------
    float
        For a gain chosen ``margin_db`` below the stability limit, that limit.

    Examples
    --------
    >>> gain_at_margin(1.0, 20.0)
    10.0
    """
    return float(gain * 10 ** (margin_db / 20.0))


def pressure_limited_force(p: ParameterSet, limit_psi: float | None = None) -> float:
    """The force ``D P / R`` the pressure limit lets the actuator push at the sensor, lbf.

    Parameters
    ----------
    p : ParameterSet
    limit_psi : float, optional
        The pressure limit (default ``p.pressure_limit_psi``), psi.

    Returns
    -------
    float
        Infinite without a limit.
    """
    limit = p.pressure_limit_psi if limit_psi is None else limit_psi
    return math.inf if limit is None else limit * p.D / p.R


def exceeds_pressure_limit(p: ParameterSet, force_lb: float) -> bool:
    """Whether ``force_lb`` is more than the set's pressure limit lets the actuator push.

    Parameters
    ----------
    p : ParameterSet
    force_lb : float
        A static force, lbf.

    Returns
    -------
    bool
        False without a pressure limit, or for a NaN force.
    """
    return bool(force_lb > pressure_limited_force(p))


def collision_study(p: ParameterSet, scenario_of: ScenarioOf, rate: float,
                    force_setpoint_lb: float = 0.0, law: ForceLaw | None = None,
                    band: float = 0.05) -> dict:
    """One accommodation collision with the forces, ringing and settling it shows.

    Parameters
    ----------
    p : ParameterSet
    scenario_of : callable
        ``scenario_of(p)``: the collision (an :func:`hydroservo.sim.scenarios.approach`).
    rate : float
        Its commanded rate, rad/s.
    force_setpoint_lb : float
        Its force setpoint, lbf.
    law : ForceLaw, optional
        Its force-feedback law (default linear).
    band : float
        Settling band, a fraction of the static force.

    Returns
    -------
    dict
        ``stable`` (False: the contact loop is unstable and nothing was simulated, every
        number NaN), the :func:`~hydroservo.analysis.response.contact_metrics`,
        ``ringing_hz``, ``static_force_lb`` (:func:`~hydroservo.analysis.statics.static_force`),
        ``settling_time_s`` (from first contact), ``iae_lb_s`` (integral of
        ``|F - static|`` from first contact to the end), and ``sim`` (the run, or None).
    """
    ref = static_force(p, rate, force_setpoint_lb, law)
    nan = {"stable": False, "peak_force_lb": math.nan, "final_force_lb": math.nan,
           "peak_pressure_psi": math.nan, "contact_time_s": math.nan, "ringing_hz": math.nan,
           "static_force_lb": ref, "settling_time_s": math.nan, "iae_lb_s": math.nan,
           "sim": None}
    try:
        sim = simulate(scenario_of(p))
    except (UnstableDesignError, SimulationDivergedError):
        return nan
    m = contact_metrics(sim)
    F, t, t0 = sim.output("F"), sim.t, m["contact_time_s"]
    after = t >= t0 if math.isfinite(t0) else np.zeros(len(t), dtype=bool)
    iae = float(np.trapezoid(np.abs(F[after] - ref), t[after])) if after.sum() > 1 \
        else math.nan
    return {"stable": True, **m, "ringing_hz": ringing_hz(t, F, t0), "static_force_lb": ref,
            "settling_time_s": settling_time(t, F, t0, ref, band) if math.isfinite(t0)
            else math.nan, "iae_lb_s": iae, "sim": sim}


# ----------------------------------------------------------------------------- KC sweep

class KCSweep(NamedTuple):
    """Contact poles and a collision at each KC of a sweep (:func:`kc_sweep`).

    Attributes
    ----------
    columns : dict of str to list
        One value per KC: ``kc``, ``min_damping`` (9-state loop), ``least_hz`` and
        ``least_zeta`` (its least damped pair), ``mode_hz`` and ``mode_zeta`` (the contact
        mode, :func:`~hydroservo.analysis.poles.track_contact_mode`; NaN where overdamped),
        ``least_is_contact``, the :func:`collision_study` numbers (not ``sim``) and
        ``static_deflection_rad`` (static force / KC).
    split_kc : float
        Where the contact mode splits into two real poles, lbf/rad (NaN: it does not).
    """

    columns: dict
    split_kc: float


def kc_sweep(p: ParameterSet, kcs: np.ndarray, scenario_of: ScenarioOf, rate: float,
             force_setpoint_lb: float = 0.0, law: ForceLaw | None = None,
             band: float = 0.05) -> KCSweep:
    """Contact poles and a :func:`collision_study` at each sensor stiffness KC.

    Parameters
    ----------
    p : ParameterSet
        The loop gains (PG, TG, FG, FG1) are kept at every KC.
    kcs : np.ndarray
        Stiffnesses, lbf/rad, ascending.
    scenario_of : callable
        ``scenario_of(q)``: the collision for the set ``q`` (``p`` at one KC).
    rate, force_setpoint_lb, law, band
        As :func:`collision_study`.

    Returns
    -------
    KCSweep
    """
    tracked, split_kc = track_contact_mode(p, kcs)
    rows = []
    for kc, mode in zip(kcs, tracked, strict=True):
        q = p.replace(KC=float(kc))
        poles = contact_poles(q)
        weak = least_damped_pair(poles)
        col = collision_study(q, scenario_of, rate, force_setpoint_lb, law, band)
        rows.append({"kc": float(kc), "min_damping": min_damping(poles),
                     "least_hz": pole_hz(weak), "least_zeta": pole_zeta(weak),
                     "mode_hz": pole_hz(mode), "mode_zeta": pole_zeta(mode),
                     "least_is_contact": mode is not None and weak is not None
                     and abs(weak - mode) < 1e-6 * abs(weak),
                     **{k: v for k, v in col.items() if k != "sim"},
                     "static_deflection_rad": col["static_force_lb"] / float(kc)})
    return KCSweep({k: [r[k] for r in rows] for k in rows[0]}, split_kc)


class IAEOptimum(NamedTuple):
    """The KC of least collision IAE (:func:`iae_optimum`).

    Attributes
    ----------
    kc : float
        lbf/rad.
    iae_lb_s : float
    at_sweep_end : bool
        The sweep's smallest IAE is at one of its ends (the optimum may lie outside).
    study : dict
        The :func:`collision_study` at ``kc``.
    min_damping : float
        Of the 9-state contact loop at ``kc``.
    mode_hz, mode_zeta : float
        The contact mode at ``kc`` (NaN: overdamped).
    """

    kc: float
    iae_lb_s: float
    at_sweep_end: bool
    study: dict
    min_damping: float
    mode_hz: float
    mode_zeta: float


def iae_optimum(p: ParameterSet, kcs: np.ndarray, iae_lb_s: Sequence[float],
                stable: Sequence[bool], scenario_of: ScenarioOf, rate: float,
                force_setpoint_lb: float = 0.0, law: ForceLaw | None = None,
                band: float = 0.05) -> IAEOptimum | None:
    """The KC minimising the collision's IAE: the sweep's minimum, refined.

    The grid minimum is refined by a bounded scalar search in log KC between its two
    neighbours (the IAE is smooth in KC, unlike a settling time).

    Parameters
    ----------
    p : ParameterSet
    kcs : np.ndarray
        The sweep's stiffnesses, lbf/rad, ascending.
    iae_lb_s, stable : sequence
        The sweep's :func:`collision_study` ``iae_lb_s`` and ``stable`` at each KC.
    scenario_of, rate, force_setpoint_lb, law, band
        As :func:`kc_sweep`.

    Returns
    -------
    IAEOptimum or None
        None when no KC of the sweep gives a stable contact loop with a finite IAE.
    """
    iae = np.array([v if s else math.inf for v, s in zip(iae_lb_s, stable, strict=True)])
    iae[~np.isfinite(iae)] = math.inf
    if np.all(np.isinf(iae)):
        return None
    j = int(np.argmin(iae))
    lo, hi = kcs[max(j - 1, 0)], kcs[min(j + 1, len(kcs) - 1)]

    def cost(log_kc):
        r = collision_study(p.replace(KC=float(math.exp(log_kc))), scenario_of, rate,
                            force_setpoint_lb, law, band)
        return r["iae_lb_s"] if r["stable"] and math.isfinite(r["iae_lb_s"]) else math.inf

    best_kc, best = float(kcs[j]), float(iae[j])
    if hi > lo:
        res = scipy.optimize.minimize_scalar(cost, bounds=(math.log(lo), math.log(hi)),
                                             method="bounded", options={"xatol": 2e-3})
        if res.fun < best:
            best_kc, best = float(math.exp(res.x)), float(res.fun)
    opt = collision_study(p.replace(KC=best_kc), scenario_of, rate, force_setpoint_lb, law,
                          band)
    mode = track_contact_mode(p, [best_kc]).modes[0]
    return IAEOptimum(best_kc, best, j in (0, len(kcs) - 1), opt,
                      min_damping(contact_poles(p.replace(KC=best_kc))), pole_hz(mode),
                      pole_zeta(mode))


def stability_limit_kc(p: ParameterSet, kcs: Sequence[float], stable: Sequence[bool]
                       ) -> float:
    """The KC above which the contact loop is unstable, between the sweep's stable and
    unstable values.

    Parameters
    ----------
    p : ParameterSet
    kcs : sequence of float
        The sweep's stiffnesses, lbf/rad.
    stable : sequence of bool
        Whether the contact loop is stable at each.

    Returns
    -------
    float
        The root of the minimum damping (lbf/rad, to 0.1 % of the largest stable KC); NaN
        when the sweep does not bracket one (every KC stable, unstable KCs below stable
        ones, or no sign change of the damping).
    """
    unstable = [k for k, s in zip(kcs, stable, strict=True) if not s]
    stable_kc = [k for k, s in zip(kcs, stable, strict=True) if s]
    if unstable and stable_kc and min(unstable) > max(stable_kc):
        a, b = max(stable_kc), min(unstable)
        try:
            return float(scipy.optimize.brentq(
                lambda k: min_damping(contact_poles(p.replace(KC=k))), a, b, xtol=1e-3 * a))
        except ValueError:  # no sign change: unstable for another reason than damping
            pass
    return math.nan


def damping_plateau(kcs: Sequence[float], min_damping_values: Sequence[float],
                    tol: float = 0.005) -> tuple[float, float]:
    """The largest minimum damping of a sweep, and the stiffest KC within ``tol`` of it.

    Parameters
    ----------
    kcs : sequence of float
        lbf/rad.
    min_damping_values : sequence of float
        The minimum damping at each KC.
    tol : float
        Width of the plateau, in damping ratio.

    Returns
    -------
    max_min_damping, stiffest_kc : float

    Examples
    --------
    >>> damping_plateau([1.0, 2.0, 3.0], [0.30, 0.298, 0.1])
    (0.3, 2.0)
    """
    md = np.array(min_damping_values)
    plateau = [k for k, d in zip(kcs, min_damping_values, strict=True) if d >= md.max() - tol]
    return float(md.max()), float(max(plateau))


# ----------------------------------------------------------------------------- FG1 sweep

class FG1Sweep(NamedTuple):
    """Contact damping and a collision at each FG1 of a sweep (:func:`fg1_sweep`).

    Attributes
    ----------
    columns : dict of str to list
        One value per FG1: ``fg1``, ``min_damping``, ``least_hz``, ``plateau`` (mean force
        over the last ``plateau_fraction`` of the run), ``dc`` (the static force, DC gain
        of the 9-state loop times the rate; NaN where unstable) and the
        :func:`collision_study` numbers (not ``sim``).
    sims : list of Simulation or None
        The collision at each FG1 (None: unstable, not run).
    damping_falls : bool
        The minimum damping falls strictly with FG1.
    end_force_higher_at_zero, plateau_force_higher_at_zero : bool
        The final force, and the plateau force, are higher at the first FG1 than at the last.
    static_force_spread_lb : float
        Range of the static force over the sweep.
    steady_force_higher_at_zero : bool
        Both of the above hold and the static force itself changes (spread above 1e-6 of it).
    """

    columns: dict
    sims: list
    damping_falls: bool
    end_force_higher_at_zero: bool
    plateau_force_higher_at_zero: bool
    static_force_spread_lb: float
    steady_force_higher_at_zero: bool


def fg1_sweep(p: ParameterSet, fg1_max: float, n: int, scenario_of: ScenarioOf, rate: float,
              force_setpoint_lb: float = 0.0, law: ForceLaw | None = None,
              plateau_fraction: float = 0.2) -> FG1Sweep:
    """Contact poles and a :func:`collision_study` at ``n`` values of FG1 from 0 to ``fg1_max``.

    Parameters
    ----------
    p : ParameterSet
        The other gains are kept.
    fg1_max : float
        The largest FG1, mA/lbf.
    n : int
        Number of FG1 values (evenly spaced).
    scenario_of : callable
        ``scenario_of(q)``: the collision for the set ``q`` (``p`` at one FG1).
    rate, force_setpoint_lb, law
        As :func:`collision_study` (settling band 5 %).
    plateau_fraction : float
        Share of the run at its end averaged as the quasi-steady force.

    Returns
    -------
    FG1Sweep
    """
    rows, sims = [], []
    for fg1 in np.linspace(0.0, fg1_max, n):
        q = p.replace(FG1=float(fg1))
        poles = contact_poles(q)
        weak = least_damped_pair(poles)
        col = collision_study(q, scenario_of, rate, force_setpoint_lb, law)
        plateau = math.nan
        if col["sim"] is not None:
            t, F = col["sim"].t, col["sim"].output("F")
            plateau = float(np.mean(F[t >= t[-1] * (1.0 - plateau_fraction)]))
        stable = min_damping(poles) > 0
        rows.append({"fg1": float(fg1), "min_damping": min_damping(poles),
                     "least_hz": pole_hz(weak), "plateau": plateau,
                     "dc": rate * float(ct.dcgain(fine_loop(q, True)["F", "thc_rate"]))
                     if stable else math.nan,
                     **{k: v for k, v in col.items() if k != "sim"}})
        sims.append(col["sim"])
    columns = {k: [r[k] for r in rows] for k in rows[0]}
    md, final, plat = (np.array(columns[k]) for k in ("min_damping", "final_force_lb",
                                                      "plateau"))
    end_higher, plat_higher = bool(final[0] > final[-1]), bool(plat[0] > plat[-1])
    spread = float(np.ptp(columns["dc"]))
    return FG1Sweep(columns, sims, bool(np.all(np.diff(md) < 0)), end_higher, plat_higher,
                    spread, bool(end_higher and plat_higher
                                 and spread > 1e-6 * abs(columns["dc"][0])))


# ----------------------------------------------------------------------------- failures

def first_contact(scenario: Scenario, fail_s: float) -> tuple[bool, float]:
    """Whether the sensor touches the barrier by the failure time, and when it first does.

    Parameters
    ----------
    scenario : Scenario
        The run without a failure.
    fail_s : float
        Failure time, s (rounded to the output step, as the failing run does).

    Returns
    -------
    in_contact : bool
    contact_time_s : float
        NaN when it never touches.
    """
    t_contact = contact_metrics(simulate(scenario))["contact_time_s"]
    return bool(t_contact <= scenario.dt * round(fail_s / scenario.dt)), t_contact


def join_runs(before: Simulation, after: Simulation, columns: dict[str, str]
              ) -> dict[str, np.ndarray]:
    """The trace of two runs, the second started from the end of the first, joined.

    Parameters
    ----------
    before, after : Simulation
        ``after`` with its time from the end of ``before``.
    columns : dict of str to str
        As :meth:`~hydroservo.sim.simulate.Simulation.trace`.

    Returns
    -------
    dict of str to np.ndarray
        ``t_s`` on the time of ``before``; the joint sample appears once.
    """
    a, b = before.trace(columns), after.trace(columns)
    b["t_s"] = b["t_s"] + before.t[-1]
    return {k: np.concatenate([a[k], b[k][1:]]) for k in a}


class FailureRun(NamedTuple):
    """One computer failure in contact (:func:`failure_outcome`).

    Attributes
    ----------
    metrics : dict
        ``force_at_failure_lb``, ``peak_force_lb`` and ``peak_pressure_psi`` (after the
        failure), ``final_force_lb``, ``time_to_full_scale_s`` and
        ``time_to_safety_load_s`` (from the failure; NaN: never), ``below_full_scale``,
        ``below_safety_load``; a frozen command adds ``command_lead_rad`` and
        ``static_bound_lb`` (stiffness x lead), a lost reading ``force_slope_lb_s``
        (without a pressure limit: a line through the last 30 % of the time after the
        failure) or ``tail_force_range_lb`` (with one: [min, max] there).
    trace : dict of str to np.ndarray
        The whole run (:func:`join_runs`).
    """

    metrics: dict
    trace: dict


def failure_outcome(p: ParameterSet, failure: str, fail_s: float, scenario: Scenario,
                    barrier_rad: float, full_scale_lb: float, safety_load_lb: float,
                    stiffness_lb_rad: float, columns: dict[str, str]) -> FailureRun:
    """:func:`hydroservo.sim.scenarios.computer_failure` and the forces it leads to.

    Parameters
    ----------
    p : ParameterSet
        The set as it runs (its FG1 and pressure limit).
    failure : {"frozen", "lost"}
    fail_s : float
        Failure time, s.
    scenario : Scenario
        The :func:`~hydroservo.sim.scenarios.approach` of ``p`` that fails.
    barrier_rad : float
        Its barrier angle.
    full_scale_lb, safety_load_lb : float
        The sensor's rating.
    stiffness_lb_rad : float
        The servo's static contact stiffness
        (:func:`~hydroservo.analysis.statics.static_contact_stiffness` of ``p``).
    columns : dict of str to str
        The trace's columns (:meth:`~hydroservo.sim.simulate.Simulation.trace`).

    Returns
    -------
    FailureRun
    """
    before, after = scenarios.computer_failure(p, failure, fail_s, scenario)
    sig = join_runs(before, after, {"F": "F", "dP": "dP"})
    t, F = sig["t_s"], sig["F"]
    t_fail = float(before.t[-1])
    later = t >= t_fail
    m: dict[str, object] = {
        "force_at_failure_lb": float(before.output("F")[-1]),
        "peak_force_lb": float(F[later].max()),
        "final_force_lb": float(F[-1]),
        "peak_pressure_psi": float(np.abs(sig["dP"][later]).max()),
        "time_to_full_scale_s": time_to_reach(t, F, t_fail, full_scale_lb),
        "time_to_safety_load_s": time_to_reach(t, F, t_fail, safety_load_lb),
        "below_full_scale": bool(F[later].max() < full_scale_lb),
        "below_safety_load": bool(F[later].max() < safety_load_lb),
    }
    if failure == "frozen":
        lead = float(before.signal("thc")[-1] - barrier_rad)
        m["command_lead_rad"] = lead
        m["static_bound_lb"] = stiffness_lb_rad * lead
    else:
        tail = t >= t[-1] - 0.3 * (t[-1] - t_fail)
        if p.pressure_limit_psi is None:
            m["force_slope_lb_s"] = float(np.polyfit(t[tail], F[tail], 1)[0])
        else:
            m["tail_force_range_lb"] = [float(F[tail].min()), float(F[tail].max())]
    return FailureRun(m, join_runs(before, after, columns))


class FG1Failures(NamedTuple):
    """The failures at one FG1 (:func:`failure_study`).

    Attributes
    ----------
    stiffness_lb_rad : float
        The servo's static contact stiffness.
    lost_slope_lb_s : float
        The force growth a lost reading predicts: rate x stiffness, lbf/s.
    runs : list of list of FailureRun
        Per pressure limit, per failure of :data:`hydroservo.sim.scenarios.FAILURES`.
    """

    stiffness_lb_rad: float
    lost_slope_lb_s: float
    runs: list


def failure_study(p: ParameterSet, fg1_values: Sequence[float],
                  limits_psi: Sequence[float | None], fail_s: float, scenario_of: ScenarioOf,
                  rate: float, barrier_rad: float, full_scale_lb: float, safety_load_lb: float,
                  columns: dict[str, str]) -> list[FG1Failures]:
    """Every computer failure at every FG1 and pressure limit (:func:`failure_outcome`).

    Parameters
    ----------
    p : ParameterSet
    fg1_values : sequence of float
        The FG1 of each group of runs, mA/lbf (set from the start).
    limits_psi : sequence of float or None
        The pressure limits (None: no limit), psi.
    fail_s : float
        Failure time, s.
    scenario_of : callable
        ``scenario_of(q)``: the approach for the set ``q`` (``p`` at one FG1 and limit).
    rate : float
        Its commanded rate, rad/s.
    barrier_rad, full_scale_lb, safety_load_lb, columns
        As :func:`failure_outcome`.

    Returns
    -------
    list of FG1Failures
        One per FG1 value.
    """
    out = []
    for fg1 in fg1_values:
        stiffness = static_contact_stiffness(p.replace(FG1=fg1))
        runs = []
        for lim in limits_psi:
            q = p.replace(FG1=fg1, pressure_limit_psi=lim)
            runs.append([failure_outcome(q, failure, fail_s, scenario_of(q), barrier_rad,
                                         full_scale_lb, safety_load_lb, stiffness, columns)
                         for failure in scenarios.FAILURES])
        out.append(FG1Failures(stiffness, rate * stiffness, runs))
    return out
