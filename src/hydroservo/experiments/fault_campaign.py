"""The computer in charge, and what happens when it fails: ``fault-campaign``.

Numbers from :func:`hydroservo.analysis.faults.run_fault_campaign` (one batch through the
engine); this module declares the settings, names the metrics and writes the notes.
Reasoning in ``docs/safety.md``.
"""

from __future__ import annotations

from ..analysis.faults import run_fault_campaign
from ..errors import SettingError
from ..params import ParameterSet
from ..plots import faults as fault_plots
from ..sim.campaign import CampaignSetup, campaign_protection
from .layout import SHARED_LABELS, Records, TableLayout
from .registry import Experiment, ExperimentResult, Setting

__all__ = ["GROUP", "FAULT_TRACE_COLUMNS", "run_fault_campaign_experiment",
           "FAULT_CAMPAIGN", "EXPERIMENTS"]

GROUP = "digital computer"

#: The columns of a dangerous fault's figure trace.
FAULT_TRACE_COLUMNS = ("t_s", "force_lb", "rate_rad_s", "pressure_psi", "valve_mA")


def _setup(settings: dict) -> CampaignSetup:
    try:
        return CampaignSetup(update_hz=settings["software_update_hz"], rate_rad_s=settings["rate"],
                             barrier_rad=settings["barrier_rad"],
                             duration_s=settings["duration_s"],
                             contact_fault_s=settings["contact_fault_s"],
                             free_fault_s=settings["free_fault_s"])
    except Exception as exc:  # a ParameterError names the field: say it is a setting
        raise SettingError(f"fault-campaign: {exc}") from None


def run_fault_campaign_experiment(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Every fault in contact and in free motion, with and without protection.

    FEEL2 runs all loops in software at ``update_hz``; the plant is ``p`` with its pressure
    limit and without it. Metrics: ``rows`` (one object per case: ``fault``,
    ``situation``, ``protected``, ``pressure_limit``, ``peak_force_lb``,
    ``peak_pressure_psi``, ``time_to_safe_s`` (null: never), ``final_state``, ``safe``) and
    the counts of safe cases.
    """
    setup = _setup(settings)
    if p.pressure_limit_psi is None:
        raise SettingError("fault-campaign compares the plant with and without its pressure "
                           "limit: the set has no pressure_limit_psi (give one, e.g. "
                           "--set pressure_limit_psi=1200)")
    rows, traces = run_fault_campaign(p, setup, keep_traces=True)
    for r in rows:
        if (r["situation"] == "contact") != (r["force_at_fault_lb"] > 0):
            raise SettingError(
                f"fault-campaign: at {r['fault_s']:g} s the arm is "
                f"{'not ' if r['situation'] == 'contact' else ''}in contact (force "
                f"{r['force_at_fault_lb']:.3g} lbf), so the {r['situation']} faults would not "
                "meet that situation: move contact_fault_s, free_fault_s or barrier_rad")
    for r in rows:  # in the notes and the checks; the table keeps what a reader compares
        for key in ("fault_s", "final_force_lb", "force_at_fault_lb"):
            r.pop(key)
    protection = campaign_protection(p, setup)
    protected = [r for r in rows if r["protected"]]
    bare = [r for r in rows if not r["protected"]]
    m = {
        "rows": rows,
        "n_cases": len(rows),
        "protected_safe": sum(r["safe"] for r in protected),
        "protected_cases": len(protected),
        "unprotected_unsafe": sum(not r["safe"] for r in bare),
        "sensor_rating_lb": protection.sensor_rating_lb,
        "force_limit_lb": protection.limit_lb,
        "following_error_rad": protection.following_error_rad,
        "overspeed_rad_s": protection.overspeed_rad_s,
        "update_hz": setup.update_hz,
    }
    dangerous = {}
    for k, r in enumerate(rows):
        if not r["safe"] and not r["protected"]:
            name = (f"{r['fault']}, {r['situation']}, pressure limit "
                    f"{'on' if r['pressure_limit'] else 'off'}")
            mate = next(j for j, q in enumerate(rows) if q["protected"] and all(
                q[key] == r[key] for key in ("fault", "situation", "pressure_limit")))
            trace = {c: traces[k][c] for c in FAULT_TRACE_COLUMNS}
            trace["protected_force_lb"] = traces[mate]["force_lb"]
            dangerous[name] = trace
    notes = _notes(p, setup, m, protected, bare)
    return ExperimentResult(metrics=m, traces=dangerous, notes=notes)


def _notes(p, setup, m, protected, bare) -> list[str]:
    unsafe = sorted({f"{r['fault']} ({r['situation']}, limit "
                     f"{'on' if r['pressure_limit'] else 'off'})" for r in bare if not r["safe"]})
    still = [r for r in protected if not r["safe"]]
    return [
        f"FEEL2 with all loops in software at {setup.update_hz:g} updates/s drives the valve "
        f"current; the arm approaches a barrier at {setup.barrier_rad:g} rad at "
        f"{setup.rate_rad_s:g} rad/s. Each fault starts at {setup.contact_fault_s:g} s "
        f"(in contact) or {setup.free_fault_s:g} s (in free motion) and lasts to the end "
        f"({setup.duration_s:g} s). Safe: the force stays below the sensor's rating "
        f"({m['sensor_rating_lb']:g} lbf) from the fault on and the arm ends at rest or "
        "moving away from the barrier.",
        f"Protection: the watchdog (3 missed updates, category 0), the plausibility checks, "
        f"the force limit ({m['force_limit_lb']:.4g} lbf), a following-error limit "
        f"({m['following_error_rad']:.4g} rad, the error that holds the force limit at rest) "
        f"and an overspeed limit ({m['overspeed_rad_s']:.3g} rad/s); a jump or an overspeed "
        "stops in category 0 (null the valve, dump the supply), the others in category 1.",
        "Unprotected, unsafe: " + (", ".join(unsafe) if unsafe else "none") + ".",
        (f"Protected: all {m['protected_cases']} cases end safe." if not still else
         f"Protected, still unsafe: {', '.join(sorted({r['fault'] for r in still}))}."),
        "Modelled as: a stall or a dropped update skips the program (the D/A latch holds); "
        "the A/D faults replace the count READ sees; a broken wire reads zero and is flagged "
        "not finite by the bridge's wire-break sense; a noise burst adds white noise "
        "(20 lbf) for 50 ms; a stuck D/A holds its output; a stuck-open valve is driven at "
        "the D/A's full-scale current towards the barrier; the supply lost is KS -> 0 (no "
        "flow through the valve: its spool held at null); the barrier moves away for good.",
    ]


#: The headings of the fault campaign's metrics and of its rows' fields.
_FAULT_LABELS = {
    **SHARED_LABELS,
    "n_cases": ("cases run", ""),
    "protected_safe": ("protected cases that end safe", ""),
    "protected_cases": ("protected cases", ""),
    "unprotected_unsafe": ("unprotected cases that end unsafe", ""),
    "sensor_rating_lb": ("sensor's rating", "lb"),
    "force_limit_lb": ("protection's force limit", "lb"),
    "following_error_rad": ("protection's following-error limit", "rad"),
    "overspeed_rad_s": ("protection's overspeed limit", "rad/s"),
    "update_hz": ("FEEL2's update rate", "updates/s"),
    "fault": ("fault", ""), "protected": ("protected", ""),
    "peak_force_lb": ("peak force from the fault on", "lb"),
    "time_to_safe_s": ("safe after the fault", "s"),
    "final_state": ("how it ends", ""), "safe": ("safe", "")}
FAULT_CAMPAIGN = Experiment(
    name="fault-campaign", run=run_fault_campaign_experiment,
    description="Each fault (stall, dropped updates, A/D, wire, noise, D/A, valve, supply, "
                "barrier) in contact and in free motion, with and without protection",
    settings=(
        Setting("software_update_hz", 1000.0, "Hz", "FEEL2's update rate (loops in software)",
                low=100.0, high=5000.0),
        Setting("rate", 0.03, "rad/s", "commanded approach rate", low=1e-3, high=0.1),
        Setting("barrier_rad", 0.01, "rad", "barrier angle", low=1e-3, high=0.1),
        Setting("duration_s", 3.0, "s", "simulated time", low=0.2, high=20.0),
        Setting("contact_fault_s", 0.8, "s", "fault time in contact", low=0.0),
        Setting("free_fault_s", 0.1, "s", "fault time in free motion", low=0.0),
    ),
    nullable_metrics=("rows",),  # a row's time_to_safe_s is null when never safe
    group=GROUP,
    table=TableLayout(labels=_FAULT_LABELS, records={"rows": Records(
        by=("situation", "pressure_limit"), keys=("fault", "protected"),
        labels={"situation": {"contact": "in contact", "free motion": "in free motion"},
                "pressure_limit": {True: "with the {pressure_limit_psi} psi pressure limit",
                                   False: "without a pressure limit"}},
        headings={"peak_pressure_psi": ("peak |dP|", "psi")},
        wrap=("final_state",))}),
    figures=fault_plots.plot_dangerous_faults,
    captions=(
        "A fault that ends unsafe without protection ({trace}): contact force "
        "unprotected and protected, with the sensor's rating and the force limit; the "
        "unprotected run's rate and valve current.",))

#: This module's experiments, in the order of ``hydroservo list`` and of the report.
EXPERIMENTS = (FAULT_CAMPAIGN,)
