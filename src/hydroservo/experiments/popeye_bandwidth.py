"""POPEYE's fine-motion bandwidth (``popeye-bandwidth``, question 3): the hand's
small-signal response per hand direction, extended and with the elbow at 90 deg, against
the table's 10 Hz and its 30 Hz structural mode.

Numbers from :mod:`hydroservo.design.arm_bandwidth` (the linearised coupled arm of
:mod:`hydroservo.analysis.arm_linear`, driven through the inverse Jacobian); reasoning in
``docs/popeye.md``.
"""

from __future__ import annotations

from ..analysis.arm_bandwidth import frequency_grid_hz
from ..arm import arm_from_settings
from ..design.arm_bandwidth import (
    FINE_GOAL_HZ,
    GAINS_AT,
    STRUCTURAL_MODE_HZ,
    bandwidth_rows,
)
from ..params import ParameterSet
from ..plots.popeye_arm import plot_hand_bandwidth
from .layout import Records, TableLayout
from .popeye import ARM_SETTINGS, GROUP, STIFFNESS_POSES
from .registry import Experiment, ExperimentResult, Setting
from .settings import ZETA

__all__ = ["POPEYE_BANDWIDTH", "EXPERIMENTS", "run_popeye_bandwidth"]


def run_popeye_bandwidth(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Bandwidth and -90 deg frequency per hand direction and pose, and what limits it."""
    arm = arm_from_settings(settings)
    f = frequency_grid_hz(settings["low_hz"], settings["high_hz"], settings["points"])
    poses = {name: q for name, (q, _) in STIFFNESS_POSES.items()}
    rows, joints, stability, curves = bandwidth_rows(arm, p, settings["zeta"],
                                                     settings["gains_at"], poses, f)
    measured = [r for r in rows if r["bandwidth_hz"] is not None]
    m = {"rows": rows, "joints": joints, "coupled": stability,
         "goal_hz": FINE_GOAL_HZ, "structural_mode_hz": STRUCTURAL_MODE_HZ,
         "directions_meeting_10hz": sum(r["meets_10hz"] for r in rows),
         "directions_measured": len(measured),
         "lowest_bandwidth_hz": min((r["bandwidth_hz"] for r in measured), default=None)}
    notes = [
        "Hand frame (the wrist point's, turning with every joint): reach along its x (the "
        "forearm with the wrist straight), sweep along y (to the side), lift along z; "
        "twist, tilt and turn about x, y and z. A small hand command in one direction is "
        "sent to the joints through the Jacobian's (pseudo-)inverse; the hand's answer in "
        "that direction, from the linearised coupled arm with gravity, each joint its "
        f"sized servo with gains designed at gains_at = {settings['gains_at']!r}.",
        "The limiting joint: the one whose angle carries most of the coupled mode that "
        "dominates the response at the direction's bandwidth; limiting_mode_hz is that "
        "mode's natural frequency (the joint's closed position loop, not its hydraulic "
        "resonance wH, given beside).",
        "Extended, the arm cannot move the hand along its reach (the straight elbow is "
        "a singularity): that row is singular, not a number.",
    ]
    for name, s in stability.items():
        if not s["stable"]:
            notes.append(f"At {name} the coupled arm is UNSTABLE (largest real part "
                         f"{s['max_real_rad_s']:.3g} rad/s): no frequency response there.")
    traces = {"bandwidth": {"f_hz": f, **{k.replace(":", "_"): v
                                         for k, v in curves.items()}}}
    return ExperimentResult(metrics=m, traces=traces, notes=notes)


def _figures(result: ExperimentResult):
    tr = result.traces["bandwidth"]
    rows = result.metrics["rows"]
    curves = {f"{r['pose']}:{r['direction']}": tr[f"{r['pose']}_{r['direction']}"]
              for r in rows if f"{r['pose']}_{r['direction']}" in tr}
    return [plot_hand_bandwidth(tr["f_hz"], curves, result.metrics["goal_hz"],
                                result.metrics["structural_mode_hz"])]


POPEYE_BANDWIDTH = Experiment(
    name="popeye-bandwidth", run=run_popeye_bandwidth,
    description="POPEYE: the hand's small-signal bandwidth and -90 deg frequency per hand "
                "direction, extended and elbow at 90 deg, the joint that limits it, "
                "against 10 Hz and the 30 Hz structural mode",
    settings=(*ARM_SETTINGS, ZETA,
              Setting("gains_at", "free", "", "where each joint's gains are designed: "
                      "free (design pose, the others free), own (design pose, M_ii), "
                      "pose (each pose's own free inertias)", kind="str", choices=GAINS_AT),
              Setting("low_hz", 0.1, "Hz", "the frequency grid's low end", low=1e-3,
                      high=10.0),
              Setting("high_hz", 1000.0, "Hz", "the frequency grid's high end", low=20.0,
                      high=1e5),
              Setting("points", 1200, "", "points of the frequency grid", kind="int",
                      low=50, high=100000)),
    nullable_metrics=("rows", "joints", "lowest_bandwidth_hz"),
    group=GROUP,
    table=TableLayout(records={"rows": Records(keys=("pose", "direction"),
                                               wrap=("verdict",)),
                               "joints": Records(keys=("pose", "joint"))}),
    figures=_figures,
    captions=("The hand's response per hand direction (dB from DC), extended and with "
              "the elbow at 90 deg, the linearised coupled arm with each joint's servo; "
              "the 10 Hz goal and the 30 Hz structural mode dashed.",))

EXPERIMENTS = (POPEYE_BANDWIDTH,)
