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
from .layout import Records, TableLayout
from .popeye import ARM_SETTINGS, GROUP
from .registry import Experiment, ExperimentResult, Setting
from .settings import ZETA

__all__ = ["POPEYE_TASK", "TASK_GOAL_S", "EXPERIMENTS", "run_popeye_task"]

#: Table 2-1's gross-motion task time, s.
TASK_GOAL_S = 0.5


def _peaks(run) -> list[dict[str, object]]:
    return [{"joint": j, "peak_torque_lb_in": float(run.peak_torque_lb_in[k]),
             "peak_flow_in3_s": float(run.peak_flow_in3_s[k]),
             "peak_pressure_psi": float(run.peak_pressure_psi[k])}
            for k, j in enumerate(JOINTS)]


def run_popeye_task(p: ParameterSet, settings: dict) -> ExperimentResult:
    """The sweep by a step and by the planned trajectory through the engine."""
    arm = arm_from_settings(settings)
    # the engine's step: the computer's update period (the commands are held between)
    r = run_task(arm, p, settings["tolerance_deg"], settings["duration_s"], p.update_hz,
                 settings["zeta"])
    step, planned = r["step"], r["planned"]
    supply = arm.supply_psi
    over = [j for j, run in (("step", step), ("planned", planned))
            if float(np.max(run.peak_pressure_psi)) > supply]
    meets = planned.task_time_s is not None and planned.task_time_s <= TASK_GOAL_S \
        and "planned" not in over
    m = {
        "task_time_s": planned.task_time_s, "step_task_time_s": step.task_time_s,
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
    }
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
        "the six through the engine's arm plant with gravity.",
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
        "The joints' linear plant has no supply limit (the arm's model carries no ideal "
        "pressure clamp): a peak load pressure above the supply "
        f"({supply:g} psi) is a demand the actuator cannot meet, flagged in "
        "runs_beyond_supply, and such a run's time is not the arm's.",
    ]
    return ExperimentResult(metrics=m, traces=traces, notes=notes)


POPEYE_TASK = Experiment(
    name="popeye-task", run=run_popeye_task,
    description="POPEYE: the extended, unloaded arm swept 90 deg in elevation with gravity, "
                "by a step and by a trajectory planned within the actuators' limits, "
                "against 0.5 s, with the bang-bang lower bound",
    settings=(*ARM_SETTINGS, ZETA,
              Setting("tolerance_deg", 1.0, "deg", "the task is done once the elevation "
                      "stays within this of its target", low=1e-4, high=45.0),
              Setting("duration_s", 1.5, "s", "the run's length", low=0.05, high=20.0)),
    # a run that never settles within the tolerance has no task time (None: not a number)
    nullable_metrics=("task_time_s", "step_task_time_s"),
    group=GROUP,
    table=TableLayout(labels={
        "rated_torque_lb_in": ("rated torque, shoulder elevation", "lb in"),
        "gravity_torque_max_lb_in": ("gravity torque, largest", "lb in"),
        "shoulder_inertia_lb_in_s2": ("shoulder inertia, extended, unloaded", "lb in s^2")},
        records={key: Records(keys=("joint",), headings={
            "peak_torque_lb_in": ("peak torque", "lb in")})
            for key in ("step_joints", "planned_joints")}),
    figures=popeye_plots.plot_popeye_task,
    captions=(
        "The shoulder elevation swept 90 deg, extended and unloaded, with gravity: by a "
        "step and by the planned trajectory (its command dotted), against Table 2-1's "
        "0.5 s and the tolerance band; the joint's torque against its rated torque and its "
        "load pressure against the supply (a run far beyond them clipped, its peak in the "
        "panel's title).",))

EXPERIMENTS = (POPEYE_TASK,)
