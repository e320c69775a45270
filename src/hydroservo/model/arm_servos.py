"""Each POPEYE joint a servo of the rig's model, sized from Table 2-1 by stated rules.

A joint's servo is a :class:`~hydroservo.params.ParameterSet` like the rig's, with its own
D, KS, RL, C, I (and V0, Ps, beta, valve, stops), so that every linear block
(:mod:`.plant`, :mod:`.loops`) and the nonlinear plant (``plant="nonlinear"``,
:mod:`.physics`) are built from it as they are for the rig; the loop filters, gains and
the computer come from a template set (the rig's, ``--params``). The rules
(``docs/popeye.md``):

- rated load pressure ``P_L = T / D``; rated flow ``Q_r = D w_r`` (w_r the rated speed);
- the valve passes ``Q_r`` at its rated current with the drop ``Ps - P_L = valve_drop``;
  a four-way valve's flow goes as the square root of the drop over its two lands, so at
  null (no load) ``KS = (Q_r / i_r) sqrt(Ps / valve_drop)``
  (:class:`~hydroservo.model.physics.PhysicsCoefficients`'s ``k sqrt(Ps/2) = KS``);
- leakage ``Q_leak = f Q_full`` at ``P_L``: ``RL = P_L / (f Q_full)``, ``Q_full`` the
  rated flow (reading ``rated-flow``) or the valve's no-load flow at that opening
  (``no-load-flow``, ``sqrt(Ps / valve_drop)`` larger);
- each chamber at mid-travel holds ``V0 = D excursion / 2 + V_line``; ``C = V0 / beta``
  (the linear model's ``dP' = (2/C)(...)``);
- ``I`` is the joint's own ``M_ii(q)`` at a pose; ``wH^2 = 2 D^2 / (I C)`` and
  ``2 zH wH = 2 / (RL C)`` follow (:class:`ParameterSet`'s derived values);
- no force feedback at the joint (``FG1 = FG = 0``): the rig's came from its own sensor.

``size_arm(arm, template, q=None, load_kg=0.0) -> list[JointSizing]`` sizes every joint;
``joint_servo(sizing, inertia)`` gives the servo at another inertia (a pose).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..arm import ACTUATOR_GROUP, EXCURSION_DEG, JOINTS, ArmDescription
from ..errors import ParameterError
from ..params import ParameterSet
from .arm_dynamics import mass_matrix, pack_arm
from .physics import loaded_speed

__all__ = ["CHECK_SHARE", "DESIGN_POSE", "JointSizing", "size_joint", "size_arm", "joint_servo",
           "sizing_checks", "STOP_DEFLECTION_RAD", "require_linear_joints"]

#: The design pose: the arm extended horizontally, the wrist straight (the highest
#: inertia at the shoulder: the gross-motion task's pose).
DESIGN_POSE = np.zeros(len(JOINTS))
#: How near the table's figures a check takes as agreeing (a share of the figure).
CHECK_SHARE = 0.05
#: The vane stops' stiffness is the joint's rated torque over this deflection (the rig's
#: own rule: rated torque over 1 mrad).
STOP_DEFLECTION_RAD = 1e-3


@dataclass(frozen=True)
class JointSizing:
    """One joint's sizing: the table's figures, the rules' results, and its servo."""

    joint: str
    rated_torque_lb_in: float
    D_in3_per_rad: float
    rated_load_pressure_psi: float
    rated_flow_in3_s: float
    no_load_flow_in3_s: float
    valve_rated_current_mA: float
    KS: float
    leak_flow_in3_s: float
    RL: float
    RL_other_reading: float
    V0_in3: float
    C: float
    I: float
    wH: float
    zH: float
    zH_other_reading: float
    params: ParameterSet

    def row(self) -> dict[str, object]:
        """The JSON row of the sizing table (``metrics.rows``)."""
        keys = ("joint", "rated_torque_lb_in", "D_in3_per_rad", "rated_load_pressure_psi",
                "rated_flow_in3_s", "no_load_flow_in3_s", "KS", "leak_flow_in3_s", "RL",
                "RL_other_reading", "V0_in3", "C", "I", "wH", "zH", "zH_other_reading")
        return {k: getattr(self, k) for k in keys}


def _table(arm: ArmDescription, joint: str):
    group = ACTUATOR_GROUP[joint]
    return (getattr(arm, f"{group}_torque_lb_in"), getattr(arm, f"{group}_D"),
            getattr(arm, f"{group}_line_in3"))


def size_joint(arm: ArmDescription, joint: str, inertia: float, template: ParameterSet
               ) -> JointSizing:
    """One joint's servo by the module's rules at the inertia ``inertia`` (lbf in s^2).

    Raises
    ------
    ParameterError
        When the table and the assumptions give an absurd servo: a rated load pressure
        the supply cannot hold with the valve's drop, or a value outside the rig's ranges
        (:class:`ParameterSet`'s validation, naming the joint).
    """
    T, D, V_line = _table(arm, joint)
    Ps, drop = arm.supply_psi, arm.valve_drop_psi
    P_L = T / D
    if P_L + drop > Ps * (1.0 + 1e-9):
        group = ACTUATOR_GROUP[joint]
        raise ParameterError(f"{group}_torque_lb_in", T, f"the {joint.replace('_', ' ')}'s "
                             f"rated load pressure T/D = {P_L:.5g} psi plus the valve's "
                             f"drop {drop:g} psi exceeds the supply {Ps:g} psi: no valve "
                             "passes the rated flow at the rated torque", arm.name)
    Q_r = D * arm.rated_speed_rad_s
    opening = math.sqrt(Ps / drop)  # no-load over rated flow at the same opening
    Q_nl = Q_r * opening
    KS = Q_nl / arm.valve_rated_current_mA
    full = {"rated-flow": Q_r, "no-load-flow": Q_nl}
    other = "no-load-flow" if arm.leakage_reading == "rated-flow" else "rated-flow"
    leak = arm.leakage_fraction * full[arm.leakage_reading]
    RL = P_L / leak
    RL_other = P_L / (arm.leakage_fraction * full[other])
    V0 = D * math.radians(EXCURSION_DEG[joint]) / 2.0 + V_line
    C = V0 / arm.bulk_modulus_psi
    try:
        params = template.replace(
            name=f"popeye-{joint}", C=C, D=D, I=inertia, RL=RL, KS=KS,
            wV=arm.valve_wV, zV=arm.valve_zV, Ps=Ps, Pr=0.0, beta=arm.bulk_modulus_psi,
            V0=V0, air_fraction=0.0, pressure_limit_psi=Ps,
            current_limit_mA=arm.valve_rated_current_mA,
            actuator_rating_psi=Ps, Tc=0.0, Ts=0.0, b_viscous=0.0, backlash_rad=0.0,
            leak_external_share=0.0, clearance_ratio=1.0,
            # No joint has the rig's force sensor: force feedback at the wrist is the
            # 6-axis sensor's (question 6), so the rig's FG1 and FG do not carry over.
            FG1=0.0, FG=0.0,
            vane_stop_rad=math.radians(EXCURSION_DEG[joint]) / 2.0,
            stop_stiffness=T / STOP_DEFLECTION_RAD, seal_stiffness=T / STOP_DEFLECTION_RAD)
    except ParameterError as exc:
        raise ParameterError(exc.key, exc.value, f"the {joint.replace('_', ' ')}'s sized "
                             f"servo: {exc.rule}", arm.name) from None
    zH_other = 1.0 / (RL_other * C * params.wH)
    return JointSizing(joint, T, D, P_L, Q_r, Q_nl, arm.valve_rated_current_mA, KS, leak, RL,
                       RL_other, V0, C, inertia, params.wH, params.zH, zH_other, params)


def joint_servo(sizing: JointSizing, inertia: float) -> ParameterSet:
    """The joint's servo at another inertia (``M_ii`` at another pose): only ``I`` changes."""
    return sizing.params.replace(I=float(inertia))


def size_arm(arm: ArmDescription, template: ParameterSet, q=None, load_kg: float = 0.0
             ) -> list[JointSizing]:
    """Every joint sized at its own inertia ``M_ii(q)`` (default :data:`DESIGN_POSE`).

    Parameters
    ----------
    arm : ArmDescription
    template : ParameterSet
        Where the loop filters, gains, sensor and computer come from (the rig's set).
    q : array_like, optional
        The pose, rad.
    load_kg : float
        A load at the wrist point.
    """
    q = DESIGN_POSE if q is None else np.asarray(q, dtype=float)
    M = mass_matrix(pack_arm(arm, load_kg), q)
    return [size_joint(arm, j, float(M[k, k]), template) for k, j in enumerate(JOINTS)]


def sizing_checks(arm: ArmDescription, rows: list[JointSizing], plant: str = "linear"
                  ) -> list[dict[str, object]]:
    """The table's consistency checks, one row each: what, the value, the expectation, ok.

    - the rated load pressure plus the valve's drop against the supply (the table is
      consistent when they add up to about 2500 psi);
    - the stall torque at full supply, ``D Ps``, above the rated torque;
    - the rated flow ``D x 6 rad/s`` (an identity the rows obey);
    - with ``plant="nonlinear"``, the sized servo's speed at the rated torque and the
      rated current by the nonlinear plant's orifices and leakage
      (:func:`~hydroservo.model.physics.loaded_speed`) against the table's rated speed,
      within the 5 % the supply check allows (the linear plant has no such speed: its
      flow does not fall with the load).
    """
    out = []
    seen = set()
    for r in rows:
        group = ACTUATOR_GROUP[r.joint]
        if group in seen:
            continue
        seen.add(group)
        total = r.rated_load_pressure_psi + arm.valve_drop_psi
        out.append({"check": f"{group}: T/D + valve drop vs supply",
                    "value": total, "expected": arm.supply_psi,
                    "ok": abs(total - arm.supply_psi) <= CHECK_SHARE * arm.supply_psi})
        stall = r.D_in3_per_rad * arm.supply_psi
        out.append({"check": f"{group}: stall torque D Ps vs rated", "value": stall,
                    "expected": r.rated_torque_lb_in, "ok": stall > r.rated_torque_lb_in})
        out.append({"check": f"{group}: rated flow D x speed", "value": r.rated_flow_in3_s,
                    "expected": r.D_in3_per_rad * arm.rated_speed_rad_s,
                    "ok": math.isclose(r.rated_flow_in3_s,
                                       r.D_in3_per_rad * arm.rated_speed_rad_s)})
        if plant == "nonlinear":
            speed = loaded_speed(r.params, r.valve_rated_current_mA,
                                 r.rated_load_pressure_psi)
            out.append({"check": f"{group}: speed at rated torque, nonlinear plant",
                        "value": speed, "expected": arm.rated_speed_rad_s,
                        "ok": speed >= (1.0 - CHECK_SHARE) * arm.rated_speed_rad_s})
    return out


def require_linear_joints(p: ParameterSet, experiment: str) -> None:
    """Refuse a nonlinear joint plant for an arm experiment laid out for the linear one.

    Parameters
    ----------
    p : ParameterSet
        The joints' template (its ``plant``).
    experiment : str
        The experiment's name, for the message.

    Raises
    ------
    ParameterError
        If ``p.plant`` is not ``"linear"``: the experiment's contact mode, words or
        layout are the linear arm's, and running them on another plant would misread it.
    """
    if p.plant != "linear":
        # (the arm's task and sizing take the nonlinear joints: docs/popeye.md)
        raise ParameterError("plant", p.plant, f"{experiment} runs on the arm's linear "
                             "joints only (its model is laid out for them)", "--set")
