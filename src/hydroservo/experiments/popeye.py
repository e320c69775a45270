"""POPEYE, the six-joint arm the rig was built for: each joint sized from Table 2-1
(``popeye-sizing``), its gains by the thesis's rules at its own inertia
(``popeye-gains``), and the arm's stiffness and droop at the wrist point
(``popeye-stiffness``).

Every field of the arm's description (:mod:`hydroservo.arm`) is a setting of these
experiments (``--set upper_arm_in=23``; unset: the arm's own value), and ``arm`` names the
description (``popeye`` or a TOML file); ``--params`` is the rig's set whose loop filters,
gains and computer each joint's servo starts from. Numbers from
:mod:`hydroservo.model.arm_servos`, :mod:`hydroservo.design.arm_gains` and
:mod:`hydroservo.analysis.arm_linear`; reasoning in ``docs/popeye.md``.
"""

from __future__ import annotations

import numpy as np

from ..analysis import arm_linear, arm_stiffness
from ..arm import (
    JOINTS,
    arm_fields,
    arm_from_settings,
    arm_weight_lb,
    joint_limits_rad,
    reach_extremes,
    reach_min_within_limits,
)
from ..design.arm_bandwidth import arm_servos
from ..design.arm_gains import joint_gains
from ..model.arm_dynamics import mass_matrix, pack_arm, skeleton_points
from ..model.arm_servos import DESIGN_POSE, joint_servo, size_arm, sizing_checks
from ..params import ParameterSet
from ..plots import popeye as popeye_plots
from ..progress import track
from .layout import SHARED_LABELS, Pivot, Records, TableLayout
from .registry import Experiment, ExperimentResult, Setting
from .settings import ZETA

__all__ = ["DEFAULT_DESIGN_RULE", "GROUP", "TABLE_2_1", "ARM_SETTINGS", "STIFFNESS_POSES",
           "VIEW_POSES",
           "run_popeye_sizing", "run_popeye_gains", "run_popeye_stiffness", "POPEYE_SIZING",
           "POPEYE_GAINS", "POPEYE_STIFFNESS", "EXPERIMENTS"]

GROUP = "POPEYE: the arm the rig was for"
#: Where the arm's runs design each joint's gains by default (``gains_at``): at the joint's
#: inertia with the others free, 1/(M^-1)_ii, where the coupled arm is stable (at M_ii it
#: is not: the elbow's mode, popeye-gains).
DEFAULT_DESIGN_RULE = "free"
#: The prefix of the summary's rows that set Table 2-1 beside the model (the POPEYE
#: section repeats them at its head).
TABLE_2_1 = "Table 2-1"


def _arm_setting(f) -> Setting:
    meta = f.metadata
    if meta["kind"] == "str":
        return Setting(f.name, "arm", "", f"{meta['doc']} ('arm': the description's)",
                       kind="str", choices=("arm", *meta["choices"]))
    return Setting(f.name, None, meta["unit"], f"{meta['doc']} (none: the description's)",
                   kind="optional_float", low=meta["low"], high=meta["high"])


#: The arm's description and each of its fields, as settings.
ARM_SETTINGS = (Setting("arm", "popeye", "", "the arm's description: 'popeye' or a TOML "
                        "file (base = \"popeye\", an [arm] table)", kind="str"),
                *(_arm_setting(f) for f in arm_fields()))

#: The sizing figures also given per joint as scalar metrics (``wH_elbow``), for sweeps.
SWEPT_SIZING = ("KS", "RL", "C", "wH", "zH")

_ROW_HEADINGS = {"rated_torque_lb_in": ("T rated", "lb in"), "D_in3_per_rad": ("D", "in3/rad"),
                 "rated_load_pressure_psi": ("P_L", "psi"), "rated_flow_in3_s": ("Q", "in3/s")}


def _view_poses(arm) -> dict[str, np.ndarray]:
    """The poses of the 3-D view, degrees: extended, the elbow at 90 deg, folded (the
    elbow at its limit)."""
    return {"extended": np.zeros(len(JOINTS)),
            "elbow_90": np.array([0.0, 0.0, 90.0, 0.0, 0.0, 0.0]),
            "folded": np.array([0.0, 0.0, arm.elbow_max, 0.0, 0.0, 0.0])}


#: The poses the 3-D view of ``popeye-sizing`` draws (the folded one at the elbow's limit).
VIEW_POSES = ("extended", "elbow_90", "folded")


def run_popeye_sizing(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Each joint's servo from the table by the stated rules, and the table's checks."""
    arm = arm_from_settings(settings)
    rows = size_arm(arm, p)
    loaded = mass_matrix(pack_arm(arm, arm.load_kg), DESIGN_POSE)
    reach_min, reach_max = reach_extremes(arm)
    checks = sizing_checks(arm, rows, p.plant)
    other = "no-load-flow" if arm.leakage_reading == "rated-flow" else "rated-flow"
    m = {
        "rows": [r.row() for r in rows],
        "checks": checks,
        "reach_max_in": reach_max,
        "reach_min_in": reach_min,
        "reach_min_within_limits_in": reach_min_within_limits(arm),
        "shoulder_inertia_loaded_lb_in_s2": float(loaded[1, 1]),
        "shoulder_inertia_unloaded_lb_in_s2": rows[1].I,
        "arm_weight_lb": arm_weight_lb(arm),
        "leakage_reading": arm.leakage_reading,
        "arm_name": arm.name,
        "checks_ok": all(c["ok"] for c in checks),
    }
    # The servo figures per joint as scalars too, so that a sweep's table holds them.
    for r in rows:
        m.update({f"{key}_{r.joint}": getattr(r, key) for key in SWEPT_SIZING})
    # The arm drawn at its poses (the 3-D view): joint origins, then the wrist point.
    a = pack_arm(arm)
    traces = {}
    for name, q_deg in _view_poses(arm).items():
        pts = skeleton_points(a, np.radians(q_deg))
        traces[f"pose_{name}"] = {"x_in": pts[:, 0], "y_in": pts[:, 1], "z_in": pts[:, 2]}
    notes = [
        f"Sizing rules (docs/popeye.md): P_L = T/D; Q = D x {arm.rated_speed_rad_s:g} "
        f"rad/s; the valve passes Q at its rated current {arm.valve_rated_current_mA:g} mA "
        f"with the {arm.valve_drop_psi:g} psi drop, so KS = (Q/i) sqrt(Ps/drop); leakage "
        f"{100 * arm.leakage_fraction:g} % of '{arm.leakage_reading}' at P_L gives RL; "
        f"C = (D excursion/2 + line volume) / {arm.bulk_modulus_psi:.3g} psi; I = M_ii "
        "with the arm extended horizontally, unloaded; wH^2 = 2 D^2/(I C), "
        "2 zH wH = 2/(RL C).",
        f"The other reading of 'full flow' ({other}) gives the RL_other_reading and "
        "zH_other_reading columns: " + ", ".join(
            f"{r.joint} zH {r.zH:.3g} -> {r.zH_other_reading:.3g}" for r in rows) + ".",
        f"Reach: {reach_max:.4g} in extended, {reach_min:.4g} in folded (|L2 - L3|); "
        f"within the elbow's limits ({arm.elbow_min:g} to {arm.elbow_max:g} deg) the "
        f"nearest the wrist point comes is {reach_min_within_limits(arm):.4g} in: the "
        "table's 9.4 in needs a 180 deg elbow, its 135 deg excursion cannot give it.",
        f"Shoulder inertia, extended: {rows[1].I:.4g} lb in s^2 unloaded, "
        f"{loaded[1, 1]:.4g} with {arm.load_kg:g} kg at the wrist point (Table 2-1: 200); "
        f"weight {arm_weight_lb(arm):.4g} lb (Table 2-1: 80).",
    ]
    return ExperimentResult(metrics=m, traces=traces, notes=notes)


#: The headings of the arm's sizing: the servo figures per joint, the arm's figures.
_SIZING_LABELS = {
    "KS": ("flow gain KS", "in³/(s mA)"),
    "RL": ("leakage RL", "psi s/in³"),
    "C": ("capacity C", "in³/psi"),
    "wH": ("wH", "rad/s"),
    "zH": ("damping zH", ""),
    "reach_max_in": ("reach, extended", "in"),
    "reach_min_in": ("reach, folded", "in"),
    "reach_min_within_limits_in": ("nearest reach within the elbow's limits", "in"),
    "shoulder_inertia_loaded_lb_in_s2": ("shoulder inertia, extended, loaded", "lb in s²"),
    "shoulder_inertia_unloaded_lb_in_s2": ("shoulder inertia, extended, unloaded",
                                           "lb in s²"),
    "arm_weight_lb": ("arm's weight", "lb"),
    "leakage_reading": ("reading of the table's 'full flow'", ""),
    "arm_name": ("arm", ""), "checks_ok": ("every check of the table holds", ""),
    "joint": ("joint", ""),
    "no_load_flow_in3_s": ("flow at no load", "in³/s"),
    "leak_flow_in3_s": ("leakage flow", "in³/s"),
    "RL_other_reading": ("RL, the other reading of 'full flow'", "psi s/in³"),
    "V0_in3": ("actuator volume V0", "in³"),
    "I": ("inertia the joint drives", "lb in s²"),
    "zH_other_reading": ("zH, the other reading of 'full flow'", ""),
    "check": ("check", ""), "value": ("value", ""), "expected": ("expected", ""),
    "ok": ("holds", "")}
POPEYE_SIZING = Experiment(
    name="popeye-sizing", run=run_popeye_sizing,
    description="POPEYE: each joint's servo (KS, RL, C, wH, zH) sized from Table 2-1 by "
                "stated rules, with the table's consistency checks",
    settings=ARM_SETTINGS, group=GROUP,
    figures=popeye_plots.plot_popeye_sizing,
    captions=(
        "Each joint's hydraulic resonance wH and damping zH as sized from Table 2-1, and zH "
        "under the other reading of the table's leakage figure (above zH = 1 the hydraulic "
        "poles are real: no resonance to break away).",
        "The table's consistency checks, each value over its reference: the rated load "
        "pressure plus the valve's drop against the supply, the stall torque against the "
        "rated torque, the rated flow against D x 6 rad/s.",
        "The arm at its poses from its forward kinematics (joint origins, the wrist point "
        "starred): extended (reach 36 in), the elbow at 90 deg, folded at the elbow's "
        "135 deg limit (16.3 in from the shoulder, not the table's 9.4)."),

    table=TableLayout(labels={
        **_SIZING_LABELS,
        "shoulder_inertia_loaded_lb_in_s2": ("shoulder inertia, extended, 10 kg load",
                                             "lb in s^2"),
        "shoulder_inertia_unloaded_lb_in_s2": ("shoulder inertia, extended, unloaded",
                                               "lb in s^2"),
        "reach_min_within_limits_in": ("reach minimum within the elbow's limits", "in")},
        pivot=Pivot(where="suffix", scenarios=JOINTS, labels={},
                    heading=("joint",)), records={
        "rows": Records(keys=("joint",), headings=_ROW_HEADINGS),
        "checks": Records(keys=("check",))}))


def run_popeye_gains(p: ParameterSet, settings: dict) -> ExperimentResult:
    """TG and PG per joint at its own inertia, their spread over the workspace, and the
    coupled arm with these gains and with the rig's on every joint."""
    arm = arm_from_settings(settings)
    zeta = settings["zeta"]
    rows = size_arm(arm, p)
    a = pack_arm(arm)
    inertias = arm_linear.inertia_over_workspace(a, joint_limits_rad(arm),
                                                 settings["workspace_poses"],
                                                 settings["seed"])
    lo, hi = inertias.min(axis=0), inertias.max(axis=0)
    out, designed = [], []
    for k, r in enumerate(track(rows, "joints", len(rows), unit="joint")):
        g = joint_gains(r.params, zeta)
        designed.append(g.params)
        row = {"joint": r.joint, "I": r.I, "zH": r.zH, "TG": g.TG, "PG": g.PG,
               "TG_rule": g.TG_rule, "PG_rule": g.PG_rule,
               "TG_why_not_thesis": g.TG_why_not_thesis,
               "PG_why_not_thesis": g.PG_why_not_thesis, "min_damping": g.min_damping,
               "I_min": float(lo[k]), "I_max": float(hi[k])}
        # The spread: the gains at the joint's lightest and heaviest inertia over the
        # sampled poses (a joint whose inertia does not change has no spread to compute).
        if hi[k] - lo[k] > 1e-3 * hi[k]:
            g_lo, g_hi = (joint_gains(joint_servo(r, x), zeta) for x in (lo[k], hi[k]))
            row.update(TG_at_I_min=g_lo.TG, TG_at_I_max=g_hi.TG, PG_at_I_min=g_lo.PG,
                       PG_at_I_max=g_hi.PG, rules_at_extremes=f"{g_lo.TG_rule}; "
                       f"{g_hi.TG_rule}")
        else:
            row.update(TG_at_I_min=g.TG, TG_at_I_max=g.TG, PG_at_I_min=g.PG,
                       PG_at_I_max=g.PG, rules_at_extremes="inertia constant")
        out.append(row)
    # The joints' inertias with the others free, 1/(M^-1)_ii: what each servo drives when
    # the others yield (at most M_ii; docs/popeye.md).
    free = 1.0 / np.diag(np.linalg.inv(mass_matrix(a, DESIGN_POSE)))
    designed_free = []
    for row, r, inertia in zip(out, rows, free, strict=True):
        g = joint_gains(joint_servo(r, inertia), zeta)
        designed_free.append(g.params)
        row.update(I_free=float(inertia), TG_at_I_free=g.TG, PG_at_I_free=g.PG)
    rig = [r.params.replace(TG=p.TG, PG=p.PG) for r in rows]
    alone_rig = [arm_linear.summarise_poles(arm_linear.joint_poles(s)) for s in rig]
    alone = [arm_linear.summarise_poles(arm_linear.joint_poles(s)) for s in designed]
    for row, s_rig, s in zip(out, alone_rig, alone, strict=True):
        row["alone_stable"] = s["stable"]
        row["alone_rig_gains_stable"] = s_rig["stable"]
        row["alone_rig_gains_min_damping"] = s_rig["min_damping"]
    poles = {key: arm_linear.coupled_poles(servos, a, DESIGN_POSE) for key, servos in
             (("M_ii", designed), ("I_free", designed_free), ("rig", rig))}
    coupled, coupled_free, coupled_rig = (arm_linear.summarise_poles(poles[key])
                                          for key in ("M_ii", "I_free", "rig"))
    # the three cases' poles for the figure (the same states: one table of columns)
    traces = {"coupled_poles": {f"{key}_{part}": getattr(p_, part) for key, p_ in
                                poles.items() for part in ("real", "imag")}}
    poses = arm_linear.workspace_poses(joint_limits_rad(arm), settings["coupled_poses"],
                                       settings["seed"])
    over = arm_linear.coupled_over_poses(designed, a, poses)
    over_free = arm_linear.coupled_over_poses(designed_free, a, poses)
    # At the worst pose: whose mode, and the gains designed there instead (scheduled with
    # the pose, at that pose's free inertias).
    q_worst = np.radians(over["worst_pose_deg"])
    worst_pose_joint = JOINTS[arm_linear.least_damped_mode_joint(designed, a, q_worst)]
    free_there = 1.0 / np.diag(np.linalg.inv(mass_matrix(a, q_worst)))
    scheduled = [joint_gains(joint_servo(r, inertia), zeta).params
                 for r, inertia in zip(rows, free_there, strict=True)]
    at_worst = arm_linear.summarise_poles(arm_linear.coupled_poles(scheduled, a, q_worst))
    worst = JOINTS[arm_linear.least_damped_mode_joint(designed, a, DESIGN_POSE)]
    worst_free = JOINTS[arm_linear.least_damped_mode_joint(designed_free, a, DESIGN_POSE)]
    m = {
        "rows": out,
        "coupled_stable": coupled["stable"],
        "coupled_max_real_rad_s": coupled["max_real_rad_s"],
        "coupled_min_damping": coupled["min_damping"],
        "coupled_least_damped_pole": coupled["least_damped_pole"],
        "coupled_least_damped_joint": worst,
        "coupled_free_inertia_stable": coupled_free["stable"],
        "coupled_free_inertia_max_real_rad_s": coupled_free["max_real_rad_s"],
        "coupled_free_inertia_min_damping": coupled_free["min_damping"],
        "coupled_free_inertia_least_damped_joint": worst_free,
        "coupled_stable_poses": over["stable_poses"],
        "coupled_worst_max_real_rad_s": over["max_real_rad_s"],
        "coupled_worst_pose_deg": over["worst_pose_deg"],
        "coupled_free_inertia_stable_poses": over_free["stable_poses"],
        "coupled_free_inertia_worst_max_real_rad_s": over_free["max_real_rad_s"],
        "coupled_free_inertia_worst_pose_deg": over_free["worst_pose_deg"],
        "coupled_poses": over["poses"],
        "coupled_worst_pose_joint": worst_pose_joint,
        "scheduled_at_worst_pose_stable": at_worst["stable"],
        "scheduled_at_worst_pose_max_real_rad_s": at_worst["max_real_rad_s"],
        "coupled_rig_gains_stable": coupled_rig["stable"],
        "coupled_rig_gains_max_real_rad_s": coupled_rig["max_real_rad_s"],
        "coupled_rig_gains_min_damping": coupled_rig["min_damping"],
        "rig_TG": p.TG, "rig_PG": p.PG,
        "workspace_poses": settings["workspace_poses"],
        # the rule the arm's runs take by default (popeye-task, popeye-bandwidth,
        # popeye-rmrc: gains_at = free): the design whose coupled arm is stable
        "default_design_rule": DEFAULT_DESIGN_RULE,
    }
    thesis = sum(r["TG_rule"].endswith("(thesis)") for r in out)
    notes = [
        f"Each joint's servo (popeye-sizing) at I = M_ii with the arm extended "
        f"horizontally; the thesis's TG rule applies at {thesis} of {len(out)} joints. "
        "Where it does not, the alternative named in TG_rule is used and TG_why_not_thesis "
        "says why; likewise PG (docs/popeye.md). The rig's loop filters (wF, wD, wG) and "
        "valve dynamics are kept on every joint: with them, the joints whose hydraulic "
        "resonance is not the slowest pair have no breakaway.",
        f"Spread: M_ii over {settings['workspace_poses']} poses drawn within the joint "
        "limits (seed " f"{settings['seed']}); the gains at each joint's smallest and "
        "largest inertia (I_min, I_max). With the wrist's links modelled as balls at the "
        "wrist point, the elbow's and the wrist's own inertias do not change with the pose.",
        "Coupled: the arm linearised at rest at the design pose, M(q0) dq'' = D dP - K_g dq, "
        "every joint its own analog servo (docs/popeye.md). "
        f"With the per-joint gains: {'stable' if coupled['stable'] else 'UNSTABLE'} "
        f"(largest real part {coupled['max_real_rad_s']:.4g} rad/s, least damping "
        f"{coupled['min_damping']:.3g}, its least damped mode the {worst}'s). Designed "
        "instead at each joint's inertia with the others free, 1/(M^-1)_ii (I_free): "
        f"{'stable' if coupled_free['stable'] else 'UNSTABLE'} (largest real part "
        f"{coupled_free['max_real_rad_s']:.4g} rad/s, least damping "
        f"{coupled_free['min_damping']:.3g}). The same gains (designed at the design pose) "
        f"at {over['poses']} still poses drawn within the limits: stable at "
        f"{over['stable_poses']} designed at M_ii, at {over_free['stable_poses']} designed "
        f"at I_free (largest real parts {over['max_real_rad_s']:.4g} and "
        f"{over_free['max_real_rad_s']:.4g} rad/s; at the worst pose the mode is the "
        f"{worst_pose_joint}'s). Designed at the worst pose's own free inertias (gains "
        f"scheduled with the pose): {'stable' if at_worst['stable'] else 'UNSTABLE'} "
        f"there (largest real part {at_worst['max_real_rad_s']:.4g} rad/s). With the rig's "
        f"TG = {p.TG:g}, PG = {p.PG:g} on "
        f"every joint: {'stable' if coupled_rig['stable'] else 'UNSTABLE'} (largest real "
        f"part {coupled_rig['max_real_rad_s']:.4g} rad/s); alone, the joints with the rig's "
        "gains are " + ", ".join(
            f"{r['joint']} {'stable' if r['alone_rig_gains_stable'] else 'unstable'}"
            for r in out) + ".",
        "The design rule the arm's runs take by default (gains_at = free in popeye-task, "
        "popeye-bandwidth and popeye-rmrc): each joint's gains by these rules at its "
        "inertia with the others free, 1/(M^-1)_ii (the TG_at_I_free and PG_at_I_free "
        "columns), because the coupled arm designed at M_ii is "
        f"{'stable' if coupled['stable'] else 'UNSTABLE'} and at I_free "
        f"{'stable' if coupled_free['stable'] else 'UNSTABLE'}. The M_ii columns are the "
        "thesis's rule applied to each joint alone.",
    ]
    return ExperimentResult(metrics=m, traces=traces, notes=notes)


#: The headings of the arm's gains and of the coupled arm's poles.
_GAINS_LABELS = {
    **SHARED_LABELS,
    "coupled_stable": ("coupled arm stable, gains at Mᵢᵢ", ""),
    "coupled_max_real_rad_s": ("coupled arm's largest real part, gains at Mᵢᵢ", "rad/s"),
    "coupled_min_damping": ("coupled arm's least damping, gains at Mᵢᵢ", ""),
    "coupled_least_damped_pole": ("coupled arm's least damped pole", "rad/s"),
    "coupled_least_damped_joint": ("joint of that mode", ""),
    "coupled_free_inertia_stable": ("coupled arm stable, gains at the free inertia", ""),
    "default_design_rule": ("the inertia the arm's runs design their gains at", ""),
    "coupled_free_inertia_max_real_rad_s": ("coupled arm's largest real part, gains at the "
                                            "free inertia", "rad/s"),
    "coupled_free_inertia_min_damping": ("coupled arm's least damping, gains at the free inertia",
                                         ""),
    "coupled_free_inertia_least_damped_joint": ("joint of its least damped mode", ""),
    "coupled_poses": ("poses the coupled arm is checked at", ""),
    "coupled_stable_poses": ("poses stable, gains at Mᵢᵢ", ""),
    "coupled_worst_max_real_rad_s": ("largest real part over the poses, gains at Mᵢᵢ",
                                     "rad/s"),
    "coupled_worst_pose_deg": ("worst pose, gains at Mᵢᵢ", "deg"),
    "coupled_free_inertia_stable_poses": ("poses stable, gains at the free inertia", ""),
    "coupled_free_inertia_worst_max_real_rad_s": ("largest real part over the poses, "
                                                  "gains at the free inertia", "rad/s"),
    "coupled_free_inertia_worst_pose_deg": ("worst pose, gains at the free inertia", "deg"),
    "coupled_worst_pose_joint": ("joint of the worst pose's mode", ""),
    "scheduled_at_worst_pose_stable": ("stable, gains designed at the worst pose", ""),
    "scheduled_at_worst_pose_max_real_rad_s": ("largest real part, gains designed at the "
                                               "worst pose", "rad/s"),
    "coupled_rig_gains_stable": ("coupled arm stable, the rig's gains", ""),
    "coupled_rig_gains_max_real_rad_s": ("coupled arm's largest real part, the rig's "
                                         "gains", "rad/s"),
    "coupled_rig_gains_min_damping": ("coupled arm's least damping, the rig's gains", ""),
    "rig_TG": ("the rig's TG", "mA s/rad"), "rig_PG": ("the rig's PG", "mA/rad"),
    "workspace_poses": ("poses drawn for the inertias' spread", ""),
    "joint": ("joint", ""),
    "I": ("inertia Mᵢᵢ (design pose)", "lb in s²"),
    "zH": ("hydraulic damping zH", ""),
    "TG_rule": ("TG's rule", ""), "PG_rule": ("PG's rule", ""),
    "TG_why_not_thesis": ("why not the thesis's TG rule", ""),
    "PG_why_not_thesis": ("why not the thesis's PG rule", ""),
    "min_damping": ("least damping ratio", ""),
    "I_min": ("smallest inertia over the poses", "lb in s²"),
    "I_max": ("largest inertia over the poses", "lb in s²"),
    "TG_at_I_min": ("TG at the smallest inertia", "mA s/rad"),
    "TG_at_I_max": ("TG at the largest inertia", "mA s/rad"),
    "PG_at_I_min": ("PG at the smallest inertia", "mA/rad"),
    "PG_at_I_max": ("PG at the largest inertia", "mA/rad"),
    "rules_at_extremes": ("TG's rules there", ""),
    "I_free": ("free inertia (the others free)", "lb in s²"),
    "TG_at_I_free": ("TG at the free inertia", "mA s/rad"),
    "PG_at_I_free": ("PG at the free inertia", "mA/rad"),
    "alone_stable": ("joint alone stable", ""),
    "alone_rig_gains_stable": ("joint alone stable, the rig's gains", ""),
    "alone_rig_gains_min_damping": ("joint alone's least damping, the rig's gains", "")}
POPEYE_GAINS = Experiment(
    name="popeye-gains", run=run_popeye_gains,
    description="POPEYE: TG and PG per joint by the thesis's rules at its own inertia "
                "(stated alternatives where a rule does not apply), their spread over the "
                "workspace, and the coupled arm with these gains and with the rig's",
    settings=(*ARM_SETTINGS, ZETA,
              Setting("workspace_poses", 500, "", "poses drawn within the joint limits for "
                      "the inertias' spread", kind="int", low=1, high=100000),
              Setting("coupled_poses", 100, "", "poses drawn within the joint limits at "
                      "which the coupled arm's poles are computed", kind="int", low=1,
                      high=10000),
              Setting("seed", 0, "", "seed of the poses drawn", kind="int", low=0,
                      high=2**31 - 1)),
    group=GROUP,
    figures=popeye_plots.plot_popeye_gains,
    captions=(
        "TG and PG per joint by the thesis's rules (or the stated alternative) at the "
        "design pose, and over the workspace: the bar runs from the gains at the joint's "
        "smallest to its largest inertia M_ii over the sampled poses (none: the inertia "
        "does not change). A TG of 1e-5 is the alternative rule's search at its low end: "
        "rate feedback adds no damping at that joint.",
        "The coupled arm's poles at the design pose, linearised at rest: each joint "
        "designed at M_ii, at its inertia with the others free (I_free), and the rig's "
        "gains on every joint; right: near the imaginary axis (shaded: unstable)."),
    table=TableLayout(labels=_GAINS_LABELS, records={"rows": Records(keys=("joint",), wrap=(
        "TG_rule", "PG_rule", "TG_why_not_thesis", "PG_why_not_thesis",
        "rules_at_extremes"))}))

#: The poses of the stiffness figures (Table 2-1): extended, and the elbow at 90 deg (the
#: upper arm horizontal, the forearm up), with the stiffness goal of each, lbf/in.
STIFFNESS_POSES = {"extended": ((0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 6000.0),
                   "elbow_90": ((0.0, 0.0, 90.0, 0.0, 0.0, 0.0), 7000.0)}
#: Table 2-1's unloaded vertical droop at the wrist point, in.
DROOP_GOAL_IN = 0.0062


def _finite(x):
    return float(x) if np.isfinite(x) else None


#: The stiffness tables' headings: the unit ``lb/in`` or ``lb in/rad`` whole, not split at
#: its "per".
_STIFFNESS_JOINT_HEADINGS = {
    f"{kind}_lb_in_per_rad": (kind.replace("_", " "), "lb in/rad") for kind in (
        "static", "oil_column", "dynamic_min", "at_1hz", "at_1hz_integral",
        "static_integral")}
_STIFFNESS_POSE_HEADINGS = {
    "goal_lb_per_in": ("goal (Table 2-1)", "lb/in"), "droop_in": ("droop", "in"),
    **{f"{kind}_{axis}_lb_per_in": (f"{kind.replace('_', ' ')} {axis}", "lb/in")
       for kind in ("static", "oil_column", "dynamic_min") for axis in "xyz"}}


def run_popeye_stiffness(p: ParameterSet, settings: dict) -> ExperimentResult:
    """The servos' stiffness at the wrist point, static and dynamic, against Table 2-1's
    6000 and 7000 lb/in; the droop under gravity against 0.0062 in; integral action."""
    arm = arm_from_settings(settings)
    rows = size_arm(arm, p)
    a = pack_arm(arm)
    # The arm's default design rule (gains_at), as popeye-task and popeye-bandwidth take:
    # at M_ii the coupled arm is unstable, and an unstable servo has no stiffness to show.
    servos = arm_servos(arm, p, settings["zeta"], settings["gains_at"])
    f = np.logspace(-1, 3, 600)
    w_i = 2 * np.pi * settings["integral_hz"]
    joints = []
    for r, s in zip(rows, servos, strict=True):
        joints.append({
            "joint": r.joint, "PG": s.PG, "TG": s.TG,
            "static_lb_in_per_rad": arm_stiffness.joint_static_stiffness(s),
            "oil_column_lb_in_per_rad": arm_stiffness.oil_column_stiffness(s),
            "dynamic_min_lb_in_per_rad": float(
                arm_stiffness.joint_dynamic_stiffness(s, f).min()),
            "at_1hz_lb_in_per_rad": float(arm_stiffness.joint_dynamic_stiffness(s, [1.0])[0]),
            "at_1hz_integral_lb_in_per_rad": float(
                arm_stiffness.joint_dynamic_stiffness(s, [1.0], w_i)[0]),
            "static_integral_lb_in_per_rad": _finite(
                arm_stiffness.integral_stiffness(s, w_i)),
        })
    kinds = {"static": "static_lb_in_per_rad", "oil_column": "oil_column_lb_in_per_rad",
             "dynamic_min": "dynamic_min_lb_in_per_rad"}
    poses = []
    for name, (q_deg, goal) in STIFFNESS_POSES.items():
        q = np.radians(q_deg)
        row = {"pose": name, "goal_lb_per_in": goal}
        for kind, key in kinds.items():
            k = arm_stiffness.hand_stiffness(a, q, [j[key] for j in joints])
            for axis, value in zip("xyz", k, strict=True):
                row[f"{kind}_{axis}_lb_per_in"] = _finite(value)
        vertical = row["oil_column_z_lb_per_in"]
        row["meets_goal_z"] = bool(vertical is not None and vertical >= goal)
        row["droop_in"] = arm_stiffness.gravity_droop(a, q, [j["static_lb_in_per_rad"]
                                                              for j in joints])
        poses.append(row)
    ext = poses[0]
    # The bulk modulus the oil column alone would need for the extended goal (its
    # stiffness goes as 1/C, C as 1/beta).
    beta_needed = arm.bulk_modulus_psi * ext["goal_lb_per_in"] / ext["oil_column_z_lb_per_in"]
    m = {
        "joints": joints, "poses": poses,
        "droop_goal_in": DROOP_GOAL_IN,
        "droop_extended_in": ext["droop_in"],
        "droop_meets_goal": bool(ext["droop_in"] <= DROOP_GOAL_IN),
        "droop_with_integral_in": 0.0,
        "bulk_modulus_for_goal_psi": beta_needed,
        "servo_can_give_table_stiffness": bool(all(r["meets_goal_z"] for r in poses)),
    }
    notes = [
        "Each joint its servo (popeye-sizing) with the gains of popeye-gains designed "
        + {"free": "at its inertia with the others free, 1/(M^-1)_ii (gains_at = free, "
                   "the arm's default rule: at M_ii the coupled arm is unstable)",
           "own": "at its own M_ii (gains_at = own: the coupled arm is unstable there)"}[
               settings["gains_at"]]
        + "; static: the closed loop's DC stiffness (the position loop against the leakage, "
        "D RL KS PG); oil column: 2 D^2/C, the trapped fluid's spring; dynamic_min: the "
        "least |T/th|(jw) over 0.1 to 1000 Hz. At the wrist point: 1 / diag(Jv (K + "
        "K_g)^-1 Jv'), K_g the gravity stiffness; x along the base's x (reach when "
        "extended, where the joints cannot move the wrist point: no figure), z up.",
        f"Extended: vertical {ext['static_z_lb_per_in']:.4g} lb/in static, "
        f"{ext['oil_column_z_lb_per_in']:.4g} lb/in from the oil column, against Table "
        f"2-1's {ext['goal_lb_per_in']:g}; elbow at 90 deg: "
        f"{poses[1]['static_z_lb_per_in']:.4g} and {poses[1]['oil_column_z_lb_per_in']:.4g}"
        f" against {poses[1]['goal_lb_per_in']:g}. The oil column is the stiffest the "
        "servo can be at any frequency the valve cannot follow; it would need a bulk "
        f"modulus of {beta_needed:.3g} psi (the assumed {arm.bulk_modulus_psi:.3g}) for the "
        "extended goal. The table's 6000 and 7000 lb/in can only be the structure's "
        "(links and bearings), not the servos'.",
        f"Droop under the arm's own weight, extended: {ext['droop_in']:.3g} in through the "
        f"servos' static stiffness, against the table's {DROOP_GOAL_IN} in: "
        + ("within it." if m["droop_meets_goal"] else "far beyond it: the table's figure "
           "too can only be the structure's, or a servo with integral action."),
        f"Integral action (the position error integrated into the command at "
        f"{settings['integral_hz']:g} Hz): the static stiffness is unbounded and the servo's "
        "droop zero (a steady load leaves no steady error); at 1 Hz it raises each joint's "
        "stiffness (at_1hz_integral), above the loop's bandwidth it changes nothing: the "
        "oil column still caps it. Its effect on stability is not analysed here.",
    ]
    return ExperimentResult(metrics=m, notes=notes)


#: The headings of the arm's stiffness: per joint (lb in/rad) and at the wrist point
#: (lb/in, along x, y, z).
_ARM_STIFFNESS_LABELS = {
    **SHARED_LABELS,
    "droop_goal_in": ("droop at the wrist point, Table 2-1's goal", "in"),
    "droop_extended_in": ("droop at the wrist point, extended", "in"),
    "droop_meets_goal": ("the droop meets the goal", ""),
    "droop_with_integral_in": ("droop with integral action", "in"),
    "bulk_modulus_for_goal_psi": ("bulk modulus the oil would need for the goal", "psi"),
    "servo_can_give_table_stiffness": ("the servos give the table's stiffness", ""),
    "joint": ("joint", ""), "pose": ("pose", ""),
    "static_lb_in_per_rad": ("static stiffness", "lb in/rad"),
    "oil_column_lb_in_per_rad": ("oil column's stiffness", "lb in/rad"),
    "dynamic_min_lb_in_per_rad": ("least dynamic stiffness", "lb in/rad"),
    "at_1hz_lb_in_per_rad": ("dynamic stiffness at 1 Hz", "lb in/rad"),
    "at_1hz_integral_lb_in_per_rad": ("at 1 Hz with integral action", "lb in/rad"),
    "static_integral_lb_in_per_rad": ("static with integral action", "lb in/rad"),
    "goal_lb_per_in": ("goal", "lb/in"),
    **{f"{kind}_{axis}_lb_per_in": (f"{words}, {axis}", "lb/in")
       for kind, words in (("static", "static"), ("oil_column", "oil column"),
                           ("dynamic_min", "least dynamic")) for axis in "xyz"},
    "meets_goal_z": ("meets the goal in z", ""),
    "droop_in": ("droop at the wrist point", "in")}
POPEYE_STIFFNESS = Experiment(
    name="popeye-stiffness", run=run_popeye_stiffness,
    description="POPEYE: the servos' stiffness at the wrist point, static and dynamic, "
                "extended and elbow at 90 deg, against 6000/7000 lb/in; droop against "
                "0.0062 in; what integral action changes",
    settings=(*ARM_SETTINGS, ZETA,
              Setting("integral_hz", 1.0, "Hz", "corner of the integral action on the "
                      "position error", low=1e-3, high=100.0),
              Setting("gains_at", DEFAULT_DESIGN_RULE, "", "where each joint's gains are "
                      "designed: free (its inertia with the others free, the arm's "
                      "default), own (its M_ii)", kind="str", choices=("free", "own"))),
    nullable_metrics=("poses", "joints"),
    group=GROUP,
    figures=popeye_plots.plot_popeye_stiffness,
    captions=(
        "The servos' vertical stiffness at the wrist point (static, the oil column's, the "
        "least over 0.1 to 1000 Hz) extended and with the elbow at 90 deg, against Table "
        "2-1's 6000 and 7000 lb/in; the droop under the arm's weight, extended, against "
        "its 0.0062 in (log scales).",),
    table=TableLayout(labels=_ARM_STIFFNESS_LABELS, records={
        "joints": Records(keys=("joint",), headings=_STIFFNESS_JOINT_HEADINGS),
        "poses": Records(keys=("pose",), headings=_STIFFNESS_POSE_HEADINGS)}))

#: This module's experiments, in the order of ``hydroservo list``.
EXPERIMENTS = (POPEYE_SIZING, POPEYE_GAINS, POPEYE_STIFFNESS)
