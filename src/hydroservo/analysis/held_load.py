"""A held load on the digital rig's sensor in free space: the rate FEEL drives, beside what
FEEL's arithmetic and the realised FG predict.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..computer.interface import RigInterface
from ..computer.scaling import feel_response, limitc_rad, physical_fg, rate_per_comrat
from ..errors import SettingError
from ..params import ParameterSet
from ..sim import scenarios
from ..sim.scenarios import digital_interface
from ..sim.simulate import Simulation, simulate

__all__ = ["LoadResponse", "load_response"]


@dataclass(frozen=True)
class LoadResponse:
    """The rate a constant load on the sensor drives, FEEL in the loop (:func:`load_response`).

    Attributes
    ----------
    interface : RigInterface
        The interface with the force shift that realises FG.
    fg_shift : int
    fg_realised : float
        FG of that shift, rad/(s lbf).
    rate_rad_s, command_rate_rad_s : float
        The arm's and the command's rate, a straight-line fit over the steady part.
    expected_rate_rad_s : float
        ``-FG x load`` with the realised FG.
    expected_rate_quantised_rad_s : float
        FEEL's UPRATE on the held load's A/D word, in rad/s.
    force_counts, rforce_counts, uprate_counts : int
        FEEL's FORCE, RFORCE and UPRATE for the held load (one cycle, :func:`feel_response`).
    reached_limitc : bool
        Whether the command reached the excursion limit LIMITC.
    rate_read_until_s : float
        The end of the fit: where the command reaches LIMITC, else the end of the run.
    simulation : Simulation
    """

    interface: RigInterface
    fg_shift: int
    fg_realised: float
    rate_rad_s: float
    command_rate_rad_s: float
    expected_rate_rad_s: float
    expected_rate_quantised_rad_s: float
    force_counts: int
    rforce_counts: int
    uprate_counts: int
    reached_limitc: bool
    rate_read_until_s: float
    simulation: Simulation


def load_response(p: ParameterSet, load_lb: float, load_on_s: float, duration_s: float,
                  seed: int = 0) -> LoadResponse:
    """A constant load on the sensor in free space, FEEL in the loop: the rate it drives.

    FG is set by the nearest force shift. The rate is fitted (a straight line) from 40 % of
    the way between ``load_on_s`` and the end of the read, which is the end of the run or,
    if the command gets there, within a D/A step and a half of LIMITC (the last step before
    the clamp).

    Parameters
    ----------
    p : ParameterSet
        The servo and its interface.
    load_lb : float
        The load, lbf (from ``load_on_s``).
    load_on_s, duration_s : float
    seed : int
        Noise seed.

    Returns
    -------
    LoadResponse

    Raises
    ------
    SettingError
        When the load comes on at or after the end, or the command reaches LIMITC before a
        steady rate can be read.
    """
    on, duration = load_on_s, duration_s
    if not on < duration:
        raise SettingError(f"load_on_s = {on:g} s: the load must come on before the end of the "
                           f"run (duration_s = {duration:g} s)")
    iface = digital_interface(p)
    fg_realised = physical_fg(iface)
    load = load_lb
    sim = simulate(scenarios.rig(p, 0, duration, None, load_lb=load, load_on_s=on,
                                 seed=seed, interface=iface))
    t, th, thc = sim.t, sim.signal("th"), sim.signal("thc")
    # The rate is read before the command reaches the excursion limit LIMITC, if it does
    # (within a D/A step and a half of it: the last step before the clamp).
    free = np.abs(thc) < limitc_rad(iface) - 1.5 * iface.rad_per_count
    at_limit = not bool(free.all())
    end = t[np.argmin(free)] if at_limit else t[-1]
    steady = (t > on + 0.4 * (end - on)) & (t <= end)
    if steady.sum() < 10:
        raise SettingError(f"load_lb = {load}: the command reaches LIMITC before a steady rate "
                           "can be read; use a smaller load or a shorter duration_s")
    rate = float(np.polyfit(t[steady], th[steady], 1)[0])
    unit = rate_per_comrat(iface)
    # What FEEL makes of the held load: one cycle of the program on its A/D word.
    feel_vars = feel_response(iface, 0, load)
    rforce, uprate = feel_vars["RFORCE"], feel_vars["UPRATE"]
    return LoadResponse(
        interface=iface, fg_shift=iface.force_shift, fg_realised=fg_realised, rate_rad_s=rate,
        command_rate_rad_s=float(np.polyfit(t[steady], thc[steady], 1)[0]),
        expected_rate_rad_s=-fg_realised * load, expected_rate_quantised_rad_s=uprate * unit,
        force_counts=feel_vars["FORCE"], rforce_counts=int(rforce), uprate_counts=int(uprate),
        reached_limitc=at_limit, rate_read_until_s=float(end), simulation=sim)
