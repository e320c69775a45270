"""POPEYE's gross-motion task (``popeye-task``, question 2): the fully extended, unloaded
arm swept 90 deg in elevation with gravity, by a step command and by a trajectory planned
within the actuators' limits, against the table's 0.5 s; the bang-bang lower bound beside.

Numbers from :mod:`hydroservo.design.arm_task` (the arm through the engine,
:mod:`hydroservo.sim.arm_model`); reasoning in ``docs/engine.md`` and ``docs/popeye.md``.
"""

from __future__ import annotations

import numpy as np

from ..arm import JOINTS, arm_from_settings
from ..design.arm_task import SWEEP_DEG, run_task
from ..params import ParameterSet
from ..plots import popeye as popeye_plots
from ..thesis import (
    POPEYE_BANDWIDTH_HZ,
    POPEYE_DROOP_IN,
    POPEYE_REACH_MAX_IN,
    POPEYE_REACH_MIN_IN,
    POPEYE_SHOULDER_INERTIA_LB_IN_S2,
    POPEYE_STIFFNESS_ELBOW_90_LB_IN,
    POPEYE_STIFFNESS_EXTENDED_LB_IN,
    POPEYE_TASK_S,
    POPEYE_WEIGHT_LB,
)
from .evidence import (
    COMPUTED_TOL_PCT,
    READ_TOL_PCT,
    Comparison,
    Results,
    fact_row,
    info_row,
    not_run_row,
    number_row,
)
from .layout import SHARED_LABELS, Records, TableLayout
from .popeye import (
    ARM_SETTINGS,
    DEFAULT_DESIGN_RULE,
    GROUP,
    POPEYE_SIZING,
    POPEYE_STIFFNESS,
    TABLE_2_1,
)
from .registry import Experiment, ExperimentResult, Setting
from .settings import ZETA

__all__ = ["POPEYE_TASK", "TASK_GAINS_AT", "TASK_GOAL_S", "EXPERIMENTS", "run_popeye_task",
           "table_2_1_rows"]

#: Table 2-1's gross-motion task time, s.
TASK_GOAL_S = POPEYE_TASK_S
#: This experiment's name (the Table 2-1 rows read its result).
POPEYE_TASK_NAME = "popeye-task"


#: Where the task's joints have their gains designed (popeye-gains): ``free``, at each
#: joint's inertia with the others free, 1/(M^-1)_ii (the default: the coupled arm is
#: stable there), or ``own``, at M_ii (the coupled arm is unstable: the elbow's mode).
TASK_GAINS_AT = ("free", "own")


def _peaks(run) -> list[dict[str, object]]:
    rows = []
    for k, j in enumerate(JOINTS):
        row = {"joint": j, "peak_torque_lb_in": float(run.peak_torque_lb_in[k]),
               "peak_flow_in3_s": float(run.peak_flow_in3_s[k]),
               "peak_pressure_psi": float(run.peak_pressure_psi[k])}
        if run.chamber_max_psi is not None:
            row.update(chamber_max_psi=float(run.chamber_max_psi[k]),
                       chamber_min_psi=float(run.chamber_min_psi[k]))
        rows.append(row)
    return rows


def _highest(run) -> float:
    """The run's highest pressure against the supply: a chamber's with the nonlinear
    plant, the load pressure's with the linear one (which has no chambers)."""
    peaks = run.chamber_max_psi if run.chamber_max_psi is not None else run.peak_pressure_psi
    return float(np.max(peaks))


def run_popeye_task(p: ParameterSet, settings: dict) -> ExperimentResult:
    """The sweep by a step and by the planned trajectory through the engine."""
    arm = arm_from_settings(settings)
    # the engine's step: the computer's update period (the commands are held between)
    r = run_task(arm, p, settings["tolerance_deg"], settings["duration_s"], p.update_hz,
                 settings["zeta"], settings["gains_at"])
    step, planned = r["step"], r["planned"]
    supply = arm.supply_psi
    nonlinear = p.plant == "nonlinear"
    over = [j for j, run in (("step", step), ("planned", planned)) if _highest(run) > supply]
    coupled = r["coupled"]
    stable = coupled["stable"]
    # an unstable arm's times are not the arm's: none, and the goal is not met; nor is
    # the time of a run the linear joints take beyond the supply (they have no limit
    # there; the nonlinear joints' chambers may go past it by physics: their times stand)
    unphysical = set() if nonlinear else set(over)
    task_s = planned.task_time_s if stable and "planned" not in unphysical else None
    step_s = step.task_time_s if stable and "step" not in unphysical else None
    meets = task_s is not None and task_s <= TASK_GOAL_S and "planned" not in over
    m = {
        "task_time_s": task_s, "step_task_time_s": step_s,
        "coupled_stable": stable, "coupled_max_real_rad_s": coupled["max_real_rad_s"],
        "planned_duration_s": r["plan_s"], "lower_bound_s": r["lower_bound_s"],
        "against_gravity_bang_bang_s": r["against_gravity_s"],
        "binding_limit": r["binding_limit"], "meets_goal": bool(meets),
        "goal_s": TASK_GOAL_S, "shoulder_inertia_lb_in_s2": r["inertia"],
        "gravity_torque_max_lb_in": r["gravity_max_lb_in"],
        "final_error_deg": float(np.degrees(planned.elevation_rad[-1]
                                            - np.radians(SWEEP_DEG[1]))),
        "step_joints": _peaks(step), "planned_joints": _peaks(planned),
        "runs_beyond_supply": over,
        "target_deg": SWEEP_DEG[1], "tolerance_deg": settings["tolerance_deg"],
        "rated_torque_lb_in": arm.shoulder_torque_lb_in, "supply_psi": supply,
        "plant": p.plant, "gains_at": settings["gains_at"],
        "step_highest_pressure_psi": _highest(step),
        "planned_highest_pressure_psi": _highest(planned),
    }
    # the chambers' lowest pressures (cavitation): the nonlinear plant's (None: the linear
    # plant has no chambers)
    m.update({f"{key}_lowest_chamber_psi": float(np.min(run.chamber_min_psi))
              if nonlinear else None for key, run in (("step", step), ("planned", planned))})
    gains_words = {"free": "at each joint's inertia with the others free, 1/(M^-1)_ii",
                   "own": "at each joint's own M_ii"}[settings["gains_at"]]
    gains_words += (" (the coupled arm, linearised at rest at the sweep's ends, is stable)"
                    if stable else " (the coupled arm, linearised at rest at the sweep's "
                    f"ends, is UNSTABLE: a pole at +{coupled['max_real_rad_s']:.3g} rad/s; "
                    "the runs' times are not reported)")
    traces = {"sweep": {"t_s": step.t, "step_deg": np.degrees(step.elevation_rad),
                        "planned_deg": np.degrees(planned.elevation_rad),
                        "planned_command_deg": np.degrees(planned.command_rad),
                        "step_torque_lb_in": step.elevation_torque_lb_in,
                        "planned_torque_lb_in": planned.elevation_torque_lb_in,
                        "step_dP_psi": step.elevation_dP_psi,
                        "planned_dP_psi": planned.elevation_dP_psi}}
    notes = [
        f"Shoulder elevation from {SWEEP_DEG[0]:g} to {SWEEP_DEG[1]:g} deg (the joint's "
        "excursion is +-60 deg: the 90 deg sweep centred on the horizontal, where gravity "
        "pulls hardest), the other joints held at zero: extended, unloaded. Each joint's "
        "servo sized (popeye-sizing) with the gains of popeye-gains at the design pose, "
        f"{gains_words}; the six through the engine's arm plant with gravity, each joint "
        f"the {p.plant} servo.",
        f"The planned quintic takes {r['plan_s']:.3g} s at the least, bound by "
        f"{r['binding_limit']}; no trajectory beats {r['lower_bound_s']:.3g} s (bang-bang "
        f"at the rated torque with gravity's help, {r['gravity_max_lb_in']:.4g} lb in at "
        f"most, within the rated speed). Bang-bang at the rated torque against gravity "
        f"each way: {r['against_gravity_s']:.3g} s.",
        f"The servo following the plan is within {settings['tolerance_deg']:g} deg "
        + (f"from {planned.task_time_s:.3g} s" if planned.task_time_s is not None
           else "at no time to the run's end")
        + f"; its final error {m['final_error_deg']:.3g} deg is the position loop's droop "
        "under gravity (no integral action). The step: "
        + (f"{step.task_time_s:.3g} s." if step.task_time_s is not None
           else "never within the tolerance in the run."),
    ]
    if nonlinear:
        lowest = min(m["step_lowest_chamber_psi"], m["planned_lowest_chamber_psi"])
        notes.append(
            "The joints' nonlinear plant (the rig's, plant=nonlinear): orifices between the "
            f"{supply:g} psi supply and the return, the spool's opening capped at the rated "
            "current, chambers floored at the vapour pressure, the vane's stops"
            + ("" if p.relief_crack_psi is None else
               f", a cross-port relief cracking at {p.relief_crack_psi:g} psi") + ". "
            f"A chamber's highest pressure: {m['step_highest_pressure_psi']:.4g} psi (step), "
            f"{m['planned_highest_pressure_psi']:.4g} psi (planned), its lowest "
            f"{lowest:.4g} psi gauge (the vapour floor: cavitation). The orifices keep a "
            "chamber that the valve fills below the supply; a chamber that brakes the "
            "moving arm while the loop holds the valve near closed is compressed beyond it "
            "(only a relief, relief_crack_psi, would hold it): flagged in "
            "runs_beyond_supply.")
    else:
        notes.append(
            "The joints' linear plant has no supply limit (the arm's model carries no ideal "
            "pressure clamp): a peak load pressure above the supply "
            f"({supply:g} psi) is a demand the actuator cannot meet, flagged in "
            "runs_beyond_supply, and such a run's time is not reported: it is not the "
            "arm's (plant=nonlinear gives the joints the supply's orifices).")
    return ExperimentResult(metrics=m, traces=traces, notes=notes)


#: The headings of the task: the sweep's times, and each joint's peaks.
_TASK_LABELS = {
    **SHARED_LABELS,
    "task_time_s": ("task time, planned trajectory", "s"),
    "step_task_time_s": ("task time, step", "s"),
    "planned_duration_s": ("planned trajectory's length", "s"),
    "lower_bound_s": ("least time of any trajectory (bang-bang)", "s"),
    "against_gravity_bang_bang_s": ("bang-bang against gravity", "s"),
    "binding_limit": ("limit that binds the plan", ""),
    "meets_goal": (f"meets the {TASK_GOAL_S:g} s goal", ""),
    "goal_s": ("goal", "s"),
    "shoulder_inertia_lb_in_s2": ("shoulder inertia", "lb in s²"),
    "supply_psi": ("supply pressure", "psi"),
    "tolerance_deg": ("tolerance on the elevation", "deg"),
    "target_deg": ("elevation's target", "deg"),
    "gravity_torque_max_lb_in": ("largest gravity torque", "lb in"),
    "final_error_deg": ("elevation error at the end", "deg"),
    "joint": ("joint", ""),
    "peak_torque_lb_in": ("peak torque", "lb in"),
    "peak_flow_in3_s": ("peak flow", "in³/s"),
    "runs_beyond_supply": ("runs beyond the supply pressure", ""),
    "plant": ("joints' plant", ""), "gains_at": ("gains designed at", ""),
    "coupled_stable": ("coupled arm stable at the sweep's ends", ""),
    "coupled_max_real_rad_s": ("coupled arm's largest real part", "rad/s"),
    "step_highest_pressure_psi": ("highest pressure, step", "psi"),
    "planned_highest_pressure_psi": ("highest pressure, planned", "psi"),
    "step_lowest_chamber_psi": ("lowest chamber pressure, step", "psi"),
    "planned_lowest_chamber_psi": ("lowest chamber pressure, planned", "psi"),
    "chamber_max_psi": ("highest chamber pressure", "psi"),
    "chamber_min_psi": ("lowest chamber pressure", "psi")}
def _goal_row(quantity, goal_words, model_words, meets, criterion, section, reason):
    # A goal of the arm's design (Table 2-1), met or missed by the model's arm: a
    # statement of the thesis with a number in it, not its arithmetic nor a rig
    # observation (docs/report.md, "Table 2-1's goals").
    return fact_row(f"{TABLE_2_1}: {quantity}", goal_words, model_words, meets, criterion,
                    section, reason, evidence="qualitative")


def _plant_caveat(plant: str) -> str:
    """What a verdict on the joints' ``plant`` cannot see (empty for the nonlinear one)."""
    if plant == "nonlinear":
        return ""
    # the linear joints have a load pressure but no chambers: the one that brakes the arm
    # rises above the supply on the orifices' plant (docs/popeye.md, the gross-motion task)
    return ("; on the linear joints, which carry no chamber pressures: the braking "
            "chamber's peak is the nonlinear joints' (--set plant=nonlinear)")


def _bandwidth_hz(result) -> float | None:
    """The least fine-motion bandwidth the bandwidth experiment's result reports, Hz (its
    metrics named ``*bandwidth_hz``; None: none)."""
    found = [v for k, v in result.metrics.items() if k.endswith("bandwidth_hz")
             and "goal" not in k and isinstance(v, (int, float)) and not isinstance(v, bool)]
    return min(found) if found else None


def table_2_1_rows(_result, results: Results) -> list[Comparison]:
    """Table 2-1 beside the arm's model, one row per goal or specification, each read from
    the experiment that computes it (a row ``not run`` where it is not in the report)."""
    rows: list[Comparison] = []
    task = results.get(POPEYE_TASK_NAME)
    if task is None:
        rows.append(not_run_row(f"{TABLE_2_1}: gross-motion task (90 deg, extended)",
                                f"<= {POPEYE_TASK_S:g} s", "", POPEYE_TASK_NAME,
                                evidence="qualitative"))
    else:
        m = task.metrics
        t = m["task_time_s"]
        words = ("no time" if t is None else f"{t:.3g} s") + " planned" + \
            (f", {m['step_task_time_s']:.3g} s step" if m["step_task_time_s"] is not None
             else ", no step time") + \
            (f"; beyond the supply: {', '.join(m['runs_beyond_supply'])}"
             if m["runs_beyond_supply"] else "")
        rows.append(_goal_row(
            "gross-motion task (90 deg, extended)", f"<= {POPEYE_TASK_S:g} s", words,
            bool(m["meets_goal"]), "goal met if the planned sweep is within the tolerance "
            "by then, within the supply", POPEYE_TASK_NAME,
            f"bound by {m['binding_limit']}; no trajectory beats {m['lower_bound_s']:.3g} s "
            "(bang-bang at the rated torque)" + _plant_caveat(m["plant"])))
    # the hand's bandwidth from whichever POPEYE experiment reports one (``*bandwidth_hz``
    # metrics), none named here: an experiment is spelled in its own module only
    found = [(name, _bandwidth_hz(r)) for name, r in results.items()
             if name.startswith("popeye") and isinstance(r, ExperimentResult)]
    found = [(name, v) for name, v in found if v is not None]
    if not found:
        rows.append(info_row(f"{TABLE_2_1}: fine-motion bandwidth", f">= {POPEYE_BANDWIDTH_HZ:g}"
                             " Hz", "not computed", "not modelled", "",
                             "no experiment in this report computes the hand's "
                             "small-signal bandwidth", evidence="qualitative"))
    else:
        name, value = min(found, key=lambda x: x[1])
        rows.append(_goal_row("fine-motion bandwidth", f">= {POPEYE_BANDWIDTH_HZ:g} Hz",
                              f"{value:.3g} Hz (the least reported)",
                              value >= POPEYE_BANDWIDTH_HZ, "goal met if every "
                              "direction's bandwidth reaches it", name,
                              "the hand's small-signal response per direction"))
    stiff = results.get(POPEYE_STIFFNESS.name)
    goals = {"extended": POPEYE_STIFFNESS_EXTENDED_LB_IN,
             "elbow_90": POPEYE_STIFFNESS_ELBOW_90_LB_IN}
    if stiff is None:
        rows += [not_run_row(f"{TABLE_2_1}: stiffness at the wrist point, "
                             f"{pose.replace('_', ' ')}",
                             f">= {goal:g}", "lb/in", POPEYE_STIFFNESS.name,
                             evidence="qualitative") for pose, goal in goals.items()]
        rows.append(not_run_row(f"{TABLE_2_1}: droop, unloaded (extended)",
                                f"<= {POPEYE_DROOP_IN}",
                                "in", POPEYE_STIFFNESS.name, evidence="qualitative"))
    else:
        m = stiff.metrics
        for pose in m["poses"]:
            goal = goals.get(pose["pose"])
            if goal is None:
                continue
            rows.append(_goal_row(
                f"stiffness at the wrist point, {pose['pose'].replace('_', ' ')}",
                f">= {goal:g} lb/in", f"{pose['static_z_lb_per_in']:.4g} static, "
                f"{pose['oil_column_z_lb_per_in']:.4g} oil column (lb/in, vertical)",
                bool(pose["meets_goal_z"]), "goal met if the oil column's vertical stiffness "
                "reaches it", POPEYE_STIFFNESS.name,
                "the servos' stiffness; the table's figure can only be the structure's"))
        rows.append(_goal_row(
            "droop, unloaded (extended)", f"<= {POPEYE_DROOP_IN} in",
            f"{m['droop_extended_in']:.3g} in", bool(m["droop_meets_goal"]),
            "goal met if the servos' droop is within it", POPEYE_STIFFNESS.name,
            "through the servos' static stiffness; zero with integral action"))
    size = results.get(POPEYE_SIZING.name)
    specs = (("shoulder inertia, extended, 10 kg load", POPEYE_SHOULDER_INERTIA_LB_IN_S2,
              "shoulder_inertia_loaded_lb_in_s2", "lb in s^2", READ_TOL_PCT,
              "the assumed mass layout, chosen to give the table's 'about 200'"),
             ("weight", POPEYE_WEIGHT_LB, "arm_weight_lb", "lb", COMPUTED_TOL_PCT,
              "the assumed masses, chosen to sum to it"),
             ("reach, extended", POPEYE_REACH_MAX_IN, "reach_max_in", "in",
              COMPUTED_TOL_PCT, "the link lengths, L2 + L3 = 36.0"),
             ("reach, folded", POPEYE_REACH_MIN_IN, "reach_min_in", "in", COMPUTED_TOL_PCT,
              "the link lengths, |L2 - L3| = 9.4 (an elbow folded 180 deg)"))
    for quantity, ref, key, unit, tol, reason in specs:
        q = f"{TABLE_2_1}: {quantity}"
        rows.append(not_run_row(q, ref, unit, POPEYE_SIZING.name, evidence="input")
                    if size is None else
                    number_row(q, ref, size.metrics[key], unit, tol, POPEYE_SIZING.name, reason,
                               evidence="input"))
    if size is None:
        rows.append(not_run_row(f"{TABLE_2_1}: reach, folded within the elbow's 135 deg",
                                f"{POPEYE_REACH_MIN_IN:g}", "in", POPEYE_SIZING.name,
                                evidence="qualitative"))
    else:
        within = size.metrics["reach_min_within_limits_in"]
        rows.append(fact_row(
            f"{TABLE_2_1}: reach, folded within the elbow's 135 deg", f"{POPEYE_REACH_MIN_IN:g}"
            " in", f"{within:.3g} in", within <= POPEYE_REACH_MIN_IN * 1.02, "the table's "
            "9.4 in reachable within its own excursions (±2 %)", POPEYE_SIZING.name,
            "no two-link layout gives both the 9.4 in and the 135 deg elbow",
            evidence="qualitative"))
    return rows


POPEYE_TASK = Experiment(
    name=POPEYE_TASK_NAME, run=run_popeye_task,
    description="POPEYE: the extended, unloaded arm swept 90 deg in elevation with gravity, "
                "by a step and by a trajectory planned within the actuators' limits, "
                "against 0.5 s, with the bang-bang lower bound",
    settings=(*ARM_SETTINGS, ZETA,
              Setting("gains_at", DEFAULT_DESIGN_RULE, "", "where each joint's gains are "
                      "designed: free (design pose, the others free: the coupled arm "
                      "stable), own (design pose, M_ii: the coupled arm unstable)", kind="str",
                      choices=TASK_GAINS_AT),
              Setting("tolerance_deg", 1.0, "deg", "the task is done once the elevation "
                      "stays within this of its target", low=1e-4, high=45.0),
              Setting("duration_s", 1.5, "s", "the run's length", low=0.05, high=20.0)),
    # a run that never settles within the tolerance has no task time (None: not a number)
    nullable_metrics=("task_time_s", "step_task_time_s", "step_lowest_chamber_psi",
                      "planned_lowest_chamber_psi"),
    group=GROUP,
    table=TableLayout(labels={
        **_TASK_LABELS,
        "rated_torque_lb_in": ("rated torque, shoulder elevation", "lb in"),
        "gravity_torque_max_lb_in": ("gravity torque, largest", "lb in"),
        "shoulder_inertia_lb_in_s2": ("shoulder inertia, extended, unloaded", "lb in s^2")},
        records={key: Records(keys=("joint",), headings={
            "peak_torque_lb_in": ("peak torque", "lb in")})
            for key in ("step_joints", "planned_joints")}),
    thesis_rows=table_2_1_rows,
    figures=popeye_plots.plot_popeye_task,
    captions=(
        "The shoulder elevation swept 90 deg, extended and unloaded, with gravity: by a "
        "step and by the planned trajectory (its command dotted), against Table 2-1's "
        "0.5 s and the tolerance band; the joint's torque against its rated torque and its "
        "load pressure against the supply (a run far beyond them clipped, its peak in the "
        "panel's title).",))

EXPERIMENTS = (POPEYE_TASK,)
