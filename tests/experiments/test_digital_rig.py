"""The digital rig: interface scaling, the limit-cycle rule, the detector, the experiments.

Every expectation here is computed from the model: FEEL run on a held word, the servo's DC
gain, the static quantisation map, the rule. The calibration runs A-E of
spec/experiments.md are checked with the inferred interface and two worn-seal sets. With
``worn`` (zH by the damping rule) run C is not reproduced, and the strict xfail says why,
from the numbers the model computes: the set's static contact stiffness lies outside the
interval the table implies under the rule. ``worn-calibrated`` (zH fitted to the same table
by maximum likelihood, the digital experiments' default) reproduces all five; since that
set was fitted to A-E this is a consistency check, not an independent test.
"""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from typer.testing import CliRunner

from hydroservo.analysis import limitcycle as lc
from hydroservo.analysis.classification import classify_case
from hydroservo.analysis.collisions import CollisionCase, run_collisions
from hydroservo.analysis.limitcycle import (
    calibration_stiffness_interval,
    calibration_zh_interval,
    interface_summary,
)
from hydroservo.analysis.rootlocus import max_stable_gain
from hydroservo.analysis.sampled import digital_stable, sampled_max_stable_fg
from hydroservo.analysis.statics import droop_lead_rad, static_contact_stiffness
from hydroservo.catalog import load_parameters
from hydroservo.cli import app
from hydroservo.computer import feel
from hydroservo.computer.interface import DEFAULT_INTERFACE, RigInterface
from hydroservo.computer.scaling import (
    CALIBRATION_RATE_PER_COUNT,
    CALIBRATION_RUNS,
    LIMITR_COUNTS,
    RATE_HOLD_UPDATES,
    calibration_forces_lb,
    comrat_for_rate,
    feel_memory,
    feel_response,
    limitc_rad,
    physical_fg,
    rate_hold_updates,
    rate_per_comrat,
    shift_for_fg,
)
from hydroservo.errors import ParameterError, SettingError
from hydroservo.experiments import get, run_experiment
from hydroservo.experiments.digital_rig import RATE_SETTING_MAX, interface_notes
from hydroservo.model.loops import fg_loop_open

WORN = load_parameters("worn")
HZ = DEFAULT_INTERFACE.update_hz  # the worn set's too
UNIT = rate_per_comrat(DEFAULT_INTERFACE)
COLLISION_BARRIER = 0.005  # rig-collision's default barrier
PLACEMENTS = 8


def _run(name):
    return next(r for r in CALIBRATION_RUNS if r[0] == name)


# ------------------------------------------------------------------ interface


def test_the_default_interface_realises_the_inferred_rate_per_count():
    assert rate_per_comrat(DEFAULT_INTERFACE) == pytest.approx(CALIBRATION_RATE_PER_COUNT,
                                                                 rel=1e-12)
    # Every commanded rate of the table is a whole number of COMRAT counts.
    for _, rate, _, _ in CALIBRATION_RUNS:
        q = comrat_for_rate(rate, DEFAULT_INTERFACE)
        assert q.realised == pytest.approx(rate, rel=1e-12) and q.setting >= 1


@pytest.mark.parametrize("run", [r[0] for r in CALIBRATION_RUNS])
def test_every_calibration_fg_is_a_force_shift(run):
    _, _, fg, _ = _run(run)
    q = shift_for_fg(fg, DEFAULT_INTERFACE)
    assert q.realised == pytest.approx(fg, rel=1e-12)
    # nearest in ratio: a request between two shifts' FGs picks the closer one
    assert shift_for_fg(fg * 1.2, DEFAULT_INTERFACE).setting == q.setting
    assert shift_for_fg(fg / 1.2, DEFAULT_INTERFACE).setting == q.setting


def test_fg_formula_by_hand():
    i = DEFAULT_INTERFACE
    expected = HZ * (i.rad_per_count / 4) / 2**i.shftp / (i.lb_per_count * 2**3)
    assert physical_fg(i, 3) == pytest.approx(expected, rel=1e-14)


def test_limitc_is_where_feel_clamps_the_command():
    """Drive the integrator into LIMITC in free space: the D/A shows limitc_rad."""
    mem, io = feel_memory(LIMITR_COUNTS), feel.initial_io()
    n = 2 * (feel.LISTING_INITIAL_VALUES["LIMITC"] + 1) * 2**DEFAULT_INTERFACE.shftp \
        // LIMITR_COUNTS
    feel.feel_run(mem, io, np.zeros(n, dtype=np.int64), 0, DEFAULT_INTERFACE.force_shift,
                  DEFAULT_INTERFACE.read_shift, DEFAULT_INTERFACE.shftp, True)
    command = feel.position_command_count(io) * DEFAULT_INTERFACE.rad_per_count
    assert command == pytest.approx(limitc_rad(DEFAULT_INTERFACE), rel=1e-12)


def test_interface_summary_headroom_follows_the_static_map(worn):
    d = interface_summary(DEFAULT_INTERFACE, worn, barrier_rad=COLLISION_BARRIER)
    k = static_contact_stiffness(worn)
    limit = limitc_rad(DEFAULT_INTERFACE)
    assert set(d["droop_lead_rad"]) == set(calibration_forces_lb())
    assert max(calibration_forces_lb()) == pytest.approx(
        max(rate / fg for _, rate, fg, _ in CALIBRATION_RUNS))
    assert d["max_force_inside_limitc_lb"] == pytest.approx(k * (limit - COLLISION_BARRIER))
    for force, room in d["headroom_rad"].items():
        # the command for a force F against the barrier is thB + F / K_static
        assert room == pytest.approx(limit - COLLISION_BARRIER - force / k)
        assert (room > 0) == (force < d["max_force_inside_limitc_lb"])
    assert d["adc_full_scale_lb"] == pytest.approx(
        (2 ** (DEFAULT_INTERFACE.adc_bits - 1) - 1) * DEFAULT_INTERFACE.lb_per_count)
    assert "headroom_rad" not in interface_summary(DEFAULT_INTERFACE, worn)


def test_interface_notes_use_the_experiments_barrier(worn):
    for barrier in (0.002, 0.03):
        note = interface_notes(DEFAULT_INTERFACE, worn, barrier_rad=barrier)[-1]
        force = static_contact_stiffness(worn) * (limitc_rad(DEFAULT_INTERFACE) - barrier)
        assert f"barrier at {barrier:g} rad" in note and f"{force:.4g} lbf" in note
    assert not any("barrier" in n for n in interface_notes(DEFAULT_INTERFACE, worn))


@pytest.mark.parametrize("PF, FG1", [(0.0, 0.0), (2e-4, 0.0), (1e-4, 5e-4)])
def test_droop_lead_is_the_current_balance_at_rest(worn, PF, FG1):
    """At rest in contact iv = 0, the valve flow feeds the leakage dP / RL and dP = R F / D:
    PG (thc - th) = i + FG1 F + PF dP with KS i = dP / RL."""
    p = worn.replace(PF=PF, FG1=FG1)
    F = 20.0
    dP = p.R * F / p.D
    by_hand = (dP / (p.RL * p.KS) + FG1 * F + PF * dP) / p.PG
    assert droop_lead_rad(p, F) == pytest.approx(by_hand, rel=1e-9)


def test_feel_memory_holds_the_rate_for_ratdly_updates():
    comrat = 12
    mem, io = feel_memory(comrat), feel.initial_io()
    words = np.zeros(RATE_HOLD_UPDATES, dtype=np.int64)
    feel.feel_run(mem, io, words, 0, 4, 6, 7, True)
    assert feel.signed_variables(mem)["COMRAT"] == comrat
    feel.feel_run(mem, io, words[:1], 0, 4, 6, 7, True)
    assert feel.signed_variables(mem)["COMRAT"] == 2 * comrat  # the hold ran out
    # a run of n updates executes n + 1 cycles: n < RATDLY is what stays at the rate
    assert rate_hold_updates((RATE_HOLD_UPDATES - 1) / HZ, DEFAULT_INTERFACE) \
        == RATE_HOLD_UPDATES - 1
    with pytest.raises(SettingError, match="duration_s.*update_hz.*RATDLY"):
        rate_hold_updates(RATE_HOLD_UPDATES / HZ, DEFAULT_INTERFACE)
    with pytest.raises(SettingError, match="RATDLY"):
        feel_memory(comrat, RATE_HOLD_UPDATES / HZ, DEFAULT_INTERFACE)


def test_feel_clamps_the_rate_at_limitr_so_larger_rates_are_refused():
    over = feel_response(DEFAULT_INTERFACE, LIMITR_COUNTS + 5, 0.0)
    assert over["UPRATE"] == LIMITR_COUNTS
    top = LIMITR_COUNTS * UNIT
    assert comrat_for_rate(top, DEFAULT_INTERFACE).setting == LIMITR_COUNTS
    with pytest.raises(SettingError, match=r"rate = .*LIMITR = 512"):
        comrat_for_rate(top * 1.01, DEFAULT_INTERFACE)
    assert RATE_SETTING_MAX == pytest.approx(top)
    with pytest.raises(SettingError, match="setting 'rate'"):
        run_experiment("rig-collision", None, {"rate": 1.01 * RATE_SETTING_MAX})
    # a finer D/A lowers the limit: the run is refused by the interface's own LIMITR
    fine = {"rad_per_count": DEFAULT_INTERFACE.rad_per_count / 4, "rate": 0.5 * top}
    with pytest.raises(SettingError, match="LIMITR"):
        run_experiment("rig-collision", None, fine)


@pytest.mark.parametrize("field, value", [
    ("force_shift", 3.5), ("shftp", 7.0), ("adc_bits", True), ("read_shift", "6"),
    ("adc_offset_counts", math.inf), ("lb_per_count", math.nan), ("force_shift", 18),
    ("hum_lb", -1.0)])
def test_rig_interface_refuses_bad_fields(field, value):
    # the interface is part of the parameter set: a bad field is a parameter error, and a
    # setting error as the digital experiments' knobs raised before
    with pytest.raises(ParameterError, match=field):
        RigInterface(**{field: value})
    with pytest.raises(SettingError, match=field):
        RigInterface(**{field: value})


# ------------------------------------------------------------------ rule and static map


def test_rule_closed_form(worn):
    """Run C by hand: K = 1/(1/KC + R/(D RL KS PG)), dthF = FG K 4 2**SHFTP / update_hz."""
    p = worn
    _, _, fg, _ = _run("C")
    k = 1.0 / (1.0 / p.KC + p.R / (p.D * p.RL * p.KS * p.PG))
    assert static_contact_stiffness(p) == pytest.approx(k, rel=1e-9)
    by_hand = fg * k * 4 * 2**DEFAULT_INTERFACE.shftp / HZ
    rule = lc.rule_predicts_limit_cycle(p, DEFAULT_INTERFACE, FG=fg)
    assert rule.fg_shift == shift_for_fg(fg, DEFAULT_INTERFACE).setting
    assert rule.delta_thF_lsb == pytest.approx(by_hand, rel=1e-9)
    assert rule.limit_cycle == (by_hand >= lc.RULE_THRESHOLD_LSB)


@pytest.mark.parametrize("zH, fg", [(1.921, 0.0096), (1.4, 0.0048), (2.5, 0.0192)])
def test_map_share_is_one_minus_two_over_dthF(worn, zH, fg):
    """A window of two LSB: the share of placements that hunt is 1 - 2/dthF, to within
    the placement grid (each end of the hunting band is off by at most one placement)."""
    p = worn.with_overrides({"zH": zH})
    rule = lc.rule_predicts_limit_cycle(p, DEFAULT_INTERFACE, FG=fg)
    iface = DEFAULT_INTERFACE.replace(force_shift=rule.fg_shift)
    n = 200
    frac = lc.limit_cycle_fraction(p, iface, 12, COLLISION_BARRIER, n_placements=n)
    assert frac == pytest.approx(max(0.0, 1 - 2 / rule.delta_thF_lsb), abs=2 / n)


def _placement_runs(p, run, n=16):
    _, rate, fg, _ = _run(run)
    q = p.interface.rad_per_count
    return run_collisions([CollisionCase(p, rate, fg, COLLISION_BARRIER + q * j / n, 3.0)
                           for j in range(n)])


@pytest.mark.parametrize("run", ["C", "D"])
def test_simulation_hunts_wherever_the_static_map_does(worn, run):
    """The map is the quasi-static limit of the simulation: every placement the map says
    hunts, hunts in simulation, between two D/A counts; below the rule's 2 LSB (the map
    never hunts) no placement does."""
    results = [r["metrics"] for r in _placement_runs(worn, run)]
    for m in results:
        if m["map_predicts_limit_cycle"]:
            assert m["limit_cycle"] and m["da_counts_after_transient"] == 2
    if results[0]["delta_thF_lsb"] < lc.RULE_THRESHOLD_LSB:
        assert not any(m["map_predicts_limit_cycle"] or m["limit_cycle"] for m in results)
    else:
        assert any(m["map_predicts_limit_cycle"] for m in results)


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
    settled = lc.detect_limit_cycle(t, 3 + 0 * t, 0.1)
    assert not settled.limit_cycle
    assert settled.threshold_lb == lc.SETTLED_ADC_COUNTS * DEFAULT_INTERFACE.lb_per_count


def test_detector_refuses_a_window_too_short_to_judge():
    t = np.arange(0, 1, 5e-4)
    with pytest.raises(SettingError, match="duration_s.*settle_fraction"):
        lc.detect_limit_cycle(t, np.ones_like(t), t[-lc.MIN_WINDOW_SAMPLES])


def test_hum_average_removes_a_hum_of_whole_updates_per_period():
    """Averaged over one period of an integer number of samples, a hum sums to zero."""
    n = 40
    t = np.arange(2000) / 2000.0
    f = 3.0 + 0.5 * np.sin(2 * np.pi * (2000.0 / n) * t + 0.3)
    avg = lc._hum_average(f, n)
    assert np.allclose(avg[n:], 3.0, atol=1e-12)


# ------------------------------------------------------------------ calibration runs


def _k_outside_reason():
    lo, hi = calibration_stiffness_interval(DEFAULT_INTERFACE)
    k = static_contact_stiffness(WORN)
    d = lc.rule_predicts_limit_cycle(WORN, DEFAULT_INTERFACE, FG=_run("C")[2]).delta_thF_lsb
    return (f"worn set (zH {WORN.zH:.4g}): K_static = {k:.4g} lbf/rad is outside "
            f"[{lo:.4g}, {hi:.4g}), the stiffness the calibration table implies under the "
            f"2-LSB rule, so run C has dthF = {d:.3g} < 2 and settles in rule and simulation; "
            "the rig cycled")


def test_worn_stiffness_is_outside_the_calibration_interval(worn):
    lo, hi = calibration_stiffness_interval(DEFAULT_INTERFACE)
    assert lo < hi  # the table is consistent with some stiffness
    assert not lo <= static_contact_stiffness(worn) < hi


@pytest.mark.parametrize("run", [
    "A", "B",
    pytest.param("C", marks=pytest.mark.xfail(strict=True, reason=_k_outside_reason())),
    "D", "E"])
def test_calibration_runs_worn(worn, run):
    _, rate, fg, observed = _run(run)
    c = classify_case(worn, rate, fg, COLLISION_BARRIER, PLACEMENTS, 3.0)
    assert c["limit_cycle"] == observed, "simulation"
    assert c["rule"] == observed, "rule"


@pytest.mark.parametrize("run", [r[0] for r in CALIBRATION_RUNS])
def test_calibration_runs_worn_calibrated(run):
    """The set fitted to A-E classifies all five as observed, run C included, in simulation
    and by the rule; its stiffness lies inside the table's interval."""
    p = load_parameters("worn-calibrated")
    lo, hi = calibration_stiffness_interval(DEFAULT_INTERFACE)
    assert lo <= static_contact_stiffness(p) < hi
    _, rate, fg, observed = _run(run)
    c = classify_case(p, rate, fg, COLLISION_BARRIER, PLACEMENTS, 3.0)
    assert c["limit_cycle"] == observed, "simulation"
    assert c["rule"] == observed, "rule"


def test_the_zh_interval_the_table_implies_reproduces_it_under_the_rule(worn):
    """zH from the table's stiffness interval (the code's own computation): its ends give
    the interval's stiffnesses back, and at its midpoint the rule classifies A-E as
    observed."""
    lo_k, hi_k = calibration_stiffness_interval(DEFAULT_INTERFACE)
    z_lo, z_hi = calibration_zh_interval(worn, DEFAULT_INTERFACE)
    assert z_lo < z_hi
    assert static_contact_stiffness(worn.with_overrides({"zH": z_hi})) == pytest.approx(lo_k)
    assert static_contact_stiffness(worn.with_overrides({"zH": z_lo})) == pytest.approx(hi_k)
    mid = worn.with_overrides({"zH": 0.5 * (z_lo + z_hi)})
    for run, _, fg, observed in CALIBRATION_RUNS:
        assert lc.rule_predicts_limit_cycle(mid, DEFAULT_INTERFACE, FG=fg).limit_cycle \
            == observed, run


# ------------------------------------------------------------------ experiments


def _hunting_barrier(p, rate, fg):
    """The first barrier placement within a D/A step where the static map hunts."""
    q = shift_for_fg(fg, DEFAULT_INTERFACE)
    iface = DEFAULT_INTERFACE.replace(force_shift=q.setting)
    comrat = comrat_for_rate(rate, iface).setting
    for j in range(32):
        b = COLLISION_BARRIER + iface.rad_per_count * j / 32
        m = lc.static_map_prediction(p, iface, comrat, b)
        if m.limit_cycle:
            return b, m
    raise AssertionError("the map hunts at no placement")


def test_rig_collision_hunts_between_the_two_counts_the_map_names():
    worn = load_parameters(get("rig-collision").default_params)
    _, rate, fg, _ = _run("D")
    barrier, smap = _hunting_barrier(worn, rate, fg)
    m = run_experiment("rig-collision", None, {"rate": rate, "FG": fg,
                                               "barrier_rad": barrier}).metrics
    assert m["limit_cycle"] and m["rule_predicts_limit_cycle"] and m["map_predicts_limit_cycle"]
    assert m["da_counts_after_transient"] == 2
    # The D/A hunts between the map's count and the one below: the mean force lies between
    # their static forces K (n q - thB).
    k, q = m["static_stiffness_lb_rad"], DEFAULT_INTERFACE.rad_per_count
    assert k * ((smap.da_count - 1) * q - barrier) < m["mean_force_after_transient_lb"] \
        < k * (smap.da_count * q - barrier)
    # In contact the sensor spring ties force and angle: F = KC (th - thB).
    assert m["limit_cycle_amplitude_lb"] == pytest.approx(
        worn.KC * m["limit_cycle_amplitude_rad"], rel=1e-6)
    assert m["limit_cycle_period_s"] > 0


@pytest.mark.parametrize("load", [10.0, -10.0])
def test_rig_load_rate(load):
    m = run_experiment("rig-load", None, {"load_lb": load}).metrics
    # The quantised prediction (FEEL on the held word) to within a tenth of a COMRAT count,
    # and -FG x load to within one count (RFORCE is the force truncated to whole LSB).
    assert m["rate_rad_s"] == pytest.approx(m["expected_rate_quantised_rad_s"], abs=0.1 * UNIT)
    assert abs(m["rate_rad_s"] - m["expected_rate_rad_s"]) < UNIT
    assert m["expected_rate_quantised_rad_s"] == m["uprate_counts"] * UNIT


def test_sampled_limit_near_continuous_at_high_rate(worn):
    q = worn.replace(update_hz=5000.0)
    cont = max_stable_gain(fg_loop_open(q), gain_range=(1e-6, 10.0))
    assert sampled_max_stable_fg(q, delay=True) == pytest.approx(cont, rel=0.03)


def test_digital_stable_refuses_forces_the_rig_cannot_hold(worn):
    fg = 0.2
    s = shift_for_fg(fg, worn.interface)
    full_scale = worn.interface.replace(
        lb_per_count=worn.interface.lb_per_count * s.realised / fg).adc_full_scale_lb
    with pytest.raises(SettingError, match="force_lb.*A/D full scale"):
        digital_stable(worn, fg, full_scale, 0.1)
    pressure_force = worn.D * worn.pressure_limit_psi / worn.R
    with pytest.raises(SettingError, match="force_lb.*pressure_limit_psi"):
        digital_stable(worn, 0.0024, pressure_force, 0.1)


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("name, sets, message", [
    ("rig-load", {"FG": 0}, "FG = 0"),
    ("rig-collision", {"FG": 0}, "FG = 0"),
    ("rig-collision", {"duration_s": 0.27}, "duration_s = 0.27"),
    ("rig-load", {"load_on_s": 1.0, "duration_s": 1.0}, "load_on_s = 1"),
    ("rig-collision", {"rate": 0.4 * UNIT}, f"half a COMRAT count \\({0.5 * UNIT:.4g}"),
    ("rig-collision", {"update_hz": 3000, "duration_s": 50}, "duration_s = 50.*RATDLY"),
    ("limit-cycle-map", {"rate_min": 0.4 * UNIT}, f"rate_min.*{0.5 * UNIT:.4g}"),
])
def test_bad_settings_are_setting_errors(name, sets, message):
    with pytest.raises(SettingError, match=message):
        run_experiment(name, None, sets)


@pytest.mark.parametrize("args", [["run", "rig-load", "--set", "FG=0"],
                                  ["run", "rig-collision", "--set", "duration_s=0.27"]])
def test_cli_exits_2_without_a_traceback(args):
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, (result.stdout, result.stderr)
    assert "Traceback" not in result.stdout + result.stderr


# ------------------------------------------------------------------ figures


@pytest.mark.parametrize("name, sets", [
    ("rig-collision", {"duration_s": 0.5}),
    ("rig-load", {}),
    ("limit-cycle-map", {"n_rates": 2, "n_fg": 2, "n_placements": 1, "duration_s": 1.0}),
    ("update-rate-stability", {"update_rates": "1000,2000", "duration_s": 0.2}),
])
def test_figures_draw_from_the_saved_metrics_and_traces(name, sets):
    """Each figure reads only what a saved result holds: the JSON of the metrics (NaN as
    null), the traces and the parameters."""
    r = run_experiment(name, None, sets)
    saved = json.loads(json.dumps(r.summary()))
    figs = get(name).figures(SimpleNamespace(metrics=saved["metrics"], traces=r.traces,
                                             parameters=saved["parameters"]))
    assert len(figs) == max(1, len(r.traces)) and all(f.axes for f in figs)
