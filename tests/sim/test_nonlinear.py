"""The nonlinear servo plant: the checks of physics.md (linearization, small-amplitude
limit, closed forms, physical range) and the engine against solve_ivp on its equations."""

import control as ct
import numpy as np
import pytest

import hydroservo as hs
from hydroservo.errors import ParameterError, PhysicalRangeError
from hydroservo.model.physics import equivalent_linear, physics_coefficients
from hydroservo.model.plant import NO_BARRIER_RAD, actuator, servovalve
from hydroservo.sim.hybrid import build_model
from hydroservo.sim.linearize import linearize_physics

NOMINAL = hs.load_parameters("nominal")


def linear_plant(p):
    """The thesis's plant, inputs i and T_ext, outputs th and dP."""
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


def test_derived_coefficients_meet_the_linear_constraints():
    p = NOMINAL.replace(leak_external_share=0.3)
    c = physics_coefficients(p)
    assert np.isclose(c.k * np.sqrt((p.Ps - p.Pr) / 2), p.KS, rtol=1e-15)
    assert np.isclose(2 * c.beta / c.V0, 2 / p.C, rtol=1e-15)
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
