"""hydraulic-impulse and rig-frequency-fit: what they report follows from their own
numbers (round trips and identities); no fitted value is compared with a thesis number."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydroservo.analysis import hydraulic_id as hid
from hydroservo.analysis import identify as idf
from hydroservo.catalog import NOMINAL
from hydroservo.errors import ParameterError, SettingError
from hydroservo.experiments import captions_for, figures_for, run_experiment

#: A plant other than the built-in sets, for the impulse test's round trip.
OTHER = {"zH": "0.62", "KS": "3.7", "C": "6.5e-5"}


@pytest.fixture(scope="module")
def impulse():
    return run_experiment("hydraulic-impulse", "nominal", OTHER)


def test_impulse_identifies_the_plant_it_was_given(impulse):
    m = impulse.metrics
    truth = NOMINAL.with_overrides(OTHER)
    assert m["true_wH_rad_s"] == pytest.approx(truth.wH)
    assert m["true_zH"] == pytest.approx(truth.zH)
    for key, name in (("ls_wH_ci95_rad_s", "wH"), ("ls_zH_ci95", "zH"),
                      ("ls_KH_ci95_rad_s_mA", "KH")):
        lo, hi = m[key]
        assert lo <= getattr(truth, name) <= hi, name
    assert m["ls_truth_inside_ci95"]
    assert figures_for(impulse) and len(captions_for(impulse)) == 2


def test_noise_free_eye_reading_is_the_second_order_reading(impulse):
    # Without noise the log decrement sees the plant with its valve and tachometer lag:
    # close to, but not exactly, the second-order wH and zH.
    res = run_experiment("hydraulic-impulse", "nominal", {**OTHER, "noise_rad_s": "0"})
    m, truth = res.metrics, NOMINAL.with_overrides(OTHER)
    assert m["eye_zH"] == pytest.approx(truth.zH, rel=0.03)
    assert m["eye_wH_rad_s"] == pytest.approx(truth.wH, rel=0.03)
    assert m["eye_KH_rad_s_mA"] == pytest.approx(truth.KH, rel=1e-3)


def test_reading_error_bandwidths_are_the_bandwidths_of_the_misread_sets(impulse):
    m = impulse.metrics
    e = impulse.settings["reading_error"]
    r = idf.decrement_reading(m["eye_decrement"] * (1 + e), m["eye_period_s"])
    truth = NOMINAL.with_overrides(OTHER)
    q = idf.apply_free(truth, {"wH": r["wH_rad_s"], "zH": r["zH"]})
    assert hid.bandwidth_of(q)["bandwidth_hz"] == pytest.approx(
        m["bandwidth_decrement_high_hz"], rel=1e-9)
    shifts = [m[f"bandwidth_{w}_{s}_hz"] for w in ("decrement", "period")
              for s in ("low", "high")]
    worst = max(abs(b / m["bandwidth_eye_hz"] - 1) for b in shifts)
    assert m["bandwidth_shift_max_pct"] == pytest.approx(100 * worst)


@pytest.fixture(scope="module")
def rig_fit():
    return run_experiment("rig-frequency-fit", "nominal", {"candidates": "wH,KS",
                                                           "nonlinear_candidates": ""})


def test_rig_fit_values_give_the_frequencies_they_report(rig_fit):
    m = rig_fit.metrics
    for name in ("wH", "KS"):
        q = idf.apply_free(NOMINAL, {name: m[f"{name}_value"]})
        got = hid.bandwidth_of(q)
        assert got["bandwidth_hz"] == pytest.approx(m[f"{name}_bandwidth_hz"], rel=1e-9)
        assert got["phase90_hz"] == pytest.approx(m[f"{name}_phase90_hz"], rel=1e-9)
        errors = [got["bandwidth_hz"] / m["rig_bandwidth_hz"] - 1,
                  got["phase90_hz"] / m["rig_phase90_hz"] - 1]
        assert m[f"{name}_residual_rms"] == pytest.approx(
            math.sqrt(sum(x * x for x in errors) / 2), rel=1e-6)
        assert m[f"{name}_plausible"] == (abs(m[f"{name}_ratio"] - 1) <= hid.PLAUSIBLE_REL)
    assert m["best_parameter"] in ("wH", "KS")
    assert figures_for(rig_fit)


def test_rig_fit_with_the_model_own_numbers_finds_the_set_value():
    # Fitting a parameter to the frequencies the set itself gives returns the set's value.
    own = hid.bandwidth_of(NOMINAL)
    r = hid.single_parameter_fit(NOMINAL, "zH", own["bandwidth_hz"], own["phase90_hz"])
    assert r["ratio"] == pytest.approx(1.0, rel=1e-4) and r["residual_rms"] < 1e-6


def test_rig_fit_refuses_an_unknown_candidate():
    with pytest.raises(ParameterError, match="'wX'"):
        run_experiment("rig-frequency-fit", "nominal", {"candidates": "wX"})


# --------------------------------------------------------------------------- nonlinear effects

def test_nonlinear_candidates_report_a_fit_or_why_there_is_none():
    own = hid.bandwidth_of(NOMINAL)
    res = run_experiment("rig-frequency-fit", "nominal",
                         {"candidates": "zH", "nonlinear_candidates": "clearance_ratio,Ps"})
    m = res.metrics
    for name in ("clearance_ratio", "Ps"):
        assert m[f"{name}_finding"] in ("fit", "wrong way", "no effect", "no response")
        scan = res.traces[f"scan_{name}"]
        assert len(scan["value"]) == len(scan["bandwidth_hz"]) == len(scan["phase90_hz"])
        if m[f"{name}_finding"] == "fit":
            q = NOMINAL.replace(**{name: m[f"{name}_value"]})
            got = hid.nonlinear_response(q, name, m[f"{name}_value"], 0.01)
            assert got["bandwidth_hz"] == pytest.approx(m[f"{name}_bandwidth_hz"], rel=1e-9)
            low, high = m[f"{name}_plausible_range"]
            assert m[f"{name}_plausible"] == (low <= m[f"{name}_value"] <= high)
        else:
            assert f"{name}_value" not in m
    # The orifice constraint ties the flow gain to KS: at null the supply moves nothing.
    assert m["Ps_finding"] == "no effect"
    assert np.allclose(res.traces["scan_Ps"]["bandwidth_hz"], own["bandwidth_hz"])
    # The seal at its nominal clearance is the linear set itself.
    assert hid.nonlinear_response(NOMINAL, "clearance_ratio", 1.0, 0.01)["bandwidth_hz"] \
        == pytest.approx(own["bandwidth_hz"], rel=1e-12)


def test_a_nonlinear_candidate_that_moves_the_wrong_way_gets_no_value():
    # Targets below everything the leakage scan reaches from above, and above it: the
    # logic, not the rig's numbers.
    scan = hid.nonlinear_parameter_fit(NOMINAL, "clearance_ratio", 1.0, 1.0)
    top = float(np.nanmax(scan["scan_bandwidth_hz"]))
    low = float(np.nanmin(scan["scan_bandwidth_hz"]))
    assert scan["finding"] == "fit" or top < 1.0 or low > 1.0
    high = hid.nonlinear_parameter_fit(NOMINAL, "clearance_ratio", 10 * top, 10 * top)
    assert high["finding"] == "wrong way" and "value" not in high
    assert "stays below" in high["reason"]


def test_an_unknown_nonlinear_candidate_is_refused():
    with pytest.raises(SettingError, match="'wH'"):
        run_experiment("rig-frequency-fit", "nominal",
                       {"candidates": "zH", "nonlinear_candidates": "wH"})
