"""The POPEYE arm as data: six joints, an assumed link and mass layout, the actuator table.

:class:`ArmDescription` holds the thesis's Table 2-1 (joint names, axes, excursions, rated
torques, displacements, supply, valve drop, leakage) and every number the thesis does not
give (link lengths, masses, joint limits within the excursions, line volumes, the fluid,
the valve's rated current), each a field whose metadata states its unit, range and the
reason for its default. ``hydroservo params popeye`` lists them; a TOML file with
``base = "popeye"`` and an ``[arm]`` table, or ``--set name=value``, overrides them.
The reasoning is in ``docs/popeye.md``. The dynamics built from it are in
:mod:`hydroservo.model.arm_dynamics` (compiled) and :mod:`hydroservo.model.arm_pinocchio`
(the oracle); the joint servos in :mod:`hydroservo.model.arm_servos`.

Units: inch, lbf, second, radian internally; masses are given in pounds (mass) and
converted by :data:`G_IN_S2` (a mass of ``m`` lb is ``m / 386.09`` lbf s^2/in).
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from .errors import ParameterError, did_you_mean
from .units import parse_value
from .validated_fields import check_fields, field_spec

__all__ = ["G_IN_S2", "LB_PER_KG", "JOINTS", "JOINT_AXES", "EXCURSION_DEG", "ACTUATOR_GROUP",
           "ArmDescription", "POPEYE", "arm_fields", "arm_keys", "describe_arm", "load_arm",
           "arm_with_overrides", "joint_limits_rad", "reach_extremes", "reach_min_within_limits",
           "arm_weight_lb", "validate_arm", "BUILTIN_ARMS", "is_arm_spec", "arm_from_settings",
           "ARM_DERIVED", "arm_rows"]

#: Standard gravity, in/s^2: a weight of 1 lbf is a mass of 1/386.09 lbf s^2/in.
G_IN_S2 = 386.089
#: Pounds (mass) per kilogram.
LB_PER_KG = 2.20462

#: The six joints in order from the base (thesis Figure 2-4).
JOINTS = ("shoulder_azimuth", "shoulder_elevation", "elbow", "wrist_roll", "wrist_pitch",
          "wrist_yaw")
#: Each joint's axis in its own frame (base z up; the arm extended along x at q = 0).
#: Elevation, elbow and pitch turn about -y, so that a positive angle lifts.
JOINT_AXES = ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0), (0.0, -1.0, 0.0), (1.0, 0.0, 0.0),
              (0.0, -1.0, 0.0), (0.0, 0.0, 1.0))
#: The thesis's excursions (Table 2-1), degrees of total travel (wrist roll +-150, wrist
#: pitch +-135). The joint limits must lie within them.
EXCURSION_DEG = {"shoulder_azimuth": 150.0, "shoulder_elevation": 120.0, "elbow": 135.0,
                 "wrist_roll": 300.0, "wrist_pitch": 270.0, "wrist_yaw": 100.0}
#: Which row of the actuator table each joint takes (shoulder, elbow, wrist).
ACTUATOR_GROUP = {"shoulder_azimuth": "shoulder", "shoulder_elevation": "shoulder",
                  "elbow": "elbow", "wrist_roll": "wrist", "wrist_pitch": "wrist",
                  "wrist_yaw": "wrist"}


def _f(unit: str, doc: str, low: float | None, high: float | None, reason: str,
       group: str, low_open: bool = True, kind: str = "float", choices=None):
    """Field metadata: unit, description, range (finite), group, and why the default."""
    return field_spec(unit, doc, low, high, low_open=low_open, kind=kind, choices=choices,
                      group=group, reason=reason)


def _limit(joint: str, end: str, default: float, reason: str):
    return field(default=default, metadata=_f(
        "degree", f"{joint.replace('_', ' ')} joint limit, {end}", -360.0, 360.0, reason,
        "limits", low_open=False))


@dataclass(frozen=True)
class ArmDescription:
    """The POPEYE arm: layout, masses, joint limits, actuator table and sizing rules.

    Every field is a float (or a string choice) in the unit of its metadata
    (:func:`describe_arm` lists unit, range, meaning and the reason for the default).
    Build one with :func:`load_arm` or :func:`arm_with_overrides`; it validates itself.
    """

    # --- link layout (assumed: Figure 2-5 is illegible)
    upper_arm_in: float = field(default=22.7, metadata=_f(
        "inch", "upper arm: shoulder elevation axis to elbow axis", 1.0, 200.0,
        "assumed: L2 + L3 = 36.0 in and L2 - L3 = 9.4 in, the thesis's reach", "layout"))
    forearm_in: float = field(default=13.3, metadata=_f(
        "inch", "forearm: elbow axis to the wrist point", 1.0, 200.0,
        "assumed: L2 + L3 = 36.0 in and L2 - L3 = 9.4 in, the thesis's reach", "layout"))
    reach_max_goal_in: float = field(default=36.0, metadata=_f(
        "inch", "maximum reach at the wrist point the layout must give", 1.0, 400.0,
        "Table 2-1: 36 in (914 mm)", "layout"))
    reach_min_goal_in: float = field(default=9.4, metadata=_f(
        "inch", "minimum reach at the wrist point the layout must give (elbow folded)",
        0.0, 400.0, "Table 2-1: 9.4 in (239 mm)", "layout", low_open=False))
    reach_tolerance_in: float = field(default=0.05, metadata=_f(
        "inch", "how far the layout's reach may miss the goals", 1e-6, 10.0,
        "the table's last printed digit (0.1 in) halved", "layout"))
    # --- masses (assumed: only the 80 lb total and the 200 lb in s^2 are given)
    upper_arm_lb: float = field(default=40.0, metadata=_f(
        "lb", "mass of the upper arm with the elbow actuator", 0.0, 1e4,
        "assumed: half the 80 lb (the elbow actuator, 258 ft lb, rides on it)", "masses",
        low_open=False))
    upper_arm_com: float = field(default=0.6, metadata=_f(
        "", "upper arm's centre of mass, fraction of its length from the shoulder", 0.0,
        1.0, "assumed: the elbow actuator pulls it outboard of mid-length", "masses",
        low_open=False))
    forearm_lb: float = field(default=28.0, metadata=_f(
        "lb", "mass of the forearm with the wrist actuators", 0.0, 1e4,
        "assumed: with the upper arm and wrist, the 80 lb and ~126 lb in s^2 unloaded",
        "masses", low_open=False))
    forearm_com: float = field(default=0.5, metadata=_f(
        "", "forearm's centre of mass, fraction of its length from the elbow", 0.0, 1.0,
        "assumed: the wrist actuators spread along it", "masses", low_open=False))
    wrist_lb: float = field(default=12.0, metadata=_f(
        "lb", "mass of the three wrist links and sensor, at the wrist point", 1e-3, 1e4,
        "assumed: the rest of the 80 lb; sets the extended arm's inertia to ~126 lb in s^2",
        "masses"))
    link_gyration: float = field(default=0.2887, metadata=_f(
        "", "upper arm's and forearm's radius of gyration across the link about its "
        "centre of mass, fraction of its length", 0.0, 1.0,
        "assumed: a uniform slender link, 1/sqrt(12)", "masses", low_open=False))
    link_axial_gyration_in: float = field(default=2.0, metadata=_f(
        "inch", "links' radius of gyration about their own long axis", 1e-3, 100.0,
        "assumed: actuator bodies about 6 in across", "masses"))
    wrist_gyration_in: float = field(default=1.5, metadata=_f(
        "inch", "wrist links' radius of gyration about each axis (each a third of "
        "wrist_lb)", 1e-3, 100.0, "assumed: wrist actuators about 4 in across", "masses"))
    load_kg: float = field(default=10.0, metadata=_f(
        "kg", "load at the wrist point for the loaded figures", 0.0, 1e4,
        "Table 2-1: the 200 lb in s^2 is with a 10 kg load", "masses", low_open=False))
    # --- joint limits (assumed within the thesis's excursions)
    shoulder_azimuth_min: float = _limit("shoulder_azimuth", "low", -75.0,
                                         "assumed: the 150 deg excursion centred")
    shoulder_azimuth_max: float = _limit("shoulder_azimuth", "high", 75.0,
                                         "assumed: the 150 deg excursion centred")
    shoulder_elevation_min: float = _limit("shoulder_elevation", "low", -60.0,
                                           "assumed: 120 deg centred on horizontal")
    shoulder_elevation_max: float = _limit("shoulder_elevation", "high", 60.0,
                                           "assumed: 120 deg centred on horizontal")
    elbow_min: float = _limit("elbow", "low", 0.0, "assumed: 0 is the arm extended")
    elbow_max: float = _limit("elbow", "high", 135.0, "Table 2-1's 135 deg from extended")
    wrist_roll_min: float = _limit("wrist_roll", "low", -150.0, "Table 2-1: +-150 deg")
    wrist_roll_max: float = _limit("wrist_roll", "high", 150.0, "Table 2-1: +-150 deg")
    wrist_pitch_min: float = _limit("wrist_pitch", "low", -135.0, "Table 2-1: +-135 deg")
    wrist_pitch_max: float = _limit("wrist_pitch", "high", 135.0, "Table 2-1: +-135 deg")
    wrist_yaw_min: float = _limit("wrist_yaw", "low", -50.0, "assumed: 100 deg centred")
    wrist_yaw_max: float = _limit("wrist_yaw", "high", 50.0, "assumed: 100 deg centred")
    # --- actuators (Table 2-1)
    shoulder_torque_lb_in: float = field(default=6120.0, metadata=_f(
        "lbf*inch", "rated torque, shoulder azimuth and elevation", 1e-3, 1e7,
        "Table 2-1: 510 ft lb", "actuators"))
    elbow_torque_lb_in: float = field(default=3096.0, metadata=_f(
        "lbf*inch", "rated torque, elbow", 1e-3, 1e7, "Table 2-1: 258 ft lb", "actuators"))
    wrist_torque_lb_in: float = field(default=732.0, metadata=_f(
        "lbf*inch", "rated torque, each wrist joint", 1e-3, 1e7, "Table 2-1: 61 ft lb",
        "actuators"))
    shoulder_D: float = field(default=3.12, metadata=_f(
        "inch**3/radian", "vane displacement, shoulder joints", 1e-3, 1e3,
        "Table 2-1", "actuators"))
    elbow_D: float = field(default=1.56, metadata=_f(
        "inch**3/radian", "vane displacement, elbow", 1e-3, 1e3, "Table 2-1", "actuators"))
    wrist_D: float = field(default=0.38, metadata=_f(
        "inch**3/radian", "vane displacement, each wrist joint", 1e-3, 1e3, "Table 2-1",
        "actuators"))
    rated_speed_rad_s: float = field(default=6.0, metadata=_f(
        "rad/s", "speed at rated torque", 1e-3, 1e4, "Table 2-1: 6 rad/s", "actuators"))
    supply_psi: float = field(default=2500.0, metadata=_f(
        "psi", "supply pressure", 1.0, 1e5, "Table 2-1: 2500 psi", "actuators"))
    valve_drop_psi: float = field(default=500.0, metadata=_f(
        "psi", "valve pressure drop at rated torque and speed (the valve's sizing point)",
        1.0, 1e5, "Table 2-1: under 500 psi", "actuators"))
    leakage_fraction: float = field(default=0.15, metadata=_f(
        "", "leakage as a fraction of full flow at rated speed", 1e-6, 1.0,
        "Table 2-1: about 15 % at 100 F", "actuators"))
    leakage_reading: str = field(default="rated-flow", metadata=_f(
        "", "what 'full flow' means: the rated flow D x speed at the rated load pressure, "
        "or the valve's no-load flow at that opening (sqrt(Ps/drop) larger)", None, None,
        "assumed: the rated flow (the table's own flow); popeye-sizing shows the other",
        "actuators", kind="str", choices=("rated-flow", "no-load-flow")))
    # --- servovalves, lines, fluid (assumed)
    valve_rated_current_mA: float = field(default=15.0, metadata=_f(
        "mA", "servovalve rated current (one valve family for all joints)", 1e-3, 1e4,
        "assumed: a common rating of the Moog 30-series, the rig's valve family",
        "servos"))
    valve_wV: float = field(default=502.0, metadata=_f(
        "rad/s", "servovalve resonance (every joint)", 1.0, 1e5,
        "assumed: the rig's Moog 34 (a lower bound for small valves, an upper one for a "
        "large shoulder valve)", "servos"))
    valve_zV: float = field(default=0.5, metadata=_f(
        "", "servovalve damping ratio", 1e-3, 10.0, "assumed: the rig's Moog 34",
        "servos"))
    shoulder_line_in3: float = field(default=1.0, metadata=_f(
        "inch**3", "line and port volume per chamber, shoulder joints", 0.0, 1e4,
        "assumed: about 10 in of 3/8 in bore tube from valve to vane", "servos",
        low_open=False))
    elbow_line_in3: float = field(default=0.5, metadata=_f(
        "inch**3", "line and port volume per chamber, elbow", 0.0, 1e4,
        "assumed: valve close to the actuator, 1/4 in bore", "servos", low_open=False))
    wrist_line_in3: float = field(default=0.2, metadata=_f(
        "inch**3", "line and port volume per chamber, each wrist joint", 0.0, 1e4,
        "assumed: valve on the forearm, 3/16 in bore", "servos", low_open=False))
    bulk_modulus_psi: float = field(default=2.0e5, metadata=_f(
        "psi", "effective bulk modulus of the fluid with its lines", 1e2, 1e8,
        "assumed: mineral oil (MIL-H-5606) about 2.5e5 psi, less for hose and air",
        "servos"))

    # --- the 6-axis wrist force sensor (assumed: the thesis gives only its place; two
    # scales from the spec: the rig's 1-axis sensor and the wrist's rated torque)
    sensor_force_stiffness_lb_in: float = field(default=48165.37 / 30.0, metadata=_f(
        "lbf/inch", "wrist sensor stiffness along each hand force axis (x, y, z)", 1e-3,
        1e9, "the rig's sensor: KC = 48,165 lb/rad of tip force at R = 30 in is "
        "KC/R = 1605.5 lb/in at its tip; the same strain-gauge design on each axis",
        "sensor"))
    sensor_torque_stiffness_lb_in_rad: float = field(default=732.0 * 48165.37 / 110.0,
                                                     metadata=_f(
        "lbf*inch/radian", "wrist sensor stiffness about each hand axis", 1e-3, 1e12,
        "the torque axes turn at full scale (732 lb in) by the rig's sensor's full-scale "
        "angle, 110 lb / 48,165 lb/rad = 2.28e-3 rad: 3.2e5 lb in/rad", "sensor"))
    sensor_force_full_scale_lb: float = field(default=110.0, metadata=_f(
        "lbf", "wrist sensor full scale on each force axis", 0.0, 1e6,
        "the rig's sensor: 110 lb full scale", "sensor"))
    sensor_torque_full_scale_lb_in: float = field(default=732.0, metadata=_f(
        "lbf*inch", "wrist sensor full scale on each torque axis", 0.0, 1e7,
        "Table 2-1: the wrist's rated torque, 61 ft lb (732 lb in): the sensor reads "
        "what the wrist can push", "sensor"))
    sensor_adc_bits: float = field(default=12.0, metadata=_f(
        "", "wrist sensor A/D word, bits per axis (an integer)", 2.0, 18.0,
        "the rig's A/D: 12 bits", "sensor", low_open=False))
    sensor_range_over_full_scale: float = field(default=2048 * 0.0703125 / 110.0,
                                                metadata=_f(
        "", "the A/D's range (its largest count) over the axis's full scale", 1.0, 100.0,
        "the rig: 2048 counts of 0.0703125 lb = 144 lb over its 110 lb full scale (1.309)",
        "sensor", low_open=False))
    sensor_noise_counts: float = field(default=0.0, metadata=_f(
        "", "wrist sensor noise, standard deviation per axis in A/D counts", 0.0, 1e4,
        "assumed: none (the rig's hum is a separate option there); a noise option",
        "sensor", low_open=False))

    name: str = field(default="custom", compare=False)

    def __post_init__(self):
        validate_arm(self)

    def replace(self, **values: object) -> ArmDescription:
        """A copy with some values replaced (internal units); validated."""
        return dataclasses.replace(self, **values)

    def to_dict(self) -> dict[str, object]:
        """The fields' values, by name, plus the derived reach and weight."""
        out: dict[str, object] = {"name": self.name}
        out.update({f.name: getattr(self, f.name) for f in arm_fields()})
        lo, hi = reach_extremes(self)
        out.update({"reach_max_in": hi, "reach_min_in": lo, "arm_weight_lb":
                    arm_weight_lb(self)})
        return out


def arm_fields() -> tuple[dataclasses.Field, ...]:
    """The fields of :class:`ArmDescription` that are values (all but ``name``)."""
    return tuple(f for f in dataclasses.fields(ArmDescription) if f.name != "name")


def arm_keys() -> tuple[str, ...]:
    """Every key ``--set`` or an ``[arm]`` table may give."""
    return tuple(f.name for f in arm_fields())


def describe_arm() -> list[dict[str, object]]:
    """One row per field: name, unit, description, range, group and reason."""
    return [{"name": f.name, **f.metadata} for f in arm_fields()]


def joint_limits_rad(arm: ArmDescription):
    """The joint limits in joint order, radians: a list of ``(low, high)``."""
    return [(math.radians(getattr(arm, f"{j}_min")), math.radians(getattr(arm, f"{j}_max")))
            for j in JOINTS]


def reach_extremes(arm: ArmDescription) -> tuple[float, float]:
    """Minimum and maximum distance, shoulder to wrist point, inches.

    The distance depends on the elbow alone: ``|L2 + L3 exp(i q3)|``. The maximum is over
    the elbow's limits; the minimum is the layout's folded reach ``|L2 - L3|`` (the
    thesis's 9.4 in), which the elbow's 135 deg does not reach: ``docs/popeye.md``.
    """
    L2, L3 = arm.upper_arm_in, arm.forearm_in
    lo, hi = (math.radians(arm.elbow_min), math.radians(arm.elbow_max))
    nearest_straight = min(max(0.0, lo), hi)
    reach_max = math.hypot(L2 + L3 * math.cos(nearest_straight), L3 * math.sin(nearest_straight))
    return abs(L2 - L3), reach_max


def reach_min_within_limits(arm: ArmDescription) -> float:
    """The smallest shoulder-to-wrist-point distance the elbow's limits allow, inches."""
    L2, L3 = arm.upper_arm_in, arm.forearm_in
    lo, hi = (math.radians(arm.elbow_min), math.radians(arm.elbow_max))
    most_folded = max(lo, hi, key=lambda a: -math.cos(a))
    most_folded = math.pi if lo <= math.pi <= hi else most_folded
    return math.hypot(L2 + L3 * math.cos(most_folded), L3 * math.sin(most_folded))


def arm_weight_lb(arm: ArmDescription) -> float:
    """The arm's weight without the shoulder actuators, lb: links and wrist."""
    return arm.upper_arm_lb + arm.forearm_lb + arm.wrist_lb


def validate_arm(arm: ArmDescription, source: str | None = None) -> None:
    """Check every field's range, the limits against the excursions, and the reach.

    Raises
    ------
    ParameterError
        Naming the field, its value and the rule it breaks.
    """
    source = source or arm.name
    check_fields(arm, ParameterError, source)
    for j in JOINTS:
        lo, hi = getattr(arm, f"{j}_min"), getattr(arm, f"{j}_max")
        if not lo < hi:
            raise ParameterError(f"{j}_max", hi, f"must lie above {j}_min = {lo} deg",
                                 source)
        if hi - lo > EXCURSION_DEG[j] + 1e-9:
            raise ParameterError(f"{j}_max", hi, f"the limits {lo} to {hi} deg span "
                                 f"{hi - lo:g} deg, beyond the thesis's excursion of "
                                 f"{EXCURSION_DEG[j]:g} deg for the {j.replace('_', ' ')}",
                                 source)
    if not arm.elbow_min <= 0.0 <= arm.elbow_max:
        raise ParameterError("elbow_min", arm.elbow_min, "the elbow's limits must include "
                             "0 deg (the arm extended: the design pose and the maximum "
                             "reach)", source)
    reach_min, reach_max = reach_extremes(arm)
    tol = arm.reach_tolerance_in
    if reach_max < arm.reach_max_goal_in - tol:
        raise ParameterError("upper_arm_in", arm.upper_arm_in, f"with forearm_in = "
                             f"{arm.forearm_in} the layout reaches {reach_max:.4g} in, short "
                             f"of reach_max_goal_in = {arm.reach_max_goal_in} in "
                             f"(tolerance {tol} in): a layout that cannot reach", source)
    if abs(reach_max - arm.reach_max_goal_in) > tol:
        raise ParameterError("upper_arm_in", arm.upper_arm_in, f"the layout reaches "
                             f"{reach_max:.4g} in, not reach_max_goal_in = "
                             f"{arm.reach_max_goal_in} in (tolerance {tol} in)", source)
    if abs(reach_min - arm.reach_min_goal_in) > tol:
        raise ParameterError("forearm_in", arm.forearm_in, f"the folded layout reaches "
                             f"in to {reach_min:.4g} in, not reach_min_goal_in = "
                             f"{arm.reach_min_goal_in} in (tolerance {tol} in)", source)
    if arm.valve_drop_psi >= arm.supply_psi:
        raise ParameterError("valve_drop_psi", arm.valve_drop_psi, "the valve's drop must "
                             f"be below the supply, supply_psi = {arm.supply_psi} psi", source)
    if arm.sensor_adc_bits != int(arm.sensor_adc_bits):
        raise ParameterError("sensor_adc_bits", arm.sensor_adc_bits, "an A/D word is a whole "
                             "number of bits", source)
    if arm.upper_arm_lb + arm.forearm_lb <= 0.0:
        raise ParameterError("upper_arm_lb", arm.upper_arm_lb, "the upper arm and forearm "
                             "cannot both be massless", source)


#: The built-in description (every default above).
POPEYE = ArmDescription(name="popeye")


def arm_with_overrides(base: ArmDescription, values: Mapping[str, object], source: str,
                       lines: Mapping[str, int] | None = None, name: str | None = None
                       ) -> ArmDescription:
    """``base`` with user values (numbers in the internal unit, or strings with units).

    Raises
    ------
    ParameterError
        Naming the key, the value, the rule and ``source:line``.
    """
    lines = lines or {}
    fields = {f.name: f for f in arm_fields()}

    def where(key):
        return f"{source}:{lines[key]}" if key in lines else source

    new = {}
    for key, raw in values.items():
        if key not in fields:
            raise ParameterError(key, raw, f"not a field of the arm description"
                                 f"{did_you_mean(key, fields)} (fields: "
                                 f"{', '.join(fields)})", where(key))
        meta = fields[key].metadata
        new[key] = parse_value(raw, meta["unit"], key, where(key), kind=meta["kind"],
                               low=meta["low"], high=meta["high"], low_open=meta["low_open"],
                               choices=meta["choices"], doc=meta["doc"])
    try:
        return dataclasses.replace(base, name=name or base.name, **new)
    except ParameterError as exc:
        raise ParameterError(exc.key, exc.value, exc.rule,
                             where(exc.key) if exc.key in lines else source) from None


#: The description's derived values: unit and meaning (computed, never stored).
ARM_DERIVED = {
    "reach_max_in": ("inch", "maximum reach at the wrist point, within the elbow's limits"),
    "reach_min_in": ("inch", "the folded layout's reach |L2 - L3| (the elbow's limits may "
                     "not fold it so far: docs/popeye.md)"),
    "arm_weight_lb": ("lb", "weight without the shoulder actuators"),
}


def arm_rows() -> list[dict[str, object]]:
    """:func:`describe_arm` with each field's reason in its description (what ``hydroservo
    params popeye`` prints)."""
    return [{**r, "doc": f"{r['doc']} [{r['reason']}]"} for r in describe_arm()]


#: The built-in arm descriptions by name.
BUILTIN_ARMS = {"popeye": POPEYE}


def is_arm_spec(spec: str | Path) -> bool:
    """Whether ``spec`` names an arm: a built-in arm, or a TOML file with ``base =
    "popeye"`` (or another built-in arm) or an ``[arm]`` table."""
    if isinstance(spec, str) and spec in BUILTIN_ARMS:
        return True
    path = Path(spec)
    if path.suffix != ".toml" or not path.is_file():
        return False
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False
    return data.get("base") in BUILTIN_ARMS or "arm" in data


def load_arm(spec: str | Path | ArmDescription | None = None) -> ArmDescription:
    """An arm description by built-in name (``"popeye"``) or from a TOML file.

    The file holds ``base = "popeye"`` (optional) and an ``[arm]`` table of ``key = value``
    pairs, values numbers in the internal unit or strings with units
    (``upper_arm_in = "0.58 m"``).

    Examples
    --------
    >>> arm = load_arm("popeye")
    >>> reach_extremes(arm)
    (9.399999999999999, 36.0)
    """
    if isinstance(spec, ArmDescription):
        return spec
    spec = "popeye" if spec is None else spec
    if isinstance(spec, str) and spec in BUILTIN_ARMS:
        return BUILTIN_ARMS[spec]
    path = Path(spec)
    if not path.is_file():
        raise ParameterError("arm", str(spec), f"neither a built-in arm "
                             f"({', '.join(BUILTIN_ARMS)}) nor a file")
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError("arm", str(path), f"cannot read it as UTF-8 text ({exc})"
                             ) from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError("arm", str(path), f"not valid TOML: {exc}", str(path)) from None
    base = data.pop("base", "popeye")
    if base not in BUILTIN_ARMS:
        raise ParameterError("base", base, f"must be one of {', '.join(BUILTIN_ARMS)}",
                             str(path))
    table = data.pop("arm", {})
    if data:
        raise ParameterError(sorted(data)[0], "", "an arm file holds only 'base' and an "
                             "[arm] table", str(path))
    if not isinstance(table, dict):
        raise ParameterError("arm", table, "must be a table ([arm])", str(path))
    lines = {}
    for key in table:
        m = re.search(rf"^\s*{re.escape(key)}\s*=", text, re.MULTILINE)
        if m:
            lines[key] = text.count("\n", 0, m.start()) + 1
    return arm_with_overrides(BUILTIN_ARMS[base], table, str(path), lines, name=path.stem)


def arm_from_settings(settings: Mapping[str, object], spec_key: str = "arm",
                      unset: object = None) -> ArmDescription:
    """The arm an experiment's settings name: ``settings[spec_key]`` (a built-in arm or a
    TOML file) with every arm field the settings give (a value other than ``unset``).

    Raises
    ------
    ParameterError
        As :func:`load_arm` and :func:`arm_with_overrides`.
    """
    base = load_arm(settings.get(spec_key) or "popeye")
    given = {k: settings[k] for k in arm_keys() if k in settings and settings[k] is not unset
             and settings[k] != "arm"}
    return arm_with_overrides(base, given, "--set") if given else base
