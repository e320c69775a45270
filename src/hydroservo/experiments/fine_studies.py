"""The thesis's fine-motion comparisons, and its recommended safe-failure work, by name.

Three experiments of the group "fine motion", built on the scenarios of :mod:`.fine`
(:func:`~.fine.run_fine`, :func:`~.fine.contact_metrics`, :func:`~.fine.ringing_hz`) and on
the one simulation engine (:func:`hydroservo.engine.simulate`):

``sensor-stiffness``
    Sweep the sensor stiffness KC at the set's loop gains: the contact poles (9-state
    loop) and an accommodation collision at each KC, and the optimal KC by a stated
    criterion (:func:`run_sensor_stiffness`).
``fg1-tradeoff``
    Sweep the direct force gain FG1 from 0 to the gain-margin rule's value: contact
    damping against collision and steady forces (:func:`run_fg1_tradeoff`).
``collision-safety``
    The computer fails in contact: its command freezes, or it loses the force reading;
    with and without the pressure limit and the analog FG1 path
    (:func:`run_collision_safety`).

The computer's failure is a switch of the continuous computer model at the failure
instant, done with two runs of the engine (no other stepping loop): the run up to the
failure, then, from its final state and mode, a run of the same loop with ``FG = 0`` (the
computer no longer sees the force) and ``thc_rate`` either kept (the integrator drives on)
or set to 0 (the command ``thc`` holds).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import control as ct
import numpy as np
import scipy.optimize

from .. import design
from ..analysis import metrics as response_metrics
from ..analysis.metrics import _first_reach as first_reach
from ..engine import build_model, simulate
from ..errors import SettingError, SimulationDivergedError, UnstableDesignError
from ..interfaces import static_contact_stiffness
from ..loops import fine_loop
from ..parameters import ParameterSet
from .fine import (
    check_barrier,
    contact_metrics,
    fine_settings,
    force_law_from,
    plot_fine,
    ringing_hz,
    run_fine,
    trace_of,
)
from .registry import ExperimentResult, Setting, register

GROUP = "fine motion"

#: Imaginary part (relative to the modulus) below which a pole counts as real.
_REAL_TOL = 1e-6
#: Step ratio of the KC grid along which the contact mode is followed.
_TRACK_RATIO = 1.03


# ----------------------------------------------------------------------------- helpers

def parse_kc_values(text: str, n: int) -> np.ndarray:
    """The KC values of a sweep, lbf/rad, ascending.

    Parameters
    ----------
    text : str
        ``"a..b"``: ``n`` values spaced evenly in log from ``a`` to ``b``; or a comma list
        ``"1000,5000,48165"``.
    n : int
        Number of values of a range.

    Returns
    -------
    np.ndarray

    Raises
    ------
    SettingError
        On a value that is not a positive number, or a range with ``n < 2``.
    """
    is_range = ".." in text
    try:
        if is_range:
            lo, hi = (float(v) for v in text.split(".."))
            ends = np.array([min(lo, hi), max(lo, hi)])
        else:
            values = np.array([float(v) for v in text.split(",") if v.strip()])
    except ValueError:
        raise SettingError(f"kc_lb_rad = {text!r}: give 'low..high' (log spaced) or a comma "
                           "list of stiffnesses in lbf/rad") from None
    if is_range:
        if n < 2:
            raise SettingError(f"n_kc = {n}: a KC range ({text!r}) needs at least 2 values")
        values = ends
    if values.size == 0 or not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise SettingError(f"kc_lb_rad = {text!r}: stiffnesses must be positive numbers")
    if is_range:
        values = np.geomspace(ends[0], ends[1], n)
    return np.unique(values)


def collision_barrier(settings: dict, experiment: str) -> float:
    """The barrier angle of a collision study, rad: there must be a barrier to collide with.

    Raises
    ------
    SettingError
        With ``barrier_rad = none`` (no barrier), and as :func:`~.fine.check_barrier`.
    """
    if settings["barrier_rad"] is None:
        raise SettingError(f"setting 'barrier_rad' = none: {experiment} studies a collision "
                           "and needs a barrier to collide with; give its angle in rad "
                           "(> 0, e.g. --set barrier_rad=0.05)")
    return check_barrier(settings)


def static_force(p: ParameterSet, settings: dict) -> float:
    """The force at which the computer's integrator rests (``thc' = 0``), lbf.

    ``thc' = thc_rate - FG phi(iF - F_set)`` vanishes at ``F = F_set + phi^-1(rate/FG)``
    whatever the plant: for the linear law ``rate/FG + F_set``. Infinite with ``FG = 0``
    or a law whose limit is below ``rate/FG`` (no equilibrium: the force keeps growing).

    Parameters
    ----------
    p : ParameterSet
    settings : dict
        Fine-motion settings (:func:`~.fine.fine_settings`).

    Returns
    -------
    float
    """
    if p.FG <= 0:
        return math.inf if settings["rate"] > 0 else math.nan
    return settings["force_setpoint_lb"] + force_law_from(settings).inverse(
        settings["rate"] / p.FG)


def least_damped_pair(poles: np.ndarray) -> complex | None:
    """The complex pole (positive imaginary part) with the smallest damping ratio.

    Parameters
    ----------
    poles : np.ndarray
        Poles, rad/s.

    Returns
    -------
    complex or None
        None when every pole is real (imaginary part below ``1e-6`` of its modulus).

    Examples
    --------
    >>> least_damped_pair(np.array([-1.0, -2 + 20j, -2 - 20j, -5 + 5j, -5 - 5j]))
    (-2+20j)
    >>> least_damped_pair(np.array([-1.0, -3.0])) is None
    True
    """
    poles = np.asarray(poles, dtype=complex)
    upper = poles[poles.imag > _REAL_TOL * np.maximum(np.abs(poles), 1.0)]
    if upper.size == 0:
        return None
    return complex(upper[np.argmin(-upper.real / np.abs(upper))])


class ContactModes(NamedTuple):
    """The contact-resonance pole along a KC sweep (:func:`track_contact_mode`).

    Attributes
    ----------
    modes : list of complex or None
        The contact mode's pole with positive imaginary part (rad/s) at each KC asked for;
        None where the mode is overdamped (its pair has split into two real poles).
    split_kc : float
        The smallest KC of the continuation grid at which the pair is still complex, when it
        splits inside the grid (resolution: the grid's step ratio), lbf/rad; NaN when it
        never does.
    """

    modes: list
    split_kc: float


def track_contact_mode(p: ParameterSet, kcs: np.ndarray | None = None,
                       ratio: float = _TRACK_RATIO,
                       poles_of: Callable[[ParameterSet], np.ndarray] = design.contact_poles
                       ) -> ContactModes:
    """The contact-resonance pole at each KC, followed from a stiff sensor down.

    The contact resonance is the mode the sensor spring creates. With a stiff sensor it is
    the least damped pair of the contact loop; with a compliant one the servovalve pair is
    less damped and the contact mode merges with the position-loop poles, so it is
    identified by continuation: start at the top of the sweep, or at
    ``KC = 10 I wH^2 / R`` (sensor spring ten times the oil spring) if that is stiffer,
    take the least damped pair there (:func:`least_damped_pair`), and follow it down a log
    grid of step ``ratio`` by the nearest pole. Where it reaches the real axis the pair
    has split into two real poles: the contact mode is overdamped from there down.

    Parameters
    ----------
    p : ParameterSet
        The loop gains used at every KC.
    kcs : np.ndarray, optional
        The stiffnesses wanted, lbf/rad (default: the set's ``KC`` alone, so that
        ``track_contact_mode(p).modes[0]`` is the set's contact mode).
    ratio : float
        Grid step ratio of the continuation (> 1).
    poles_of : callable, optional
        ``poles_of(q)``: the contact loop's poles for a parameter set ``q`` (rad/s).
        Default :func:`hydroservo.design.contact_poles`, the 9-state loop with the
        computer; e.g. ``lambda q: servo_loop(q, contact=True).poles()`` for the 7-state
        servo.

    Returns
    -------
    ContactModes
        ``modes`` (one per KC of ``kcs``) and ``split_kc``; unpacks as
        ``modes, split_kc = track_contact_mode(...)``.
    """
    kcs = np.atleast_1d(np.asarray([p.KC] if kcs is None else kcs, dtype=float))
    if not ratio > 1:
        raise ValueError(f"ratio must be > 1, not {ratio!r}")
    top = max(float(kcs.max()), 10.0 * p.I * p.wH**2 / p.R)
    n = int(math.ceil(math.log(top / kcs.min()) / math.log(ratio))) + 1
    grid = np.unique(np.concatenate([np.geomspace(kcs.min(), top, n), kcs]))[::-1]
    s: complex | None = None
    split_kc = math.nan
    found: dict[float, complex | None] = {}
    for k, kc in enumerate(grid):
        poles = np.asarray(poles_of(p.replace(KC=float(kc))), dtype=complex)
        if k == 0:
            s = least_damped_pair(poles)
        elif s is not None:
            candidates = poles[poles.imag >= -_REAL_TOL * np.abs(poles)]
            s = complex(candidates[np.argmin(np.abs(candidates - s))])
            if abs(s.imag) <= _REAL_TOL * abs(s):
                s, split_kc = None, float(grid[k - 1])
        found[float(kc)] = s
    return ContactModes([found[float(kc)] for kc in kcs], split_kc)


def _hz(s: complex | None) -> float:
    return math.nan if s is None or not np.isfinite(s) else abs(s) / (2 * math.pi)


def _zeta(s: complex | None) -> float:
    return math.nan if s is None or not np.isfinite(s) else -s.real / abs(s)


def settling_time(t: np.ndarray, force: np.ndarray, t0: float, target: float,
                  band: float) -> float:
    """Time from ``t0`` until the force settles within ``band`` of the step to ``target``, s.

    The 2 %-style settling time of :func:`hydroservo.analysis.metrics.step_metrics` for the
    record from ``t0`` on, read as a step from the force at ``t0`` to ``target``. NaN when
    it is still outside the band at the end of the run, or when there is no finite step.
    """
    sel = t >= t0
    if sel.sum() < 2 or not math.isfinite(target):
        return math.nan
    try:
        return response_metrics.step_metrics(t[sel], force[sel], final_value=target,
                                             settling_band=band)["settling_time_s"]
    except ValueError:  # no step: the force at t0 is already the target
        return math.nan


def collision_study(p: ParameterSet, settings: dict, band: float = 0.05) -> dict:
    """One accommodation collision with the forces, ringing and settling it shows.

    Parameters
    ----------
    p : ParameterSet
    settings : dict
        Fine-motion settings (:func:`~.fine.fine_settings`).
    band : float
        Settling band, a fraction of the static force.

    Returns
    -------
    dict
        ``stable`` (False: the contact loop is unstable and nothing was simulated, every
        number NaN), the :func:`~.fine.contact_metrics`, ``ringing_hz``,
        ``static_force_lb`` (:func:`static_force`), ``settling_time_s`` (from first
        contact), ``iae_lb_s`` (integral of ``|F - static|`` from first contact to the
        end), and ``sim`` (the run, or None).
    """
    ref = static_force(p, settings)
    nan = {"stable": False, "peak_force_lb": math.nan, "final_force_lb": math.nan,
           "peak_pressure_psi": math.nan, "contact_time_s": math.nan, "ringing_hz": math.nan,
           "static_force_lb": ref, "settling_time_s": math.nan, "iae_lb_s": math.nan,
           "sim": None}
    try:
        sim = run_fine(p, settings)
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


def pressure_note(p: ParameterSet, force_lb: float) -> list[str]:
    """A warning when ``force_lb`` is more than the pressure limit lets the actuator push.

    Parameters
    ----------
    p : ParameterSet
    force_lb : float
        The force the scenario settles to without the limit (the static force), lbf.

    Returns
    -------
    list of str
        Empty, or one sentence for the notes.
    """
    if p.pressure_limit_psi is None or not force_lb > p.pressure_limit_psi * p.D / p.R:
        return []
    return [f"The static force {force_lb:.4g} lbf is more than the {p.pressure_limit_psi:g} psi "
            f"pressure limit lets the actuator push (D P/R = "
            f"{p.pressure_limit_psi * p.D / p.R:.4g} lbf): the collisions end at the limit, "
            "not at rest, and their force metrics measure that."]


def run_sensor_stiffness(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Sweep KC: contact poles and a collision at each, and the optimal KC.

    Optimality criterion: the KC that minimises the collision's integral absolute force
    error ``IAE = int |F - F_static| dt`` from first contact to the end of the run
    (``F_static`` the force at which the integrator rests, :func:`static_force`). It
    measures how soon and how cleanly the accommodation force is established after an
    accidental collision, and it penalises both ends of the thesis's trade: a stiff
    sensor's overshoot and lightly damped ringing, a compliant sensor's slow force build-up
    (time constant about ``1/(FG K)``, ``K`` the servo's static contact stiffness,
    :func:`hydroservo.interfaces.static_contact_stiffness`). It is
    smooth in KC (unlike a settling time, which jumps when a ringing peak leaves the band),
    so the grid minimum is refined by a bounded scalar search in log KC. The alternatives
    are reported too: the largest minimum damping (a plateau set by the servovalve pair,
    not a point) and the peak force (monotonic in KC: no interior optimum).

    Parameters
    ----------
    p : ParameterSet
        The loop gains (PG, TG, FG, FG1) are kept at every KC.
    settings : dict
        :func:`~.fine.fine_settings` plus ``kc_lb_rad``, ``n_kc``, ``settle_band``.

    Returns
    -------
    ExperimentResult
    """
    kcs = parse_kc_values(settings["kc_lb_rad"], settings["n_kc"])
    band = settings["settle_band"]
    collision_barrier(settings, "sensor-stiffness")
    tracked, split_kc = track_contact_mode(p, kcs)
    rows = []
    for kc, mode in zip(kcs, tracked, strict=True):
        q = p.replace(KC=float(kc))
        poles = design.contact_poles(q)
        weak = least_damped_pair(poles)
        col = collision_study(q, settings, band)
        rows.append({"kc": float(kc), "min_damping": design.min_damping(poles),
                     "least_hz": _hz(weak), "least_zeta": _zeta(weak),
                     "mode_hz": _hz(mode), "mode_zeta": _zeta(mode),
                     "least_is_contact": mode is not None and weak is not None
                     and abs(weak - mode) < 1e-6 * abs(weak),
                     **{k: v for k, v in col.items() if k != "sim"}})

    def column(key):
        return [r[key] for r in rows]

    iae = np.array([r["iae_lb_s"] if r["stable"] else math.inf for r in rows])
    iae[~np.isfinite(iae)] = math.inf
    notes = []
    m: dict[str, object] = {
        "kc_lb_rad": column("kc"), "min_damping_9state": column("min_damping"),
        "least_damped_hz": column("least_hz"), "least_damped_zeta": column("least_zeta"),
        "contact_mode_hz": column("mode_hz"), "contact_mode_zeta": column("mode_zeta"),
        "least_damped_is_contact_mode": column("least_is_contact"),
        "stable": column("stable"), "peak_force_lb": column("peak_force_lb"),
        "final_force_lb": column("final_force_lb"), "ringing_hz": column("ringing_hz"),
        "settling_time_s": column("settling_time_s"), "iae_lb_s": column("iae_lb_s"),
        "static_deflection_rad": [r["static_force_lb"] / r["kc"] for r in rows],
        "static_force_lb": rows[0]["static_force_lb"],
        "criterion": "minimum IAE of the collision force from first contact",
    }
    traces = {}
    if np.all(np.isinf(iae)):
        m["optimal_KC_lb_rad"] = math.nan
        notes.append("No KC of the sweep gives a stable contact loop: no optimum.")
    else:
        j = int(np.argmin(iae))
        lo, hi = kcs[max(j - 1, 0)], kcs[min(j + 1, len(kcs) - 1)]

        def cost(log_kc):
            r = collision_study(p.replace(KC=float(math.exp(log_kc))), settings, band)
            return r["iae_lb_s"] if r["stable"] and math.isfinite(r["iae_lb_s"]) else math.inf

        best_kc, best = float(kcs[j]), float(iae[j])
        if hi > lo:
            res = scipy.optimize.minimize_scalar(cost, bounds=(math.log(lo), math.log(hi)),
                                                 method="bounded", options={"xatol": 2e-3})
            if res.fun < best:
                best_kc, best = float(math.exp(res.x)), float(res.fun)
        opt = collision_study(p.replace(KC=best_kc), settings, band)
        opt_mode = track_contact_mode(p, [best_kc]).modes[0]
        m.update({"optimal_KC_lb_rad": best_kc, "optimal_iae_lb_s": best,
                  "optimal_peak_force_lb": opt["peak_force_lb"],
                  "optimal_settling_time_s": opt["settling_time_s"],
                  "optimal_min_damping": design.min_damping(
                      design.contact_poles(p.replace(KC=best_kc))),
                  "optimal_contact_mode_hz": _hz(opt_mode),
                  "optimal_contact_mode_zeta": _zeta(opt_mode)})
        traces["optimal"] = trace_of(opt["sim"])
        if j in (0, len(kcs) - 1):
            notes.append("The IAE is smallest at an end of the sweep: widen kc_lb_rad to "
                         "bracket the optimum.")
    nominal = collision_study(p, settings, band)
    if nominal["sim"] is not None:
        traces["set_KC"] = trace_of(nominal["sim"])
    m.update({"set_KC_lb_rad": p.KC, "set_KC_iae_lb_s": nominal["iae_lb_s"],
              "set_KC_peak_force_lb": nominal["peak_force_lb"]})

    md = np.array(column("min_damping"))
    unstable = [r["kc"] for r in rows if not r["stable"]]
    stable_kc = [r["kc"] for r in rows if r["stable"]]
    m["stability_limit_KC_lb_rad"] = math.nan
    if unstable and stable_kc and min(unstable) > max(stable_kc):
        a, b = max(stable_kc), min(unstable)
        try:
            m["stability_limit_KC_lb_rad"] = float(scipy.optimize.brentq(
                lambda k: design.min_damping(design.contact_poles(p.replace(KC=k))), a, b,
                xtol=1e-3 * a))
        except ValueError:  # no sign change: unstable for another reason than damping
            pass
    plateau = [r["kc"] for r in rows if r["min_damping"] >= md.max() - 0.005]
    m["max_min_damping"] = float(md.max())
    m["max_min_damping_stiffest_KC_lb_rad"] = float(max(plateau))
    m["contact_mode_split_KC_lb_rad"] = split_kc

    stat = m["static_force_lb"]
    notes += [
        f"Criterion for the optimal compliance: the KC minimising the collision's IAE, "
        f"int |F - {stat:.4g} lbf| dt from first contact to {settings['duration_s']:g} s "
        "(the static force is where the integrator rests, rate/FG for the linear law). It "
        "penalises a stiff sensor's lightly damped ringing and overshoot and a compliant "
        "sensor's slow force build-up; the sweep's minimum is refined by a bounded search "
        "in log KC. Loop gains are the set's at every KC (not redesigned).",
        "The contact mode is followed by continuation from a stiff sensor (its pole at "
        "each KC: contact_mode_hz, contact_mode_zeta); "
        + (f"below KC = {split_kc:.4g} lbf/rad (3% grid) it is overdamped (two real poles, "
           "NaN in the lists). " if math.isfinite(split_kc) else
           "it stays complex over the whole sweep. ")
        + "The least damped pair of the 9-state loop (least_damped_*) is the "
        "contact mode only where least_damped_is_contact_mode is true; elsewhere it is the "
        "servovalve pair, which caps the minimum damping at "
        f"{m['max_min_damping']:.3g} for KC up to about "
        f"{m['max_min_damping_stiffest_KC_lb_rad']:.4g} lbf/rad: maximising the minimum "
        "damping gives a plateau, not an optimum.",
    ]
    if math.isfinite(m["optimal_KC_lb_rad"]):
        notes.append(
            f"Optimal KC {m['optimal_KC_lb_rad']:.4g} lbf/rad (IAE "
            f"{m['optimal_iae_lb_s']:.3g} lbf s, peak {m['optimal_peak_force_lb']:.3g} lbf, "
            f"contact mode {m['optimal_contact_mode_hz']:.3g} Hz at damping "
            f"{m['optimal_contact_mode_zeta']:.3g}); the set's KC {p.KC:.6g} lbf/rad gives "
            f"IAE {m['set_KC_iae_lb_s']:.3g} lbf s and peak {m['set_KC_peak_force_lb']:.3g} "
            f"lbf. The optimum deflects {stat / m['optimal_KC_lb_rad'] * p.R:.3g} in at the "
            f"tip under the static force ({stat / p.KC * p.R:.3g} in at the set's KC).")
    notes += pressure_note(p, stat)
    if math.isfinite(m["stability_limit_KC_lb_rad"]):
        notes.append(f"With these gains the contact loop goes unstable above KC = "
                     f"{m['stability_limit_KC_lb_rad']:.4g} lbf/rad (no collision is run "
                     "there: its metrics are NaN).")
    data = {"optimal": m["optimal_KC_lb_rad"], "set_KC": p.KC}
    return ExperimentResult("sensor-stiffness", metrics=m, traces=traces, notes=notes,
                            data=data)


def plot_sensor_stiffness(result: ExperimentResult):
    """Damping and resonance against KC; peak force and IAE against KC."""
    from matplotlib.figure import Figure

    m, d = result.metrics, result.data
    kc = np.array(m["kc_lb_rad"])

    def marks(ax):
        if math.isfinite(d["optimal"]):
            ax.axvline(d["optimal"], color="tab:green", ls="--", label="optimal KC (min IAE)")
        ax.axvline(d["set_KC"], color="gray", ls=":", label="the set's KC")
        ax.grid(True, which="both", alpha=0.3)

    f1 = Figure(figsize=(8.0, 6.0), layout="constrained")
    a1, a2 = f1.subplots(2, 1, sharex=True)
    a1.semilogx(kc, m["min_damping_9state"], "o-", label="min damping (9-state loop)")
    a1.semilogx(kc, m["contact_mode_zeta"], "s--", label="contact mode")
    a1.axhline(0.0, color="k", lw=0.8)
    a1.set_ylabel("damping ratio")
    marks(a1)
    a1.legend(fontsize="small")
    a2.semilogx(kc, m["contact_mode_hz"], "s--", label="contact mode")
    a2.semilogx(kc, m["least_damped_hz"], "o-", label="least damped pair")
    a2.semilogx(kc, m["ringing_hz"], "^:", label="collision ringing")
    a2.set_ylabel("frequency [Hz]")
    a2.set_xlabel("sensor stiffness KC [lbf/rad]")
    marks(a2)
    a2.legend(fontsize="small")
    f1.suptitle("Contact resonance against sensor stiffness")

    f2 = Figure(figsize=(8.0, 6.0), layout="constrained")
    b1, b2 = f2.subplots(2, 1, sharex=True)
    b1.semilogx(kc, m["peak_force_lb"], "o-", label="peak force")
    b1.semilogx(kc, m["final_force_lb"], "s--", label="final force")
    b1.set_ylabel("force [lbf]")
    marks(b1)
    b1.legend(fontsize="small")
    b2.semilogx(kc, m["iae_lb_s"], "o-", label="IAE of the force")
    b2.set_ylabel("IAE [lbf s]")
    b2.set_xlabel("sensor stiffness KC [lbf/rad]")
    marks(b2)
    b2.legend(fontsize="small")
    f2.suptitle("Collision force against sensor stiffness")
    return [f1, f2, *plot_fine(result)]


register(
    name="sensor-stiffness",
    description="Sensor stiffness sweep: contact resonance and damping, collision forces, "
                "and the optimal compliance (minimum IAE of the collision force)",
    settings=fine_settings(rate=0.25, barrier=0.05, duration=1.0) + (
        Setting("kc_lb_rad", "1000..200000", "", "KC values, lbf/rad: 'low..high' (log "
                "spaced, n_kc values) or a comma list", kind="str"),
        Setting("n_kc", 25, "", "number of KC values of a range", kind="int", low=2,
                high=400),
        Setting("settle_band", 0.05, "", "settling band, fraction of the static force",
                low=1e-4, high=1.0),
    ),
    plot=plot_sensor_stiffness, group=GROUP,
)(run_sensor_stiffness)


# ----------------------------------------------------------------------------- fg1-tradeoff

def run_fg1_tradeoff(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Sweep FG1 from 0 to the gain-margin rule: contact damping against forces.

    "Steady force" has three readings here, all reported: the static force where the
    integrator rests (the DC gain of the 9-state loop: rate/FG whatever FG1), the force at
    the end of the run (the thesis's 0.5 s window), and the mean force over the last
    ``plateau_fraction`` of the window (a quasi-steady plateau, less sensitive to where the
    window happens to cut the slow transient).

    Parameters
    ----------
    p : ParameterSet
    settings : dict
        :func:`~.fine.fine_settings` plus ``n_fg1``, ``fg1_max_mA_lb``,
        ``plateau_fraction``.

    Returns
    -------
    ExperimentResult
    """
    collision_barrier(settings, "fg1-tradeoff")
    rule = design.direct_force_gain(p)
    top = settings["fg1_max_mA_lb"] if settings["fg1_max_mA_lb"] is not None else rule.value
    fg1s = np.linspace(0.0, top, settings["n_fg1"])
    frac = settings["plateau_fraction"]
    rows, traces = [], {}
    for k, fg1 in enumerate(fg1s):
        q = p.replace(FG1=float(fg1))
        poles = design.contact_poles(q)
        weak = least_damped_pair(poles)
        col = collision_study(q, settings)
        plateau = math.nan
        if col["sim"] is not None:
            t, F = col["sim"].t, col["sim"].output("F")
            plateau = float(np.mean(F[t >= t[-1] * (1.0 - frac)]))
            if k in (0, len(fg1s) - 1):
                traces[f"FG1_{fg1:.4g}"] = trace_of(col["sim"])
        stable = design.min_damping(poles) > 0
        rows.append({"fg1": float(fg1), "min_damping": design.min_damping(poles),
                     "least_hz": _hz(weak), "plateau": plateau,
                     "dc": settings["rate"] * float(ct.dcgain(fine_loop(q, True)["F", "thc_rate"]))
                     if stable else math.nan, **col})

    def column(key):
        return [r[key] for r in rows]

    md, final, plat = (np.array(column(k)) for k in ("min_damping", "final_force_lb",
                                                     "plateau"))
    m = {
        "fg1_mA_lb": column("fg1"), "min_damping_9state": column("min_damping"),
        "least_damped_hz": column("least_hz"), "peak_force_lb": column("peak_force_lb"),
        "final_force_lb": column("final_force_lb"), "plateau_force_lb": column("plateau"),
        "ringing_hz": column("ringing_hz"), "static_force_lb": column("dc"),
        "FG1_rule": rule.value, "FG1_stability_limit": float(
            rule.value * 10 ** (design.FORCE_GAIN_MARGIN_DB / 20.0)),
        "damping_falls_with_FG1": bool(np.all(np.diff(md) < 0)),
        "end_force_higher_without_FG1": bool(final[0] > final[-1]),
        "plateau_force_higher_without_FG1": bool(plat[0] > plat[-1]),
        "static_force_spread_lb": float(np.ptp(column("dc"))),
    }
    m["thesis_damping_statement_holds"] = m["damping_falls_with_FG1"]
    m["thesis_steady_force_statement_holds"] = bool(
        m["end_force_higher_without_FG1"] and m["plateau_force_higher_without_FG1"]
        and m["static_force_spread_lb"] > 1e-6 * abs(m["static_force_lb"][0]))
    t_end = settings["duration_s"]
    notes = [
        f"FG1 from 0 to {top:.4g} mA/lbf ("
        + (f"the rule: {rule.rule}" if top == rule.value else "given")
        + f"); the other gains are the set's (FG {p.FG:g}).",
        f"Contact damping (least damping ratio of the 9-state loop) goes from {md[0]:.3g} at "
        f"FG1 = 0 to {md[-1]:.3g} at FG1 = {top:.4g}: "
        + ("it falls steadily with FG1, as the thesis says (without FG1 the collision is "
           "more damped)." if m["damping_falls_with_FG1"] else
           "it does not fall steadily with FG1, unlike the thesis's statement."),
        f"Peak collision force {m['peak_force_lb'][0]:.4g} lbf at FG1 = 0 and "
        f"{m['peak_force_lb'][-1]:.4g} lbf at FG1 = {top:.4g}.",
        f"Static force (DC gain of the 9-state loop, thc_rate -> F): {m['static_force_lb'][0]:.5g} "
        f"lbf at every FG1 (spread {m['static_force_spread_lb']:.2g} lbf): the computer's "
        "integrator rests only where FG F = rate, so FG1 cannot change the steady force of "
        "the linear model.",
        f"Force at the end of the {t_end:g} s window: {final[0]:.4g} lbf without FG1, "
        f"{final[-1]:.4g} lbf at FG1 = {top:.4g}"
        + (" (higher without FG1, as the thesis says)" if m["end_force_higher_without_FG1"]
           else " (not higher without FG1)")
        + f"; mean over the last {100 * frac:g}% of the window: {plat[0]:.4g} and "
        f"{plat[-1]:.4g} lbf"
        + (" (higher without FG1)." if m["plateau_force_higher_without_FG1"] else
           " (lower without FG1)."),
        "What the model shows: the damping half of the thesis's statement "
        + ("holds" if m["thesis_damping_statement_holds"] else "does not hold")
        + "; the steady-force half "
        + ("holds." if m["thesis_steady_force_statement_holds"] else
           "does not: any difference in 'steady' force is the residue of the slow "
           "transient where the window ends, whose sign depends on the window, not a "
           "steady effect."),
    ]
    notes += pressure_note(p, m["static_force_lb"][0])
    return ExperimentResult("fg1-tradeoff", metrics=m, traces=traces, notes=notes)


def plot_fg1_tradeoff(result: ExperimentResult):
    """Damping and forces against FG1, and the collisions at its two ends."""
    from matplotlib.figure import Figure

    m = result.metrics
    fg1 = np.array(m["fg1_mA_lb"])
    fig = Figure(figsize=(8.0, 7.5), layout="constrained")
    a1, a2, a3 = fig.subplots(3, 1, sharex=True)
    a1.plot(fg1, m["min_damping_9state"], "o-")
    a1.set_ylabel("min damping (9-state)")
    a2.plot(fg1, m["peak_force_lb"], "o-")
    a2.set_ylabel("peak force [lbf]")
    for key, style in (("final_force_lb", "s--"), ("plateau_force_lb", "^:"),
                       ("static_force_lb", "k-")):
        a3.plot(fg1, m[key], style, label=key.removesuffix("_lb").replace("_", " "))
    a3.set_ylabel("steady force [lbf]")
    a3.set_xlabel("FG1 [mA/lbf]")
    a3.legend(fontsize="small")
    for ax in (a1, a2, a3):
        ax.grid(True, alpha=0.3)
    fig.suptitle("FG1: contact damping against collision and steady force")
    return [fig, *plot_fine(result)]


register(
    name="fg1-tradeoff",
    description="Direct force gain FG1 from 0 to its gain-margin rule: contact damping "
                "against collision peak and steady force",
    settings=fine_settings(rate=0.25, barrier=0.05, duration=0.5) + (
        Setting("n_fg1", 9, "", "number of FG1 values", kind="int", low=2, high=200),
        Setting("fg1_max_mA_lb", None, "mA/lbf", "largest FG1 ('none': the gain-margin "
                "rule, design.direct_force_gain)", kind="optional_float", low=0.0),
        Setting("plateau_fraction", 0.2, "", "share of the window at its end averaged as "
                "the quasi-steady force", low=0.01, high=1.0),
    ),
    plot=plot_fg1_tradeoff, group=GROUP,
)(run_fg1_tradeoff)


# ----------------------------------------------------------------------------- collision-safety

FAILURES = ("frozen", "lost")


def run_failure(p: ParameterSet, settings: dict, failure: str, fail_s: float):
    """A fine-motion run in which the computer fails at ``fail_s``.

    Parameters
    ----------
    p : ParameterSet
        The set as it runs (its FG1 and pressure limit apply before and after).
    settings : dict
        Fine-motion settings; ``duration_s`` is the whole run.
    failure : {"frozen", "lost"}
        ``"frozen"``: the computer stops updating, the command ``thc`` holds.
        ``"lost"``: the force reading is lost (read as 0), the integrator drives on at
        ``thc_rate``.
    fail_s : float
        Failure time, s.

    Returns
    -------
    trace : dict of str to np.ndarray
        :func:`~.fine.trace_of` of the whole run (the two runs joined).
    before : Simulation
        The run up to the failure.
    """
    if failure not in FAILURES:
        raise ValueError(f"failure must be one of {FAILURES}, not {failure!r}")
    before = run_fine(p, {**settings, "duration_s": fail_s})
    # After the failure the computer no longer sees the force (FG = 0); the integrator
    # either stops (thc_rate = 0: thc holds) or drives on at the commanded rate.
    model = build_model(p.replace(FG=0.0), "fine", breakaway_lb=settings["breakaway_lb"])
    z = before.z[-1].copy()
    if failure == "frozen":
        z[model.index("thc_rate")] = 0.0
    rest = settings["duration_s"] - before.t[-1]
    after = simulate(model, rest, settings["dt_s"], z,
                     mode=before.model.modes[before.mode[-1]])
    a, b = trace_of(before), trace_of(after)
    b["t_s"] = b["t_s"] + before.t[-1]
    return {k: np.concatenate([a[k], b[k][1:]]) for k in a}, before


def time_to_reach(t: np.ndarray, force: np.ndarray, t0: float, level: float) -> float:
    """Time from ``t0`` until the force first reaches ``level``, s (NaN: never).

    The crossing helper of :mod:`hydroservo.analysis.metrics` (interpolated between the
    samples that bracket it; 0 if the force is at or above ``level`` at ``t0``).
    """
    sel = t >= t0
    return float(first_reach(t[sel] - t0, force[sel], level))


def run_collision_safety(p: ParameterSet, settings: dict) -> ExperimentResult:
    """The computer fails in contact; is the sensor (and barrier) safe?

    Eight runs: failure ``frozen`` or ``lost`` x the pressure limit on or off x the analog
    FG1 path on or off (both as set from the start). Metrics per scenario
    ``<failure>_<limit|nolimit>_<fg1|nofg1>_...``: peak force after the failure, final
    force, the time from the failure to the sensor's full scale and to its safety-factor
    load, whether the force stays below them, and the peak pressure. With them the
    computed bounds: the servo's static contact stiffness
    (:func:`hydroservo.interfaces.static_contact_stiffness`) times the command lead at the
    failure (frozen command), the growth rate
    ``rate x stiffness`` (force lost), and the force ``D P_limit / R`` the pressure limit
    allows.

    Parameters
    ----------
    p : ParameterSet
        Its ``sensor_full_scale_lb`` and ``sensor_safety_factor`` rate the sensor (the
        safety load is their product).
    settings : dict
        :func:`~.fine.fine_settings` plus ``fail_s``, ``fg1_mA_lb``, ``relief_psi``.

    Returns
    -------
    ExperimentResult
    """
    barrier = collision_barrier(settings, "collision-safety")
    fail_s, dt, end = settings["fail_s"], settings["dt_s"], settings["duration_s"]
    if not dt <= fail_s <= end - dt:
        raise SettingError(
            f"setting 'fail_s' = {fail_s:g} s: the failure must come at least one output step "
            f"after the start and before the end of the run (dt_s = {dt:g} s <= fail_s <= "
            f"duration_s - dt_s = {end - dt:g} s)")
    relief = settings["relief_psi"]
    if relief is not None and not relief > 0:
        raise SettingError(f"setting 'relief_psi' = {relief:g} psi: must be > 0 psi (the "
                           "pressure limit of the limited scenarios; 'none': the set's "
                           "pressure_limit_psi)")
    limit = relief if relief is not None else p.pressure_limit_psi
    if limit is None:
        raise SettingError("setting 'relief_psi' = none, and the set has no "
                           "pressure_limit_psi: give relief_psi (psi, > 0) for the limited "
                           "scenarios")
    # The computer is to fail in contact: the sensor must touch the barrier before.
    t_contact = contact_metrics(run_fine(p, settings))["contact_time_s"]
    if not t_contact <= dt * round(fail_s / dt):
        when = (f"at {t_contact:.4g} s" if math.isfinite(t_contact)
                else f"not within duration_s = {end:g} s")
        raise SettingError(
            f"setting 'fail_s' = {fail_s:g} s: the computer must fail in contact, and the "
            f"sensor first touches the barrier (barrier_rad = {barrier:g} rad, rate = "
            f"{settings['rate']:g} rad/s) {when}; give a later fail_s, a nearer barrier or "
            "a faster approach")
    fg1_on = settings["fg1_mA_lb"]
    if fg1_on is None:
        fg1_on = p.FG1 if p.FG1 > 0 else design.direct_force_gain(p).value
    full = p.sensor_full_scale_lb
    safe = full * p.sensor_safety_factor
    m: dict[str, object] = {"fail_s": fail_s, "full_scale_lb": full,
                            "safety_factor": p.sensor_safety_factor, "safety_load_lb": safe,
                            "FG1_on_mA_lb": fg1_on, "relief_psi": limit,
                            "pressure_limited_force_lb": limit * p.D / p.R}
    traces, curves = {}, {}
    for fg1_name, fg1 in (("fg1", fg1_on), ("nofg1", 0.0)):
        stiffness = static_contact_stiffness(p.replace(FG1=fg1))
        m[f"servo_stiffness_{fg1_name}_lb_rad"] = stiffness
        m[f"lost_slope_predicted_{fg1_name}_lb_s"] = settings["rate"] * stiffness
        for lim_name, lim in (("limit", limit), ("nolimit", None)):
            q = p.replace(FG1=fg1, pressure_limit_psi=lim)
            for failure in FAILURES:
                name = f"{failure}_{lim_name}_{fg1_name}"
                trace, before = run_failure(q, settings, failure, fail_s)
                t, F = trace["t_s"], trace["force_lb"]
                t_fail = float(before.t[-1])
                after = t >= t_fail
                lead = float(before.signal("thc")[-1] - barrier)
                m.update({
                    f"{name}_force_at_failure_lb": float(before.output("F")[-1]),
                    f"{name}_peak_force_lb": float(F[after].max()),
                    f"{name}_final_force_lb": float(F[-1]),
                    f"{name}_peak_pressure_psi": float(np.abs(trace["dP_psi"][after]).max()),
                    f"{name}_time_to_full_scale_s": time_to_reach(t, F, t_fail, full),
                    f"{name}_time_to_safety_load_s": time_to_reach(t, F, t_fail, safe),
                    f"{name}_below_full_scale": bool(F[after].max() < full),
                    f"{name}_below_safety_load": bool(F[after].max() < safe),
                })
                if failure == "frozen":
                    m[f"{name}_command_lead_rad"] = lead
                    m[f"{name}_static_bound_lb"] = stiffness * lead
                else:
                    tail = t >= t[-1] - 0.3 * (t[-1] - t_fail)
                    if lim is None:
                        m[f"{name}_force_slope_lb_s"] = float(
                            np.polyfit(t[tail], F[tail], 1)[0])
                    else:
                        m[f"{name}_tail_force_range_lb"] = [float(F[tail].min()),
                                                            float(F[tail].max())]
                traces[name] = trace
                curves[name] = (t, F)

    def verdict(name):
        if m[f"{name}_below_full_scale"]:
            return (f"stays below full scale within the run (peak "
                    f"{m[f'{name}_peak_force_lb']:.4g} lbf)")
        t1, t3 = m[f"{name}_time_to_full_scale_s"], m[f"{name}_time_to_safety_load_s"]
        return (f"reaches full scale {t1:.3g} s after the failure and "
                + (f"the safety load {t3:.3g} s after it" if math.isfinite(t3)
                   else f"stays below the safety load (peak {m[f'{name}_peak_force_lb']:.4g} lbf)"))

    rate = settings["rate"]
    notes = [
        f"The computer fails at {fail_s:g} s (first contact at {t_contact:.3g} s without a "
        "failure). "
        "Frozen: its command thc holds. Lost: it reads the force as 0 and its integrator "
        f"drives on at {rate:g} rad/s. FG1 ({fg1_on:.4g} mA/lbf) and the pressure limit "
        f"({limit:g} psi) are the analog path and the hardware, set (or not) from the start. "
        f"The sensor's rating is the parameter set's: full scale {full:g} lbf, factor of "
        f"safety {p.sensor_safety_factor:g} (safety load {safe:g} lbf).",
        f"Static contact stiffness of the position servo (DC gain thc -> F, leakage droop "
        f"included): {m['servo_stiffness_fg1_lb_rad']:.4g} lbf/rad with FG1, "
        f"{m['servo_stiffness_nofg1_lb_rad']:.4g} without (the sensor alone: {p.KC:.6g}).",
        f"Frozen command: the force settles to the servo stiffness times the command lead "
        f"(with FG1, {m['frozen_limit_fg1_command_lead_rad']:.4g} rad -> "
        f"{m['frozen_limit_fg1_static_bound_lb']:.4g} lbf); with FG1 and the limit it "
        + verdict("frozen_limit_fg1") + "; without either it " + verdict("frozen_nolimit_nofg1")
        + ". "
        + ("A frozen command is a safe failure in every configuration: the force stays "
           "below the sensor's full scale."
           if all(m[f"frozen_{a}_{b}_below_full_scale"] for a in ("limit", "nolimit")
                  for b in ("fg1", "nofg1"))
           else "A frozen command takes the force past the full scale in some "
                "configurations (see frozen_*_below_full_scale)."),
        f"Force reading lost, no pressure limit: the force grows without bound at "
        f"{m['lost_nolimit_fg1_force_slope_lb_s']:.4g} lbf/s with FG1 (rate x stiffness "
        f"{m['lost_slope_predicted_fg1_lb_s']:.4g}) and "
        f"{m['lost_nolimit_nofg1_force_slope_lb_s']:.4g} lbf/s without "
        f"({m['lost_slope_predicted_nofg1_lb_s']:.4g}); with FG1 it "
        + verdict("lost_nolimit_fg1") + "; without FG1 it " + verdict("lost_nolimit_nofg1")
        + ". FG1 only softens the servo: it slows the growth, it does not bound it.",
        f"Force reading lost, with the {limit:g} psi limit: the force stops near D P/R = "
        f"{m['pressure_limited_force_lb']:.4g} lbf; with FG1 it " + verdict("lost_limit_fg1")
        + "; without FG1 it " + verdict("lost_limit_nofg1") + ". "
        + ("At the limit the ideal relief removes the oil's damping and the arm rings on "
           "the sensor spring (end of the run with FG1: "
           f"{m['lost_limit_fg1_tail_force_range_lb'][0]:.4g} to "
           f"{m['lost_limit_fg1_tail_force_range_lb'][1]:.4g} lbf). "
           if m["lost_limit_fg1_peak_pressure_psi"] >= limit * (1 - 1e-9) else "")
        + ("The pressure limit alone keeps the sensor below full scale, with or without FG1."
           if m["lost_limit_fg1_below_full_scale"] and m["lost_limit_nofg1_below_full_scale"]
           else "The pressure limit does not keep the sensor below full scale."),
        "The valve current is not limited here (current_limit_mA "
        + ("none" if p.current_limit_mA is None else f"{p.current_limit_mA:g} mA")
        + "); after a lost reading the command runs away, so a real valve would saturate. "
        f"Without the limit the load pressure reaches "
        f"{m['lost_nolimit_nofg1_peak_pressure_psi']:.4g} psi, which no supply gives: the "
        "unlimited runs bound what the linear model allows, not what the rig would do.",
    ]
    return ExperimentResult("collision-safety", metrics=m, traces=traces, notes=notes,
                            data={"curves": curves, "fail_s": fail_s, "full": full,
                                  "safe": safe, "limit_force": m["pressure_limited_force_lb"]})


def plot_collision_safety(result: ExperimentResult):
    """Force against time for every failure scenario, frozen command above, lost below."""
    from matplotlib.figure import Figure

    d = result.data
    fig = Figure(figsize=(8.0, 7.0), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    for ax, failure, title in zip(axes, FAILURES, ("computer stops: command frozen",
                                                   "force reading lost: integrator drives "
                                                   "on"), strict=True):
        for name, (t, F) in d["curves"].items():
            if name.startswith(failure):
                ax.plot(t, F, label=name.removeprefix(failure + "_").replace("_", ", "))
        ax.axvline(d["fail_s"], color="k", ls=":", label="failure")
        ax.axhline(d["full"], color="tab:orange", ls="--", label="sensor full scale")
        ax.axhline(d["safe"], color="tab:red", ls="--", label="safety-factor load")
        ax.axhline(d["limit_force"], color="gray", ls="-.", label="pressure-limited force")
        ax.set_ylabel("force [lbf]")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", ncol=2)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Collision safety when the computer fails")
    return [fig]


register(
    name="collision-safety",
    description="The computer fails in contact (command frozen, or force reading lost), "
                "with and without the pressure limit and FG1: is the sensor safe?",
    settings=fine_settings(rate=0.25, barrier=0.05, duration=1.3) + (
        Setting("fail_s", 0.3, "s", "failure time (default: during the collision "
                "transient)", low=0.0),
        Setting("fg1_mA_lb", None, "mA/lbf", "FG1 of the 'with FG1' scenarios ('none': the "
                "set's, or the rule's if the set has none)", kind="optional_float", low=0.0),
        Setting("relief_psi", None, "psi", "pressure limit of the limited scenarios "
                "('none': the set's pressure_limit_psi)", kind="optional_float", low=0.0),
    ),
    plot=plot_collision_safety, group=GROUP,
)(run_collision_safety)
