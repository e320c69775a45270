"""All loops in software: stability and bandwidth against the update rate,
``software-loop-stability`` (the sibling, for FEEL2's loops, of FEEL's update-rate study
in :mod:`.digital_rig`).

Numbers from :mod:`hydroservo.analysis.sampled`; reasoning in ``docs/feel2.md``.
"""

from __future__ import annotations

import math

from ..analysis import sampled
from ..errors import SettingError
from ..params import ParameterSet
from ..plots import digital as digital_plots
from ..progress import track
from .layout import SHARED_LABELS, TableLayout
from .registry import Experiment, ExperimentResult, Setting
from .settings import UPDATE_RATES, number_list

__all__ = ["GROUP", "RATE_RANGE_HZ", "run_software_loop_stability",
           "SOFTWARE_LOOP_STABILITY", "EXPERIMENTS"]

GROUP = "digital computer"

#: The update rates the experiment accepts (the engine steps every update).
RATE_RANGE_HZ = (10.0, 20000.0)


def run_software_loop_stability(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Largest stable PG and TG factors and the bandwidth of the all-software servo against
    the update rate, by sampled analysis and through the engine; the analog loops'
    for comparison; the update rate that matches the analog bandwidth."""
    rates = [float(v) for v in number_list(settings["update_rates"], "update_rates",
                                           "update rates in Hz")]
    bad = [r for r in rates if not RATE_RANGE_HZ[0] <= r <= RATE_RANGE_HZ[1]]
    if bad:
        raise SettingError(f"setting 'update_rates': {bad[0]:g} Hz is outside "
                           f"{RATE_RANGE_HZ[0]:g} .. {RATE_RANGE_HZ[1]:g} updates/s")
    bw_analog = sampled.analog_bandwidth_hz(p)
    rows = {k: [] for k in ("pg_sampled", "tg_sampled", "pg_engine", "tg_engine", "bw")}
    for hz in track(rates, "update rates", len(rates), unit="rate"):
        rows["pg_sampled"].append(sampled.software_max_stable_scale(p, hz, "PG"))
        rows["tg_sampled"].append(sampled.software_max_stable_scale(p, hz, "TG"))
        rows["pg_engine"].append(sampled.software_max_stable_scale_engine(p, hz, "PG"))
        rows["tg_engine"].append(sampled.software_max_stable_scale_engine(p, hz, "TG"))
        rows["bw"].append(sampled.discrete_bandwidth_hz(sampled.software_loop_closed(p, hz)))
    tol = settings["match_tolerance"]
    need = sampled.update_rate_for_bandwidth(p, bw_analog, tol)
    m = {
        "update_rates_hz": rates,
        "pg_factor_sampled": rows["pg_sampled"], "pg_factor_engine": rows["pg_engine"],
        "tg_factor_sampled": rows["tg_sampled"], "tg_factor_engine": rows["tg_engine"],
        "bandwidth_software_hz": rows["bw"],
        "bandwidth_analog_hz": bw_analog,
        "pg_factor_analog": sampled.analog_max_stable_scale(p, "PG"),
        "tg_factor_analog": sampled.analog_max_stable_scale(p, "TG"),
        "update_rate_to_match_analog_hz": None if math.isnan(need) else need,
    }
    notes = [
        "The servo with every loop in software (FEEL2, docs/feel2.md): the plant with no "
        "analog loops under a zero-order hold of the valve current; PG on the sampled angle, "
        "the tach lag and the lead/lag on the sampled rate, discretised by Tustin's rule "
        "(bilinear, no prewarping) as FEEL2 computes them; the valve word written at the "
        "update that read the samples. Free motion.",
        "Factors: the largest multiple of the set's PG (TG held) and of its TG (PG held) "
        "that keeps the loop stable. Sampled: spectral radius 1 (exact discretisation, no "
        "quantisation, bisection). Engine: FEEL2 in the compiled loop with 18-bit words and "
        "quantised A/Ds, kicked 5 mrad from its command, over factors 1 to 16 in steps of "
        "x1.12 (the last stable one); above about 1100 updates/s the PDP-9 cannot run the "
        "loops, and the engine runs them as on a machine fast enough. Analog: the same loops "
        "continuous.",
        f"Bandwidth (-3 dB of th/thc): analog {bw_analog:.4g} Hz; the software servo's "
        + ", ".join(f"{b:.4g} Hz at {r:g}" for r, b in zip(rates, rows["bw"], strict=True))
        + " updates/s. "
        + (f"It matches the analog bandwidth within {100 * tol:g} % from "
           f"{need:.4g} updates/s up." if not math.isnan(need) else
           f"It does not come within {100 * tol:g} % of the analog bandwidth by 5000 "
           "updates/s."),
    ]
    return ExperimentResult(metrics=m, notes=notes)


#: The headings of the software loops' stability against update rate.
_SOFTWARE_LOOP_LABELS = {
    **SHARED_LABELS,
    "bandwidth_analog_hz": ("bandwidth, analog loops", "Hz"),
    "pg_factor_analog": ("largest stable PG, analog loops", "× PG"),
    "tg_factor_analog": ("largest stable TG, analog loops", "× TG"),
    "update_rate_to_match_analog_hz": ("update rate whose bandwidth matches the analog",
                                       "updates/s"),
    "pg_factor_sampled": ("largest stable PG, sampled analysis", "× PG"),
    "pg_factor_engine": ("largest stable PG, through the engine", "× PG"),
    "tg_factor_sampled": ("largest stable TG, sampled analysis", "× TG"),
    "tg_factor_engine": ("largest stable TG, through the engine", "× TG"),
    "bandwidth_software_hz": ("bandwidth, loops in software", "Hz")}
SOFTWARE_LOOP_STABILITY = Experiment(
    name="software-loop-stability", run=run_software_loop_stability,
    description="All loops in software (FEEL2): largest stable PG and TG and the bandwidth "
                "against the update rate, sampled-data and through the engine",
    settings=(
        UPDATE_RATES,
        Setting("match_tolerance", 0.05, "", "how close the bandwidth must come to the "
                "analog loops' (a share)", low=0.001, high=0.5),
    ),
    nullable_metrics=("update_rate_to_match_analog_hz", "*_factor_engine"),
    group=GROUP,
    table=TableLayout(labels=_SOFTWARE_LOOP_LABELS, index="update_rates_hz"),
    figures=digital_plots.plot_software_loop_stability,
    captions=(
        "All loops in software (FEEL2): the largest stable multiple of PG and of TG "
        "against the update rate, by sampled analysis and through the engine, the "
        "analog loops' dotted (top); the bandwidth against the update rate, the analog "
        "loops' dotted, and the rate from which it matches them (bottom).",))

#: This module's experiments, in the order of ``hydroservo list`` and of the report.
EXPERIMENTS = (SOFTWARE_LOOP_STABILITY,)
