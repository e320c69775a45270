"""Calibration over several unknowns (hydroservo.analysis.calibration.calibrate_grid): the
likelihood-ratio statistic and AIC by their definitions, the region's chi-square bound, a
flat direction found on constructed likelihoods, and the contact check's flag by its rule.
Nothing here simulates a grid: the shares are stubbed where a grid would run."""

import math

import numpy as np
import pytest
import scipy.stats
from typer.testing import CliRunner

from hydroservo.analysis import calibration as cal
from hydroservo.analysis.poles import contact_poles, min_damping
from hydroservo.catalog import load_parameters
from hydroservo.cli import app
from hydroservo.design.rules import CONTACT_DAMPING_MARGIN, contact_margin
from hydroservo.errors import VacuousResultError
from hydroservo.model.physics import RATED_TORQUE


@pytest.mark.parametrize("ll_r, k_r, ll_f, k_f", [(-3.0, 1, -1.5, 3), (-2.5, 1, -2.5, 2),
                                                  (-6.0, 2, -0.5, 3)])
def test_the_likelihood_ratio_test_and_aic_by_their_definitions(ll_r, k_r, ll_f, k_f):
    c = cal.compare_nested(ll_r, k_r, ll_f, k_f)
    assert c.lr == 2 * (ll_f - ll_r) and c.dof == k_f - k_r
    assert c.p_value == pytest.approx(scipy.stats.chi2.sf(c.lr, c.dof))
    assert c.aic_restricted == 2 * k_r - 2 * ll_r and c.aic_full == 2 * k_f - 2 * ll_f
    assert (c.winner == "full") == (c.lr > scipy.stats.chi2.ppf(0.95, c.dof))


def test_the_region_bound_is_the_chi_square_quantile_of_the_free_count():
    for k in (1, 2, 3):
        assert cal.region_threshold(k) == pytest.approx(scipy.stats.chi2.ppf(0.95, k))
    assert cal.region_threshold(1) == pytest.approx(cal.LR_THRESHOLD)


def test_a_flat_direction_is_found_and_a_sloped_one_is_not():
    zh = np.array([-1.0, -2.0, -np.inf])[:, None, None]
    ll = np.broadcast_to(zh, (3, 4, 2)).copy()  # depends on the first axis only
    assert cal.flat_directions(ll, ["zH", "Tc_share", "Ts_share"]) == ("Tc_share", "Ts_share")
    ll[1, 2, 1] -= 0.5  # Tc_share and Ts_share now move it at one cell
    assert cal.flat_directions(ll, ["zH", "Tc_share", "Ts_share"]) == ()
    ok = np.ones(ll.shape, dtype=bool)
    ok[1, 2, 1] = False  # ... an inadmissible cell: not compared
    assert cal.flat_directions(ll, ["zH", "Tc_share", "Ts_share"], ok) == \
        ("Tc_share", "Ts_share")


def _stub_shares(monkeypatch, shares_of):
    """hunting_shares_at returning ``shares_of(point)`` (no simulation)."""
    def fake(p, observations, points, *args, **kwargs):
        rows = np.array([shares_of(pt) for pt in points], dtype=float)
        return rows, [None] * len(points)
    monkeypatch.setattr(cal, "hunting_shares_at", fake)


def test_a_grid_whose_likelihood_is_flat_along_a_parameter_is_refused(monkeypatch):
    _stub_shares(monkeypatch, lambda pt: [0.0, 0.0, 0.5 / pt["zH"], 0.6, 0.6])
    p = load_parameters("worn").replace(plant="nonlinear")
    axes = {"zH": [1.3, 1.5], "Ts_share": [0.0, 0.001, 0.002]}
    with pytest.raises(VacuousResultError, match="cannot separate Ts_share"):
        cal.calibrate_grid(p, axes, progress=False)
    g = cal.calibrate_grid(p, axes, progress=False, check_separable=False)
    assert g.estimate == {"zH": 1.3, "Ts_share": 0.0}  # the first maximum
    names, ll = g.at({"Ts_share": 0.0})
    assert names == ("zH",) and np.array_equal(ll, g.log_likelihood[:, 0])
    assert np.array_equal(g.profile(["zH"]), g.log_likelihood.max(axis=1))
    assert g.params.Ts == 0.0 and g.params.zH == pytest.approx(1.3)


def test_the_grid_estimate_region_and_nested_comparison_agree(monkeypatch):
    # shares that rise with friction at run C: the fuller model fits better, by construction
    _stub_shares(monkeypatch, lambda pt: [0.0, 0.0, 0.2 + 100 * pt["Ts_share"], 0.6, 0.6])
    p = load_parameters("worn").replace(plant="nonlinear")
    g = cal.calibrate_grid(p, {"zH": [1.3, 1.5], "Ts_share": [0.0, 0.001, 0.002]},
                           progress=False, check_separable=False)
    assert g.index == (0, 2) and g.params.Ts == pytest.approx(0.002 * RATED_TORQUE)
    rel = 2 * (g.log_likelihood_max - g.log_likelihood)
    assert np.array_equal(g.region, rel <= cal.region_threshold(2))
    names, ll = g.at({"Ts_share": 0.0})
    c = cal.compare_nested(ll.max(), len(names), g.log_likelihood_max, 2)
    assert c.lr == 2 * (g.log_likelihood_max - ll.max()) >= 0


def test_calibrate_exits_2_naming_what_the_runs_cannot_separate(monkeypatch):
    _stub_shares(monkeypatch, lambda pt: [0.0, 0.0, 0.3, 0.6, 0.6])
    got = CliRunner().invoke(app, ["calibrate", "--free", "zH,Ts_share", "--low", "1.3",
                                   "--high", "1.4", "--points", "2"])
    assert got.exit_code == 2 and "zH, Ts_share" in " ".join(got.output.split()) and \
        "Traceback" not in got.output, got.output


@pytest.mark.parametrize("setting, name", [("air_fraction=0.3", "air_fraction"),
                                           ("vapour_pressure_psia=15",
                                            "vapour_pressure_psia")])
def test_calibrate_refuses_a_bad_physics_value_naming_it(setting, name):
    got = CliRunner().invoke(app, ["calibrate", "--set", "plant=nonlinear", "--set", setting,
                                   "--points", "2"])
    assert got.exit_code == 2 and name in got.output, got.output


@pytest.mark.parametrize("name", ["worn", "worn-calibrated", "worn-as-read"])
def test_the_contact_flag_is_its_rule(name):
    p = load_parameters(name)
    m = contact_margin(p)
    assert m.damping == min_damping(contact_poles(p))
    assert m.near_instability == (m.damping < CONTACT_DAMPING_MARGIN)
    assert m.zH_margin == pytest.approx(p.zH / m.zH_limit - 1.0)
    assert ("NEAR INSTABILITY" in m.verdict or "UNSTABLE" in m.verdict) == m.near_instability
    assert math.isfinite(m.frequency_rad_s)


def test_the_held_out_cells_are_the_grid_without_the_calibration_rows():
    rows = cal.prediction_rows()
    given = {(rate, fg) for _, rate, fg, _ in cal.CALIBRATION_RUNS}
    cells = {(rate, fg) for _, rate, fg in rows}
    assert not cells & given and len(rows) == len(cells)
    assert cells | given == {(r, f) for r in cal.PREDICTION_RATES for f in cal.PREDICTION_FGS}


def test_predictions_print_one_row_per_fg_and_mark_the_held_out(capsys, monkeypatch):
    from hydroservo.parameter_printouts import print_predictions

    monkeypatch.setenv("COLUMNS", "80")
    rows = [{"row": "C", "rate_rad_s": 0.0324, "FG": 0.0048, "kind": "calibration",
             "seen": True, "share": 0.3125},
            {"row": "x", "rate_rad_s": 0.0135, "FG": 0.0048, "kind": "held out",
             "seen": None, "share": 0.25}]
    print_predictions(rows, 16)
    text = capsys.readouterr().out
    assert "0.312 C (yes)" in text and "0.25*" in text and "* held out" in text


def test_a_one_parameter_scan_that_is_flat_is_refused_naming_it(monkeypatch):
    _stub_shares(monkeypatch, lambda pt: [0.0, 0.0, 0.3, 0.6, 0.6])
    with pytest.raises(VacuousResultError, match="cannot separate Ts_share"):
        cal.calibrate(load_parameters("worn"), name="Ts_share", values=[0.0, 0.001],
                      progress=False)


def test_the_chosen_set_is_the_criterions_model(monkeypatch):
    # friction moves run C a little: the model without friction must win, and be chosen
    _stub_shares(monkeypatch, lambda pt: [0.0, 0.0, 0.3 + 10 * pt["Ts_share"], 0.6,
                                          0.6 - pt["zH"] / 10])
    p = load_parameters("worn").replace(plant="nonlinear")
    g = cal.calibrate_grid(p, {"zH": [1.3, 1.5], "Ts_share": [0.0, 0.001, 0.002]},
                           progress=False)
    c, restricted, chosen = cal.friction_comparison(g)
    assert restricted == ("zH",) and c.winner == "restricted"
    assert chosen == {"zH": 1.3, "Ts_share": 0.0} != g.estimate
