"""The nonlinear servo's right-hand side (orifices, chambers, leakage, friction, stops).

The kernel adds it to the loop's linear part ``M z``; ``docs/nonlinear.md`` has the
equations and the step rule.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..model.physics import PHYSICS_FIELDS, mixture_bulk_modulus, vapour_floor
from ..params import ATMOSPHERE_PSI

__all__ = ["PHYSICS_STATES", "RK4_RATE_STEP", "TRAVEL", "VANE_STATES", "VIOLATIONS",
           "chamber_pressures", "coupling_torque", "floored_pressures", "physical_records",
           "physical_state", "servo_rate", "servo_rhs", "servo_substeps", "servo_violation"]

#: The step rule of the nonlinear plant: RK4 sub-steps with h * rate <= this, ``rate`` the
#: bound of :func:`servo_rate` (RK4 is stable to h |lambda| = 2.78 on the real axis; 0.5
#: keeps its error per step near 1e-4 of the mode's change).
RK4_RATE_STEP = 0.5

#: The states the nonlinear plant reads and writes, in the order of its index array.
PHYSICS_STATES = ("th", "th_dot", "dP", "xs", "P_mean")
#: The vane's own states, after ``P_mean`` and in the index array, when backlash is on
#: (``th``, ``th_dot`` are then the bar's).
VANE_STATES = ("th_vane", "w_vane")

#: Codes of :func:`servo_violation` (cavitation and over-pressure are physics the plant
#: integrates through: its runs measure them, ``docs/nonlinear.md``; code 3 kept its number).
TRAVEL = 3
VIOLATIONS = {TRAVEL: "the vane left its travel (a stop was overrun)"}

(_PS, _PR, _BETA, _V0, _D, _K, _GI, _GE, _TC, _TS, _WS, _BV, _WSTICK, _STOP, _KSTOP, _BSTOP,
 _RELIEF, _RSLOPE, _XSMAX, _PLAM, _I, _AIR, _NAIR, _PVAP, _VBAND, _OVERRUN, _BACKLASH,
 _KSEAL, _BSEAL, _IVANE, _IBAR) = range(len(PHYSICS_FIELDS))
#: Where the parameter array's optional tail starts: the column of the loop's ``M`` that
#: reads the load pressure state (``nz`` values, :func:`servo_rhs`).
_NFIXED = len(PHYSICS_FIELDS)

#: The mixture law and the vapour floor of :mod:`hydroservo.model.physics`, compiled: the
#: one formula each, for the kernel and for the derivation of V0 alike.
_modulus = numba.njit(cache=True, inline="always")(mixture_bulk_modulus)
_floor = numba.njit(cache=True, inline="always")(vapour_floor)


@numba.njit(cache=True, inline="always")
def signed_root(dp, p_laminar):
    """``sign(dp) sqrt(|dp|)``, turned into a cubic below ``p_laminar`` that matches its
    value and slope there (finite slope ``1.25/sqrt(p_laminar)`` at zero drop)."""
    a = abs(dp)
    if a >= p_laminar:
        r = math.sqrt(a)
        return r if dp >= 0.0 else -r
    x = dp / p_laminar
    return math.sqrt(p_laminar) * x * (1.25 - 0.25 * x * x)


@numba.njit(cache=True, inline="always")
def chamber_pressures(z, idx, par):
    """``P1, P2`` from the load pressure and the mean pressure's offset from mid-supply."""
    mid = 0.5 * (par[_PS] + par[_PR]) + z[idx[4]]
    half = 0.5 * z[idx[2]]
    return mid + half, mid - half


@numba.njit(cache=True, inline="always")
def floored_pressures(z, idx, par):
    """The chambers' pressures ``P1, P2`` (gauge) as the plant sees them: the states
    (:func:`chamber_pressures`) floored smoothly at the vapour pressure
    (:func:`hydroservo.model.physics.vapour_floor`; unchanged, bit for bit, above it)."""
    p1, p2 = chamber_pressures(z, idx, par)
    return (_floor(p1, par[_PVAP], par[_VBAND]), _floor(p2, par[_PVAP], par[_VBAND]))


@numba.njit(cache=True, inline="always")
def _chamber_rates(par, th, w, xs_state, p1, p2):
    """The chamber states' rates with the vane at angle ``th`` and rate ``w`` and the
    chambers at the (floored) pressures ``p1, p2``: the flows use them as they are, the
    mixture's bulk modulus is read at each chamber's absolute pressure."""
    xs = min(max(xs_state, -par[_XSMAX]), par[_XSMAX])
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
    beta, air, n = par[_BETA], par[_AIR], par[_NAIR]
    atm = ATMOSPHERE_PSI
    beta1 = _modulus(p1 + atm, beta, air, n)  # beta itself without free air
    beta2 = _modulus(p2 + atm, beta, air, n)
    dp1 = beta1 / v1 * (q1 - d * w - q_int - par[_GE] * (p1 - pr))
    dp2 = beta2 / v2 * (-q2 + d * w + q_int - par[_GE] * (p2 - pr))
    return dp1, dp2


@numba.njit(cache=True, inline="always")
def _stop_torque(th, w, par):
    """The vane's stops, pushing out only."""
    stop = par[_STOP]
    on_stop = 0.0
    if th > stop:
        on_stop = max(0.0, par[_KSTOP] * (th - stop) + par[_BSTOP] * w)
    elif th < -stop:
        on_stop = min(0.0, par[_KSTOP] * (th + stop) + par[_BSTOP] * w)
    return on_stop


@numba.njit(cache=True, inline="always")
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
    with angle-dependent volumes and a bulk modulus with free air, each floored at the
    vapour pressure, leakage across the vane and at the shaft, a cross-port relief, seal
    friction (Karnopp: Stribeck slip, a stick band), the vane's stops and, when
    ``backlash > 0``, the dead band between vane and bar.

    A cavitating chamber (its state below the vapour floor) is seen at the floored
    pressure by everything: the rows of ``M`` that read the ``dP`` state (the torque
    ``D dP / I``; a pressure feedback ``PF``) are corrected by the difference, from the
    column the parameter array carries after its fields. Above the floor nothing is added.
    """
    p1s, p2s = chamber_pressures(z, idx, par)
    p1 = _floor(p1s, par[_PVAP], par[_VBAND])
    p2 = _floor(p2s, par[_PVAP], par[_VBAND])
    dP = z[idx[2]]
    if p1 != p1s or p2 != p2s:
        excess = (p1 - p1s) - (p2 - p2s)  # the floored load pressure less the state's
        dP += excess
        if par.shape[0] > _NFIXED:
            for r in range(z.shape[0]):
                c = par[_NFIXED + r]
                if c != 0.0:
                    out[r] += c * excess
    if par[_BACKLASH] > 0.0:
        _backlash_rhs(z, idx, par, out, dP, p1, p2)
        return
    w = z[idx[1]]
    torque = _vane_rates(z, idx, par, out, z[idx[0]], w, par[_I] * out[idx[1]], p1, p2)
    out[idx[1]] -= torque / par[_I]


@numba.njit(cache=True, inline="always")
def _vane_rates(z, idx, par, out, th, w, drive, p1, p2):
    """Add the chambers' pressure rates to ``out``; return the vane's resisting torque
    (stops, viscous, friction) under the ``drive`` torque of the rest."""
    dp1, dp2 = _chamber_rates(par, th, w, z[idx[3]], p1, p2)
    out[idx[2]] += dp1 - dp2
    out[idx[4]] += 0.5 * (dp1 + dp2)
    on_stop = _stop_torque(th, w, par)
    torque = on_stop + par[_BV] * w
    if par[_TS] > 0.0:
        torque += _friction_torque(w, drive - on_stop, par)
    return torque


@numba.njit(cache=True, inline="always")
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


@numba.njit(cache=True, inline="always")
def _backlash_rhs(z, idx, par, out, dP, p1, p2):
    """The plant with the vane (``th_vane``, ``w_vane``: the chambers, friction, stops)
    and the bar (``th``, ``th_dot``: the sensor, the load, the loop's feedback) apart."""
    w = z[idx[6]]
    coupling = coupling_torque(z, idx, par)
    # The bar: M's row holds -T_ext/I (its D dP/I moved to the vane).
    out[idx[1]] = (par[_I] * out[idx[1]] + coupling) / par[_IBAR]
    drive = par[_D] * dP - coupling  # dP: the floored load pressure
    torque = _vane_rates(z, idx, par, out, z[idx[5]], w, drive, p1, p2)
    out[idx[5]] += w
    out[idx[6]] += (drive - torque) / par[_IVANE]


@numba.njit(cache=True, inline="always")
def _root_slope(dp, p_laminar):
    """Slope of :func:`signed_root` at a drop ``dp >= 0``."""
    if dp >= p_laminar:
        return 0.5 / math.sqrt(dp)
    x = dp / p_laminar
    return (1.25 - 0.75 * x * x) / math.sqrt(p_laminar)


@numba.njit(cache=True, inline="always")
def servo_rate(z, idx, par):
    """A bound of the plant's fastest local rate at ``z``, 1/s (Gershgorin on the
    chambers' and the arm's rows of the Jacobian).

    Pressure: the open orifices' flow-pressure slopes, evaluated at a quarter of the
    smallest drop now (a drop may shrink fourfold within a step; near zero drop the
    regularised slope is at most ``1.25/sqrt(p_laminar)``), the leakage and the relief, at
    the smaller chamber volume and the liquid's ``beta`` (the mixture's modulus never
    exceeds it; the floor only flattens the slopes). Arm: the stick band's slope
    ``Ts/(w_stick I)``, the viscous ``b/I`` and a stop's ``sqrt(K/I) + B/I``.
    """
    xs = min(abs(z[idx[3]]), par[_XSMAX])
    p1, p2 = floored_pressures(z, idx, par)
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


@numba.njit(cache=True, inline="always")
def servo_substeps(z, idx, par, h):
    """RK4 sub-steps of a held-input step ``h`` by the step rule :data:`RK4_RATE_STEP`."""
    return max(1, int(math.ceil(h * servo_rate(z, idx, par) / RK4_RATE_STEP)))


@numba.njit(cache=True, inline="always")
def servo_violation(z, idx, par):
    """0 while the state is physical, else :data:`TRAVEL` (the vane past a stop by more than
    ten rated torques' deflection). Cavitation and over-pressure are not violations: the
    plant integrates through them (the vapour floor, the mixture's modulus) and a run's
    metrics measure them."""
    th = z[idx[5]] if par[_BACKLASH] > 0.0 else z[idx[0]]
    if not abs(th) <= par[_STOP] + par[_OVERRUN]:
        return TRAVEL
    return 0


@numba.njit(cache=True, inline="always")
def physical_state(z, idx, par, out):
    """Whether a chamber of ``z`` is below its vapour floor; if so, ``out`` is ``z`` with
    the chambers' states replaced by their floored pressures (``dP = P1 - P2``,
    ``P_mean`` their mean's offset from mid-supply), else ``out`` is left alone.

    What a run records: the engine integrates the states (a cavitating chamber's state
    runs below the floor, by the cavity's volume), the traces show the pressures; above
    the floor a record is ``z`` itself, bit for bit."""
    p1s, p2s = chamber_pressures(z, idx, par)
    p1 = _floor(p1s, par[_PVAP], par[_VBAND])
    p2 = _floor(p2s, par[_PVAP], par[_VBAND])
    if p1 == p1s and p2 == p2s:
        return False
    for c in range(z.shape[0]):
        out[c] = z[c]
    out[idx[2]] = p1 - p2
    out[idx[4]] = 0.5 * (p1 + p2) - 0.5 * (par[_PS] + par[_PR])
    return True


@numba.njit(cache=True)
def physical_records(rows, idx, par):
    """:func:`physical_state` of every row of ``rows`` (records of ``z``), in place."""
    tmp = np.empty(rows.shape[1])
    for r in range(rows.shape[0]):
        if physical_state(rows[r], idx, par, tmp):
            for c in range(rows.shape[1]):
                rows[r, c] = tmp[c]


def describe_violation(code: int) -> str:
    """The words for a :func:`servo_violation` code."""
    return VIOLATIONS.get(int(code), f"violation {code}")


def empty_physics() -> tuple[np.ndarray, np.ndarray]:
    """The physics block of a linear model: no indices, no parameters."""
    return np.zeros(0, dtype=np.int64), np.zeros(0)
