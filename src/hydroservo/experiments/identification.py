"""Identification (issue 10): the thesis's impulse test redone, and the one parameter that
would give the rig's frequency response. Numerics in :mod:`hydroservo.analysis.identify`
and :mod:`hydroservo.analysis.hydraulic_id`; reasoning in ``docs/identification.md``.
"""

from __future__ import annotations

import numpy as np

from ..analysis import hydraulic_id as hid
from ..analysis import identify as ident
from ..errors import SettingError
from ..params import ParameterSet
from ..plots import identify as identify_plots
from ..thesis import RIG_BANDWIDTH_HZ, RIG_PHASE90_HZ
from .layout import SHARED_LABELS, Pivot, TableLayout
from .registry import Experiment, ExperimentResult, Setting
from .settings import name_list

__all__ = ["GROUP", "HYDRAULIC", "REPRODUCES_REL", "run_hydraulic_impulse",
           "run_rig_frequency_fit", "HYDRAULIC_IMPULSE", "RIG_FREQUENCY_FIT", "EXPERIMENTS"]

GROUP = "identification"
#: The wH, zH, KH of the thesis's impulse test, in the order they are reported.
HYDRAULIC = ("wH", "zH", "KH")
#: A single-parameter fit "reproduces" the rig when both numbers come within this share.
REPRODUCES_REL = 0.03


def run_hydraulic_impulse(p: ParameterSet, settings: dict) -> ExperimentResult:
    """The impulse record, its least-squares and by-eye readings, and what a misreading does."""
    if settings["duration_s"] < 20 * settings["dt_s"]:
        raise SettingError(f"duration_s = {settings['duration_s']} with dt_s = "
                           f"{settings['dt_s']}: fewer than 20 samples")
    cols = hid.impulse_record(p, settings["amplitude_mA"], settings["width_s"],
                              settings["duration_s"], settings["dt_s"],
                              settings["noise_rad_s"], settings["seed"])
    record = ident.record_from_columns(cols, ["i_mA"], ["tach_rad_s"], source="impulse")
    off = 1.0 + settings["start_error"]
    start = ident.apply_free(p, {k: getattr(p, k) * off for k in HYDRAULIC})
    fit = ident.identify(record, start, HYDRAULIC)
    eye = hid.eye_reading(cols)
    truth = {k: getattr(p, k) for k in HYDRAULIC}
    ls = {k: fit.estimate(k) for k in HYDRAULIC}
    eye_set = ident.apply_free(p, {"wH": eye["wH_rad_s"], "zH": eye["zH"], "KH": eye["KH"]})
    bw_true = hid.bandwidth_of(p)["bandwidth_hz"]
    bw_ls = hid.bandwidth_of(ident.apply_free(p, {k: ls[k][0] for k in HYDRAULIC}))
    bw_eye = hid.bandwidth_of(eye_set)["bandwidth_hz"]
    e = settings["reading_error"]
    grid = np.linspace(-2 * e, 2 * e, 9) if e > 0 else np.zeros(1)
    misread = hid.reading_error_bandwidths(p, eye["decrement"], eye["period_s"], grid)
    at_e = hid.reading_error_bandwidths(p, eye["decrement"], eye["period_s"], [-e, e])
    shifts = np.concatenate([at_e["decrement_bandwidth_hz"], at_e["period_bandwidth_hz"]])
    shift_pct = 100.0 * (shifts / bw_eye - 1.0)
    inside = all(ls[k][1] <= truth[k] <= ls[k][2] for k in HYDRAULIC)
    metrics = {
        "true_wH_rad_s": truth["wH"], "true_zH": truth["zH"], "true_KH_rad_s_mA": truth["KH"],
        "ls_wH_rad_s": ls["wH"][0], "ls_wH_ci95_rad_s": list(ls["wH"][1:]),
        "ls_zH": ls["zH"][0], "ls_zH_ci95": list(ls["zH"][1:]),
        "ls_KH_rad_s_mA": ls["KH"][0], "ls_KH_ci95_rad_s_mA": list(ls["KH"][1:]),
        "ls_truth_inside_ci95": inside,
        "ls_condition": fit.condition, "ls_residual_rms_rad_s": fit.rms["iL"],
        "ls_nfev": fit.nfev,
        "eye_decrement": eye["decrement"], "eye_period_s": eye["period_s"],
        "eye_wH_rad_s": eye["wH_rad_s"], "eye_zH": eye["zH"], "eye_KH_rad_s_mA": eye["KH"],
        "bandwidth_hz": bw_true, "bandwidth_ls_hz": bw_ls["bandwidth_hz"],
        "bandwidth_eye_hz": bw_eye,
        "bandwidth_decrement_low_hz": float(at_e["decrement_bandwidth_hz"][0]),
        "bandwidth_decrement_high_hz": float(at_e["decrement_bandwidth_hz"][1]),
        "bandwidth_period_low_hz": float(at_e["period_bandwidth_hz"][0]),
        "bandwidth_period_high_hz": float(at_e["period_bandwidth_hz"][1]),
        "bandwidth_shift_max_pct": float(np.max(np.abs(shift_pct))),
    }
    fitted = fit.fitted["iL"]
    notes = [
        f"The record: a {settings['amplitude_mA']:g} mA valve-current pulse of "
        f"{settings['width_s'] * 1e3:g} ms into the open plant, the arm free, read through "
        f"the tachometer's lag (wF = {p.wF:g} rad/s) with {settings['noise_rad_s']:g} rad/s "
        f"of white noise (seed {settings['seed']}).",
        f"Least squares from a start {100 * settings['start_error']:+.0f} % off: wH "
        f"{ls['wH'][0]:.4g} [{ls['wH'][1]:.4g}, {ls['wH'][2]:.4g}] rad/s, zH "
        f"{ls['zH'][0]:.4g} [{ls['zH'][1]:.4g}, {ls['zH'][2]:.4g}], KH {ls['KH'][0]:.4g} "
        f"[{ls['KH'][1]:.4g}, {ls['KH'][2]:.4g}] rad/(s mA) (95 %); the set's values are "
        f"{'inside' if inside else 'NOT all inside'} the intervals.",
        f"By eye (log decrement of the first peak and trough): wH {eye['wH_rad_s']:.4g} "
        f"rad/s, zH {eye['zH']:.4g}, KH {eye['KH']:.4g} (final angle over the pulse area).",
        f"A reading error of +-{100 * e:g} % in the decrement or the period moves the "
        f"predicted closed-loop bandwidth by at most {metrics['bandwidth_shift_max_pct']:.1f} "
        f"% (from {bw_eye:.3g} Hz, gains held); the thesis's gap to the rig is 17 %.",
    ]
    return ExperimentResult(
        parameters=p.to_dict(), metrics=metrics,
        traces={"impulse": {"t_s": cols["t_s"], "i_mA": cols["i_mA"],
                            "tach_rad_s": cols["tach_rad_s"], "tach_fit_rad_s": fitted,
                            "th_rad": cols["th_rad"]},
                "reading": {"error_pct": 100.0 * misread["error"],
                            "bandwidth_decrement_hz": misread["decrement_bandwidth_hz"],
                            "bandwidth_period_hz": misread["period_bandwidth_hz"],
                            "wH_decrement_rad_s": misread["decrement_wH"],
                            "zH_decrement": misread["decrement_zH"],
                            "wH_period_rad_s": misread["period_wH"],
                            "zH_period": misread["period_zH"]}},
        notes=notes)


def run_rig_frequency_fit(p: ParameterSet, settings: dict) -> ExperimentResult:
    """Each candidate parameter fitted alone to the rig's bandwidth and -90 deg frequency."""
    names = name_list(settings["candidates"], "candidates")
    if not names:
        raise SettingError("candidates = '': name at least one parameter (wV,zV,wH,zH,KS)")
    for n in names:
        ident.free_parameters(p, [n])  # an unknown name fails here, naming it
    bw, f90 = settings["rig_bandwidth_hz"], settings["rig_phase90_hz"]
    model = hid.bandwidth_of(p)
    ratios = np.logspace(-1.0, 1.0, 41)  # the decade either side the fit searches
    scan = {"ratio": ratios}
    metrics = {"model_bandwidth_hz": model["bandwidth_hz"],
               "model_phase90_hz": model["phase90_hz"], "rig_bandwidth_hz": bw,
               "rig_phase90_hz": f90, "plausible_rel": hid.PLAUSIBLE_REL}
    rows = []
    for n in names:
        r = hid.single_parameter_fit(p, n, bw, f90)
        rows.append(r)
        for key in ("value", "ratio", "bandwidth_hz", "phase90_hz", "residual_rms",
                    "plausible", "at_bound"):
            metrics[f"{n}_{key}"] = r[key]
        s = hid.scan_parameter(p, n, ratios)
        scan[f"{n}_bandwidth_hz"], scan[f"{n}_phase90_hz"] = s["bandwidth_hz"], s["phase90_hz"]
    nl_names = name_list(settings["nonlinear_candidates"], "nonlinear_candidates")
    for n in nl_names:
        if n not in hid.NONLINEAR_FIT_PARAMETERS:
            raise SettingError(f"nonlinear_candidates: {n!r} is not a nonlinear effect the "
                               f"fit tries ({', '.join(hid.NONLINEAR_FIT_PARAMETERS)})")
    nl_rows, nl_scans = [], {}
    for n in nl_names:
        r = hid.nonlinear_parameter_fit(p, n, bw, f90, settings["amplitude_rad"])
        nl_rows.append(r)
        metrics[f"{n}_finding"] = r["finding"]
        metrics[f"{n}_plausible_range"] = [r["plausible_low"], r["plausible_high"]]
        if r["finding"] == "fit":
            rows.append(r)
            for key in ("value", "bandwidth_hz", "phase90_hz", "residual_rms", "plausible",
                        "at_bound"):
                metrics[f"{n}_{key}"] = r[key]
        nl_scans[f"scan_{n}"] = {"value": r["scan_value"],
                                 "bandwidth_hz": r["scan_bandwidth_hz"],
                                 "phase90_hz": r["scan_phase90_hz"]}
    best = min(rows, key=lambda r: r["residual_rms"])
    good = [r for r in rows if r["residual_rms"] <= REPRODUCES_REL and r["plausible"]]
    metrics["best_parameter"] = best["name"]
    metrics["best_residual_rms"] = best["residual_rms"]
    metrics["reproduced_by_plausible"] = ",".join(r["name"] for r in good) or "none"
    notes = [f"The model with {p.name}'s gains gives {model['bandwidth_hz']:.3g} Hz and "
             f"-90 deg at {model['phase90_hz']:.3g} Hz; the rig gave {bw:g} and {f90:g} Hz."]
    for r in rows[:len(names)]:
        notes.append(f"{r['name']} = {r['value']:.4g} {r['unit']} ({r['ratio']:.3g} x the "
                     f"set's): {r['bandwidth_hz']:.3g} Hz, -90 deg at {r['phase90_hz']:.3g} "
                     f"Hz, residual {100 * r['residual_rms']:.1f} %; "
                     + ("plausible" if r["plausible"] else "implausible")
                     + f" (rule: within {100 * hid.PLAUSIBLE_REL:.0f} % of the set's value)"
                     + ("; at the edge of the search" if r["at_bound"] else "") + ".")
    for r in nl_rows:
        head = f"{r['name']} (nonlinear plant): "
        if r["finding"] != "fit":
            notes.append(head + f"{r['finding']}: {r['reason']}.")
            continue
        notes.append(head + f"{r['value']:.4g} {r['unit']}: {r['bandwidth_hz']:.3g} Hz, "
                     f"-90 deg at {r['phase90_hz']:.3g} Hz, residual "
                     f"{100 * r['residual_rms']:.1f} %; "
                     + ("plausible" if r["plausible"] else "implausible")
                     + f" (rule: {r['plausible_low']:.4g}-{r['plausible_high']:.4g} "
                     f"{r['unit']}, {r['rule']})"
                     + ("; at the edge of the search" if r["at_bound"] else "") + ".")
    notes.append(f"Reproduces both numbers (within {100 * REPRODUCES_REL:.0f} %) with a "
                 f"plausible value: {metrics['reproduced_by_plausible']}.")
    return ExperimentResult(parameters=p.to_dict(), metrics=metrics,
                            traces={"scan": scan, **nl_scans}, notes=notes)


#: The headings of the impulse test: the truth, the least-squares fit (ls) and the
#: by-eye reading of the strip chart (eye).
_IMPULSE_LABELS = {
    "true_wH_rad_s": ("hydraulic frequency wH, true", "rad/s"),
    "true_zH": ("hydraulic damping zH, true", ""),
    "true_KH_rad_s_mA": ("hydraulic gain KH, true", "rad/(s mA)"),
    "ls_wH_rad_s": ("wH by least squares", "rad/s"),
    "ls_zH": ("zH by least squares", ""),
    "ls_KH_rad_s_mA": ("KH by least squares", "rad/(s mA)"),
    "ls_wH_ci95_rad_s": ("wH by least squares, 95 % interval", "rad/s"),
    "ls_zH_ci95": ("zH by least squares, 95 % interval", ""),
    "ls_KH_ci95_rad_s_mA": ("KH by least squares, 95 % interval", "rad/(s mA)"),
    "ls_truth_inside_ci95": ("the truth inside the 95 % intervals", ""),
    "ls_condition": ("condition number of the fit", ""),
    "ls_residual_rms_rad_s": ("RMS residual of the fit", "rad/s"),
    "ls_nfev": ("model runs the fit took", ""),
    "eye_decrement": ("log decrement read by eye", ""),
    "eye_period_s": ("period read by eye", "s"),
    "eye_wH_rad_s": ("wH by eye", "rad/s"),
    "eye_zH": ("zH by eye", ""),
    "eye_KH_rad_s_mA": ("KH by eye", "rad/(s mA)"),
    "bandwidth_hz": ("bandwidth (-3 dB), true plant", "Hz"),
    "bandwidth_ls_hz": ("bandwidth, least-squares plant", "Hz"),
    "bandwidth_eye_hz": ("bandwidth, by-eye plant", "Hz"),
    "bandwidth_decrement_low_hz": ("bandwidth, decrement read low", "Hz"),
    "bandwidth_decrement_high_hz": ("bandwidth, decrement read high", "Hz"),
    "bandwidth_period_low_hz": ("bandwidth, period read low", "Hz"),
    "bandwidth_period_high_hz": ("bandwidth, period read high", "Hz"),
    "bandwidth_shift_max_pct": ("largest bandwidth shift by a misreading", "%")}
HYDRAULIC_IMPULSE = Experiment(
    name="hydraulic-impulse", run=run_hydraulic_impulse,
    table=TableLayout(labels=_IMPULSE_LABELS),
    group=GROUP, in_report=False,
    description="The thesis's impulse test: valve-current pulse, tachometer record; wH, "
                "zH, KH by least squares and by log decrement; reading error vs bandwidth",
    settings=(
        Setting("amplitude_mA", 20.0, "mA", "valve-current pulse height",
                low=1e-3, high=1e3),
        Setting("width_s", 2e-3, "s", "pulse width", low=1e-5, high=0.1),
        Setting("duration_s", 0.5, "s", "record length", low=0.01, high=10.0),
        Setting("dt_s", 1e-3, "s", "sample step", low=1e-5, high=0.01),
        Setting("noise_rad_s", 0.01, "rad/s", "white noise on the tachometer record",
                low=0.0, high=10.0),
        Setting("seed", 0, "", "noise seed", kind="int", low=0, high=2**31),
        Setting("start_error", 0.2, "", "the fit starts with wH, zH, KH off by this "
                "share", low=-0.5, high=1.0),
        Setting("reading_error", 0.1, "", "relative error of the by-eye decrement and "
                "period", low=0.0, high=0.5)),
    figures=identify_plots.plot_hydraulic_impulse,
    captions=(
        "The thesis's impulse test: tachometer record of a valve-current pulse, the "
        "least-squares fit and its residual.",
        "The closed-loop bandwidth the model predicts when the strip chart's decrement "
        "or period is misread."))
#: The headings of the single-parameter fits, one row a parameter (``{name}_{key}``).
_RIG_FIT_LABELS = {
    **SHARED_LABELS,
    "model_bandwidth_hz": ("bandwidth of the model, the set's gains", "Hz"),
    "model_phase90_hz": ("-90 deg frequency of the model, the set's gains", "Hz"),
    "rig_bandwidth_hz": ("bandwidth of the rig", "Hz"),
    "rig_phase90_hz": ("-90 deg frequency of the rig", "Hz"),
    "plausible_rel": ("plausible within", "of the set's value"),
    "value": ("value that fits", ""), "ratio": ("over the set's value", "×"),
    "bandwidth_hz": ("bandwidth at that value", "Hz"),
    "phase90_hz": ("-90 deg frequency at that value", "Hz"),
    "residual_rms": ("RMS misfit to the rig", "relative"),
    "plausible": ("plausible", ""), "at_bound": ("at the search's bound", ""),
    "finding": ("finding", ""), "plausible_range": ("plausible range", ""),
    "best_parameter": ("parameter that fits best", ""),
    "best_residual_rms": ("its RMS misfit", "relative"),
    "reproduced_by_plausible": ("plausible values that reproduce the rig", "")}
RIG_FREQUENCY_FIT = Experiment(
    name="rig-frequency-fit", run=run_rig_frequency_fit,
    table=TableLayout(labels=_RIG_FIT_LABELS, pivot=Pivot(
        "prefix", (*hid.RIG_FIT_PARAMETERS, *hid.NONLINEAR_FIT_PARAMETERS), {},
        ("parameter",))),
    group=GROUP, in_report=False,
    description="Which single parameter, at what value, gives the rig's 5.2 Hz bandwidth "
                "and -90 deg at 4.5 Hz; is it plausible",
    settings=(
        Setting("candidates", ",".join(hid.RIG_FIT_PARAMETERS), "", "parameters tried "
                "one at a time (comma separated)", kind="str"),
        Setting("rig_bandwidth_hz", RIG_BANDWIDTH_HZ, "Hz", "the rig's measured "
                "bandwidth", low=0.1, high=100.0),
        Setting("rig_phase90_hz", RIG_PHASE90_HZ, "Hz", "the rig's -90 deg frequency",
                low=0.1, high=100.0),
        Setting("nonlinear_candidates", ",".join(hid.NONLINEAR_FIT_PARAMETERS), "",
                "nonlinear effects tried one at a time on the nonlinear plant (comma "
                "separated; '' for none)", kind="str"),
        Setting("amplitude_rad", 0.01, "rad", "sine amplitude of the friction "
                "candidate's measured response", low=1e-4, high=0.5)),
    figures=identify_plots.plot_rig_frequency_fit,
    captions=(
        "Bandwidth and -90 deg frequency as each candidate parameter moves alone; the "
        "rig's 5.2 Hz and 4.5 Hz dashed, each fit marked.",))

#: This module's experiments, in the order of ``hydroservo list`` and of the report.
EXPERIMENTS = (HYDRAULIC_IMPULSE, RIG_FREQUENCY_FIT)
