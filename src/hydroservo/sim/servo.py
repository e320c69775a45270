"""The nonlinear servo's right-hand side (orifices, chambers, leakage, friction, stops).

The kernel adds it to the loop's linear part ``M z``; ``docs/nonlinear.md`` has the
equations and the step rule.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..model.physics import PHYSICS_FIELDS

__all__ = ["CAVITATION", "OVER_PRESSURE", "PHYSICS_STATES", "RK4_RATE_STEP", "TRAVEL",
           "VANE_STATES", "VIOLATIONS", "chamber_pressures", "coupling_torque", "servo_rate",
           "servo_rhs", "servo_substeps", "servo_violation"]

#: The step rule of the nonlinear plant: RK4 sub-steps with h * rate <= this, ``rate`` the
#: bound of :func:`servo_rate` (RK4 is stable to h |lambda| = 2.78 on the real axis; 0.5
#: keeps its error per step near 1e-4 of the mode's change).
RK4_RATE_STEP = 0.5

#: The states the nonlinear plant reads and writes, in the order of its index array.
PHYSICS_STATES = ("th", "th_dot", "dP", "xs", "P_mean")
#: The vane's own states, after ``P_mean`` and in the index array, when backlash is on
#: (``th``, ``th_dot`` are then the bar's).
VANE_STATES = ("th_vane", "w_vane")

#: Codes of :func:`servo_violation`.
CAVITATION, OVER_PRESSURE, TRAVEL = 1, 2, 3
VIOLATIONS = {CAVITATION: "cavitation (a chamber pressure fell below vacuum, the return "
                          "less one atmosphere)",
              OVER_PRESSURE: "over-pressure (a chamber pressure rose above the supply by "
                             "more than overpressure_margin_psi, and no relief is set)",
              TRAVEL: "the vane left its travel (a stop was overrun)"}

(_PS, _PR, _BETA, _V0, _D, _K, _GI, _GE, _TC, _TS, _WS, _BV, _WSTICK, _STOP, _KSTOP, _BSTOP,
 _RELIEF, _RSLOPE, _XSMAX, _PLAM, _I, _PVAC, _POVER, _OVERRUN, _BACKLASH, _KSEAL, _BSEAL,
 _IVANE, _IBAR) = range(len(PHYSICS_FIELDS))


@numba.njit(cache=True)
def signed_root(dp, p_laminar):
    """``sign(dp) sqrt(|dp|)``, turned into a cubic below ``p_laminar`` that matches its
    value and slope there (finite slope ``1.25/sqrt(p_laminar)`` at zero drop)."""
    a = abs(dp)
    if a >= p_laminar:
        r = math.sqrt(a)
        return r if dp >= 0.0 else -r
    x = dp / p_laminar
    return math.sqrt(p_laminar) * x * (1.25 - 0.25 * x * x)


@numba.njit(cache=True)
def chamber_pressures(z, idx, par):
    """``P1, P2`` from the load pressure and the mean pressure's offset from mid-supply."""
    mid = 0.5 * (par[_PS] + par[_PR]) + z[idx[4]]
    half = 0.5 * z[idx[2]]
    return mid + half, mid - half


@numba.njit(cache=True)
def _chamber_rates(z, idx, par, th, w):
    """``P1', P2'`` with the vane at angle ``th`` and rate ``w``."""
    xs = min(max(z[idx[3]], -par[_XSMAX]), par[_XSMAX])
    p1, p2 = chamber_pressures(z, idx, par)
    ps, pr, lam = par[_PS], par[_PR], par[_PLAM]
    k = par[_K]
    if xs >= 0.0:
        q1 = k * xs * signed_root(ps - p1, lam)  # supply -> chamber 1
        q2 = k * xs * signed_root(p2 - pr, lam)  # chamber 2 -> return
    else:
        q1 = k * xs * signed_root(p1 - pr, lam)  # (negative) chamber 1 -> return
        q2 = k * xs * signed_root(ps - p2, lam)  # (negative) supply -> chamber 2
    dp = p1 - p2
    q_int = par[_GI] * dp
    relief = par[_RELIEF]
    if dp > relief:
        q_int += par[_RSLOPE] * (dp - relief)
    elif dp < -relief:
        q_int += par[_RSLOPE] * (dp + relief)
    d = par[_D]
    v1 = par[_V0] + d * th
    v2 = par[_V0] - d * th
    beta = par[_BETA]
    dp1 = beta / v1 * (q1 - d * w - q_int - par[_GE] * (p1 - pr))
    dp2 = beta / v2 * (-q2 + d * w + q_int - par[_GE] * (p2 - pr))
    return dp1, dp2


@numba.njit(cache=True)
def _stop_torque(th, w, par):
    """The vane's stops, pushing out only."""
    stop = par[_STOP]
    on_stop = 0.0
    if th > stop:
        on_stop = max(0.0, par[_KSTOP] * (th - stop) + par[_BSTOP] * w)
    elif th < -stop:
        on_stop = min(0.0, par[_KSTOP] * (th + stop) + par[_BSTOP] * w)
    return on_stop


@numba.njit(cache=True)
def _friction_torque(w, applied, par):
    """Seal friction, Karnopp's model with a velocity band: slipping, the Stribeck curve
    from breakaway Ts down to Coulomb Tc; inside the band |w| < w_stick the seal holds the
    ``applied`` torque up to Ts and brings the speed to rest at the band's slope
    Ts/w_stick (so a stuck arm does not creep). No event, no chatter: both sides of the
    band's edge push the speed the same way."""
    ts = par[_TS]
    band = par[_WSTICK]
    if abs(w) < band:
        return min(max(applied + ts / band * w, -ts), ts)
    ratio = w / par[_WS]
    level = par[_TC] + (ts - par[_TC]) * math.exp(-ratio * ratio)
    return level if w > 0.0 else -level


@numba.njit(cache=True)
def servo_rhs(z, idx, par, out):
    """Add the nonlinear plant to ``out`` (which holds ``M z``, whose ``dP`` and ``P_mean``
    rows are zero and whose ``th_dot`` row holds ``(D dP - T_ext)/I``; with backlash,
    ``-T_ext/I`` and zero rows for the vane's states).

    Orifices of a critically centred four-way spool (opening capped at ``xs_max``), chambers
    with angle-dependent volumes, leakage across the vane and at the shaft, a cross-port
    relief, seal friction (Karnopp: Stribeck slip, a stick band), the vane's stops and,
    when ``backlash > 0``, the dead band between vane and bar.
    """
    if par[_BACKLASH] > 0.0:
        _backlash_rhs(z, idx, par, out)
        return
    w = z[idx[1]]
    torque = _vane_rates(z, idx, par, out, z[idx[0]], w, par[_I] * out[idx[1]])
    out[idx[1]] -= torque / par[_I]


@numba.njit(cache=True)
def _vane_rates(z, idx, par, out, th, w, drive):
    """Add the chambers' pressure rates to ``out``; return the vane's resisting torque
    (stops, viscous, friction) under the ``drive`` torque of the rest."""
    dp1, dp2 = _chamber_rates(z, idx, par, th, w)
    out[idx[2]] += dp1 - dp2
    out[idx[4]] += 0.5 * (dp1 + dp2)
    on_stop = _stop_torque(th, w, par)
    torque = on_stop + par[_BV] * w
    if par[_TS] > 0.0:
        torque += _friction_torque(w, drive - on_stop, par)
    return torque


@numba.njit(cache=True)
def coupling_torque(z, idx, par):
    """The torque the vane passes to the bar through the backlash band (zero inside it):
    a spring-damper on the deflection beyond half the band, pushing only."""
    half = 0.5 * par[_BACKLASH]
    gap = z[idx[5]] - z[idx[0]]
    rel = z[idx[6]] - z[idx[1]]
    if gap > half:
        return max(0.0, par[_KSEAL] * (gap - half) + par[_BSEAL] * rel)
    if gap < -half:
        return min(0.0, par[_KSEAL] * (gap + half) + par[_BSEAL] * rel)
    return 0.0


@numba.njit(cache=True)
def _backlash_rhs(z, idx, par, out):
    """The plant with the vane (``th_vane``, ``w_vane``: the chambers, friction, stops)
    and the bar (``th``, ``th_dot``: the sensor, the load, the loop's feedback) apart."""
    w = z[idx[6]]
    coupling = coupling_torque(z, idx, par)
    # The bar: M's row holds -T_ext/I (its D dP/I moved to the vane).
    out[idx[1]] = (par[_I] * out[idx[1]] + coupling) / par[_IBAR]
    drive = par[_D] * z[idx[2]] - coupling
    torque = _vane_rates(z, idx, par, out, z[idx[5]], w, drive)
    out[idx[5]] += w
    out[idx[6]] += (drive - torque) / par[_IVANE]


@numba.njit(cache=True)
def _root_slope(dp, p_laminar):
    """Slope of :func:`signed_root` at a drop ``dp >= 0``."""
    if dp >= p_laminar:
        return 0.5 / math.sqrt(dp)
    x = dp / p_laminar
    return (1.25 - 0.75 * x * x) / math.sqrt(p_laminar)


@numba.njit(cache=True)
def servo_rate(z, idx, par):
    """A bound of the plant's fastest local rate at ``z``, 1/s (Gershgorin on the
    chambers' and the arm's rows of the Jacobian).

    Pressure: the open orifices' flow-pressure slopes, evaluated at a quarter of the
    smallest drop now (a drop may shrink fourfold within a step; near zero drop the
    regularised slope is at most ``1.25/sqrt(p_laminar)``), the leakage and the relief, at
    the smaller chamber volume. Arm: the stick band's slope ``Ts/(w_stick I)``, the viscous
    ``b/I`` and a stop's ``sqrt(K/I) + B/I``.
    """
    xs = min(abs(z[idx[3]]), par[_XSMAX])
    p1, p2 = chamber_pressures(z, idx, par)
    ps, pr, lam = par[_PS], par[_PR], par[_PLAM]
    drop = min(min(ps - p1, p2 - pr), min(p1 - pr, ps - p2))
    slope = 2.0 * par[_K] * xs * _root_slope(max(0.25 * drop, 0.0), lam)
    leak = 2.0 * par[_GI] + par[_GE]
    if not math.isinf(par[_RELIEF]):
        leak += 2.0 * par[_RSLOPE]
    backlash = par[_BACKLASH] > 0.0
    th = z[idx[5]] if backlash else z[idx[0]]
    v_min = par[_V0] - par[_D] * abs(th)
    rate = par[_BETA] / max(v_min, 1e-300) * (slope + leak)
    vane = par[_IVANE] if backlash else par[_I]
    arm = par[_BV] / vane
    if par[_TS] > 0.0:
        arm += par[_TS] / (par[_WSTICK] * vane)
    arm += math.sqrt(par[_KSTOP] / vane) + par[_BSTOP] / vane  # a stop may be met
    if backlash:  # the coupling, on the two inertias' reduced inertia (may engage)
        reduced = par[_IVANE] * par[_IBAR] / par[_I]
        arm += math.sqrt(par[_KSEAL] / reduced) + par[_BSEAL] / reduced
    return max(rate, arm)


@numba.njit(cache=True)
def servo_substeps(z, idx, par, h):
    """RK4 sub-steps of a held-input step ``h`` by the step rule :data:`RK4_RATE_STEP`."""
    return max(1, int(math.ceil(h * servo_rate(z, idx, par) / RK4_RATE_STEP)))


@numba.njit(cache=True)
def servo_violation(z, idx, par):
    """0 while the state is physical, else :data:`CAVITATION` (a chamber below vacuum,
    ``Pr - 1 atm``), :data:`OVER_PRESSURE` (above ``Ps + overpressure_margin_psi`` with no
    relief) or :data:`TRAVEL` (a stop overrun by more than ten rated torques' deflection)."""
    p1, p2 = chamber_pressures(z, idx, par)
    if not (p1 >= par[_PVAC] and p2 >= par[_PVAC]):
        return CAVITATION
    if math.isinf(par[_RELIEF]) and not (p1 <= par[_POVER] and p2 <= par[_POVER]):
        return OVER_PRESSURE
    th = z[idx[5]] if par[_BACKLASH] > 0.0 else z[idx[0]]
    if not abs(th) <= par[_STOP] + par[_OVERRUN]:
        return TRAVEL
    return 0


def describe_violation(code: int) -> str:
    """The words for a :func:`servo_violation` code."""
    return VIOLATIONS.get(int(code), f"violation {code}")


def empty_physics() -> tuple[np.ndarray, np.ndarray]:
    """The physics block of a linear model: no indices, no parameters."""
    return np.zeros(0, dtype=np.int64), np.zeros(0)
