"""The gross-motion comparison studies: the rules do what they say (computed facts)."""

import doctest
import math

import control as ct
import numpy as np
import pytest

from hydroservo import design
from hydroservo.analysis import poles as pl
from hydroservo.analysis import rootlocus as rl
from hydroservo.analysis.statics import droop_rad_per_lb
from hydroservo.catalog import NOMINAL, load_parameters
from hydroservo.design import strategies as st
from hydroservo.design import strategy_evaluation as ev
from hydroservo.design import tach_quality as tq
from hydroservo.errors import DesignError, SettingError
from hydroservo.experiments import get, run_experiment
from hydroservo.experiments.settings import number_list
from hydroservo.model import loops
from hydroservo.model import strategy_loops as sl
from hydroservo.model.control_laws import rate_feedback
from hydroservo.plots import gross as plots

F_HZ = np.logspace(-1, 1.5, 80)


@pytest.fixture(scope="module")
def strategies():
    return run_experiment("gross-strategies")


@pytest.fixture(scope="module")
def designs():
    return st.design_strategies(NOMINAL)


@pytest.fixture(scope="module")
def tach():
    return run_experiment("tach-quality")


def _th_thc(sys, f_hz=F_HZ):
    return ct.frequency_response(sys["th", "thc"], 2 * np.pi * f_hz).complex.ravel()


def test_gross_strategies_returns_finite_metrics_for_every_strategy(strategies):
    m = strategies.metrics
    for key in sl.STRATEGIES:
        for name in ("TG", "PG", "PF", "dominant_zeta", "bandwidth_hz", "phase90_hz",
                     "overshoot_pct", "rise_time_s", "settling_time_s", "droop_rad_per_lb"):
            value = m[f"{name}_{key}"]
            assert isinstance(value, float) and math.isfinite(value), f"{name}_{key}"
    assert m["leadlag_vs_pressure"] in ("better", "about as well", "worse", "mixed")
    assert set(strategies.traces) == {"step", "bode"}
    figures = plots.plot_gross_strategies(strategies)
    assert len(figures) == 2


def test_strategy_c_is_the_rigs_design(strategies, designs):
    g = design.gross_design(NOMINAL)
    assert strategies.metrics["TG_leadlag"] == g.TG.value
    assert strategies.metrics["PG_leadlag"] == g.PG.value
    c = designs["leadlag"]
    assert np.allclose(_th_thc(c.closed_loop), _th_thc(loops.servo_loop(g.params)), rtol=1e-9)


def test_rate_and_pressure_strategies_share_the_rigs_TG(strategies):
    m = strategies.metrics
    assert m["TG_rate"] == m["TG_pressure"] == m["TG_leadlag"]
    assert m["TG_position"] == 0.0 and m["PF_position"] == m["PF_rate"] == 0.0


def test_PG_gives_damping_075_where_reachable_else_the_largest_stability_degree(designs):
    for key in ("leadlag", "pressure"):
        dom = pl.dominant_poles(designs[key].poles)
        assert pl.damping_ratio(dom[0]) == pytest.approx(0.75, abs=1e-6)
    for key in ("position", "rate"):
        s = designs[key]
        L = s.PG_choice.open_loop
        with pytest.raises(ValueError):
            rl.gain_for_damping(L, 0.75, gain_range=design.PG_SEARCH_RANGE)
        sigma = pl.stability_degree(s.poles)
        for factor in (0.99, 1.01):
            assert pl.stability_degree(rl.closed_loop_poles(L, s.PG * factor)) < sigma


def test_PF_puts_the_hydraulic_poles_of_the_pressure_loop_at_their_breakaway(designs):
    d = designs["pressure"]
    poles = rl.closed_loop_poles(sl.pressure_loop_open(NOMINAL, d.TG), d.PF)
    assert d.PF > 0 and rl.is_double_root(poles)


def test_tach_only_rate_feedback_slows_the_hydraulic_pair_so_its_own_rule_gives_zero():
    L = sl.tach_rate_loop_open(NOMINAL)
    assert len(rl.breakaway_points(L)) == 0
    choice = st.hydraulic_branch_gain("TG", L, NOMINAL)
    assert choice.value == 0.0
    data = rl.root_locus_data(L, gains=np.linspace(0.0, 1.0, 50))
    h = pl.hydraulic_poles(NOMINAL)
    j = int(np.argmin(np.abs(data.loci[0] - h[np.argmax(h.imag)])))
    assert np.all(np.diff(data.loci[:, j].real) > 0)


def test_each_PG_rule_designs_on_the_loop_the_engine_runs(designs):
    for key in sl.STRATEGIES:
        s = designs[key]
        q = s.engine_params
        assert (q.TG, q.PG, q.PF, q.FG1) == (s.TG if s.rate != "none" else 0.0, s.PG, s.PF, 0.0)
        engine = np.asarray(loops.servo_loop(q).poles())
        designed = np.asarray(s.PG_choice.closed_loop_poles)
        # The engine's servo also has the tach-lag state the design loops leave out where
        # no signal sees it (TG = 0, or the tach-only path): a pole at -wF of its set.
        extra = [] if engine.size == designed.size else [-q.wF]
        assert engine.size == designed.size + len(extra), key
        expected = np.sort_complex(np.concatenate([designed, extra]))
        assert np.allclose(np.sort_complex(engine), expected, rtol=1e-8, atol=1e-8), key


def test_the_tach_only_rate_path_is_the_tach_lag_alone(designs):
    w = 2 * np.pi * F_HZ
    for key in ("rate", "pressure"):
        s = designs[key]
        path = rate_feedback(s.engine_params)
        got = ct.frequency_response(path, w).complex.ravel()
        assert np.allclose(got, s.TG * NOMINAL.wF / (1j * w + NOMINAL.wF), rtol=1e-10), key


def test_engine_step_matches_python_control_on_every_strategy(designs):
    for s in designs.values():
        step = ev.strategy_step(s, 1.047, 0.5, 1e-3)
        t = step["t_s"]
        assert list(s.closed_loop.input_labels) == ["thc", "thB", "F_load"]
        ref = ct.forced_response(s.closed_loop, t,
                                 np.vstack([np.full_like(t, 1.047), np.zeros_like(t),
                                            np.zeros_like(t)]))
        th = np.asarray(ref.outputs[list(s.closed_loop.output_labels).index("th")])
        assert np.max(np.abs(step["th_rad"] - th)) < 1e-8, s.key


def test_droop_is_leakage_plus_pressure_feedback_over_the_position_gain(designs):
    p = NOMINAL
    for key in ("leadlag", "pressure"):
        s = designs[key]
        expected = (p.R / p.D) * (1.0 / (p.RL * p.KS) + s.PF) / s.PG
        assert droop_rad_per_lb(s.closed_loop) == pytest.approx(expected, rel=1e-9)


def test_comparison_metrics_follow_from_the_strategy_metrics(strategies):
    m = strategies.metrics
    ratio = m["bandwidth_hz_leadlag"] / m["bandwidth_hz_pressure"]
    settle = m["settling_time_s_leadlag"] / m["settling_time_s_pressure"]
    assert m["leadlag_over_pressure_bandwidth"] == pytest.approx(ratio)
    assert m["leadlag_vs_pressure"] == ev.compare(ratio, settle, ev.AS_WELL_TOL)
    assert m["bandwidth_hz_pressure_max_bandwidth"] >= m["bandwidth_hz_pressure"]


def test_tach_quality_returns_lists_and_bandwidth_does_not_fall_with_wF(tach):
    m = tach.metrics
    n = len(m["wF_rad_s"])
    assert n == 5
    for key in ("wD_rad_s", "TG", "PG", "bandwidth_hz", "phase90_hz", "dominant_zeta"):
        assert len(m[key]) == n and all(math.isfinite(v) for v in m[key]), key
    assert np.all(np.diff(m["bandwidth_hz"]) >= 0) and m["bandwidth_nondecreasing_in_wF"]
    assert np.all(np.diff(m["wD_rad_s"]) > 0)
    assert np.allclose(m["dominant_zeta"], 0.75, atol=1e-6)
    assert m["bandwidth_rises_toward_wD_rule"]
    assert len(plots.plot_tach_quality(tach)) == 1


def test_wD_rule_is_the_edge_of_the_breakaway(tach):
    for wF, wD in zip(tach.metrics["wF_rad_s"][:2], tach.metrics["wD_rad_s"][:2], strict=True):
        q = NOMINAL.replace(wF=wF)
        assert len(rl.breakaway_points(loops.rate_loop_open(q.replace(wD=wD)))) > 0
        assert len(rl.breakaway_points(loops.rate_loop_open(q.replace(wD=wD * 1.001)))) == 0


def test_bandwidth_rises_with_wD_up_to_the_rule_at_the_rigs_tach():
    limit = tq.wD_limit(NOMINAL)
    bws = [tq.tach_design(NOMINAL, NOMINAL.wF, wD_fraction=f)["bandwidth_hz"]
           for f in (0.2, 0.5, NOMINAL.wD / limit, 0.9, 1.0)]
    assert np.all(np.diff(bws) > 0)


def test_wD_fraction_of_the_rigs_margin_reproduces_the_rigs_design():
    limit = tq.wD_limit(NOMINAL)
    row = tq.tach_design(NOMINAL, NOMINAL.wF, wD_fraction=NOMINAL.wD / limit)
    g = design.gross_design(NOMINAL)
    assert row["TG"] == pytest.approx(g.TG.value, rel=1e-6)
    assert row["PG"] == pytest.approx(g.PG.value, rel=1e-6)


def test_wF_for_10hz_gives_10hz_and_is_nan_when_the_sweep_falls_short(tach):
    m = tach.metrics
    wF = m["wF_for_10hz_rad_s"]
    swept = m["wF_rad_s"]
    default = get("tach-quality").defaults()["wF_values_rad_s"]
    assert swept == number_list(default, "wF_values_rad_s", "tach lags", sort=True).tolist()
    assert min(swept) <= wF <= max(swept)
    # The bandwidth there, by the experiment's own re-design at that wF, is the goal.
    settings = tach.settings
    bw = tq.tach_design(NOMINAL, wF, settings["zeta"], settings["wD_fraction"])["bandwidth_hz"]
    assert bw == pytest.approx(tq.POPEYE_BANDWIDTH_HZ, abs=1e-3)
    # ... and the swept values that bracket it straddle the goal.
    k = int(np.searchsorted(swept, wF))
    assert m["bandwidth_hz"][k - 1] < tq.POPEYE_BANDWIDTH_HZ <= m["bandwidth_hz"][k]
    short = run_experiment("tach-quality", overrides={"wF_values_rad_s": "490,1000"})
    assert math.isnan(short.metrics["wF_for_10hz_rad_s"])


def test_a_bad_wF_list_is_refused_with_the_setting_named():
    with pytest.raises(SettingError, match="wF_values_rad_s"):
        run_experiment("tach-quality", overrides={"wF_values_rad_s": "490,fast"})


def test_module_docstring_examples_hold():
    # The examples of the strategies' evaluation (compare) and of the pole helpers it uses.
    attempted = 0
    for module in (ev, pl):
        result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert result.failed == 0, module.__name__
        attempted += result.attempted
    assert attempted >= 3


@pytest.mark.slow  # runs the study on another set: seconds
def test_with_overdamped_hydraulics_pressure_feedback_only_slows_them_and_PF_is_zero():
    worn_set = load_parameters("worn")
    assert NOMINAL.zH < 1 < worn_set.zH
    # The TG rule has no hydraulic pair to place on real hydraulic poles: it refuses, and
    # the rig's TG is given instead.
    with pytest.raises(DesignError):
        run_experiment("gross-strategies", "worn")
    tg = design.gross_design(NOMINAL).TG.value
    worn = run_experiment("gross-strategies", "worn", {"TG": tg})
    m = worn.metrics
    assert m["TG_leadlag"] == m["TG_pressure"] == tg
    L = sl.pressure_loop_open(worn_set, tg)
    assert len(rl.breakaway_points(L)) == 0
    data = rl.root_locus_data(L, gains=np.linspace(0.0, 1e-3, 50))
    slower = np.min(-data.loci[:, st.hydraulic_branches(data, worn_set)].real, axis=1)
    assert np.all(np.diff(slower) < 0)
    assert m["PF_pressure"] == 0.0
    assert m["bandwidth_hz_pressure"] == pytest.approx(m["bandwidth_hz_rate"], rel=1e-9)
    assert m["leadlag_vs_pressure"] in ("better", "about as well", "worse", "mixed",
                                        "undetermined")


@pytest.mark.slow  # runs the study again: seconds
def test_a_given_PF_is_strategy_d_s_and_the_others_have_none():
    result = run_experiment("gross-strategies", overrides={"PF": 2e-4})
    m = result.metrics
    assert m["PF_pressure"] == 2e-4
    assert m["PF_position"] == m["PF_rate"] == m["PF_leadlag"] == 0.0
    g = design.gross_design(NOMINAL)
    assert m["TG_leadlag"] == g.TG.value and m["PG_leadlag"] == g.PG.value


@pytest.mark.parametrize("name", ["gross-step", "gross-strategies"])
def test_a_zero_step_is_refused_by_every_step_response(name):
    """gross-strategies let a zero step reach the step metrics, whose ValueError escaped
    as a traceback (found by the fuzz campaign, seed 31): one setting, one check."""
    from hydroservo.errors import SettingError
    from hydroservo.experiments import run_experiment

    with pytest.raises(SettingError, match="amplitude_rad = 0: a step response needs"):
        run_experiment(name, None, {"amplitude_rad": "0.0 turn"})
