"""Backlash from seal flexion in the nonlinear plant: off, the plant is the one without it;
on, the vane moves through the dead band without the bar, the closed forms still hold once
it is taken up, and the engine agrees with solve_ivp on the same equations."""

import numpy as np
import pytest

import hydroservo as hs
from hydroservo.errors import ParameterError
from hydroservo.model.physics import physics_coefficients
from hydroservo.model.plant import NO_BARRIER_RAD
from hydroservo.sim.hybrid import build_model
from hydroservo.sim.servo import PHYSICS_STATES, VANE_STATES

NOMINAL = hs.load_parameters("nominal")


def step_run(p, amplitude=0.1, t_end=0.3, dt=1e-3):
    return hs.scenarios.step(p, amplitude, t_end, dt, plant="nonlinear").simulate()


def test_negative_backlash_is_refused_naming_the_parameter():
    with pytest.raises(ParameterError, match="backlash_rad"):
        NOMINAL.replace(backlash_rad=-1e-3)


def test_backlash_off_is_the_plant_without_the_vane_state():
    model = build_model(NOMINAL, plant="nonlinear")
    assert not set(VANE_STATES) & set(model.states)
    assert len(model.phys_idx) == len(PHYSICS_STATES)
    # Off, the coupling's parameters are never read: any values give the same run, bit
    # for bit.
    plain = step_run(NOMINAL.replace(Tc=20.0, Ts=30.0))
    other = step_run(NOMINAL.replace(Tc=20.0, Ts=30.0, seal_stiffness=3.0,
                                     seal_damping_ratio=2.0, vane_inertia_share=0.7))
    for name in ("th", "th_dot", "dP", "P_mean"):
        assert np.array_equal(plain.state(name), other.state(name)), name


def valve_run(p, current_mA, t_end=1.0):
    """The valve loop (no analog loops) with the valve current held, the arm free."""
    model = build_model(p, loop="valve", plant="nonlinear")
    z0 = model.initial_z(inputs={"i_da": current_mA, "thB": NO_BARRIER_RAD})
    return hs.simulate(model, t_end, 1e-3, z0)


def test_inside_the_dead_band_the_vane_moves_and_the_bar_does_not():
    band = 0.01
    p = NOMINAL.replace(backlash_rad=band)
    sim = valve_run(p, 0.1)
    th, vane = sim.state("th"), sim.state("th_vane")
    inside = vane < 0.4 * band  # the gap stays inside half the band
    assert inside.sum() > 5 and vane[inside].max() > 0.1 * band
    # Nothing acts on the free bar until the vane takes up the band: it does not move.
    assert np.all(th[inside] == 0.0) and np.all(sim.state("th_dot")[inside] == 0.0)
    # Inside the band the vane runs unloaded: at the valve's no-load speed KS i / D.
    assert np.isclose(sim.state("w_vane")[-1], hs.no_load_speed(p, 0.1), rtol=1e-5)
    # Taken up, the band passes the vane's push on to the bar (which, frictionless,
    # then coasts ahead within the band).
    assert th[-1] > 0.5 * sim.state("w_vane")[-1] * sim.t[-1]
    # Without backlash the bar moves with the vane from the start.
    rigid = valve_run(NOMINAL, 0.1)
    assert np.all(rigid.state("th")[1:] > 0.0)


def test_a_vanishing_dead_band_on_a_stiff_coupling_is_the_rigid_plant():
    # The coupling's compliance is the only difference left: it shrinks as the seal
    # stiffens.
    rigid = step_run(NOMINAL).state("th")
    errors = []
    for k in (1.68e6, 1.68e7, 1.68e8):
        got = step_run(NOMINAL.replace(backlash_rad=1e-9, seal_stiffness=k)).state("th")
        errors.append(np.max(np.abs(got - rigid)))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.1 * errors[0]


def test_the_coupling_is_damped_at_its_ratio_on_the_reduced_inertia():
    p = NOMINAL.replace(backlash_rad=1e-3, vane_inertia_share=0.2, seal_damping_ratio=0.3)
    c = physics_coefficients(p)
    assert np.isclose(c.I_vane + c.I_bar, p.I, rtol=1e-15)
    reduced = c.I_vane * c.I_bar / p.I
    assert np.isclose(c.B_seal, 2 * 0.3 * np.sqrt(p.seal_stiffness * reduced), rtol=1e-15)


def reference_errors(p, dt, amplitude=0.05, t_end=0.2):
    scenario = hs.scenarios.step(p, amplitude, t_end, dt, plant="nonlinear")
    got = scenario.simulate()
    ref = hs.simulate_reference(scenario.model, t_end, dt, scenario.z0, method="DOP853",
                                rtol=1e-10, atol=1e-10)
    return {name: np.max(np.abs(got.state(name) - ref.state(name)))
            for name in ("th", "th_vane", "dP")}


def test_the_engine_matches_solve_ivp_with_backlash():
    # The coupling's torque has a kink where the band is taken up (its slope jumps to
    # K_seal within a sub-step, not located): there RK4 falls to first order, so the
    # engine's error is larger than the rigid plant's and shrinks about with the step.
    # On liquid alone (air_fraction 0), as docs/nonlinear.md's figures: below about 5e-4 s
    # the sub-steps are the step rule's, not the output step's, and the error stops
    # shrinking; with the default free air the take-up falls elsewhere within them and
    # 1e-3 s is already there (8e-7 rad, 7e-6 rad on the vane: inside the bounds below).
    plain = NOMINAL.replace(backlash_rad=2e-3, air_fraction=0.0)
    assert reference_errors(NOMINAL.replace(backlash_rad=2e-3), 1e-3)["th"] < 2e-4 * 0.05
    coarse = reference_errors(plain, 1e-3)
    for p, err in ((plain, coarse),
                   (plain.replace(Tc=20.0, Ts=30.0, b_viscous=5.0), None)):
        err = reference_errors(p, 1e-3) if err is None else err
        assert err["th"] < 2e-4 * 0.05 and err["th_vane"] < 2e-4 * 0.05, err
        assert err["dP"] < 3e-4 * p.Ps, err
    finer = reference_errors(plain, 2.5e-4)
    for name in finer:
        assert finer[name] < 0.5 * coarse[name], name
