"""The live rig's scenarios and their settings, checked once for the CLI and the page.

A live run is the digital rig (:func:`hydroservo.sim.scenarios.rig`: FEEL driving the
analog servo) with a commanded rate, a barrier or none, and optionally a fault at the
plant's A/D. The same :func:`live_setup` refuses bad input for ``hydroservo live`` and for
the browser's start request, so both say the same thing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from ..catalog import load_parameters
from ..computer.interface import RigInterface
from ..computer.scaling import comrat_for_rate, physical_fg, shift_for_fg
from ..errors import SettingError
from ..params import ParameterSet
from ..sim import scenarios
from ..sim.simulate import Scenario

__all__ = ["LIVE_FAULTS", "MAX_DURATION_S", "SCENARIOS", "SCENARIO_SETTINGS", "LiveSetup",
           "force_shift_for", "live_setup"]

#: Scenario name -> (description, default settings).
SCENARIOS = {
    "collision": ("approach at 0.0324 rad/s into a barrier at 0.005 rad",
                  {"rate": 0.0324, "barrier_rad": 0.005}),
    "touch": ("a slow approach (0.0081 rad/s) touching a barrier at 0.002 rad",
              {"rate": 0.0081, "barrier_rad": 0.002}),
    "step": ("a step of the commanded rate to 0.0324 rad/s, no barrier",
             {"rate": 0.0324, "barrier_rad": None}),
    "fault": ("the collision, with the force A/D reading 0 from fault_at_s on",
              {"rate": 0.0324, "barrier_rad": 0.005}),
}
#: Faults the plant's A/D can show (``fault`` setting): the reading lost (0), a broken
#: wire (0 and flagged), the converter at its positive rail.
LIVE_FAULTS = ("none", "A/D zero", "broken wire", "A/D full scale")
#: The settings a live run takes besides the parameter set's fields.
SCENARIO_SETTINGS = ("rate", "barrier_rad", "fault", "fault_at_s", "seed", "watchdog_misses")
MAX_DURATION_S = 600.0
DEFAULT_PARAMS = "worn"


@dataclass(frozen=True)
class LiveSetup:
    """One live run, checked: what both processes build their side from.

    Attributes
    ----------
    scenario : str
    params_spec : str
        The parameter set's name or TOML file, as given.
    overrides : dict
        The parameter overrides, as given (strings or numbers).
    params : ParameterSet
    duration_s, rate, fault_at_s : float
    barrier_rad : float or None
    fault : str
        One of :data:`LIVE_FAULTS`.
    seed : int
    interface : RigInterface
        With FEEL's force shift for the set's FG.
    comrat : int
        The COMRAT word of the rate.
    """

    scenario: str
    params_spec: str
    overrides: dict
    params: ParameterSet
    duration_s: float
    rate: float
    barrier_rad: float | None
    fault: str
    fault_at_s: float
    seed: int
    interface: RigInterface
    comrat: int
    watchdog_misses: int = 3

    @property
    def n_steps(self) -> int:
        """Engine steps (updates less one: the last update is not followed by a step)."""
        return int(round(self.duration_s / self.interface.period_s))

    @property
    def fault_update(self) -> int:
        """The update from which the fault acts (never: past the run)."""
        if self.fault == "none":
            return self.n_steps + 10
        return int(round(self.fault_at_s * self.interface.update_hz))

    def scenario_object(self) -> Scenario:
        """The engine's scenario of this run (:func:`hydroservo.sim.scenarios.rig`)."""
        return scenarios.rig(self.params, self.comrat, self.duration_s, self.barrier_rad,
                             seed=self.seed, interface=self.interface)

    def steady_force_lb(self, force_shift: int | None = None) -> float:
        """The contact force FEEL settles to, rate / FG, lbf, with the realised rate and
        the FG a force shift realises."""
        rate = comrat_for_rate(self.rate, self.interface).realised
        return rate / physical_fg(self.interface, force_shift)


def _number(name: str, value, low: float, high: float | None = None) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise SettingError(f"{name} = {value!r}: must be a number") from None
    if not math.isfinite(x) or x < low or (high is not None and x > high):
        top = f" and {high:g}" if high is not None else ""
        raise SettingError(f"{name} = {value!r}: must lie between {low:g}{top}")
    return x


def force_shift_for(FG, setup: LiveSetup) -> int:
    """FEEL's force shift for a force gain given while a run goes on (the page's FG field):
    the nearest shift, refused as :func:`live_setup` refuses it.

    Raises
    ------
    ParameterError, SettingError
        FG out of its range, or not a number.
    """
    p = setup.params.with_overrides({"FG": FG})  # worded as --set FG=... is
    return shift_for_fg(p.FG, setup.interface).setting


def live_setup(scenario: str, params: str | None = None,
               sets: Mapping[str, object] | None = None, duration_s: float = 1.0
               ) -> LiveSetup:
    """Check a live run's request and build its :class:`LiveSetup`.

    Parameters
    ----------
    scenario : str
        One of :data:`SCENARIOS`.
    params : str, optional
        A parameter set's name or TOML file (default ``worn``, the rig's gains).
    sets : mapping, optional
        :data:`SCENARIO_SETTINGS` and parameter fields (``FG=0.003``, with units allowed).
    duration_s : float
        Run time, s (at most :data:`MAX_DURATION_S`).

    Raises
    ------
    SettingError, ParameterError
        An unknown scenario, setting or fault, a value out of its range.
    """
    if scenario not in SCENARIOS:
        raise SettingError(f"unknown scenario {scenario!r}: the scenarios are "
                           f"{', '.join(SCENARIOS)}")
    duration = _number("duration_s", duration_s, 0.002, MAX_DURATION_S)
    sets = dict(sets or {})
    spec = params or DEFAULT_PARAMS
    chosen = dict(SCENARIOS[scenario][1])
    chosen.update({"fault": "A/D zero" if scenario == "fault" else "none",
                   "fault_at_s": 0.4 * duration if scenario == "fault" else 0.0, "seed": 0,
                   "watchdog_misses": 3})
    param_sets = {k: v for k, v in sets.items() if k not in SCENARIO_SETTINGS}
    p = load_parameters(spec)
    if param_sets:
        p = p.with_overrides(param_sets)
    for key in SCENARIO_SETTINGS:
        if key in sets:
            chosen[key] = sets[key]
    if chosen["fault"] not in LIVE_FAULTS:
        raise SettingError(f"fault = {chosen['fault']!r}: the faults are "
                           f"{', '.join(LIVE_FAULTS)}")
    barrier = chosen["barrier_rad"]
    if isinstance(barrier, str) and barrier.strip().lower() == "none":
        barrier = None
    if barrier is not None:
        barrier = _number("barrier_rad", barrier, 1e-6, 1.0)
    fault_at = _number("fault_at_s", chosen["fault_at_s"], 0.0, duration)
    try:
        seed = int(chosen["seed"])
    except (TypeError, ValueError):
        raise SettingError(f"seed = {chosen['seed']!r}: must be a whole number") from None
    misses = _number("watchdog_misses", chosen["watchdog_misses"], 1, 10**6)
    if misses != int(misses):
        raise SettingError(f"watchdog_misses = {chosen['watchdog_misses']!r}: must be a "
                           "whole number of updates")
    rate = _number("rate", chosen["rate"], 0.0)
    iface = scenarios.digital_interface(p)
    comrat = comrat_for_rate(rate, iface).setting  # refuses a rate above FEEL's limit
    return LiveSetup(scenario, str(spec), dict(sets), p, duration, rate, barrier,
                     chosen["fault"], fault_at, seed, iface, comrat, int(misses))
