"""The report's section "POPEYE fine motion" (``popeye-fine-report``): the hand's collision
table beside the rig's, one insertion's force traces and contact phases with a strip of
frames, and a small success map beside Whitney's wedging boundary.

It runs the section's experiments through their own interface (the hand's collision, the
rig's barrier collision, the peg: :func:`~hydroservo.experiments.registry.run_experiment`)
at settings small enough for the report (short runs, a 2 x 2 map by default: its size is a
setting and is stated in the caption), and holds no numerics of its own. Reasoning in
``docs/popeye-fine-motion.md``.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.statics import resting_force
from ..errors import SettingError
from ..model.arm_servos import require_linear_joints
from ..params import ParameterSet
from ..plots.popeye_fine import plot_insertion_frames, plot_peg_traces, plot_success_map
from ..plots.time import time_traces_plot
from ..progress import track
from .digital_rig import RIG_COLLISION
from .layout import Records, TableLayout
from .popeye_fine import GROUP, POPEYE_COLLISION, POPEYE_PEG
from .registry import Experiment, ExperimentResult, Setting, run_experiment

__all__ = ["POPEYE_FINE_MOTION", "EXPERIMENTS", "run_popeye_fine_motion"]

#: The outcomes a peg case is shown as, in the order they are decided.
_OUTCOMES = ("wedged", "jammed", "missed")


def _numbers(text: str, setting: str, peg_setting: str) -> list[float]:
    """The map's values of one of popeye-peg's settings, each within that setting's range
    (the message names the map's setting, not the peg's)."""
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        values = []
    if not values:
        raise SettingError(f"{setting} = {text!r}: a comma-separated list of numbers")
    rule = next(x for x in POPEYE_PEG.settings if x.name == peg_setting)
    low = -math.inf if rule.low is None else rule.low
    high = math.inf if rule.high is None else rule.high
    for v in values:
        if not (math.isfinite(v) and low <= v <= high):
            raise SettingError(f"{setting} = {text!r}: {v:g} is outside popeye-peg's "
                               f"{peg_setting} range [{low:g}, {high:g}]")
    return values


def _outcome(m: dict) -> str:
    if m["inserted"]:
        return "inserted"
    for name in _OUTCOMES:
        if m[name]:
            return name
    return "not inserted (creeping)"


def run_popeye_fine_motion(p: ParameterSet, settings: dict) -> ExperimentResult:
    """The collision table (the arm's and the rig's), one insertion and the map."""
    require_linear_joints(p, "popeye-fine-report")
    s = settings
    tilts = _numbers(s["map_tilts_rad"], "map_tilts_rad", "angle_error_rad")
    frictions = _numbers(s["map_frictions"], "map_frictions", "friction")
    if "reach" not in [x.strip() for x in s["collision_directions"].split(",")]:
        # the section's traces set the reach collision on the resolver word beside the
        # rig's D/A: without reach there is nothing to set beside it
        raise SettingError(f"collision_directions = {s['collision_directions']!r}: must "
                           "include reach (the traces compare the reach collision on the "
                           "joints' resolver words and on the rig's D/A)")
    short = {"poses": "elbow_90", "duration_s": s["collision_duration_s"]}
    arm = run_experiment(POPEYE_COLLISION.name, p,
                         {**short, "directions": s["collision_directions"]})
    da = run_experiment(POPEYE_COLLISION.name, p,
                        {**short, "directions": "reach", "joint_command": "rig_da"})
    rig = run_experiment(RIG_COLLISION.name, overrides={"barrier_rad": 0.01})
    rows = [{"case": "rig (worn, FEEL)", "direction": "bar",
             "command": "rig D/A", "accommodation": True,
             "peak_force_lb": rig.metrics["peak_force_lb"],
             "steady_force_lb": rig.metrics["mean_force_after_transient_lb"],
             # FEEL's integrator rests where rate = FG F, at the words' realised FG
             "predicted_steady_force_lb": resting_force(rig.metrics["rate_realised"],
                                                        rig.metrics["fg_realised"]),
             "ripple_lb": rig.metrics["force_peak_to_peak_after_transient_lb"]}]
    for res in (arm, da):
        for r in res.metrics["rows"]:
            rows.append({"case": f"arm, {r['pose']}", "direction": r["direction"],
                         "command": r["command"], "accommodation": r["accommodation"],
                         **{k: r[k] for k in ("peak_force_lb", "steady_force_lb",
                                              "predicted_steady_force_lb", "ripple_lb")}})
    peg_over = {"duration_s": s["peg_duration_s"]}
    peg = run_experiment(POPEYE_PEG.name, p, peg_over)
    cases = []
    grid = [(tilt, mu) for tilt in tilts for mu in frictions]
    for tilt, mu in track(grid, "peg map", len(grid), unit="case"):
        m = run_experiment(POPEYE_PEG.name, p, {**peg_over, "angle_error_rad": tilt,
                                             "friction": mu}).metrics
        cases.append({"angle_error_rad": tilt, "friction": mu, "outcome": _outcome(m),
                      "insertion_time_s": m["insertion_time_s"],
                      "peak_force_lb": m["peak_force_lb"],
                      "whitney_wedging_predicted": m["whitney_wedging_predicted"],
                      "whitney_jamming_predicted": m["whitney_jamming_predicted"]})
    on = {f"{r.metrics['rows'][0]['command']}": r.traces["elbow_90 reach on"]
          for r in (arm, da)}
    metrics = {"collisions": rows, "peg_map": cases,
               "peg_inserted": peg.metrics["inserted"],
               "peg_insertion_time_s": peg.metrics["insertion_time_s"],
               "peg_peak_force_lb": peg.metrics["peak_force_lb"],
               "clearance_ratio": peg.metrics["clearance_ratio"],
               "map_cases": len(cases),
               **{k: peg.settings[k] for k in ("peg_diameter_in", "hole_diameter_in",
                                               "chamfer_in")}}
    tr = peg.traces["insertion"]
    traces = {"insertion": tr,
              "collision": {"t_s": on["resolver word"]["t_s"],
                            "F_resolver_word_lb": on["resolver word"]["force"],
                            "F_rig_da_lb": on["rig D/A"]["force"]}}
    notes = [f"Collision: the hand at the elbow at 90 deg into a rigid surface at "
             f"the collision's default speed for {s['collision_duration_s']:g} s "
             f"({POPEYE_COLLISION.name}), and "
             f"the rig's barrier collision ({RIG_COLLISION.name}, barrier 0.01 rad) for "
             "reference; "
             "its steady force predicted = rate / FG at the bar. Forces in lbf, turns "
             "in lbf in.",
             f"Peg: {POPEYE_PEG.name}'s default case for {s['peg_duration_s']:g} s, and a "
             f"{len(tilts)} x {len(frictions)} map (start tilts {s['map_tilts_rad']} rad x "
             f"frictions {s['map_frictions']}): {len(cases)} cases, small to keep the "
             "report quick; the 1000-case map is in docs/popeye-fine-motion.md.",
             *peg.notes[:3]]
    return ExperimentResult(metrics=metrics, traces=traces, notes=notes)


def _figures(result: ExperimentResult):
    tr = result.traces["insertion"]
    s = result.settings
    m = result.metrics
    cases = m["peg_map"]
    t_end = float(tr["t_s"][-1])
    return [
        time_traces_plot(result.traces["collision"], columns=[
            ("F_resolver_word_lb", "F_rig_da_lb")], title="reach at the elbow at 90 deg: "
            "resolver words against the rig's D/A"),
        plot_peg_traces(tr["t_s"], tr["depth_in"], tr["fx_lb"], tr["fz_lb"], tr["my_lb_in"],
                        tr["phase"], title="the peg, its default case"),
        plot_insertion_frames(tr["t_s"], tr["depth_in"], tr["tip_x_in"], tr["tilt_rad"],
                              m["peg_diameter_in"], m["hole_diameter_in"], m["chamfer_in"],
                              np.linspace(0.0, t_end, int(s["frames"]))),
        plot_success_map([c["angle_error_rad"] for c in cases],
                         [c["friction"] for c in cases], [c["outcome"] for c in cases],
                         m["clearance_ratio"],
                         title=f"the peg: {len(cases)} cases beside Whitney's boundary"),
    ]


POPEYE_FINE_MOTION = Experiment(
    name="popeye-fine-report", run=run_popeye_fine_motion,
    description="POPEYE fine motion for the report: the hand's collision table beside the "
                "rig's, one peg insertion's force traces, phases and frames, a small "
                "success map beside Whitney's wedging boundary",
    settings=(
        Setting("collision_directions", "reach,lift,turn", "", "hand directions of the "
                "collision table (a comma list)", kind="str"),
        Setting("collision_duration_s", 1.0, "s", "each collision's simulated time",
                low=0.15, high=10.0),
        Setting("peg_duration_s", 3.0, "s", "each insertion's longest run (the insertion "
                "or a stall ends it sooner)", low=0.05, high=10.0),
        Setting("map_tilts_rad", "0.005,0.04", "rad", "the map's start tilts (a comma "
                "list)", kind="str"),
        Setting("map_frictions", "0.2,0.6", "", "the map's friction coefficients (a "
                "comma list)", kind="str"),
        Setting("frames", 6, "", "frames in the strip of the insertion", kind="int",
                low=2, high=20)),
    group=GROUP,
    table=TableLayout(records={"collisions": Records(keys=("case", "direction", "command",
                                                           "accommodation")),
                               "peg_map": Records(keys=("angle_error_rad", "friction"),
                                                  facts=("whitney_wedging_predicted",
                                                         "whitney_jamming_predicted"))}),
    nullable_metrics=("collisions", "peg_map", "peg_insertion_time_s"),
    figures=_figures,
    captions=(
        "The hand driven into a rigid surface along its reach at the elbow at 90 deg, "
        "FEEL's law in hand coordinates: with the joints commanded in POPEYE's 16-bit "
        "resolver words the force settles on speed / gain with a small ripple (its "
        "size in the table); with the rig's 10-bit D/A (a count is about 5 lbf at the "
        "hand) it hunts between two counts.",
        "One insertion (the peg's default case): the tip's depth, the contact forces "
        "and the moment at the sensor; shaded the one-point (blue) and two-point (red) "
        "contact phases.",
        "The same insertion as a strip of frames (a section through the hole; the lateral "
        "scale exaggerated ten times so that the clearance shows).",
        "The success map (its size in the notes: small, to keep the report quick) over "
        "start tilt and friction, Whitney's wedging boundary theta = c / mu dashed: "
        "wedged cases lie beyond it (docs/popeye-fine-motion.md: every wedged case of "
        "the 1000-case map is one Whitney predicts)."),
)

EXPERIMENTS = (POPEYE_FINE_MOTION,)
