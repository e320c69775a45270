"""The fault campaign's cases: FEEL2 with all loops in software meeting a barrier, a fault
injected in contact or in free motion, with or without the safety layer. ``docs/safety.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..computer.feel2_interface import SuccessorInterface
from ..computer.safety import SafetyConfig
from ..computer.scaling import comrat_for_rate, feel_memory
from ..errors import ParameterError
from ..params import ParameterSet
from .faults import Fault, Feel2Controller
from .hybrid import build_model
from .scenarios import digital_interface
from .simulate import Scenario

__all__ = ["SITUATIONS", "CampaignSetup", "campaign_protection", "fault_scenario"]

#: The two situations a fault meets: pressing on the barrier, or moving towards it.
SITUATIONS = ("contact", "free motion")


@dataclass(frozen=True)
class CampaignSetup:
    """The run every case of a fault campaign shares (:func:`fault_scenario`).

    Attributes
    ----------
    update_hz : float
        FEEL2's update rate (the all-software loops run at most about 1100 updates/s).
    rate_rad_s : float
        The commanded rate towards the barrier, rad/s.
    barrier_rad : float
        Where the barrier is (the arm starts at 0), rad.
    duration_s : float
        Length of every run, s.
    contact_fault_s, free_fault_s : float
        When the fault starts in contact (the force settled) and in free motion (before
        the arm reaches the barrier), s.
    """

    update_hz: float = 1000.0
    rate_rad_s: float = 0.03
    barrier_rad: float = 0.01
    duration_s: float = 3.0
    contact_fault_s: float = 0.8
    free_fault_s: float = 0.1

    def __post_init__(self):
        for name in ("update_hz", "rate_rad_s", "barrier_rad", "duration_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ParameterError(name, v, "must be a finite number > 0")
        for name in ("contact_fault_s", "free_fault_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and 0 <= v < self.duration_s):
                raise ParameterError(name, v, f"must lie in 0 .. duration_s = "
                                     f"{self.duration_s:g} s")

    def fault_s(self, situation: str) -> float:
        """The fault's time in a situation."""
        if situation not in SITUATIONS:
            raise ParameterError("situation", situation,
                                 f"must be one of {', '.join(SITUATIONS)}")
        return self.contact_fault_s if situation == "contact" else self.free_fault_s


def campaign_protection(p: ParameterSet, setup: CampaignSetup | None = None) -> SafetyConfig:
    """The safety layer the campaign runs when protected: the defaults plus the two checks
    the loops in software make possible.

    - Following error: the position error that holds the force limit against the barrier
      at rest, ``F_limit R / (D KS RL PG)`` (the valve's flow balancing the leakage); a
      larger error with a reading below the limit is a force the reading does not show.
    - Overspeed: three times the commanded approach rate.
    - A jump and an overspeed stop in category 0 (null the valve and dump the supply): both
      can mean the valve or the barrier is gone, where a controlled stop needs both.
    """
    setup = CampaignSetup() if setup is None else setup
    base = SafetyConfig()
    error = base.limit_lb * p.R / (p.D * p.KS * p.RL * p.PG)
    return SafetyConfig(following_error_rad=error, overspeed_rad_s=3.0 * setup.rate_rad_s,
                        categories={**base.categories, "jump": 0, "overspeed": 0})


def fault_scenario(p: ParameterSet, fault: str, situation: str, protected: bool,
                   setup: CampaignSetup | None = None,
                   protection: SafetyConfig | None = None) -> Scenario:
    """One case of a fault campaign: FEEL2 with all loops in software, and a fault.

    Parameters
    ----------
    p : ParameterSet
        The plant (its pressure and current limits apply); the software loops' gains are
        its PG, TG, wF, wD, wG; FEEL's FG the nearest force shift to its FG.
    fault : str
        One of :data:`~hydroservo.sim.faults.FAULTS`.
    situation : {"contact", "free motion"}
    protected : bool
        Whether the safety layer runs.
    setup : CampaignSetup, optional
    protection : SafetyConfig, optional
        The safety layer when protected (default :func:`campaign_protection`).

    Returns
    -------
    Scenario
    """
    setup = CampaignSetup() if setup is None else setup
    at_s = setup.fault_s(situation)
    rig = digital_interface(p.replace(update_hz=setup.update_hz))
    successor = SuccessorInterface(rig=rig, software_loops=True, PG=p.PG, TG=p.TG, wF=p.wF,
                                   wD=p.wD, wG=p.wG)
    comrat = comrat_for_rate(setup.rate_rad_s, rig).setting
    mem = feel_memory(comrat, setup.duration_s, rig)
    guard = (protection if protection is not None else campaign_protection(p, setup)) \
        if protected else SafetyConfig(enabled=False)
    ctrl = Feel2Controller(rig, mem, successor=successor, safety=guard,
                           fault=Fault(fault, at_s))
    model = build_model(p.replace(FG=0.0, FG1=0.0), "valve")
    z0 = model.initial_z(inputs={"thB": setup.barrier_rad})
    return Scenario(model, setup.duration_s, None, z0, [], ctrl)
