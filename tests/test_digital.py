"""The digital rig: interface scaling, the limit-cycle rule, the detector, the experiments.

The calibration runs A-E of spec/experiments.md are checked with the inferred interface and
the built-in worn-seal set. Run C (FG 0.0048, limit cycle observed) is *not* reproduced with
that set: its zH rule (1.921) makes the servo's leakage droop so large that the static contact
stiffness is 1290 lbf/rad, and one D/A step then changes thF by only 1.58 LSB. The test says so
(strict xfail) rather than tuning; a second test shows the table is reproduced, by simulation
and rule alike, with a zH of 1.4 (contact stable, droop smaller), as a sensitivity check.
"""

import math

import numpy as np
import pytest

from hydroservo import feel
from hydroservo.analysis import limitcycle as lc
from hydroservo.experiments import run_experiment
from hydroservo.experiments.digital import CALIBRATION_RUNS, classify_case, sampled_max_stable_fg
from hydroservo.interfaces import (
    DEFAULT_INTERFACE,
    comrat_for_rate,
    describe_interface,
    feel_memory,
    physical_fg,
    rate_per_comrat,
    shift_for_fg,
    static_contact_stiffness,
)
from hydroservo.parameters import load_parameters

HZ = 2000.0


@pytest.fixture(scope="module")
def worn():
    return load_parameters("worn")


# ------------------------------------------------------------------ interface


def test_rate_per_comrat_and_words():
    assert rate_per_comrat(DEFAULT_INTERFACE, HZ) == pytest.approx(0.0027, rel=1e-12)
    assert comrat_for_rate(0.0324, DEFAULT_INTERFACE, HZ).setting == 12
    assert comrat_for_rate(0.0135, DEFAULT_INTERFACE, HZ).setting == 5
    assert comrat_for_rate(0.0135, DEFAULT_INTERFACE, HZ).realised == pytest.approx(0.0135)


@pytest.mark.parametrize("shift, fg", [(2, 0.0096), (3, 0.0048), (4, 0.0024), (5, 0.0012)])
def test_physical_fg_per_shift(shift, fg):
    assert physical_fg(DEFAULT_INTERFACE, HZ, shift) == pytest.approx(fg, rel=1e-12)
    q = shift_for_fg(fg * 1.2, DEFAULT_INTERFACE, HZ)  # nearest in ratio
    assert (q.setting, q.realised) == (shift, pytest.approx(fg, rel=1e-12))


def test_fg_formula_by_hand():
    i = DEFAULT_INTERFACE
    expected = HZ * (i.rad_per_count / 4) / 2**i.shftp / (i.lb_per_count * 2**3)
    assert physical_fg(i, HZ, 3) == pytest.approx(expected, rel=1e-14)


def test_describe_interface(worn):
    d = describe_interface(DEFAULT_INTERFACE, worn)
    assert d["limitc_rad"] == pytest.approx(127 * 6.912e-4)
    assert d["adc_full_scale_lb"] == pytest.approx(2047 * 0.0703125)
    # The calibration runs reach at most 27 lbf: LIMITC leaves room for it.
    assert d["headroom_rad"][27.0] > 0.03


def test_feel_memory_holds_the_rate():
    mem, io = feel_memory(12), feel.initial_io()
    for _ in range(300):
        feel.feel_cycle(mem, io, 0, 0, 4, 6, 7)
    v = feel.signed_variables(mem)
    assert v["COMRAT"] == 12 and v["EITEEN"] == 12 * 300 and v["UPCOM"] == 12 * 300 >> 7


# ------------------------------------------------------------------ rule


def test_rule_closed_form(worn):
    """Run C by hand: K = 1/(1/KC + R/(D RL KS PG)), dthF = FG K 4 2**7 / 2000."""
    p = worn
    k = 1.0 / (1.0 / p.KC + p.R / (p.D * p.RL * p.KS * p.PG))
    assert static_contact_stiffness(p) == pytest.approx(k, rel=1e-9)
    by_hand = 0.0048 * k * 4 * 2**7 / 2000.0
    rule = lc.rule_predicts_limit_cycle(p, DEFAULT_INTERFACE, FG=0.0048)
    assert rule.fg_shift == 3
    assert rule.delta_thF_lsb == pytest.approx(by_hand, rel=1e-9)
    assert rule.limit_cycle == (by_hand >= 2.0)


def test_map_fraction_matches_two_lsb_window(worn):
    iface = DEFAULT_INTERFACE.replace(force_shift=2)
    d = lc.rule_predicts_limit_cycle(worn, iface, FG=0.0096).delta_thF_lsb
    frac = lc.limit_cycle_fraction(worn, iface, 12, 0.005, n_placements=200)
    assert frac == pytest.approx(1 - 2 / d, abs=0.05)
    assert lc.limit_cycle_fraction(worn, iface.replace(force_shift=4), 12, 0.005) == 0.0


# ------------------------------------------------------------------ detector


def test_detector_decaying_sine_settles():
    t = np.arange(0, 2, 5e-4)
    f = 5 + 2 * np.exp(-4 * t) * np.sin(2 * np.pi * 12 * t)
    r = lc.detect_limit_cycle(t, f, 0.0, tol_lb=0.1)
    assert not r.limit_cycle


def test_detector_square_wave_cycles():
    t = np.arange(0, 2, 5e-4)
    f = 5 + 0.6 * np.sign(np.sin(2 * np.pi * 12 * t + 0.1))
    r = lc.detect_limit_cycle(t, f, 0.2, tol_lb=0.1, position=1e-3 * f)
    assert r.limit_cycle
    assert r.period_s == pytest.approx(1 / 12, rel=0.02)
    assert r.amplitude_lb == pytest.approx(0.6, rel=1e-6)
    assert r.amplitude_rad == pytest.approx(0.6e-3, rel=1e-6)


def test_detector_creeping_staircase_is_not_a_limit_cycle():
    """An arm still stepping into the barrier, each step ringing, is not hunting."""
    t = np.arange(0, 2, 5e-4)
    f = np.zeros_like(t)
    for t0 in np.arange(0.1, 2, 0.25):
        on = t >= t0
        f[on] += 0.9 * (1 - np.exp(-30 * (t[on] - t0)) * np.cos(2 * np.pi * 40 * (t[on] - t0)))
    r = lc.detect_limit_cycle(t, f, 0.0, tol_lb=0.1)
    assert not r.limit_cycle and r.creeping


def test_detector_no_contact_and_constant():
    t = np.linspace(0, 1, 500)
    assert not lc.detect_limit_cycle(t, np.zeros_like(t), math.nan).limit_cycle
    assert not lc.detect_limit_cycle(t, 3 + 0 * t, 0.1).limit_cycle


# ------------------------------------------------------------------ calibration runs


def _classify(p, run):
    _, rate, fg, _ = next(r for r in CALIBRATION_RUNS if r[0] == run)
    return classify_case(p, DEFAULT_INTERFACE, rate, fg, 0.005, 8, 3.0)


@pytest.mark.parametrize("run", [
    "A", "B",
    pytest.param("C", marks=pytest.mark.xfail(
        strict=True, reason="worn set (zH 1.921): K_static 1290 lbf/rad, dthF 1.58 < 2 LSB; "
                            "simulation and rule both say C settles, the rig cycled")),
    "D", "E"])
def test_calibration_runs_worn(worn, run):
    observed = next(r[3] for r in CALIBRATION_RUNS if r[0] == run)
    c = _classify(worn, run)
    assert c["limit_cycle"] == observed, "simulation"
    assert c["rule"] == observed, "rule"


def test_calibration_runs_less_droop_sensitivity(worn):
    """With zH 1.4 (contact stable, K_static 1742 lbf/rad) all five runs match."""
    p = worn.with_overrides({"zH": 1.4})
    for run, _, _, observed in CALIBRATION_RUNS:
        c = _classify(p, run)
        assert (c["limit_cycle"], c["rule"]) == (observed, observed), run


# ------------------------------------------------------------------ experiments


def test_rig_collision_metrics():
    r = run_experiment("rig-collision", None, {"rate": "0.0324", "FG": "0.0096",
                                               "barrier_rad": "0.00517"})
    m = r.metrics
    assert m["fg_shift"] == 2 and m["comrat"] == 12
    assert m["limit_cycle"] and m["rule_predicts_limit_cycle"]
    assert 0.2 < m["limit_cycle_amplitude_lb"] < 2.0
    assert 0.02 < m["limit_cycle_period_s"] < 0.3


@pytest.mark.parametrize("load", [10.0, -10.0])
def test_rig_load_rate(load):
    m = run_experiment("rig-load", None, {"load_lb": load}).metrics
    unit = 0.0027
    # The quantised prediction to within a tenth of a COMRAT count, and -FG x load to within
    # one count (RFORCE is the force truncated to whole LSB).
    assert m["rate_rad_s"] == pytest.approx(m["expected_rate_quantised_rad_s"], abs=0.1 * unit)
    assert abs(m["rate_rad_s"] - m["expected_rate_rad_s"]) < unit


def test_sampled_limit_near_continuous_at_high_rate(worn):
    from hydroservo.analysis.rootlocus import max_stable_gain
    from hydroservo.loops import fg_loop_open

    q = worn.replace(update_hz=5000.0)
    cont = max_stable_gain(fg_loop_open(q), gain_range=(1e-6, 10.0))
    assert sampled_max_stable_fg(q, delay=True) == pytest.approx(cont, rel=0.03)


def test_hum_dither_makes_c_cycle(worn):
    """Sensitivity: 60 Hz hum of 0.3 lbf (about 4 A/D counts) dithers RFORCE; C then hunts
    for some barrier placements, while A and B still settle."""
    iface = DEFAULT_INTERFACE.replace(hum_lb=0.3)
    got = {run: classify_case(worn, iface, rate, fg, 0.005, 8, 3.0)["limit_cycle"]
           for run, rate, fg, _ in CALIBRATION_RUNS}
    assert got == {run: observed for run, _, _, observed in CALIBRATION_RUNS}
