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

OUT = Path(__file__).resolve().parents[1] / "docs" / "popeye-fine-motion"


def outcome(row) -> str:
    if row["inserted"]:
        return "inserted"
    for name in ("wedged", "jammed", "missed"):
        if row[name]:
            return name
    return "not inserted (creeping)"


def main(maps: list[str]) -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for label, over in (("turning", {"angle_error_rad": "0.02"}),
                        ("still", {"angle_error_rad": "0.05", "friction": "0.6",
                                   "angular_accommodation": "false", "duration_s": "3.0"})):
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
                               title=f"popeye-peg success map ({Path(path).stem})")
        fig.savefig(OUT / f"peg-map-{Path(path).stem}.png", dpi=80)
        agree = np.mean(np.asarray(table["wedged"], bool)
                        == np.asarray(table["whitney_wedging_predicted"], bool))
        print(Path(path).stem, dict(pd.Series(names).value_counts()),
              f"wedged == Whitney's wedging verdict in {agree:.0%} of cases")


if __name__ == "__main__":
    main(sys.argv[1:])
