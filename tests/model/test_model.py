"""The plant and loops: reduced forms, design rules, responses (computed facts)."""

import control as ct
import numpy as np
import pytest

from hydroservo.analysis import poles as pl
from hydroservo.catalog import NOMINAL
from hydroservo.model import loops
from hydroservo.model.plant import actuator
from hydroservo.sim import scenarios
from hydroservo.sim.hybrid import build_model
from hydroservo.sim.simulate import simulate


def step_response(p, amplitude_rad, t_end, dt, method="exact", rk4_step_s=None):
    """The linear step of the position command, by the engine (``method``: exact or RK4)."""
    return simulate(scenarios.step(p, amplitude_rad, t_end, dt, limits=False), method=method,
                    rk4_step_s=rk4_step_s)


def test_actuator_reduces_to_KH_wH2_over_hydraulic_quadratic():
    p = NOMINAL
    G = ct.tf(actuator(p)["th_dot", "xs"])
    expected = ct.tf([p.KH * p.wH**2], [1, 2 * p.zH * p.wH, p.wH**2])
    s = 1j * np.logspace(0, 3, 20)
    assert np.allclose(G(s), expected(s), rtol=1e-9)


def test_rate_loop_open_has_order_six_with_the_lead_zero():
    p = NOMINAL
    L = loops.rate_loop_open(p)
    poles = np.sort_complex(L.poles())
    assert len(poles) == 6
    assert np.allclose(L.zeros(), [-p.wD])
    for expected in (-p.wF, -p.wG, *pl.hydraulic_poles(p)):
        assert np.min(np.abs(poles - expected)) < 1e-6 * abs(expected)








def test_rk4_and_exact_step_responses_agree():
    exact = step_response(NOMINAL, 1.047, 0.5, 1e-3, "exact")
    rk4 = step_response(NOMINAL, 1.047, 0.5, 1e-3, "rk4")
    assert np.max(np.abs(exact.state("th") - rk4.state("th"))) < 1e-8


def test_exact_step_matches_python_control_step_response():
    sim = step_response(NOMINAL, 1.0, 0.3, 1e-3)
    sys = loops.servo_loop(NOMINAL)["th", "thc"]
    ref = ct.step_response(sys, T=sim.t)
    assert np.allclose(sim.state("th"), np.squeeze(ref.outputs), atol=1e-9)


def test_static_contact_force_equals_rate_over_FG_for_the_linear_law():
    p = NOMINAL.replace(pressure_limit_psi=None)
    model = build_model(p, "fine")
    rate = 0.05
    z0 = model.initial_z(inputs={"thc_rate": rate, "thB": 0.01})
    sim = simulate(model, 3.0, 1e-3, z0, record_every=0)
    force = sim.output("F")[-1]
    assert force == pytest.approx(rate / p.FG, rel=1e-6)


def test_steady_velocity_under_a_load_is_FG_times_load():
    p = NOMINAL
    model = build_model(p, "fine")
    z0 = model.initial_z(inputs={"thB": 1e3, "F_load": 50.0})
    sim = simulate(model, 2.0, 1e-3, z0)
    assert sim.state("th_dot")[-1] == pytest.approx(-p.FG * 50.0, rel=1e-6)


def test_pressure_limit_bounds_the_pressure_and_the_static_force():
    p = NOMINAL.replace(FG=0.0, FG1=0.0)
    model = build_model(p, "fine")
    z0 = model.initial_z(inputs={"thc_rate": 0.25, "thB": 0.05})
    sim = simulate(model, 2.0, 1e-4, z0)
    assert np.max(np.abs(sim.state("dP"))) <= p.pressure_limit_psi * (1 + 1e-12)
    # An ideal relief holds dP at the limit whatever the flow, so nothing damps the arm on
    # the sensor spring: it rings about the balance R F = D P_max, which the mean shows.
    period = 2 * np.pi / np.sqrt(p.R * p.KC / p.I)
    last = sim.t > sim.t[-1] - 10 * period
    mean_force = np.trapezoid(sim.output("F")[last], sim.t[last]) / (10 * period)
    assert mean_force == pytest.approx(p.D * p.pressure_limit_psi / p.R, rel=2e-2)


def test_contact_creates_no_energy_in_a_passive_bounce():
    # Loops off (PG = TG = 0, no computer): the arm coasts into the sensor spring; the
    # total energy (kinetic + sensor spring + oil spring) can only fall (leakage damps).
    p = NOMINAL.replace(PG=0.0, TG=0.0, FG=0.0, FG1=0.0, pressure_limit_psi=None)
    model = build_model(p, "servo")
    z0 = model.initial_z(states={"th_dot": 0.2}, inputs={"thB": 0.001})
    sim = simulate(model, 0.2, 1e-5, z0)
    th, w, dP = sim.state("th"), sim.state("th_dot"), sim.state("dP")
    gap = np.maximum(th - 0.001, 0.0)
    energy = 0.5 * p.I * w**2 + 0.5 * p.R * p.KC * gap**2 + 0.25 * p.C * dP**2
    assert sim.in_contact().any()
    assert np.all(np.diff(energy) <= 1e-9 * energy[0])


def test_contact_resonance_matches_sensor_and_oil_springs_without_the_servo():
    p = NOMINAL.replace(PG=0.0, TG=0.0, FG1=0.0, RL=1e12)  # no loops, no leakage
    poles = loops.servo_loop(p, contact=True).poles()
    w = np.max(np.abs(poles[np.abs(poles) < 400]))
    assert w == pytest.approx(np.sqrt((p.R * p.KC + p.I * p.wH**2) / p.I), rel=1e-6)




def test_breakaway_barrier_falls_away_above_its_load():
    p = NOMINAL.replace(pressure_limit_psi=None)
    model = build_model(p, "fine", breakaway_lb=20.0)
    z0 = model.initial_z(inputs={"thc_rate": 0.25, "thB": 0.05})
    sim = simulate(model, 0.5, 1e-4, z0)
    force = sim.output("F")
    # Samples fall on the output grid; the last one in contact is within one step's rise
    # (KC times the approach rate) below the breakaway load, and none is above it.
    rise_per_step = p.KC * 0.25 * 1e-4
    assert 20.0 - rise_per_step < force.max() <= 20.0
    broken = np.array([model.modes[m].contact == 2 for m in sim.mode])
    assert broken[-1] and np.all(force[broken] == 0.0)


def test_valve_current_limit_bounds_the_current_the_valve_sees():
    p = NOMINAL.replace(current_limit_mA=5.0, pressure_limit_psi=None)
    model = build_model(p, "servo")
    sim = simulate(model, 0.3, 1e-4, model.initial_z(inputs={"thc": 1.0, "thB": 1e3}))
    assert np.max(np.abs(sim.output("i"))) <= 5.0 + 1e-9
    assert np.max(np.abs(sim.output("i_cmd"))) > 5.0  # the loops asked for more
    assert np.max(np.abs(sim.state("xs"))) <= 5.0 * (1 + 0.2)  # second-order valve overshoot


def test_a_scheduled_command_jump_leaves_a_saturated_valve_current():
    # Regression: the mode must follow a held-input jump, not only crossings in motion.
    p = NOMINAL.replace(current_limit_mA=5.0, pressure_limit_psi=None)
    model = build_model(p, "servo")
    sim = simulate(model, 0.5, 1e-4, model.initial_z(inputs={"thc": 1.047, "thB": 1e3}),
                   schedule=[(0.02, "thc", 0.0)])
    assert abs(sim.state("th")[-1]) < 1e-3
    assert np.max(np.abs(sim.output("i"))) <= 5.0 + 1e-9


def test_a_barrier_moved_behind_the_arm_is_in_contact_at_once():
    model = build_model(NOMINAL, "servo")
    sim = simulate(model, 0.06, 1e-4, model.initial_z(inputs={"thB": 1e3}),
                   schedule=[(0.05, "thB", -0.001)])
    k = int(round(0.05 / 1e-4))
    assert model.modes[sim.mode[k]].contact == 1
    assert sim.output("F")[k] == pytest.approx(NOMINAL.KC * 0.001)


def test_rk4_error_falls_with_the_fourth_power_of_its_step():
    exact = step_response(NOMINAL, 1.0, 0.3, 1e-3, "exact").state("th")
    errors = [np.max(np.abs(step_response(NOMINAL, 1.0, 0.3, 1e-3, "rk4",
                                          rk4_step_s=h).state("th") - exact))
              for h in (1e-3, 5e-4)]
    assert 12 < errors[0] / errors[1] < 20  # 2^4 = 16 for a 4th-order method
