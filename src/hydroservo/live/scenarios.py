"""The live rig's scenarios and their settings, checked once for the CLI and the page.

A live run is the digital rig with a commanded rate, a barrier or none, and optionally a
fault at the plant's A/D. Its computer is one of :data:`COMPUTERS`: FEEL driving the
analog servo (:func:`hydroservo.sim.scenarios.rig`), FEEL2 driving it, or FEEL2 with all
loops in software, the analog loops' digital twin, driving the valve (the fault
campaign's computer, :func:`hydroservo.sim.campaign.fault_scenario`). The same
:func:`live_setup` refuses bad input for ``hydroservo live`` and for the browser's start
request, so both say the same thing.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

from ..catalog import load_parameters
from ..computer import feel2
from ..computer.feel2_interface import SuccessorInterface
from ..computer.interface import RigInterface
from ..computer.safety import SafetyConfig
from ..computer.scaling import comrat_for_rate, feel_memory, physical_fg, shift_for_fg
from ..errors import SettingError
from ..model.plant import NO_BARRIER_RAD
from ..params import ParameterSet
from ..sim import scenarios
from ..sim.campaign import campaign_protection
from ..sim.faults import Fault, Feel2Controller
from ..sim.hybrid import build_model
from ..sim.simulate import Scenario

__all__ = ["COMPUTERS", "LIVE_FAULTS", "MAX_DURATION_S", "SCENARIOS", "SCENARIO_SETTINGS",
           "TWIN_UPDATE_HZ", "LiveSetup", "force_shift_for", "live_setup"]

#: The live computers: name -> what it is.
COMPUTERS = {
    "feel": "FEEL driving the analog servo's position command",
    "feel2": "FEEL2 (its force law and setpoint) driving the analog servo's position command",
    "twin": "FEEL2 with all loops in software, the analog loops' digital twin, driving the "
            "valve current (at 1000 updates/s)",
}
#: The twin's update rate unless ``update_hz`` is set: the all-software loops' cycle runs
#: at most about 1100 updates/s on the PDP-9 (``docs/feel2.md``); the fault campaign's.
TWIN_UPDATE_HZ = 1000.0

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
SCENARIO_SETTINGS = ("rate", "barrier_rad", "fault", "fault_at_s", "seed", "watchdog_misses",
                     "force_law", "force_setpoint_lb")
#: FEEL2's force laws as a setting (``none``: FEEL's force path without FEEL2's law).
FORCE_LAWS = ("none", *feel2.LAW_CODES)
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
    watchdog_misses : int
        Missed updates in a row that trip the safety layer's watchdog.
    computer : str
        One of :data:`COMPUTERS`.
    force_law : str or None
        FEEL2's force law (``feel2``, ``twin``; None: off).
    force_setpoint_lb : float
        FEEL2's force setpoint, lbf (with a force law).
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
    computer: str = "feel"
    force_law: str | None = None
    force_setpoint_lb: float = 0.0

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

    def successor(self) -> SuccessorInterface:
        """FEEL2's switches and gains (``feel2``, ``twin``): the force law, and for the
        twin all loops in software with the set's PG, TG, wF, wD, wG."""
        p = self.params
        loops = {}
        if self.computer == "twin":
            loops = dict(software_loops=True, PG=p.PG, TG=p.TG, wF=p.wF, wD=p.wD, wG=p.wG)
        return SuccessorInterface(rig=self.interface, force_law=self.force_law,
                                  force_setpoint_lb=self.force_setpoint_lb, **loops)

    def safety_config(self) -> SafetyConfig:
        """The safety layer the computer runs: the defaults with this run's watchdog; the
        twin's adds the fault campaign's checks the software loops make possible
        (following error, overspeed at three times this run's rate: 0, not checked, for
        a rate of 0)."""
        if self.computer != "twin":
            return SafetyConfig(interface=self.interface,
                                watchdog_misses=self.watchdog_misses)
        return dataclasses.replace(campaign_protection(self.params), interface=self.interface,
                                   overspeed_rad_s=3.0 * self.rate,
                                   watchdog_misses=self.watchdog_misses)

    def scenario_object(self) -> Scenario:
        """The engine's scenario of this run.

        FEEL: the digital rig (:func:`hydroservo.sim.scenarios.rig`; the safety layer is
        the live computer's own). FEEL2 and the twin: FEEL2 in the engine
        (:class:`~hydroservo.sim.faults.Feel2Controller`) with this run's safety layer and
        its A/D fault, over the analog servo or (the twin) the valve: the engine's whole
        model of the live run.
        """
        base = scenarios.rig(self.params, self.comrat, self.duration_s, self.barrier_rad,
                             seed=self.seed, interface=self.interface)
        if self.computer == "feel":
            return base
        fault = Fault(self.fault, self.fault_update / self.interface.update_hz) \
            if self.fault != "none" else Fault()
        ctrl = Feel2Controller(self.interface, base.controller.memory, seed=self.seed,
                               successor=self.successor(), safety=self.safety_config(),
                               fault=fault)
        if self.computer == "feel2":
            return Scenario(base.model, base.t_end, None, base.z0, base.schedule, ctrl)
        model = build_model(self.params.replace(FG=0.0, FG1=0.0), "valve")
        barrier = NO_BARRIER_RAD if self.barrier_rad is None else self.barrier_rad
        z0 = model.initial_z(inputs={"thB": barrier})
        return Scenario(model, self.duration_s, None, z0, [], ctrl)

    def steady_force_lb(self, force_shift: int | None = None) -> float:
        """The contact force the computer settles to, lbf: FEEL's rate / FG (with the
        realised rate and the FG a force shift realises); with FEEL2's force law the
        setpoint plus the force error whose law gives that (linear: itself; square:
        ``sqrt(e Fref)``; sqrt: ``e**2 / Fref``)."""
        rate = comrat_for_rate(self.rate, self.interface).realised
        e = rate / physical_fg(self.interface, force_shift)
        if self.force_law is None:
            return e
        ref = feel2_reference_lb(self)
        law = {"linear": e, "square": math.sqrt(e * ref), "sqrt": e * e / ref}
        return self.force_setpoint_lb + law[self.force_law]


def feel2_reference_lb(setup: LiveSetup) -> float:
    """FEEL2's force law reference, lbf (its default)."""
    return setup.successor().force_ref_lb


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
               sets: Mapping[str, object] | None = None, duration_s: float = 1.0,
               computer: str = "feel") -> LiveSetup:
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
    computer : str
        One of :data:`COMPUTERS` (the twin at :data:`TWIN_UPDATE_HZ` unless ``update_hz``
        is set).

    Raises
    ------
    SettingError, ParameterError
        An unknown scenario, computer, setting or fault, a value out of its range, a
        FEEL2 the PDP-9 cannot run (a gain beyond its words, an update rate its cycle
        cannot meet).
    """
    if scenario not in SCENARIOS:
        raise SettingError(f"unknown scenario {scenario!r}: the scenarios are "
                           f"{', '.join(SCENARIOS)}")
    if computer not in COMPUTERS:
        raise SettingError(f"unknown computer {computer!r}: the computers are "
                           f"{', '.join(COMPUTERS)}")
    duration = _number("duration_s", duration_s, 0.002, MAX_DURATION_S)
    sets = dict(sets or {})
    spec = params or DEFAULT_PARAMS
    chosen = dict(SCENARIOS[scenario][1])
    chosen.update({"fault": "A/D zero" if scenario == "fault" else "none",
                   "fault_at_s": 0.4 * duration if scenario == "fault" else 0.0, "seed": 0,
                   "watchdog_misses": 3,
                   "force_law": "linear" if computer == "feel2" else "none",
                   "force_setpoint_lb": 0.0})
    param_sets = {k: v for k, v in sets.items() if k not in SCENARIO_SETTINGS}
    p = load_parameters(spec)
    if computer == "twin" and "update_hz" not in param_sets:
        p = p.replace(update_hz=TWIN_UPDATE_HZ)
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
    law = str(chosen["force_law"]).strip().lower()
    if law not in FORCE_LAWS:
        raise SettingError(f"force_law = {chosen['force_law']!r}: the force laws are "
                           f"{', '.join(FORCE_LAWS)}")
    if computer == "feel" and (law != "none" or "force_setpoint_lb" in sets):
        raise SettingError("force_law and force_setpoint_lb are FEEL2's: run --computer "
                           "feel2 or twin")
    setpoint = _number("force_setpoint_lb", chosen["force_setpoint_lb"], -1e4, 1e4)
    iface = scenarios.digital_interface(p)
    comrat = comrat_for_rate(rate, iface).setting  # refuses a rate above FEEL's limit
    # refuses a run longer than FEEL's RATDLY holds the rate (65 s at 2000 updates/s), here
    # and not in the session's process, where the page got it only after starting
    feel_memory(comrat, duration, iface)
    setup = LiveSetup(scenario, str(spec), dict(sets), p, duration, rate, barrier,
                      chosen["fault"], fault_at, seed, iface, comrat, int(misses), computer,
                      None if law == "none" else law, setpoint)
    if computer != "feel":
        setup.successor().ext()  # refuses what the PDP-9 cannot run, naming the parameter
    return setup
