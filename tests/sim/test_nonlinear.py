"""The nonlinear servo plant: the checks of physics.md (linearization, small-amplitude
limit, closed forms, physical range) and the engine against solve_ivp on its equations.
Cavitation and over-pressure in detail: test_cavitation.py."""

import warnings

import control as ct
import numpy as np
import pytest

import hydroservo as hs
from hydroservo.analysis.nonlinear import chamber_metrics
from hydroservo.errors import ParameterError
from hydroservo.model.physics import (
    ATMOSPHERE_PSI,
    PHYSICS_FIELDS,
    equivalent_linear,
    physics_coefficients,
)
from hydroservo.model.plant import NO_BARRIER_RAD, actuator, servovalve
from hydroservo.sim.hybrid import build_model
from hydroservo.sim.linearize import linearize_physics

NOMINAL = hs.load_parameters("nominal")
#: Gauge to absolute and back rounds: a floored chamber's absolute pressure reads the
#: vapour pressure to within this.
ROUND_OFF_PSI = 1e-12


def linear_plant(p):
    """The thesis's plant, inputs i and T_ext, outputs th and dP."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Unused", category=UserWarning)
        return ct.interconnect([actuator(p), servovalve(p)], inplist=["i", "T_ext"],
                               outlist=["th", "dP"])


@pytest.mark.parametrize("name", ["nominal", "worn", "worn-as-read"])
@pytest.mark.parametrize("wear", [1.0, 1.3])
def test_linearized_at_null_the_nonlinear_plant_is_the_linear_model(name, wear):
    p = hs.load_parameters(name).replace(clearance_ratio=wear)
    lin = linear_plant(equivalent_linear(p))
    nl = linearize_physics(p)
    w = np.logspace(-1, 4, 60)
    for i in range(2):
        for o in range(2):
            a = ct.frequency_response(lin[o, i], w).complex.ravel()
            b = ct.frequency_response(nl[o, i], w).complex.ravel()
            assert np.allclose(b, a, rtol=1e-7, atol=1e-12 * np.abs(a).max()), (o, i)
    # The extra state, the mean pressure, is a zero pole nothing excites or sees.
    poles = np.sort_complex(np.linalg.eigvals(nl.A))
    extra = poles[np.argmin(np.abs(poles))]
    assert abs(extra) < 1e-6
    lin_poles = np.sort_complex(np.linalg.eigvals(lin.A))
    rest = np.sort_complex(np.delete(poles, np.argmin(np.abs(poles))))
    assert np.allclose(rest, lin_poles, rtol=1e-7)
    k = list(nl.state_labels).index("P_mean")
    assert np.all(nl.B[k] == 0) and np.all(nl.C[:, k] == 0)


def test_wear_raises_the_leakage_by_the_cube_of_the_clearance():
    base = physics_coefficients(NOMINAL)
    worn = physics_coefficients(NOMINAL.replace(clearance_ratio=2.0))
    assert np.isclose(worn.G_int, 8.0 * base.G_int, rtol=1e-15)
    assert np.isclose(base.leakage_resistance, NOMINAL.RL, rtol=1e-14)
    assert equivalent_linear(NOMINAL.replace(clearance_ratio=2.0)).zH > NOMINAL.zH


@pytest.mark.parametrize("air", [0.0, 0.005])
def test_derived_coefficients_meet_the_linear_constraints(air):
    p = NOMINAL.replace(leak_external_share=0.3, air_fraction=air)
    c = physics_coefficients(p)
    assert np.isclose(c.k * np.sqrt((p.Ps - p.Pr) / 2), p.KS, rtol=1e-15)
    # The oil spring at null reads the mixture's modulus there (the liquid's without air).
    assert np.isclose(2 * c.beta_null / c.V0, 2 / p.C, rtol=1e-15)
    assert (c.beta_null == c.beta) == (air == 0.0)
    assert np.isclose(c.G_int + c.G_ext / 2, 1 / p.RL, rtol=1e-14)


@pytest.mark.parametrize("key, overrides", [
    ("Ps", {"Ps": 100.0, "Pr": 100.0}),
    ("Ts", {"Tc": 50.0, "Ts": 10.0}),
    ("clearance_ratio", {"clearance_ratio": 0.0}),
])
def test_unphysical_sets_are_refused_naming_the_rule(key, overrides):
    with pytest.raises(ParameterError, match=key):
        NOMINAL.replace(**overrides)


def test_a_chamber_volume_negative_inside_the_travel_is_refused():
    with pytest.raises(ParameterError, match="V0"):
        build_model(NOMINAL.replace(V0=3.0), plant="nonlinear")


def step_run(p, amplitude, plant, t_end=0.4, dt=1e-3, limits=False):
    return hs.scenarios.step(p, amplitude, t_end, dt, limits=limits, plant=plant).simulate()


def test_small_steps_approach_the_linear_response_as_the_amplitude_goes_to_zero():
    errors = []
    for a in (1e-1, 1e-2, 1e-3):
        lin = step_run(NOMINAL, a, "linear")
        nl = step_run(NOMINAL, a, "nonlinear")
        errors.append(np.max(np.abs(nl.state("th") - lin.state("th"))) / a)
    # The relative difference shrinks with the amplitude, about in proportion (the square
    # root's curvature is the first nonlinear term).
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.02 * errors[0]


def stick_threshold(p):
    """The step below which the arm never breaks away: stuck, the loop's current
    PG a builds the load pressure KS PG a RL against the leakage (TG's loop sees no
    rate), and the torque D dP must reach the breakaway Ts."""
    return p.Ts / (p.D * p.KS * p.PG * p.RL)


def test_with_friction_small_steps_stick_below_breakaway():
    p = NOMINAL.replace(Tc=40.0, Ts=50.0)
    a_star = stick_threshold(p)
    below = step_run(p, 0.5 * a_star, "nonlinear", t_end=1.0)
    above = step_run(p, 3.0 * a_star, "nonlinear", t_end=1.0)
    lin = step_run(p, 0.5 * a_star, "linear", t_end=1.0)
    assert abs(lin.state("th")[-1]) > 0.9 * 0.5 * a_star
    # Stuck: the arm does not move at all (the seal holds the torque, no creep).
    assert np.max(np.abs(below.state("th"))) < 1e-12
    assert np.max(np.abs(below.state("th_dot"))) <= p.w_stick
    assert above.state("th")[-1] > 0.5 * 3.0 * a_star


def test_no_load_and_loaded_speed_follow_the_closed_forms():
    # The spool's travel limit holds the opening at 0.5 mA while the position error asks
    # for far more: the arm runs at the valve's speed.
    p = NOMINAL.replace(current_limit_mA=0.5, TG=0.0, FG1=0.0)
    for load_lb in (0.0, 20.0):
        model = build_model(p, plant="nonlinear")
        z0 = model.initial_z(inputs={"thc": 2.0, "thB": NO_BARRIER_RAD, "F_load": load_lb})
        sim = hs.simulate(model, 1.0, 1e-3, z0)
        speed = sim.state("th_dot")[-1]
        dP = sim.state("dP")[-1]
        # Steady: the load torque R F is carried by D dP.
        assert abs(dP * p.D - load_lb * p.R) < 1e-5 * p.D * p.Ps
        assert np.isclose(speed, hs.loaded_speed(p, 0.5, dP), rtol=1e-6)
        if load_lb == 0.0:
            assert np.isclose(speed, hs.no_load_speed(p, 0.5), rtol=1e-5)
            assert np.isclose(hs.no_load_speed(p, 0.5), p.KS * 0.5 / p.D, rtol=1e-15)


def test_stall_pressure_is_the_supply_span():
    # No leakage: held against a stiff barrier with the valve open, the chambers reach
    # supply and return.
    p = NOMINAL.replace(RL=1e13)
    model = build_model(p, plant="nonlinear")
    z0 = model.initial_z(inputs={"thc": 0.5, "thB": 1e-3})
    sim = hs.simulate(model, 1.0, 1e-3, z0)
    # The arm rings a little on the sensor spring about its stall (only the orifices damp
    # it): the mean over the last half second is the stall pressure.
    assert np.isclose(sim.state("dP")[500:].mean(), hs.stall_pressure(p), rtol=1e-3)
    assert hs.stall_pressure(p) == p.Ps - p.Pr


def test_pressures_stay_between_return_and_supply_and_the_vane_inside_its_stops():
    p = NOMINAL
    sim = step_run(p, 0.3, "nonlinear", t_end=1.0)
    for name in ("P1", "P2"):
        trace = sim.output(name)
        assert np.all(trace >= p.Pr) and np.all(trace <= p.Ps), name
    # A command past the stops, the spool's travel limited (the arm arrives at 1.2 rad/s):
    # the vane rests on its stop, pressed by the stall pressure.
    q = p.replace(current_limit_mA=0.5)
    sim = step_run(q, 3.0, "nonlinear", t_end=2.5, limits=True)
    th = sim.state("th")
    overrun = physics_coefficients(q).array[PHYSICS_FIELDS.index("stop_overrun")]
    assert q.vane_stop_rad < np.max(th) < q.vane_stop_rad + overrun
    # At rest on the stop, the stop carries the load torque D dP.
    assert np.isclose(th[-1] - q.vane_stop_rad, q.D * sim.state("dP")[-1] / q.stop_stiffness,
                      rtol=1e-3)
    for name in ("P1", "P2"):
        trace = sim.output(name)
        assert np.all(trace + ATMOSPHERE_PSI > q.vapour_pressure_psia - ROUND_OFF_PSI), name


@pytest.mark.parametrize("air", [0.0, 0.005])
def test_the_big_step_runs_through_cavitation_and_over_pressure(air):
    # The step that asks the linear model for about 14,300 psi: on the nonlinear plant the
    # arm overruns the valve's flow as it slows; the run goes on and measures it.
    lin = step_run(NOMINAL, 1.047, "linear", t_end=1.0)
    assert np.max(np.abs(lin.state("dP"))) > 5 * NOMINAL.Ps
    p = NOMINAL.replace(air_fraction=air)
    sim = step_run(p, 1.047, "nonlinear", t_end=1.0)
    m = chamber_metrics(sim)
    # The decelerating arm squeezes the meter-out chamber past the supply...
    assert m["P2_max_psi"] > p.Ps and m["P2_above_supply_s"] > 0
    # ... and no chamber's absolute pressure falls below the vapour pressure.
    for name in ("P1", "P2"):
        assert m[f"{name}_min_abs_psia"] > p.vapour_pressure_psia - ROUND_OFF_PSI
    # Liquid alone cavitates in the expanding chamber; the free air cushions it (its
    # compliance grows as the pressure falls) and keeps its pressure higher.
    if air == 0.0:
        assert m["P1_cavitating_s"] > 0
    else:
        free = chamber_metrics(step_run(p.replace(air_fraction=0.0), 1.047, "nonlinear",
                                        t_end=1.0))
        assert m["P1_min_abs_psia"] > free["P1_min_abs_psia"]
        assert m["P1_cavitating_s"] <= free["P1_cavitating_s"]
    # It still arrives: the final angle is the command's.
    assert abs(sim.state("th")[-1] - 1.047) < 0.01 * 1.047


def test_a_load_beyond_the_stall_torque_cavitates_one_chamber_and_over_pressures_the_other():
    # The load drives the arm against the valve: one chamber is squeezed past the supply
    # (no relief), the other cavitates; the run goes on.
    p = NOMINAL.replace(air_fraction=0.0)
    model = build_model(p, plant="nonlinear")
    # Twice the stall torque D (Ps - Pr), short of breaking a stop within the run.
    load_lb = 2.0 * p.D * (p.Ps - p.Pr) / p.R
    z0 = model.initial_z(inputs={"thB": NO_BARRIER_RAD, "F_load": load_lb})
    m = chamber_metrics(hs.simulate(model, 0.2, 1e-3, z0))
    squeezed, expanding = ("P1", "P2") if m["P1_max_psi"] > m["P2_max_psi"] else ("P2", "P1")
    assert m[f"{squeezed}_over_supply_psi"] > 0
    assert m[f"{expanding}_cavitating_s"] > 0
    assert m[f"{expanding}_min_abs_psia"] > p.vapour_pressure_psia - ROUND_OFF_PSI


def test_the_engine_matches_solve_ivp_on_the_same_equations():
    p = NOMINAL.replace(Tc=20.0, Ts=30.0, b_viscous=5.0)
    scenario = hs.scenarios.step(p, 0.3, 0.2, 1e-3, plant="nonlinear")
    got = scenario.simulate()
    ref = hs.simulate_reference(scenario.model, 0.2, 1e-3, scenario.z0, method="DOP853",
                                rtol=1e-10, atol=1e-10)
    # The step rule (h |lambda| <= 0.5 for RK4) keeps the angle to about 1e-6 of the step
    # and the pressure, whose fast valve content RK4 follows least well, to about 2e-5 of Ps.
    for name, scale, tol in (("th", 0.3, 1e-5), ("dP", p.Ps, 1e-4)):
        err = np.max(np.abs(got.state(name) - ref.state(name)))
        assert err < tol * scale, (name, err)


def test_the_engine_matches_solve_ivp_with_feel_in_the_loop():
    p = hs.load_parameters("worn")
    scenario = hs.scenarios.rig(p, 200, 0.05, barrier_rad=0.002, plant="nonlinear")
    got = scenario.simulate()
    ref = hs.simulate_reference(scenario.model, scenario.t_end, z0=scenario.z0,
                                controller=scenario.controller, rtol=1e-10, atol=1e-9)
    assert np.max(np.abs(got.output("F") - ref.output("F"))) < 1e-4
    assert np.array_equal(got.io, ref.io)


def test_a_batch_of_nonlinear_cases_is_each_case_alone():
    amplitudes = (0.05, 0.2, 1.047)
    scenarios = [hs.scenarios.step(NOMINAL, a, 0.4, 1e-3, plant="nonlinear")
                 for a in amplitudes]
    # The big step on liquid alone cavitates: its records show the floored pressures.
    scenarios.append(hs.scenarios.step(NOMINAL.replace(air_fraction=0.0), 1.047, 0.4, 1e-3,
                                       plant="nonlinear"))
    batch = hs.simulate_batch(scenarios, record=("th", "P1"))
    for k, s in enumerate(scenarios):
        alone = s.simulate()
        assert np.array_equal(batch.signals["th"][k], alone.state("th"))
        # (The batch sums an output's row over its non-zero terms: round-off apart.)
        assert np.allclose(batch.signals["P1"][k], alone.output("P1"), rtol=0,
                           atol=1e-12 * NOMINAL.Ps)
    assert chamber_metrics(alone)["P1_cavitating_s"] > 0
    # The big step over-pressures a chamber and runs on: no case stopped.
    assert list(batch.diverged) == [False] * 4
    assert list(batch.violation) == [0] * 4


def test_plant_is_a_parameter_every_simulation_follows():
    from hydroservo.experiments import run_experiment

    q = NOMINAL.with_overrides({"plant": "nonlinear"})
    assert build_model(q).plant == "nonlinear" and build_model(NOMINAL).plant == "linear"
    with pytest.raises(ParameterError, match="plant"):
        NOMINAL.with_overrides({"plant": "wobbly"})
    lin = run_experiment("collision-passive")
    nl = run_experiment("collision-passive", overrides={"plant": "nonlinear"})
    assert nl.parameters["plant"] == "nonlinear" and lin.parameters["plant"] == "linear"
    assert nl.metrics["peak_force_lb"] != lin.metrics["peak_force_lb"]
    step = run_experiment("gross-step", overrides={"plant": "nonlinear", "amplitude_rad": "0.2"})
    assert "Nonlinear plant" in step.notes[0]
    assert step.metrics["peak_pressure_psi"] < NOMINAL.Ps
    # The thesis's own step runs with the default settings: the chambers' excursions are
    # metrics (physics.md, "Cavitation and over-pressure").
    big = run_experiment("gross-step", overrides={"plant": "nonlinear"})
    m = big.metrics
    for name in ("P1", "P2"):
        assert m[f"{name}_over_supply_psi"] == m[f"{name}_max_psi"] - NOMINAL.Ps
        assert m[f"{name}_over_rating_psi"] == (m[f"{name}_max_psi"]
                                               - NOMINAL.actuator_rating_psi)
        assert m[f"{name}_min_abs_psia"] > NOMINAL.vapour_pressure_psia - ROUND_OFF_PSI
    assert {"P1_psi", "P2_psi"} <= set(big.traces["step"])
    assert any(n.startswith("Chambers") for n in big.notes)


def test_the_measured_response_of_the_linear_plant_is_its_transfer_function():
    from hydroservo.analysis.measured import measured_position_response
    from hydroservo.analysis.response import position_response

    f = np.array([0.3, 2.0, 4.0, 8.0])
    mag, phase, _ = measured_position_response(NOMINAL, f, 0.01, plant="linear")
    ref_mag, ref_phase, _ = position_response(hs.servo_loop(NOMINAL), f)
    assert np.allclose(mag, ref_mag, rtol=1e-4)
    assert np.allclose(phase, ref_phase, atol=1e-3)


def test_gross_frequency_on_the_nonlinear_plant_is_measured_at_an_amplitude():
    from hydroservo.experiments import run_experiment

    small = run_experiment("gross-frequency", overrides={
        "plant": "nonlinear", "amplitude_rad": "1e-4", "n_measured": "12"})
    assert any("measured" in n for n in small.notes)
    # At a small amplitude the measured nonlinear response is the linear one (on the same
    # frequencies: the metrics interpolate between them).
    from hydroservo.analysis.response import position_response

    q = NOMINAL.replace(TG=small.parameters["TG"], PG=small.parameters["PG"])
    f = np.logspace(np.log10(0.1), np.log10(20.0), 12)
    _, _, linear = position_response(hs.servo_loop(q), f)
    for key in ("bandwidth_hz", "phase90_hz"):
        assert np.isclose(small.metrics[key], linear[key], rtol=2e-3), key


def test_an_experiment_that_needs_the_linear_equilibrium_refuses_the_nonlinear_plant():
    from hydroservo.errors import SettingError

    model = build_model(NOMINAL, plant="nonlinear")
    with pytest.raises(SettingError, match="plant"):
        model.equilibrium(model.modes[1])


def test_the_nonlinear_plant_refuses_exact_transitions_it_does_not_have():
    """Its M leaves dP's flow balance to the right-hand side: expm(M h) is no transition of
    it, so tables() refuses; the linear plant's are still there, and the engine runs both."""
    p = hs.load_parameters("worn")
    nonlinear = build_model(p, "servo", plant="nonlinear")
    with pytest.raises(ValueError, match="no exact transitions"):
        nonlinear.tables(1 / p.update_hz)
    step, sub, n_sub = build_model(p, "servo").tables(1 / p.update_hz)
    assert step.shape == sub.shape and n_sub >= 1
    run = hs.simulate(nonlinear, 0.01, z0=nonlinear.initial_z(), dt=1 / p.update_hz)
    assert np.isfinite(run.z).all()
