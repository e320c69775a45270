"""Figures of the POPEYE arm: each joint's servo from the table (wH, zH) and the table's
checks, the arm at its poses in 3-D, the gains per joint with their spread over the
workspace and the coupled arm's poles, the stiffness and droop at the wrist point against
Table 2-1, and the gross-motion task's traces. The drawing functions take arrays; the
``plot_popeye_*`` functions read them from an experiment's result."""

from __future__ import annotations

import numpy as np

from .canvas import Result, new_figure

__all__ = ["plot_joint_servos", "plot_sizing_checks", "plot_arm_poses", "plot_joint_gains",
           "plot_coupled_poles", "plot_hand_stiffness", "plot_task_traces",
           "plot_popeye_sizing", "plot_popeye_gains", "plot_popeye_stiffness",
           "plot_popeye_task"]


def _short(joint: str) -> str:
    """A joint's name on two lines (the axis labels of six joints fit then)."""
    return joint.replace("_", "\n")


def plot_joint_servos(joints, wH, zH, zH_other=None, other_label="other reading"):
    """Each joint's hydraulic resonance wH (log) and damping zH (zH = 1 dashed: above it
    the hydraulic poles are real)."""
    fig = new_figure(figsize=(8, 5.5), layout="constrained")
    ax_w, ax_z = fig.subplots(2, 1, sharex=True)
    x = np.arange(len(joints))
    ax_w.bar(x, wH, color="tab:blue")
    ax_w.set_yscale("log")
    ax_w.set_ylabel("wH, rad/s")
    ax_w.set_title("Each joint's servo sized from Table 2-1: hydraulic resonance and damping")
    width = 0.38 if zH_other is not None else 0.7
    ax_z.bar(x - (width / 2 if zH_other is not None else 0), zH, width,
             color="tab:blue", label="zH (as sized)")
    if zH_other is not None:
        ax_z.bar(x + width / 2, zH_other, width, color="tab:orange", label=f"zH, {other_label}")
    ax_z.axhline(1.0, color="k", ls="--", lw=1, label="zH = 1 (no resonance above)")
    ax_z.set_ylabel("zH")
    ax_z.set_xticks(x, [_short(j) for j in joints], fontsize=8)
    ax_z.legend(fontsize=8)
    return fig


def plot_sizing_checks(labels, value, expected, ok):
    """The table's consistency checks: each check's value over its reference, green where
    it holds."""
    value, expected = np.asarray(value, float), np.asarray(expected, float)
    ratio = value / expected
    fig = new_figure(figsize=(8, 0.45 * len(labels) + 1.4), layout="constrained")
    ax = fig.subplots()
    y = np.arange(len(labels))[::-1]
    ax.barh(y, ratio, color=["tab:green" if k else "tab:red" for k in ok])
    ax.axvline(1.0, color="k", lw=1)
    for yy, r, v, e in zip(y, ratio, value, expected, strict=True):
        ax.text(r, yy, f"  {v:.4g} / {e:.4g}", va="center", fontsize=8)
    ax.set_yticks(y, labels, fontsize=8)
    ax.set_xlim(0, max(1.3, float(ratio.max()) * 1.35))
    ax.set_xlabel("value / reference (green: the check holds)")
    ax.set_title("Table 2-1's consistency checks")
    return fig


def plot_arm_poses(poses, reach_in=None):
    """The arm at its poses in 3-D: ``poses`` maps a name to ``(x, y, z)`` arrays of the
    joint origins then the wrist point, inches."""
    fig = new_figure(figsize=(8, 6), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    lim = 0.0
    for (name, (x, y, z)), colour in zip(poses.items(), ("tab:blue", "tab:orange",
                                                         "tab:green", "tab:red"),
                                         strict=False):
        ax.plot(x, y, z, "-o", color=colour, lw=3, ms=4, label=name)
        ax.scatter([x[-1]], [y[-1]], [z[-1]], color=colour, marker="*", s=120)
        lim = max(lim, float(np.max(np.abs([x, y, z]))))
    lim = 1.1 * (reach_in or lim)
    # the shoulder azimuth's axis (vertical, through the base), for the eye's reference
    ax.plot([0, 0], [0, 0], [-lim / 2, lim / 2], "k:", lw=1, label="azimuth axis")
    ax.set_xlim(-lim / 4, lim)
    ax.set_ylim(-lim / 2, lim / 2)
    ax.set_zlim(-lim / 2, lim / 2)
    ax.set_box_aspect((1.25, 1, 1))
    ax.set_xlabel("x, in")
    ax.set_ylabel("y, in")
    ax.set_zlabel("z (up), in")
    ax.view_init(elev=20, azim=-60)
    ax.set_title("The arm at its poses (joint origins, the wrist point starred)")
    ax.legend(fontsize=8, loc="upper left")
    return fig


def plot_joint_gains(joints, TG, TG_lo, TG_hi, PG, PG_lo, PG_hi):
    """TG and PG per joint at the design pose (dots), and at the joint's smallest and
    largest inertia over the workspace (the bar between)."""
    fig = new_figure(figsize=(8, 5.5), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    x = np.arange(len(joints))
    for ax, g, lo, hi, name, unit in ((axes[0], TG, TG_lo, TG_hi, "TG", "mA s/rad"),
                                      (axes[1], PG, PG_lo, PG_hi, "PG", "mA/rad")):
        g, lo, hi = (np.asarray(v, float) for v in (g, lo, hi))
        low, high = np.minimum(lo, hi), np.maximum(lo, hi)
        ax.vlines(x, low, high, color="tab:gray", lw=6, alpha=0.5,
                  label="over the workspace (I_min to I_max)")
        ax.plot(x, g, "o", color="tab:blue", label="at the design pose (M_ii, extended)")
        ax.set_yscale("log")
        ax.set_ylabel(f"{name}, {unit}")
    axes[0].set_title("Gains per joint, the thesis's rules at each joint's own inertia")
    axes[0].legend(fontsize=8, loc="lower right")
    axes[1].set_xticks(x, [_short(j) for j in joints], fontsize=8)
    return fig


def plot_coupled_poles(poles):
    """The coupled arm's poles, ``poles`` mapping a case to its complex poles; the
    right half-plane shaded."""
    fig = new_figure(figsize=(8, 5.5), layout="constrained")
    axes = fig.subplots(1, 2)
    markers = ("o", "x", "+", "s")
    for ax in axes:
        for (name, p), mk in zip(poles.items(), markers, strict=False):
            p = np.asarray(p, complex)
            ax.plot(p.real, p.imag, mk, ms=6, mfc="none", label=name)
        ax.axvspan(0, 1e6, color="tab:red", alpha=0.08, lw=0)
        ax.axvline(0, color="k", lw=0.8)
        ax.set_xlabel("real part, rad/s")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("imaginary part, rad/s")
    everything = np.concatenate([np.asarray(p, complex) for p in poles.values()])
    right = max(60.0, float(everything.real.max()) * 1.2)
    axes[0].set_xlim(-3000, right)
    axes[0].set_ylim(-3000, 3000)
    axes[1].set_xlim(-60, right)
    axes[1].set_ylim(0, 800)
    axes[0].set_title("the coupled arm's poles", fontsize=10)
    axes[1].set_title("near the imaginary axis (shaded: unstable)", fontsize=10)
    axes[0].legend(fontsize=7, loc="lower left")
    return fig


def plot_hand_stiffness(poses, values, goals, droop_in, droop_goal_in):
    """The servos' vertical stiffness at the wrist point per pose (``values`` maps a kind
    to one figure per pose, lb/in) against the table's goal, and the droop against its."""
    fig = new_figure(figsize=(9, 4.5), layout="constrained")
    ax, ax_d = fig.subplots(1, 2, width_ratios=(2.2, 1))
    x = np.arange(len(poses))
    width = 0.8 / len(values)
    for k, (kind, v) in enumerate(values.items()):
        ax.bar(x + (k - (len(values) - 1) / 2) * width, v, width, label=kind)
    for xx, goal in zip(x, goals, strict=True):
        ax.hlines(goal, xx - 0.45, xx + 0.45, color="k", lw=2)
        ax.text(xx, goal * 1.1, f"Table 2-1: {goal:g}", ha="center", fontsize=8)
    ax.set_yscale("log")
    ax.set_xticks(x, poses)
    ax.set_ylabel("vertical stiffness at the wrist point, lb/in")
    ax.set_ylim(top=max(goals) * 8)
    ax.legend(fontsize=8, loc="upper center", ncols=len(values))
    ax.set_title("servo stiffness (bars) against the table (lines)")
    ax_d.bar([0, 1], [droop_in, droop_goal_in], color=["tab:blue", "k"])
    ax_d.set_yscale("log")
    ax_d.set_xticks([0, 1], ["servos,\nextended", "Table 2-1"])
    ax_d.set_ylabel("droop under the arm's weight, in")
    for xx, v in ((0, droop_in), (1, droop_goal_in)):
        ax_d.text(xx, v * 1.15, f"{v:.3g}", ha="center", fontsize=8)
    ax_d.set_ylim(droop_goal_in / 3, droop_in * 4)
    ax_d.set_title("droop")
    return fig


def plot_task_traces(t, angle, torque, pressure, goal_s, target_deg, tolerance_deg,
                     rated_torque, supply_psi, task_times=None):
    """The elevation's angle, torque and load pressure, one line per run (``angle`` etc.
    map a run's name to its trace), against the goal time, the tolerance band, the rated
    torque and the supply."""
    fig = new_figure(figsize=(8, 7.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for ax, traces in zip(axes, (angle, torque, pressure), strict=True):
        for name, y in traces.items():
            # the step (far beyond the limits) thin and under the others
            thin = name == "step"
            ax.plot(t, y, label=name, ls=":" if "command" in name else "-",
                    lw=0.7 if thin else 1.6, alpha=0.6 if thin else 1.0,
                    zorder=1 if thin else 3)
        ax.axvline(goal_s, color="k", ls="--", lw=1, label=f"Table 2-1: {goal_s:g} s")
        ax.grid(alpha=0.3)
    axes[0].axhspan(target_deg - tolerance_deg, target_deg + tolerance_deg,
                    color="tab:green", alpha=0.2, label=f"±{tolerance_deg:g} deg")
    for name, when in (task_times or {}).items():
        if when is not None:
            axes[0].plot([when], [target_deg], "v", ms=8,
                         label=f"{name} within from {when:.3g} s")
    axes[0].set_ylabel("elevation, deg")
    for sign in (1, -1):
        axes[1].axhline(sign * rated_torque, color="tab:red", ls="--", lw=1,
                        label="rated torque" if sign > 0 else None)
        axes[2].axhline(sign * supply_psi, color="tab:red", ls="--", lw=1,
                        label="supply" if sign > 0 else None)
    # a run far beyond the limits (an unstable one) would flatten the others: the axes
    # stop at 3 times the limit and the title says how far the clipped run went
    for ax, traces, limit, unit in ((axes[1], torque, rated_torque, "lb in"),
                                    (axes[2], pressure, supply_psi, "psi")):
        peak = max(float(np.max(np.abs(y))) for y in traces.values())
        if peak > 3 * limit:
            ax.set_ylim(-3 * limit, 3 * limit)
            worst = max(traces, key=lambda k: float(np.max(np.abs(traces[k]))))
            ax.set_title(f"clipped at 3x the limit: {worst} peaks at {peak:,.0f} {unit}",
                         fontsize=8)
    axes[1].set_ylabel("elevation torque, lb in")
    axes[2].set_ylabel("load pressure dP, psi")
    axes[2].set_xlabel("time, s")
    for ax in axes:
        ax.legend(fontsize=7, loc="best")
    axes[0].set_title("The 90 deg elevation sweep, extended and unloaded, with gravity")
    return fig


# ------------------------------------------------------------- from the experiments' results

def plot_popeye_sizing(result: Result):
    """The joints' wH and zH, the table's checks, the arm at its poses."""
    m, tr = result.metrics, result.traces
    rows = m["rows"]
    joints = [r["joint"] for r in rows]
    other = "no-load-flow" if m["leakage_reading"] == "rated-flow" else "rated-flow"
    f1 = plot_joint_servos(joints, [r["wH"] for r in rows], [r["zH"] for r in rows],
                           [r["zH_other_reading"] for r in rows], f"'{other}' reading")
    checks = m["checks"]
    f2 = plot_sizing_checks([c["check"] for c in checks], [c["value"] for c in checks],
                            [c["expected"] for c in checks], [c["ok"] for c in checks])
    poses = {name.removeprefix("pose_").replace("_", " "): (c["x_in"], c["y_in"], c["z_in"])
             for name, c in tr.items() if name.startswith("pose_")}
    return [f1, f2, plot_arm_poses(poses, m["reach_max_in"])]


def plot_popeye_gains(result: Result):
    """The gains per joint with their spread, the coupled arm's poles."""
    m, tr = result.metrics, result.traces
    rows = m["rows"]
    f1 = plot_joint_gains([r["joint"] for r in rows],
                          *([r[k] for r in rows] for k in ("TG", "TG_at_I_min", "TG_at_I_max",
                                                           "PG", "PG_at_I_min",
                                                           "PG_at_I_max")))
    c = tr["coupled_poles"]
    cases = {"designed at M_ii": "M_ii", "designed at I_free": "I_free",
             f"the rig's TG {m['rig_TG']:g}, PG {m['rig_PG']:g}": "rig"}
    poles = {words: np.asarray(c[f"{key}_real"]) + 1j * np.asarray(c[f"{key}_imag"])
             for words, key in cases.items()}
    return [f1, plot_coupled_poles(poles)]


def plot_popeye_stiffness(result: Result):
    """The wrist point's vertical stiffness per pose and the droop, against the table."""
    m = result.metrics
    poses = m["poses"]
    kinds = {"static": "static_z_lb_per_in", "oil column": "oil_column_z_lb_per_in",
             "least dynamic": "dynamic_min_z_lb_per_in"}
    values = {k: [np.nan if p[key] is None else p[key] for p in poses]
              for k, key in kinds.items()}
    return [plot_hand_stiffness([p["pose"].replace("_", " ") for p in poses], values,
                                [p["goal_lb_per_in"] for p in poses],
                                m["droop_extended_in"], m["droop_goal_in"])]


def plot_popeye_task(result: Result):
    """The elevation sweep's angle, torque and pressure, step and planned."""
    m, tr = result.metrics, result.traces["sweep"]
    angle = {"step": tr["step_deg"], "planned": tr["planned_deg"],
             "planned command": tr["planned_command_deg"]}
    torque = {"step": tr["step_torque_lb_in"], "planned": tr["planned_torque_lb_in"]}
    pressure = {"step": tr["step_dP_psi"], "planned": tr["planned_dP_psi"]}
    return [plot_task_traces(tr["t_s"], angle, torque, pressure, m["goal_s"],
                             m["target_deg"], m["tolerance_deg"], m["rated_torque_lb_in"],
                             m["supply_psi"], {"step": m["step_task_time_s"],
                                               "planned": m["task_time_s"]})]
