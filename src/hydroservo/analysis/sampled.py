"""Stability of the sampled-data force loop against the computer's update rate."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..computer.feel2_interface import SuccessorInterface
from ..computer.interface import FeelController
from ..computer.scaling import feel_memory, feel_response, physical_fg, shftp_for_update_rate
from ..errors import ParameterError, SettingError, SimulationDivergedError
from ..lazy import lazy_import
from ..model.control_laws import rate_feedback
from ..model.loops import fg_loop_open, servo_loop, valve_loop
from ..model.plant import NO_BARRIER_RAD
from ..params import ParameterSet
from ..sim.batch import simulate_batch
from ..sim.faults import Feel2Controller
from ..sim.hybrid import CONTACT, Mode, build_model
from ..sim.scenarios import digital_interface, servo_params
from ..sim.simulate import Scenario, simulate
from .response import position_response
from .rootlocus import max_stable_gain
from .statics import static_contact_stiffness

# python-control runs only inside functions: imported when first used (a sweep
# reads its loops from the matrix cache and never needs it; docs/sweeps.md).
ct = lazy_import("control")

__all__ = ["KICK_FRACTION", "StabilityLimits", "digital_stable", "max_stable_fg_digital",
           "sampled_max_stable_fg", "stability_limits"]

#: The kick of :func:`digital_stable`: the barrier starts this share of the held force's
#: sensor deflection closer, a step of this share of the force at t = 0.
KICK_FRACTION = 0.1


def digital_stable(p: ParameterSet, FG: float, force_lb: float, duration_s: float,
                   growth_steps: float = 4.0) -> tuple[bool, float]:
    """Is the sampled loop stable at FG? Start at rest in contact and watch the force.

    The computer is ``p.interface`` (its update rate, scales and SHFTP); ``p.FG`` is not
    read.

    The arm starts at the static equilibrium holding ``force_lb`` with the D/A at zero and
    COMRAT equal to the RFORCE FEEL derives from that force (:func:`feel_response`), so FEEL
    is balanced, and the barrier is moved in by :data:`KICK_FRACTION` of the sensor
    deflection (a step of that share of the force at t = 0) to excite the loop.
    Unstable: the run diverges, loses contact, or the force oscillation in the last quarter
    exceeds both ``growth_steps`` D/A steps' worth of force and a quarter of the held force
    (below the linear limit the quantisation limit cycles stay within a few D/A steps).

    FG is realised exactly: the nearest force shift, with the A/D scale trimmed to make up
    the rest (by at most a factor sqrt(2) inside the shifts' range; above shift 0's FG the
    A/D scale is made finer).

    Returns
    -------
    (bool, float)
        Stable, and the force peak-to-peak in the last quarter (lbf).

    Raises
    ------
    SettingError
        When the kicked force, ``(1 + KICK_FRACTION) force_lb``, exceeds the trimmed A/D's
        full scale or the force the load-pressure limit allows, ``D pressure_limit / R``.
    """
    shifted = digital_interface(p, FG)
    lb = shifted.lb_per_count * physical_fg(shifted) / FG
    iface = shifted.replace(lb_per_count=lb)
    kicked = (1.0 + KICK_FRACTION) * force_lb
    if kicked > iface.adc_full_scale_lb:
        raise SettingError(
            f"force_lb = {force_lb:g} lbf: the kicked force {kicked:.4g} lbf exceeds the A/D "
            f"full scale {iface.adc_full_scale_lb:.4g} lbf at FG = {FG:.4g} rad/(s lbf) (the "
            f"A/D scale trimmed to {lb:.4g} lbf/count to realise it); lower force_lb or fg_max")
    if p.pressure_limit_psi is not None and kicked > p.D * p.pressure_limit_psi / p.R:
        raise SettingError(
            f"force_lb = {force_lb:g} lbf: the kicked force {kicked:.4g} lbf exceeds what the "
            f"load-pressure limit holds, D x pressure_limit_psi / R = "
            f"{p.D * p.pressure_limit_psi / p.R:.4g} lbf; lower force_lb")
    servo = servo_params(p)
    k = static_contact_stiffness(servo)
    model = build_model(servo)
    z0 = model.equilibrium(Mode(CONTACT), {"thB": -force_lb / k})
    # The kick: the barrier sits KICK_FRACTION of the held force's sensor deflection closer,
    # so every mode of the contact loop is excited.
    z0[model.index("thB")] -= KICK_FRACTION * force_lb / p.KC
    comrat = feel_response(iface, 0, force_lb)["RFORCE"]
    try:
        sim = simulate(model, duration_s, z0=z0, controller=FeelController(
            iface, feel_memory(comrat, duration_s, iface)))
    except SimulationDivergedError:
        return False, math.inf
    F = sim.output("F")
    w = sim.t >= 0.75 * sim.t[-1]
    pp = float(np.ptp(F[w]))
    lost = not bool(sim.in_contact()[sim.t >= 0.1 * sim.t[-1]].all())
    return (not lost) and pp < max(growth_steps * k * iface.rad_per_count,
                                   0.25 * force_lb), pp


def sampled_max_stable_fg(p: ParameterSet, delay: bool = False, fg_hi: float = 10.0) -> float:
    """Largest FG of the sampled-data loop without quantisation (exact discretisation).

    The servo in contact (7 states) with the command held between updates (zero-order hold),
    the force sampled at the update and integrated as FEEL does:
    ``u[k] = u[k-1] - T FG F[k]`` applied over ``[kT, (k+1)T]`` (``delay``: applied one
    update later). Stability: every eigenvalue of the closed-loop transition inside the unit
    circle; the boundary is found by bisection.

    Returns
    -------
    float
        The FG where the spectral radius reaches 1 (``inf`` if stable up to ``fg_hi``).
    """
    sys = servo_loop(p, contact=True)
    A = np.asarray(sys.A, float)
    b = np.asarray(sys.B, float)[:, sys.input_labels.index("thc")]
    c = np.asarray(sys.C, float)[sys.output_labels.index("F")]
    n = A.shape[0]
    T = p.interface.period_s
    # Zero-order hold over one update: expm([[A T, b T], [0, 0]]) = [[Ad, Bd], [0, 1]].
    held = ct.sample_system(ct.ss(A, b[:, None], c[None, :], 0.0), T, method="zoh")
    Ad, Bd = np.asarray(held.A), np.asarray(held.B)[:, 0]

    def radius(fg):
        # State [x_k; u]: without delay u = u_{k-1} and the update u_k = u_{k-1} - T FG F[k]
        # is applied at once; with delay the value applied over [kT, (k+1)T] is u_{k-1}.
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = Ad - (T * fg * np.outer(Bd, c) if not delay else 0.0)
        M[:n, n] = Bd
        M[n, :n] = -T * fg * c
        M[n, n] = 1.0
        return float(np.max(np.abs(np.linalg.eigvals(M))))

    lo, hi = 1e-6, fg_hi
    if radius(hi) < 1.0:
        return math.inf
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        if radius(mid) < 1.0:
            lo = mid
        else:
            hi = mid
    return float(lo)


def max_stable_fg_digital(p: ParameterSet, force_lb: float, duration_s: float,
                          fg_lo: float = 1e-3, fg_hi: float = 0.5, iterations: int = 8
                          ) -> float:
    """Largest stable FG of the sampled loop, by a scan then bisection in log FG
    (:func:`digital_stable`: the computer is ``p.interface``).

    Returns
    -------
    float
        NaN if already unstable at ``fg_lo``; ``fg_hi`` if stable there.
    """
    grid = np.geomspace(fg_lo, fg_hi, 12)
    ok = [digital_stable(p, g, force_lb, duration_s)[0] for g in grid]
    if not ok[0]:
        return math.nan
    if all(ok):
        return float(fg_hi)
    first_bad = ok.index(False)
    lo, hi = grid[first_bad - 1], grid[first_bad]
    for _ in range(iterations):
        mid = math.sqrt(lo * hi)
        if digital_stable(p, mid, force_lb, duration_s)[0]:
            lo = mid
        else:
            hi = mid
    return float(lo)


@dataclass(frozen=True)
class StabilityLimits:
    """The largest stable FG at one update rate, three ways (:func:`stability_limits`).

    Attributes
    ----------
    update_hz : float
    continuous : float
        The continuous FG loop with the update lag ``wUP`` (NaN: no crossing found).
    sampled : float
        :func:`sampled_max_stable_fg` (``inf``: stable to its top).
    digital : float
        :func:`max_stable_fg_digital` (NaN: unstable at the bottom of the scan).
    shftp : int
        The SHFTP used.
    """

    update_hz: float
    continuous: float
    sampled: float
    digital: float
    shftp: int

    @property
    def digital_to_continuous(self) -> float:
        """``digital / continuous`` (NaN without a finite continuous limit)."""
        c = self.continuous
        return self.digital / c if c and np.isfinite(c) else math.nan


def stability_limits(p: ParameterSet, update_hz: float, force_lb: float, duration_s: float,
                     fg_max: float, retune_shftp: bool = True) -> StabilityLimits:
    """The largest stable FG of ``p`` run at ``update_hz``: lag model, sampled, FEEL.

    Parameters
    ----------
    p : ParameterSet
        The servo and its interface (the update rate is replaced).
    update_hz : float
    force_lb, duration_s : float
        The digital runs' held force and length (:func:`digital_stable`).
    fg_max : float
        The top of the digital FG scan.
    retune_shftp : bool
        Retune SHFTP to keep the rate per COMRAT count
        (:func:`~hydroservo.computer.scaling.shftp_for_update_rate`); else keep ``p``'s.

    Returns
    -------
    StabilityLimits
    """
    q = p.replace(update_hz=update_hz)
    try:
        cont = float(max_stable_gain(fg_loop_open(q), gain_range=(1e-6, 10.0)))
    except ValueError:
        cont = math.nan
    if retune_shftp:
        q = q.replace(shftp=shftp_for_update_rate(q.interface))
    samp = sampled_max_stable_fg(q, delay=q.interface.delay)
    dig = max_stable_fg_digital(q, force_lb, duration_s, fg_hi=fg_max)
    return StabilityLimits(update_hz=update_hz, continuous=cont, sampled=samp, digital=dig,
                           shftp=q.interface.shftp)


# ------------------------------------------------------- all loops in software (FEEL2)

def software_loop_closed(p: ParameterSet, update_hz: float, pg_scale: float = 1.0,
                         tg_scale: float = 1.0) -> ct.StateSpace:
    """The all-software position servo as a sampled-data system, th[k]/thc[k].

    The plant with no analog loops (:func:`hydroservo.model.loops.valve_loop`, free motion)
    under a zero-order hold of the valve current; the computer samples th and th' at each
    update and writes ``i = PG (thc - th) - R(z) th'`` at once, ``R(z)`` the tach lag and
    the lead/lag discretised by Tustin's rule (no prewarping), as FEEL2 computes them
    (``docs/feel2.md``). No quantisation.

    Returns
    -------
    control.StateSpace
        Discrete (``dt = 1/update_hz``), input ``thc``, output ``th``.
    """
    T = 1.0 / update_hz
    A, b, C = _valve_plant(p)
    held = ct.sample_system(ct.ss(A, b[:, None], C, np.zeros((2, 1))), T, method="zoh")
    rate = ct.sample_system(rate_feedback(p, TG=p.TG * tg_scale), T, method="tustin")
    Acl, Bcl, Ccl = _software_closed(np.asarray(held.A), np.asarray(held.B)[:, 0], C, rate,
                                     p.PG * pg_scale)
    return ct.ss(Acl, Bcl, Ccl, 0.0, T, inputs="thc", outputs="th")


def _valve_plant(p):
    plant = valve_loop(p, contact=False)
    A = np.asarray(plant.A, float)
    b = np.asarray(plant.B, float)[:, plant.input_labels.index("i_da")]
    C = np.asarray(plant.C, float)[[plant.output_labels.index("th"),
                                    plant.output_labels.index("th_dot")]]
    return A, b, C


def _software_closed(Ad, Bd, C, rate, pg):
    # i = PG (thc - th) - R th', R with state r: the loop's matrices in [x; r].
    c_th, c_rate = C
    Ar, Br = np.asarray(rate.A), np.asarray(rate.B)[:, 0]
    Cr, Dr = np.asarray(rate.C)[0], float(np.asarray(rate.D)[0, 0])
    n, m = len(Ad), len(Ar)
    Acl = np.zeros((n + m, n + m))
    Acl[:n, :n] = Ad - np.outer(Bd, pg * c_th + Dr * c_rate)
    Acl[:n, n:] = -np.outer(Bd, Cr)
    Acl[n:, :n] = np.outer(Br, c_rate)
    Acl[n:, n:] = Ar
    Bcl = np.concatenate([Bd * pg, np.zeros(m)])[:, None]
    Ccl = np.concatenate([c_th, np.zeros(m)])[None, :]
    return Acl, Bcl, Ccl


def _largest_stable(stable, hi):
    """The largest factor from 1 up to ``hi`` where ``stable`` holds (bisection in log)."""
    lo = 1.0
    if not stable(lo):
        return math.nan
    if stable(hi):
        return math.inf
    return _log_bisect(lo, hi, stable, 60)


def _log_bisect(good, bad, is_good, steps):
    """Bisection in log between a ``good`` and a ``bad`` end (either order): the good end."""
    for _ in range(steps):
        mid = math.sqrt(good * bad)
        if is_good(mid):
            good = mid
        else:
            bad = mid
    return float(good)


def spectral_radius(sys: ct.StateSpace) -> float:
    """The largest eigenvalue magnitude of a discrete system (stable below 1)."""
    return float(np.max(np.abs(np.linalg.eigvals(np.asarray(sys.A, float)))))


def software_max_stable_scale(p: ParameterSet, update_hz: float, gain: str,
                              hi: float = 1e3) -> float:
    """The largest factor on PG (``gain="PG"``) or TG (``"TG"``), the other at ``p``'s,
    that keeps :func:`software_loop_closed` stable: bisection in log from the design point
    (factor 1) up; ``inf`` if stable up to ``hi``, NaN if unstable at the design point."""
    def stable(k):
        kw = {"pg_scale": k} if gain == "PG" else {"tg_scale": k}
        return spectral_radius(software_loop_closed(p, update_hz, **kw)) < 1.0

    if gain not in ("PG", "TG"):
        raise ValueError(f"gain must be 'PG' or 'TG', not {gain!r}")
    return _largest_stable(stable, hi)


def analog_max_stable_scale(p: ParameterSet, gain: str, hi: float = 1e3) -> float:
    """:func:`software_max_stable_scale` of the analog servo (continuous, free motion: the
    same loops, PG and the rate feedback, closed around the same plant)."""
    A, b, C = _valve_plant(p)

    def stable(k):
        pg, tg = (p.PG * k, p.TG) if gain == "PG" else (p.PG, p.TG * k)
        Acl, _, _ = _software_closed(A, b, C, rate_feedback(p, TG=tg), pg)
        poles = np.linalg.eigvals(Acl)
        return bool(np.all(poles.real < 1e-9 * max(1.0, float(np.max(np.abs(poles))))))

    return _largest_stable(stable, hi)


def discrete_bandwidth_hz(sys: ct.StateSpace, drop_db: float = 3.0) -> float:
    """The -3 dB frequency of a discrete th/thc below its Nyquist frequency (NaN: none)."""
    nyquist = 0.5 / sys.dt
    f = np.geomspace(1e-2, 0.999 * nyquist, 4000)
    resp = ct.frequency_response(sys, 2 * np.pi * f)
    mag = np.abs(np.asarray(resp.complex).ravel())
    db = 20 * np.log10(mag)
    below = np.flatnonzero(db < db[0] - drop_db)
    if below.size == 0:
        return math.nan
    k = below[0]
    x0, x1 = np.log10(f[k - 1]), np.log10(f[k])
    y0, y1 = db[k - 1] - db[0] + drop_db, db[k] - db[0] + drop_db
    return float(10 ** (x0 + (x1 - x0) * y0 / (y0 - y1)))


def analog_bandwidth_hz(p: ParameterSet) -> float:
    """The -3 dB frequency of the analog servo's th/thc (free motion)."""
    f = np.geomspace(1e-2, 1e3, 4000)
    _mag, _phase, fm = position_response(servo_loop(p, contact=False), f)
    return float(fm["bandwidth_hz"])


def update_rate_for_bandwidth(p: ParameterSet, target_hz: float, tolerance: float = 0.05,
                              lo_hz: float = 100.0, hi_hz: float = 5000.0) -> float:
    """The lowest update rate from which the all-software servo is stable and its
    bandwidth within ``tolerance`` of ``target_hz`` (either side: sampling first raises
    the bandwidth with a resonant peak) up to ``hi_hz``: a scan in log rate, then
    bisection. ``lo_hz`` when it already matches there; NaN if it does not by ``hi_hz``."""
    def matches(hz):
        sys = software_loop_closed(p, hz)
        if spectral_radius(sys) >= 1.0:
            return False
        bw = discrete_bandwidth_hz(sys)
        return bool(np.isfinite(bw) and abs(bw / target_hz - 1.0) <= tolerance)

    grid = np.geomspace(lo_hz, hi_hz, 60)
    ok = [matches(hz) for hz in grid]
    if not ok[-1]:
        return math.nan
    k = len(ok) - 1
    while k > 0 and ok[k - 1]:
        k -= 1
    if k == 0:
        return float(grid[0])
    return _log_bisect(grid[k], grid[k - 1], matches, 40)


def discrete_peak_db(sys: ct.StateSpace) -> float:
    """The largest gain of a discrete th/thc below its Nyquist frequency, dB (its DC gain
    is 0 dB)."""
    f = np.geomspace(1e-2, 0.999 * 0.5 / sys.dt, 4000)
    resp = ct.frequency_response(sys, 2 * np.pi * f)
    return float(20 * np.log10(np.max(np.abs(np.asarray(resp.complex).ravel()))))


#: The engine runs of :func:`software_max_stable_scale_engine`: the arm starts this far
#: from its command (rad), free in space; the run's length (s).
SOFTWARE_KICK_RAD = 0.005
SOFTWARE_RUN_S = 0.5


def _software_case(p: ParameterSet, update_hz: float, pg: float, tg: float) -> Scenario:
    rig = p.interface.replace(update_hz=update_hz)
    base = SuccessorInterface(rig=rig, software_loops=True, PG=pg, TG=tg, wF=p.wF, wD=p.wD,
                              wG=p.wG)
    # A machine fast enough for the rate (the PDP-9 meets about 1100 updates/s): the
    # question here is the loop's, not the PDP-9's.
    speed = max(1.0, 1.01 * update_hz / base.max_update_hz())
    successor = base.replace(instruction_us=base.instruction_us / speed,
                             multiply_us=base.multiply_us / speed,
                             divide_us=base.divide_us / speed,
                             adc_conversion_us=base.adc_conversion_us / speed)
    ctrl = Feel2Controller(rig, feel_memory(0, SOFTWARE_RUN_S, rig),
                           successor=successor)
    model = build_model(p.replace(FG=0.0, FG1=0.0, pressure_limit_psi=None,
                                  current_limit_mA=None), "valve")
    z0 = model.initial_z({"th": SOFTWARE_KICK_RAD}, {"thB": NO_BARRIER_RAD})
    return Scenario(model, SOFTWARE_RUN_S, None, z0, [], ctrl)


def software_max_stable_scale_engine(p: ParameterSet, update_hz: float, gain: str,
                                     scales: np.ndarray | None = None) -> float:
    """The largest factor on PG or TG at which FEEL2's software loops, run in the engine
    (18-bit words, quantised converters), stay stable: one batch over ``scales``.

    Each run starts free in space with the arm :data:`SOFTWARE_KICK_RAD` from its
    command. Unstable: it diverges, or the angle's swing over the run's last quarter is
    above four position A/D counts and no smaller than 0.9 of the second quarter's (a
    growing or undamped oscillation; quantisation leaves a swing of a count or two).

    Returns
    -------
    float
        The largest scale below the first unstable one (``scales[-1]`` if all are stable;
        NaN if the first is unstable). A scale whose gain the word cannot hold ends the scan.
    """
    scales = np.geomspace(1.0, 16.0, 25) if scales is None else np.asarray(scales, float)
    cases = []
    for k in scales:
        pg, tg = (p.PG * k, p.TG) if gain == "PG" else (p.PG, p.TG * k)
        try:
            cases.append(_software_case(p, update_hz, pg, tg))
        except ParameterError:
            break  # the 18-bit word cannot hold the gain: the scan ends here
    if not cases:
        return math.nan
    res = simulate_batch(cases, record=("th",))
    t, th = res.t, res.signals["th"]
    floor = 4 * p.interface.rad_per_upcom
    q2 = (t >= 0.25 * t[-1]) & (t < 0.5 * t[-1])
    q4 = t >= 0.75 * t[-1]
    stable = []
    for i in range(len(cases)):
        if res.diverged[i]:
            stable.append(False)
            continue
        late, mid = np.ptp(th[i, q4]), np.ptp(th[i, q2])
        stable.append(not (late > floor and late >= 0.9 * mid))
    if not stable[0]:
        return math.nan
    first_bad = stable.index(False) if False in stable else len(stable)
    return float(scales[first_bad - 1])
