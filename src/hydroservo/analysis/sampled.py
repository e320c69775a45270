"""Stability of the sampled-data force loop against the computer's update rate."""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from ..computer.interface import FeelController, RigInterface
from ..computer.scaling import feel_memory, feel_response, shftp_for_update_rate, shift_for_fg
from ..errors import SettingError, SimulationDivergedError
from ..model.loops import fg_loop_open, servo_loop
from ..params import ParameterSet
from ..sim.hybrid import CONTACT, Mode, build_model
from ..sim.scenarios import servo_params
from ..sim.simulate import simulate
from .rootlocus import max_stable_gain
from .statics import static_contact_stiffness

__all__ = ["KICK_FRACTION", "StabilityLimits", "digital_stable", "max_stable_fg_digital",
           "sampled_max_stable_fg", "stability_limits"]

#: The kick of :func:`digital_stable`: the barrier starts this share of the held force's
#: sensor deflection closer, a step of this share of the force at t = 0.
KICK_FRACTION = 0.1


def digital_stable(p: ParameterSet, interface: RigInterface, FG: float, force_lb: float,
                   duration_s: float, growth_steps: float = 4.0) -> tuple[bool, float]:
    """Is the sampled loop stable at FG? Start at rest in contact and watch the force.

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
    hz = p.update_hz
    s = shift_for_fg(FG, interface, hz)
    lb = interface.lb_per_count * s.realised / FG
    iface = interface.replace(force_shift=s.setting, lb_per_count=lb)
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
            iface, feel_memory(comrat, duration_s, hz)))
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


def max_stable_fg_digital(p: ParameterSet, interface: RigInterface, force_lb: float,
                          duration_s: float, fg_lo: float = 1e-3, fg_hi: float = 0.5,
                          iterations: int = 8) -> float:
    """Largest stable FG of the sampled loop, by a scan then bisection in log FG.

    Returns
    -------
    float
        NaN if already unstable at ``fg_lo``; ``fg_hi`` if stable there.
    """
    grid = np.geomspace(fg_lo, fg_hi, 12)
    ok = [digital_stable(p, interface, g, force_lb, duration_s)[0] for g in grid]
    if not ok[0]:
        return math.nan
    if all(ok):
        return float(fg_hi)
    first_bad = ok.index(False)
    lo, hi = grid[first_bad - 1], grid[first_bad]
    for _ in range(iterations):
        mid = math.sqrt(lo * hi)
        if digital_stable(p, interface, mid, force_lb, duration_s)[0]:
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
    iface = p.interface
    q = p.replace(update_hz=update_hz)
    try:
        cont = float(max_stable_gain(fg_loop_open(q), gain_range=(1e-6, 10.0)))
    except ValueError:
        cont = math.nan
    it = iface.replace(shftp=shftp_for_update_rate(iface, update_hz)) if retune_shftp else iface
    q = q.replace(shftp=it.shftp)
    samp = sampled_max_stable_fg(q, delay=it.delay)
    dig = max_stable_fg_digital(q, q.interface, force_lb, duration_s, fg_hi=fg_max)
    return StabilityLimits(update_hz=update_hz, continuous=cont, sampled=samp, digital=dig,
                           shftp=it.shftp)
