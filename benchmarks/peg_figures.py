"""The figures of docs/popeye-fine-motion.md: one insertion's traces and frames, and the
success maps of `hydroservo sweep popeye-peg` tables against Whitney's boundary.

    PYTHONPATH=src python -m benchmarks.peg_figures MAP.csv [MAP2.csv ...]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from hydroservo.analysis.whitney import (
    clearance_ratio,
    damper_two_point_speed_ratio,
    jamming_lambda,
    jamming_parallelogram,
)
from hydroservo.experiments import run_experiment
from hydroservo.plots.popeye_fine import (
    plot_insertion_frames,
    plot_jamming_diagram,
    plot_peg_traces,
    plot_success_map,
)
from hydroservo.sim.peg_contact import STALL_FRACTION

OUT = Path(__file__).resolve().parents[1] / "docs" / "popeye-fine-motion"


def outcome(row) -> str:
    if row["inserted"]:
        return "inserted"
    for name in ("wedged", "jammed", "missed"):
        if row[name]:
            return name
    return "not inserted (creeping)"


def damper_stall_boundary(table: pd.DataFrame, c: float):
    """The tilt above which the damper's two-point speed falls under the stall rule's
    fraction, per friction (the map's gains and compliance centre)."""
    row = table.iloc[0]
    gains = (row["gain_lateral_in_s_per_lb"], row["gain_axial_in_s_per_lb"],
             row["gain_angular_rad_s_per_lb_in"])
    D = row["hole_diameter_in"] if "hole_diameter_in" in table else 1.004
    lc = row["compliance_centre_in"] if "compliance_centre_in" in table else 4.0
    mu = np.geomspace(table["friction"].min() * 0.8, table["friction"].max() * 1.1, 200)
    theta = np.linspace(1e-4, 0.2, 4000)
    ratio = damper_two_point_speed_ratio(theta[None, :], c, D, mu[:, None], gains, lc)
    first = np.argmax(ratio < STALL_FRACTION, axis=1)
    return mu, theta[first], "damper: two-point speed under 5 % (ours)"


def boundary_table(table: pd.DataFrame, c: float) -> str:
    """Per friction: Whitney's wedging tilt c/mu against the map's largest tilt that went
    in and smallest that did not (markdown)."""
    lines = ["| mu | c/mu, rad | largest tilt in | smallest tilt not in | not in: "
             "wedged/jammed/other |", "|---|---|---|---|---|"]
    for mu, rows in table.groupby("friction"):
        ins = rows[rows["inserted"].astype(bool)]["angle_error_rad"]
        out = rows[~rows["inserted"].astype(bool)]
        wedged = int(out["wedged"].astype(bool).sum())
        jammed = int(out["jammed"].astype(bool).sum())
        lines.append(
            f"| {mu:.3g} | {c / mu:.3g} | {ins.max() if len(ins) else float('nan'):.3g} | "
            f"{out['angle_error_rad'].min() if len(out) else float('nan'):.3g} | "
            f"{wedged}/{jammed}/{len(out) - wedged - jammed} |")
    return "\n".join(lines)


def verdict_table(table: pd.DataFrame) -> str:
    """The simulated outcome against Whitney's two verdicts (markdown counts)."""
    names = [outcome(row) for _, row in table.iterrows()]
    sim = pd.Series(names, name="simulated")
    wedge = table["whitney_wedging_predicted"].astype(bool)
    jam = table["whitney_jamming_predicted"].astype(bool)
    theory = pd.Series(np.where(wedge & jam, "wedging and jamming", np.where(
        wedge, "wedging", np.where(jam, "jamming", "goes in"))), name="Whitney")
    counts = pd.crosstab(theory, sim)
    cols = list(counts.columns)
    lines = ["| Whitney predicts | " + " | ".join(cols) + " | total |",
             "|---|" + "---|" * (len(cols) + 1)]
    for name, row in counts.iterrows():
        lines.append(f"| {name} | " + " | ".join(str(int(v)) for v in row)
                     + f" | {int(row.sum())} |")
    return "\n".join(lines)


def main(maps: list[str]) -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for label, over in (("inserted", {}),
                        ("wedged", {"angle_error_rad": "0.03", "lateral_error_in": "0.0",
                                    "friction": "0.6"})):
        r = run_experiment("popeye-peg", overrides=over)
        tr = r.traces["insertion"]
        fig = plot_peg_traces(tr["t_s"], tr["depth_in"], tr["fx_lb"], tr["fz_lb"],
                              tr["my_lb_in"], tr["phase"], title=f"popeye-peg ({label}: "
                              f"{', '.join(f'{k}={v}' for k, v in over.items())})")
        fig.savefig(OUT / f"peg-traces-{label}.png", dpi=80)
        t_end = float(tr["t_s"][-1])
        s = r.settings
        fig = plot_insertion_frames(tr["t_s"], tr["depth_in"], tr["tip_x_in"], tr["tilt_rad"],
                                    s["peg_diameter_in"], s["hole_diameter_in"],
                                    s["chamfer_in"], np.linspace(0.0, t_end, 6))
        fig.savefig(OUT / f"peg-frames-{label}.png", dpi=80)
        print(label, {k: r.metrics[k] for k in ("inserted", "wedged", "jammed",
                                                "insertion_time_s", "peak_force_lb")})
    # The default case's diagram at its two-point depth, with the damper's wrench.
    r = run_experiment("popeye-peg")
    m, s = r.metrics, r.settings
    lam = jamming_lambda(m["whitney_two_point_depth_in"], s["friction"], s["peg_diameter_in"])
    fig = plot_jamming_diagram(jamming_parallelogram(lam, s["friction"]),
                               [m["whitney_fx_over_fz"]], [m["whitney_m_over_rfz"]],
                               ["FEEL's damper at l2 (default case)"],
                               title=f"jamming diagram, lam = {float(lam):.3g}, "
                               f"mu = {s['friction']:g}")
    fig.savefig(OUT / "jamming-diagram.png", dpi=80)
    for path in maps:
        table = pd.read_csv(path)
        c = float(clearance_ratio(table["peg_diameter_in"].iloc[0],
                                  table["hole_diameter_in"].iloc[0])) \
            if "peg_diameter_in" in table else float(clearance_ratio(1.0, 1.004))
        names = [outcome(row) for _, row in table.iterrows()]
        fig = plot_success_map(table["angle_error_rad"], table["friction"], names, c,
                               title=f"popeye-peg success map ({Path(path).stem})",
                               boundaries=[damper_stall_boundary(table, c)])
        stem = Path(path).stem.removeprefix("peg-map-")
        fig.savefig(OUT / f"peg-map-{stem}.png", dpi=80)
        agree = np.mean(np.asarray(table["wedged"], bool)
                        == np.asarray(table["whitney_wedging_predicted"], bool))
        print(Path(path).stem, dict(pd.Series(names).value_counts()),
              f"wedged == Whitney's wedging verdict in {agree:.0%} of cases")
        print(verdict_table(table))
        print(boundary_table(table, c))


if __name__ == "__main__":
    main(sys.argv[1:])
