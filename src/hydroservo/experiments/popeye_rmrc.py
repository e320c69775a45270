"""POPEYE under resolved motion rate control (``popeye-rmrc``, question 5): a straight-line
hand motion in hand coordinates, the computer's joint commands by the Jacobian's damped
least squares inverse integrated as FEEL integrates its rate, through the arm's servos in
the engine; what the words and the update rate cost, and what the update costs on the
PDP-9.

Numbers from :mod:`hydroservo.design.arm_rmrc`; reasoning in ``docs/popeye.md``.
"""

from __future__ import annotations

import math

import numpy as np

from ..arm import JOINTS, arm_from_settings
from ..design.arm_bandwidth import GAINS_AT, arm_servos
from ..design.arm_rmrc import (
    DampingRule,
    near_singularity_runs,
    rmrc_cycle_cost,
    rmrc_summary,
    run_rmrc,
    run_rmrc_closed,
)
from ..errors import SettingError
from ..model.arm_servos import require_linear_joints
from ..params import ParameterSet
from ..plots.popeye_arm import plot_rmrc_path
from ..progress import track
from .layout import Records, TableLayout
from .popeye import ARM_SETTINGS, GROUP
from .registry import Experiment, ExperimentResult, Setting
from .settings import ZETA

__all__ = ["POPEYE_RMRC", "EXPERIMENTS", "run_popeye_rmrc"]


def _rates(text: str) -> list[float]:
    try:
        rates = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        rates = []
    if not rates or any(not (1.0 <= r <= 1e5) for r in rates):
        raise SettingError(f"compare_rates_hz = {text!r}: a comma-separated list of update "
                           "rates, each 1 to 100000 updates/s")
    return rates


def run_popeye_rmrc(p: ParameterSet, settings: dict) -> ExperimentResult:
    """The line at the computer's rate and at lower ones, float and in FEEL's words."""
    require_linear_joints(p, "popeye-rmrc")
    s = settings
    arm = arm_from_settings(s)
    compare = _rates(s["compare_rates_hz"])
    q0 = np.radians([0.0, s["start_elevation_deg"], s["start_elbow_deg"], 0.0, 0.0, 0.0])
    d = [s["reach_in"], s["sweep_in"], s["lift_in"], 0.0, 0.0, 0.0]
    if math.hypot(*d[:3]) == 0.0:
        raise SettingError("reach_in, sweep_in, lift_in: all zero, no line to follow")
    servos = arm_servos(arm, p, s["zeta"], s["gains_at"])
    rule = DampingRule(s["dls_eps"], s["dls_max"], arm.upper_arm_in + arm.forearm_in)
    words = {"hand_lsb_in": s["hand_lsb_in"], "joint_lsb_rad": s["joint_lsb_rad"],
             "shftp": p.interface.shftp, "jinv_shift": s["jinv_shift"]}
    rates = list(dict.fromkeys([p.update_hz, *compare]))
    runs, rows = {}, []
    cases = [(r, qz, "open") for r in rates for qz in (False, True)]
    cases.insert(0, (p.update_hz, True, "closed"))
    for hz, quantized, loop in track(cases, "RMRC lines", len(cases), "run"):
        if loop == "closed":
            r = run_rmrc_closed(arm, servos, q0, d, s["move_s"], hz, rule, s["settle_s"],
                                s["tail_s"], **words)
        else:
            r = run_rmrc(arm, servos, q0, d, s["move_s"], hz, rule, quantized,
                         s["settle_s"], s["tail_s"], **words)
        label = f"{hz:g}/s {'words' if quantized else 'float'} {loop}"
        runs[label] = r
        rows.append(rmrc_summary(r, update_hz=hz,
                                 arithmetic="words" if quantized else "float", loop=loop))
    main_f = runs[f"{p.update_hz:g}/s float open"]
    main_q = runs[f"{p.update_hz:g}/s words open"]
    closed = runs[f"{p.update_hz:g}/s words closed"]
    singular = near_singularity_runs(arm, servos, s["singular_start_elbow_deg"],
                                     s["singular_end_radius_in"], s["move_s"], p.update_hz,
                                     rule, s["settle_s"], s["tail_s"], words)
    peak = np.max(np.abs(main_q["rate_rad_s"]), axis=0)
    pdp9 = rmrc_cycle_cost(len(JOINTS), s["pdp9_instruction_us"], s["pdp9_multiply_us"],
                           s["pdp9_divide_us"], s["pdp9_adc_us"])
    fast = rmrc_cycle_cost(len(JOINTS), s["fast_instruction_us"], s["fast_multiply_us"],
                           s["fast_multiply_us"], s["fast_adc_us"])
    parts = pdp9.pop("parts")
    fast.pop("parts")
    row_of = {(r["update_hz"], r["arithmetic"], r["loop"]): r for r in rows}
    m = {
        "path_error_max_in": row_of[(p.update_hz, "words", "closed")]["path_error_max_in"],
        "path_error_rms_in": row_of[(p.update_hz, "words", "closed")]["path_error_rms_in"],
        "open_path_error_max_in": row_of[(p.update_hz, "words", "open")][
            "path_error_max_in"],
        "open_path_error_rms_in": row_of[(p.update_hz, "words", "open")][
            "path_error_rms_in"],
        "near_singularity": singular,
        "float_path_error_max_in": row_of[(p.update_hz, "float", "open")][
            "path_error_max_in"],
        "float_path_error_rms_in": row_of[(p.update_hz, "float", "open")][
            "path_error_rms_in"],
        "update_hz": p.update_hz, "line_length_in": float(math.hypot(*d[:3])),
        "runs": rows,
        "joints": [{"joint": j, "peak_rate_rad_s": float(peak[k]),
                    "rated_speed_rad_s": arm.rated_speed_rad_s,
                    "within_rated": bool(peak[k] <= arm.rated_speed_rad_s)}
                   for k, j in enumerate(JOINTS)],
        "damping_max": main_f["commands"].damping_max,
        "sigma_min": main_f["commands"].sigma_min,
        "integrator_saturated": any(r["integrator_saturated"] for r in rows),
        "pdp9_cycle": pdp9, "pdp9_parts": parts, "pdp9_cycle_us": pdp9["cycle_us"],
        "pdp9_max_update_hz": pdp9["max_update_hz"],
        "pdp9_meets_update_rate": bool(pdp9["max_update_hz"] >= p.update_hz),
        "fast_cycle_us": fast["cycle_us"], "fast_max_update_hz": fast["max_update_hz"],
    }
    t = main_q["t"]
    traces = {"path": {"t_s": t, "words_error_in": main_q["error_in"],
                       "float_error_in": main_f["error_in"][:len(t)],
                       "closed_error_in": closed["error_in"][:len(t)]}}
    sd = {(r["damping"], r["loop"]): r for r in singular}
    notes = [
        f"A straight line of {m['line_length_in']:.3g} in (reach {d[0]:g}, sweep {d[1]:g}, "
        f"lift {d[2]:g} in, in the hand frame at the start: reach along the forearm, sweep "
        "to the side, lift along the hand's z), orientation held, a quintic profile over "
        f"{s['move_s']:g} s, from elevation {s['start_elevation_deg']:g} deg, elbow "
        f"{s['start_elbow_deg']:g} deg. The joint commands drive the six servos and the "
        "arm's dynamics with gravity through the engine. Closed (the headline figures): the "
        "computer reads the resolvers (each joint's angle as a 16-bit word) at every "
        "update and takes the Jacobian there, in the engine's hand controller; open (the "
        "runs' table): the Jacobian at the computer's own command.",
        f"Closed through the arm the path error is {m['path_error_max_in']:.3g} in at "
        f"most, open {m['open_path_error_max_in']:.3g} in: the error is the servos' "
        "following error, which a Jacobian at the arm's angles does not correct (the "
        "rate is still integrated into the command; the resolvers' angles trail it).",
        f"Near the straight elbow's singularity (a radial line from the elbow at "
        f"{s['singular_start_elbow_deg']:g} deg to {s['singular_end_radius_in']:g} in "
        f"from the shoulder, closed): damped, the smallest scaled singular value "
        f"{sd[('damped', 'closed')]['sigma_min']:.3g}, the elbow's peak rate "
        f"{sd[('damped', 'closed')]['peak_elbow_rate_rad_s']:.3g} rad/s, the end "
        f"{sd[('damped', 'closed')]['end_error_in']:.3g} in short; undamped "
        f"{sd[('undamped', 'closed')]['sigma_min']:.3g}, "
        f"{sd[('undamped', 'closed')]['peak_elbow_rate_rad_s']:.3g} rad/s, "
        f"{sd[('undamped', 'closed')]['end_error_in']:.3g} in (damping trades the end "
        "for bounded rates).",
        "Path error: the wrist point's distance from the line through its position at "
        "the motion's start (after the servos' droop settled), over the motion and the "
        "tail; command_path_error_max_in is the commands' own kinematics (the computer's "
        "side alone: integration and words).",
        f"Damped least squares (Nakamura-Hanafusa): no damping while the scaled "
        f"Jacobian's smallest singular value is >= {s['dls_eps']:g} (translation rows / "
        f"{rule.length_in:g} in), else l_max^2 (1 - (s/eps)^2), l_max {s['dls_max']:g}. "
        f"On this line the smallest was {m['sigma_min']:.3g}, the largest damping "
        f"{m['damping_max']:.3g}.",
        f"The PDP-9 (FEEL's timing): an update of six joints is about "
        f"{pdp9['instructions']} instructions, {pdp9['multiplies']} multiplies, "
        f"{pdp9['divides']} divides: {pdp9['cycle_us'] / 1e3:.3g} ms, "
        f"{pdp9['max_update_hz']:.3g} updates/s at most "
        + ("(meets " if m["pdp9_meets_update_rate"] else "(far below ")
        + f"the {p.update_hz:g}/s of the runs). Estimated counts, not run on SIMH. A "
        f"faster computer (assumed timing: {s['fast_instruction_us']:g} us an "
        f"instruction, {s['fast_multiply_us']:g} us a multiply): "
        f"{fast['cycle_us']:.4g} us, {fast['max_update_hz']:.4g} updates/s.",
    ]
    if m["integrator_saturated"]:
        notes.append("An 18-bit integrator saturated (it spans +-2**17 / 2**SHFTP counts "
                     "from the start pose): that run's line is not the arm's.")
    return ExperimentResult(metrics=m, traces=traces, notes=notes)


def _figures(result: ExperimentResult):
    tr = result.traces["path"]
    runs = [r for r in result.metrics["runs"] if r["loop"] == "open"]
    rates = sorted({r["update_hz"] for r in runs}, reverse=True)
    by = {(r["update_hz"], r["arithmetic"]): r["path_error_max_in"] for r in runs}
    cmd = {(r["update_hz"], r["arithmetic"]): r["command_path_error_max_in"] for r in runs}
    errors = {"arm, words": [by[(h, "words")] for h in rates],
              "arm, float": [by[(h, "float")] for h in rates],
              "commands, words": [cmd[(h, "words")] for h in rates],
              "commands, float": [cmd[(h, "float")] for h in rates]}
    hz = result.metrics["update_hz"]
    return [plot_rmrc_path(tr["t_s"], {f"{hz:g}/s, words, J at resolvers":
                                       tr["closed_error_in"],
                                       f"{hz:g}/s, words": tr["words_error_in"],
                                       f"{hz:g}/s, float": tr["float_error_in"]},
                           rates, errors)]


POPEYE_RMRC = Experiment(
    name="popeye-rmrc", run=run_popeye_rmrc,
    description="POPEYE: resolved motion rate control of a straight hand line, damped "
                "least squares, integrated in FEEL's words, through the arm's servos; "
                "path error against words and update rate; the PDP-9's cost",
    settings=(*ARM_SETTINGS, ZETA,
              Setting("gains_at", "free", "", "where each joint's gains are designed (as "
                      "popeye-bandwidth)", kind="str", choices=GAINS_AT),
              Setting("start_elevation_deg", 0.0, "deg", "shoulder elevation at the start",
                      low=-60.0, high=60.0),
              Setting("start_elbow_deg", 90.0, "deg", "elbow at the start", low=0.0,
                      high=135.0),
              Setting("reach_in", 1.0, "inch", "the line along the hand's reach", low=-10.0,
                      high=10.0),
              Setting("sweep_in", 1.0, "inch", "the line along the hand's sweep", low=-10.0,
                      high=10.0),
              Setting("lift_in", 1.0, "inch", "the line along the hand's lift", low=-10.0,
                      high=10.0),
              Setting("move_s", 2.0, "s", "the line's duration (quintic profile)",
                      low=0.05, high=60.0),
              Setting("settle_s", 0.5, "s", "hold before the line (the droop settles)",
                      low=0.0, high=10.0),
              Setting("tail_s", 0.3, "s", "run on after the line", low=0.0, high=10.0),
              Setting("compare_rates_hz", "2000,1000,500,200,100", "1/s", "update rates "
                      "to compare with the computer's (comma-separated)", kind="str"),
              Setting("singular_start_elbow_deg", 8.0, "deg", "the near-singular line's "
                      "start: the elbow almost straight", low=0.5, high=60.0),
              Setting("singular_end_radius_in", 35.99, "inch", "the near-singular line "
                      "ends this far from the shoulder (the reach is 36 in)", low=1.0,
                      high=100.0),
              Setting("dls_eps", 0.05, "", "smallest scaled singular value without damping",
                      low=1e-6, high=10.0),
              Setting("dls_max", 0.05, "", "damping at a singularity", low=0.0, high=10.0),
              Setting("hand_lsb_in", 0.0035, "inch", "a hand word's LSB, translations (the "
                      "resolver's LSB at the wrist point in azimuth, Table 2-1)",
                      low=1e-7, high=1.0),
              Setting("joint_lsb_rad", 2 * math.pi / 2 ** 16, "rad", "a joint command's LSB "
                      "(16-bit resolver: 0.0035 in at 36 in)", low=1e-9, high=0.1),
              Setting("jinv_shift", 10, "", "binary point of the inverse Jacobian's words",
                      kind="int", low=0, high=17),
              Setting("pdp9_instruction_us", 1.85, "us", "PDP-9 mean instruction (FEEL's "
                      "mix, docs/feel2.md)", low=1e-6, high=100.0),
              Setting("pdp9_multiply_us", 10.0, "us", "PDP-9 EAE multiply", low=0.0,
                      high=1000.0),
              Setting("pdp9_divide_us", 12.0, "us", "PDP-9 EAE divide", low=0.0,
                      high=1000.0),
              Setting("pdp9_adc_us", 20.0, "us", "an A/D conversion", low=0.0, high=1000.0),
              Setting("fast_instruction_us", 0.3, "us", "a faster computer's instruction "
                      "(assumed)", low=1e-6, high=100.0),
              Setting("fast_multiply_us", 1.0, "us", "a faster computer's multiply and "
                      "divide (assumed)", low=0.0, high=1000.0),
              Setting("fast_adc_us", 10.0, "us", "a faster computer's A/D conversion "
                      "(assumed)", low=0.0, high=1000.0)),
    group=GROUP,
    table=TableLayout(records={"runs": Records(keys=("update_hz", "arithmetic", "loop")),
                               "near_singularity": Records(keys=("damping", "loop")),
                               "joints": Records(keys=("joint",)),
                               "pdp9_parts": Records(keys=("part",))}),
    figures=_figures,
    captions=("The wrist point's distance from the straight line under RMRC, through the "
              "arm's servos, in FEEL's words and in float (above); the largest against the "
              "update rate, of the arm and of the commands alone (below).",))

EXPERIMENTS = (POPEYE_RMRC,)
