"""POPEYE fine motion: a round peg into a chamfered hole under FEEL's accommodation in hand
coordinates, in MuJoCo, against Whitney's quasi-static verdicts (``popeye-peg``).

The arm's description (:mod:`hydroservo.arm`, its ``sensor`` group for the wrist sensor)
and ``--params`` (the rig's set: the computer's update rate, FEEL's shifts) are
settings as in :mod:`hydroservo.experiments.popeye`. Numbers from
:mod:`hydroservo.sim.peg_contact`, :mod:`hydroservo.design.accommodation_gains` and
:mod:`hydroservo.analysis.whitney`; reasoning in ``docs/popeye-fine-motion.md``.
"""

from __future__ import annotations

import numpy as np

from ..analysis import whitney
from ..arm import arm_from_settings
from ..design.accommodation_gains import (
    HAND_DIRECTIONS,
    arm_accommodation,
    check_gain_matrix,
)
from ..design.arm_bandwidth import GAINS_AT
from ..design.hand_collision import collision_rows
from ..design.peg_arm import peg_arm_gains, peg_arm_hand
from ..errors import SettingError
from ..model.arm_servos import require_linear_joints
from ..model.wrist_sensor import sensor_units_per_count
from ..params import ParameterSet
from ..sim.peg_contact import (
    COUPLING,
    EXCHANGES_PER_UPDATE,
    STALL_FRACTION,
    WRENCH_SAMPLES,
    PegAccommodation,
    PegCase,
    peg_outcome,
    run_peg,
)
from .layout import TableLayout
from .popeye import ARM_SETTINGS, STIFFNESS_POSES
from .registry import Experiment, ExperimentResult, Setting
from .settings import ZETA

__all__ = ["GROUP", "PEG_SETTINGS", "run_popeye_peg", "POPEYE_PEG", "run_popeye_collision",
           "POPEYE_COLLISION", "EXPERIMENTS"]

GROUP = "POPEYE fine motion"

_DEFAULT = PegCase()

#: The case's settings (inch, lbf, s, rad), defaults the case's own.
PEG_SETTINGS = (
    Setting("peg_diameter_in", _DEFAULT.peg_diameter_in, "inch", "peg diameter d",
            low=1e-3, high=100.0),
    Setting("hole_diameter_in", _DEFAULT.hole_diameter_in, "inch",
            "hole diameter D (> d: the clearance ratio c = (D - d)/D)", low=1e-3, high=100.0),
    Setting("chamfer_in", _DEFAULT.chamfer_in, "inch", "45 deg chamfer's width at the hole",
            low=0.0, high=10.0),
    Setting("hole_depth_in", _DEFAULT.hole_depth_in, "inch", "hole depth", low=0.01,
            high=100.0),
    Setting("target_depth_in", _DEFAULT.target_depth_in, "inch",
            "depth of the tip that counts as inserted", low=0.01, high=100.0),
    Setting("friction", _DEFAULT.friction, "", "Coulomb friction coefficient at the "
            "contacts", low=0.0, high=5.0),
    Setting("lateral_error_in", _DEFAULT.lateral_error_in, "inch",
            "start error of the tip across the hole", low=-10.0, high=10.0),
    Setting("angle_error_rad", _DEFAULT.angle_error_rad, "rad", "start tilt of the peg",
            low=-0.5, high=0.5),
    Setting("compliance_centre_in", _DEFAULT.compliance_centre_in, "inch",
            "hand frame's origin (the sensor, the accommodation's centre) above the tip",
            low=0.0, high=100.0),
    Setting("insertion_speed_in_s", _DEFAULT.insertion_speed_in_s, "inch/s",
            "commanded hand speed into the hole", low=1e-3, high=100.0),
    Setting("duration_s", _DEFAULT.duration_s, "s", "longest run", low=0.01, high=100.0),
    Setting("hand_count_in", 0.0035, "inch", "one count of the hand's position command "
            "(Table 2-1: the resolver's LSB at the wrist point, azimuth)", low=1e-6, high=1.0),
    Setting("gain_scale", 1.0, "", "the FG rule's gains times this (a gain matrix at or "
            "beyond a direction's contact stability limit is refused)", low=0.0, high=1e3),
    Setting("angular_accommodation", True, "", "accommodate the moment too (off: the "
            "hand keeps its tilt, a support that cannot turn the peg)", kind="bool"),
    Setting("pose", "elbow_90", "", "the arm's pose whose compliance sets the gains",
            kind="str", choices=tuple(STIFFNESS_POSES)),
    Setting("servos", "arm", "", "the hand: 'arm', the engine's six joint servos and the "
            "arm's dynamics coupled to MuJoCo; 'lag', the old stand-in (the hand follows "
            "the computer through a 10 Hz lag), for comparison", kind="str",
            choices=("arm", "lag")),
    Setting("exchanges_per_update", EXCHANGES_PER_UPDATE, "", "exchanges between the "
            "engine's arm and MuJoCo per update of the computer (servos=arm; must divide "
            "the update's 100 MuJoCo steps)", kind="int", low=1, high=100),
    Setting("coupling", COUPLING, "", "servos=arm: 'spring', the sensor's spring and "
            "damper in the engine too, to MuJoCo's peg pose held over an exchange; "
            "'wrench', MuJoCo's wrench held as the joints' load (for the study: unstable "
            "at most exchange rates)", kind="str", choices=("spring", "wrench")),
    Setting("wrench_samples", WRENCH_SAMPLES, "", "coupling=wrench: samples of the "
            "sensor's wrench averaged over an exchange for the arm's load (1: its end "
            "value; must divide the exchange's MuJoCo steps)", kind="int", low=1, high=100),
    Setting("gains_at", "free", "", "where the joint servos' gains are designed "
            "(servos=arm)", kind="str", choices=GAINS_AT),
)


def run_popeye_peg(p: ParameterSet, settings: dict) -> ExperimentResult:
    """One insertion: MuJoCo's contact, the accommodation in PDP-9 words, the outcome and
    Whitney's verdicts for the same case."""
    d, D = settings["peg_diameter_in"], settings["hole_diameter_in"]
    if not d < D:
        raise _refused("peg_diameter_in", d, f"the peg must be smaller than the hole "
                       f"(hole_diameter_in = {D}): no clearance, no insertion")
    if settings["chamfer_in"] >= settings["hole_depth_in"]:
        raise _refused("chamfer_in", settings["chamfer_in"], "must be less than the "
                       f"hole's depth (hole_depth_in = {settings['hole_depth_in']})")
    capture = (D - d) / 2 + settings["chamfer_in"]
    if not abs(settings["lateral_error_in"]) < capture:
        # beyond the chamfer's capture the peg's edge lands on the block's top face, which
        # the contact model does not have (it would fall past the block)
        raise _refused("lateral_error_in", settings["lateral_error_in"], "must lie "
                       "within the chamfer's capture, |error| < (D - d)/2 + chamfer = "
                       f"{capture:.4g} in: beyond it the peg lands on the block's top "
                       "face, which the model does not have")
    if settings["target_depth_in"] >= settings["hole_depth_in"]:
        raise _refused("target_depth_in", settings["target_depth_in"], "must lie "
                       f"above the hole's bottom (hole_depth_in = "
                       f"{settings['hole_depth_in']})")
    arm = arm_from_settings(settings)
    q = [x * 3.141592653589793 / 180 for x in STIFFNESS_POSES[settings["pose"]][0]]
    coupled = settings["servos"] == "arm"
    kc, G = arm_accommodation(arm, p, settings["zeta"], tuple(q))
    if coupled:
        steps = round(1.0 / (p.update_hz * _DEFAULT.timestep_s))
        for name, n_in in (("exchanges_per_update", steps),
                           ("wrench_samples", steps // settings["exchanges_per_update"])):
            if n_in % settings[name]:
                raise _refused(name, settings[name], f"must divide the {n_in} MuJoCo "
                               "steps it splits")
        # the hand is the engine's arm: the gains by the sampled contact loop with its
        # servos in it (popeye-collision's rule); the static rule's are unsafe there
        require_linear_joints(p, "popeye-peg with servos=arm")
        G, _limits = peg_arm_gains(arm, p, settings["zeta"], settings["gains_at"], q,
                                   settings["pose"], settings["gain_scale"],
                                   settings["angular_accommodation"])
    else:
        G = G * settings["gain_scale"]
        check_gain_matrix(G, kc, p.update_hz, settings["pose"])
    per = sensor_units_per_count(arm)
    # The planar case's axes: sweep (lateral, hand y), reach (into the hole, hand x),
    # turning in their plane (about lift): the gains of those hand directions.
    lat, ax, rot = (HAND_DIRECTIONS.index(n) for n in ("sweep", "reach", "turn"))
    gains = (G[lat, lat], G[ax, ax], G[rot, rot] if settings["angular_accommodation"] else 0.0)
    acc = PegAccommodation(
        sensor_k_lin_lb_in=arm.sensor_force_stiffness_lb_in,
        sensor_k_rot_lb_in_rad=arm.sensor_torque_stiffness_lb_in_rad,
        units_per_count=(per[lat], per[ax], per[rot]), adc_bits=int(arm.sensor_adc_bits),
        gains=gains, update_hz=p.update_hz, hand_count_in=settings["hand_count_in"],
        hand_count_rad=settings["hand_count_in"] / arm.reach_max_goal_in)
    case = PegCase(**{k: settings[k] for k in (
        "peg_diameter_in", "hole_diameter_in", "chamfer_in", "hole_depth_in",
        "target_depth_in", "friction", "lateral_error_in", "angle_error_rad",
        "compliance_centre_in", "insertion_speed_in_s", "duration_s")})
    hand = (peg_arm_hand(arm, p, q, settings["zeta"], settings["gains_at"], G,
                         case.insertion_speed_in_s, acc) if coupled else None)
    trace = run_peg(case, acc, arm=hand, exchanges=settings["exchanges_per_update"],
                    wrench_samples=settings["wrench_samples"], coupling=settings["coupling"])
    out = peg_outcome(trace, case)
    c = whitney.clearance_ratio(d, D)
    wedge = bool(whitney.wedging_predicted(c, case.friction, case.angle_error_rad, d, D))
    jam = bool(whitney.jamming_predicted_damper(
        case.angle_error_rad, c, D, d, case.friction, case.insertion_speed_in_s, gains,
        case.compliance_centre_in))
    w_angle = whitney.wedging_angle(c, case.friction)
    speed_ratio = float(whitney.damper_two_point_speed_ratio(
        case.angle_error_rad, c, D, case.friction, gains, case.compliance_centre_in))
    fx, m, l2 = whitney.damper_support_wrench(case.angle_error_rad, c, D, d,
                                              case.insertion_speed_in_s, gains,
                                              case.compliance_centre_in)
    m_out = {
        **out,
        # Beyond full scale the A/D still reads (it saturates at its range) but the
        # sensor itself is overloaded: reported, not hidden.
        "sensor_overloaded": bool(out["peak_force_lb"] > arm.sensor_force_full_scale_lb
                                  or out["peak_moment_lb_in"]
                                  > arm.sensor_torque_full_scale_lb_in),
        "whitney_jamming_predicted": jam,
        "whitney_wedging_predicted": wedge,
        # Ours, beside Whitney's: the damper's slow-down in two-point contact, and whether
        # it falls under the stall rule's fraction (docs/popeye-fine-motion.md).
        "damper_two_point_speed_ratio": speed_ratio,
        "damper_stall_predicted": bool(speed_ratio < STALL_FRACTION),
        "clearance_ratio": float(c),
        "whitney_two_point_depth_in": float(l2) if np.isfinite(l2) else None,
        # None without friction: nothing wedges (the angle is infinite).
        "whitney_wedging_angle_rad": (float(w_angle) if np.isfinite(w_angle) else None),
        "whitney_fx_over_fz": float(fx),
        # Unbounded where the hand cannot turn (the contacts take whatever moment it needs).
        "whitney_m_over_rfz": float(m) if np.isfinite(m) else None,
        "gain_lateral_in_s_per_lb": float(gains[0]),
        "gain_axial_in_s_per_lb": float(gains[1]),
        "gain_angular_rad_s_per_lb_in": float(gains[2]),
        "contact_stiffness_lateral_lb_in": float(kc[lat]),
        "steady_push_lb": float(case.insertion_speed_in_s / gains[1]),
        "mujoco_steps": int(trace["steps"]),
        "updates": int(trace["updates"]),
        "mujoco_us_per_update": 1e6 * trace["mujoco_s"] / max(1, trace["updates"]),
        "computer_us_per_update": 1e6 * trace["computer_s"] / max(1, trace["updates"]),
        # CPU time (the machine may be shared): MuJoCo's steps, and the loop's rest.
        "mujoco_cpu_us_per_update": 1e6 * trace["mujoco_cpu_s"] / max(1, trace["updates"]),
        "loop_cpu_us_per_update": 1e6 * trace["loop_cpu_s"] / max(1, trace["updates"]),
        "servos": settings["servos"],
        # the coupled arm's split of the loop (None on the lag): the engine's controller
        # and arm steps, and the exchange's Python around them and MuJoCo
        "engine_cpu_us_per_update": (1e6 * trace["engine_cpu_s"] / max(1, trace["updates"])
                                     if coupled else None),
        "exchange_cpu_us_per_update": (1e6 * trace["exchange_cpu_s"]
                                       / max(1, trace["updates"]) if coupled else None),
        "hand_out_of_plane": float(trace["out_of_plane"]) if coupled else None,
    }
    traces = {"insertion": {"t_s": trace["t"], "depth_in": trace["depth_in"],
                            "tip_x_in": trace["tip_x_in"], "tilt_rad": trace["tilt_rad"],
                            "fx_lb": trace["fx_lb"], "fz_lb": trace["fz_lb"],
                            "my_lb_in": trace["my_lb_in"], "phase": trace["phase"],
                            # the engine's hand in the peg's plane (servos=arm)
                            **({k: trace[k] for k in ("hand_x_in", "hand_z_in",
                                                      "hand_tilt_rad")} if coupled else {})}}
    notes = [
        f"Gains by the FG rule at pose {settings['pose']}: lateral {gains[0]:.3g} in/s/lb, "
        f"axial {gains[1]:.3g} in/s/lb (steady push {m_out['steady_push_lb']:.3g} lb at "
        f"{case.insertion_speed_in_s:g} in/s), angular {gains[2]:.3g} rad/s/(lb in).",
        f"Whitney: c = {c:.4g}; "
        + (f"two-point contact at l2 = cD/theta = {l2:.4g} in, the damper support's wrench "
           f"there F_x/F_z = {fx:.3g}, M/(r F_z) = "
           + (f"{m:.3g}; " if np.isfinite(m) else "unbounded (the hand does not turn); ")
           if np.isfinite(l2) else
           "no start tilt, no two-point contact; ")
        + (f"wedging above theta = c/mu = {float(w_angle):.4g} rad." if np.isfinite(w_angle)
           else "no friction, no wedging."),
        "Contact: MuJoCo in the loop (mj_step, 100 steps of 50 us an update; the planar "
        "section of peg and hole, elliptic friction cones: Coulomb's mu N at sliding, "
        "tested); a stall (under 5 % of the commanded travel in 0.3 s) ends the run. "
        + (f"The hand is the engine's arm (six joint servos, the arm's dynamics; gains "
           f"at {settings['gains_at']}), the computer its hand controller in words; "
           + (f"the sensor's spring in the engine too (MuJoCo's peg pose held over an "
              f"exchange): {settings['exchanges_per_update']} exchange(s) an update."
              if settings["coupling"] == "spring" else
              f"MuJoCo's wrench the joints' held load: {settings['exchanges_per_update']} "
              f"exchange(s) an update, the wrench of {settings['wrench_samples']} "
              "sample(s).")
           if coupled else
           "servos=lag: the arm's joints are not simulated (the hand follows the "
           "computer's commands through a first-order lag, the old stand-in)."),
    ]
    return ExperimentResult(metrics=m_out, traces=traces, notes=notes)


#: The peg's metrics in words (the code name stays the key of --json), with their units.
_PEG_LABELS = {
    "inserted": ("inserted to the target depth", ""),
    "insertion_time_s": ("insertion time", "s"),
    "peak_force_lb": ("peak sensor force", "lb"),
    "peak_moment_lb_in": ("peak sensor moment", "lb in"),
    "one_point_time_s": ("time in one-point contact", "s"),
    "two_point_time_s": ("time in two-point contact", "s"),
    "first_two_point_depth_in": ("depth of the first two-point contact", "in"),
    "final_depth_in": ("final depth", "in"),
    "stalled": ("stalled", ""), "missed": ("stalled on the chamfer or the top", ""),
    "jammed": ("jammed", ""), "wedged": ("wedged", ""),
    "sensor_overloaded": ("sensor beyond full scale", ""),
    "whitney_jamming_predicted": ("Whitney: jamming predicted", ""),
    "whitney_wedging_predicted": ("Whitney: wedging predicted", ""),
    "damper_two_point_speed_ratio": ("damper's two-point speed ratio v'/v", ""),
    "damper_stall_predicted": ("damper's stall predicted (v'/v < 5 %)", ""),
    "clearance_ratio": ("clearance ratio c", ""),
    "whitney_two_point_depth_in": ("Whitney: two-point depth cD/theta", "in"),
    "whitney_wedging_angle_rad": ("Whitney: wedging angle c/mu", "rad"),
    "whitney_fx_over_fz": ("Whitney: Fx/Fz at two-point contact", ""),
    "whitney_m_over_rfz": ("Whitney: M/(r Fz) at two-point contact", ""),
    "gain_lateral_in_s_per_lb": ("gain, lateral", "in/s per lb"),
    "gain_axial_in_s_per_lb": ("gain, axial", "in/s per lb"),
    "gain_angular_rad_s_per_lb_in": ("gain, angular", "rad/s per lb in"),
    "contact_stiffness_lateral_lb_in": ("contact stiffness, lateral", "lb/in"),
    "steady_push_lb": ("steady push (speed / axial gain)", "lb"),
    "mujoco_steps": ("MuJoCo steps", ""), "updates": ("computer updates", ""),
    "mujoco_us_per_update": ("MuJoCo, wall", "us/update"),
    "computer_us_per_update": ("computer and engine, wall", "us/update"),
    "mujoco_cpu_us_per_update": ("MuJoCo, CPU", "us/update"),
    "loop_cpu_us_per_update": ("whole loop, CPU", "us/update"),
    "servos": ("the hand", ""),
    "engine_cpu_us_per_update": ("engine and the spring's coupling, CPU", "us/update"),
    "exchange_cpu_us_per_update": ("exchange's Python, CPU", "us/update"),
    "hand_out_of_plane": ("hand's motion out of the plane", "in or rad"),
}
POPEYE_PEG = Experiment(
    name="popeye-peg", run=run_popeye_peg,
    description="POPEYE: a round peg into a chamfered hole under FEEL's accommodation in "
                "hand coordinates (MuJoCo's contact), against Whitney's jamming and "
                "wedging conditions",
    settings=(*ARM_SETTINGS, ZETA, *PEG_SETTINGS), group=GROUP, in_report=False,
    table=TableLayout(labels=_PEG_LABELS),
    # a case is 0.05 to 0.5 s of one core: chunks of 16 let the workers end together
    sweep_chunk_cases=16,
    # None where there is none: not inserted, no two-point contact, no tilt.
    nullable_metrics=("insertion_time_s", "first_two_point_depth_in",
                      "whitney_two_point_depth_in", "whitney_m_over_rfz",
                      "whitney_wedging_angle_rad", "engine_cpu_us_per_update",
                      "exchange_cpu_us_per_update", "hand_out_of_plane"))



def _names(text: str, allowed, setting: str) -> list[str]:
    names = [x.strip() for x in text.split(",") if x.strip()]
    bad = [x for x in names if x not in allowed]
    if bad or not names:
        raise _refused(setting, text, f"a comma list of {', '.join(allowed)}")
    return names


def run_popeye_collision(p: ParameterSet, settings: dict) -> ExperimentResult:
    """The hand into a rigid surface in each hand direction at the stated poses, with and
    without FEEL's law in hand coordinates, through the engine."""
    require_linear_joints(p, "popeye-collision")
    arm = arm_from_settings(settings)
    poses = {k: STIFFNESS_POSES[k][0]
             for k in _names(settings["poses"], tuple(STIFFNESS_POSES), "poses")}
    directions = _names(settings["directions"], HAND_DIRECTIONS, "directions")
    rows, traces = collision_rows(arm, p, poses, directions, settings["speed_in_s"],
                                  settings["approach_s"], settings["duration_s"],
                                  settings["zeta"], settings["settle_fraction"],
                                  settings["gain_scale"],
                                  settings["joint_command"] == "resolver",
                                  settings["gains_at"])
    missed = [f"{r['pose']} {r['direction']}" for r in rows if not r["contact"]]
    notes = [
        "The hand moves at speed_in_s (a turn: speed_in_s / reach rad/s) into a rigid surface "
        "speed x approach_s ahead, normal to one hand direction; the wrist sensor's spring is "
        "the contact (a mode of the engine, as the rig's barrier), FEEL's law in hand "
        "coordinates in PDP-9 words drives every joint by RMRC (CONTROLLER_HAND). Forces "
        "in lbf; on twist, tilt and turn the moment in lbf in.",
        "Gains: the FG rule's 10 dB below each direction's limit on the sampled contact "
        "loop with the joint servos' dynamics (the static rule's gain, which leaves them "
        "out, shown beside it); joint commands as "
        + ("POPEYE's 16-bit resolver words." if settings["joint_command"] == "resolver"
           else "the rig's 10-bit D/A (one count is about 5 lbf at the hand in contact: "
                "the integrator toggles between two counts, a limit cycle)."),
        "Steady: the mean over the last (1 - settle_fraction) of the time in contact, with "
        "its peak-to-peak ripple; predicted steady = realised speed / realised gain (FEEL's "
        "rate = COMRAT - FG F at rest). Without accommodation the command moves on: the "
        "force is the joint servos' stiffness against the surface, growing.",
    ]
    if missed:
        notes.append("Never reached the surface (no numbers): " + ", ".join(sorted(set(missed)))
                     + ". At the extended pose the reach direction is singular: RMRC's damped "
                     "inverse gives the joints no rate along it.")
    return ExperimentResult(metrics={"rows": rows}, traces=traces, notes=notes)


POPEYE_COLLISION = Experiment(
    name="popeye-collision", run=run_popeye_collision,
    description="POPEYE: the hand driven into a rigid surface in each hand direction, with "
                "and without FEEL's accommodation in hand coordinates (the arm through the "
                "engine; one joint of it is the rig's collision)",
    settings=(*ARM_SETTINGS, ZETA,
              Setting("speed_in_s", 1.0, "inch/s", "commanded hand speed into the surface "
                      "(a turn: this over the reach goal, rad/s)", low=1e-3, high=20.0),
              Setting("approach_s", 0.1, "s", "free approach: the surface is speed x this "
                      "ahead of the hand", low=0.0, high=5.0),
              Setting("duration_s", 1.0, "s", "simulated time", low=0.05, high=10.0),
              Setting("settle_fraction", 0.5, "", "share of the time in contact skipped "
                      "before the steady window", low=0.0, high=0.95),
              Setting("directions", ",".join(HAND_DIRECTIONS), "", "hand directions, a "
                      "comma list", kind="str"),
              Setting("poses", "extended,elbow_90", "", "poses, a comma list "
                      f"({', '.join(STIFFNESS_POSES)})", kind="str"),
              Setting("gain_scale", 1.0, "", "the FG rule's gains times this (a gain "
                      "matrix at or beyond a direction's contact stability limit is "
                      "refused, with the pose and the direction)", low=0.0, high=1e3),
              Setting("joint_command", "resolver", "", "the joints' command: POPEYE's "
                      "16-bit resolver word, or the rig's 10-bit D/A", kind="str",
                      choices=("resolver", "rig_da")),
              Setting("gains_at", "free", "", "where each joint servo's gains are "
                      "designed (as popeye-bandwidth; at M_ii the extended arm is "
                      "unstable by itself)", kind="str", choices=GAINS_AT)),
    group=GROUP, in_report=False,
    nullable_metrics=("rows",))

EXPERIMENTS = (POPEYE_PEG, POPEYE_COLLISION)


def _refused(setting: str, value, rule: str) -> SettingError:
    """A setting's value that breaks a rule across settings, as the settings' own
    checks word it (exit code 2 at the command line)."""
    return SettingError(f"--set: setting {setting!r} = {value!r}: {rule}")
