"""The nonlinear plant's coefficients and closed forms (hydroservo.model.physics)."""

import math

import pytest

from hydroservo.catalog import NOMINAL
from hydroservo.errors import ParameterError
from hydroservo.model.physics import (
    PHYSICS_FIELDS,
    air_ratio,
    equivalent_linear,
    loaded_speed,
    mixture_bulk_modulus,
    no_load_speed,
    null_pressure_abs,
    physics_coefficients,
    stall_pressure,
)


def test_the_orifice_and_the_volume_reproduce_the_linear_coefficients():
    p = NOMINAL
    c = physics_coefficients(p)
    assert c.k * math.sqrt((p.Ps - p.Pr) / 2) == pytest.approx(p.KS, rel=1e-12)
    # V0 = beta_eff C at the null pressure: the liquid's beta without free air
    liquid = physics_coefficients(p.replace(air_fraction=0.0))
    assert liquid.V0 == p.beta * p.C and liquid.beta == p.beta
    assert c.V0 == pytest.approx(mixture_bulk_modulus(
        null_pressure_abs(p), p.beta, air_ratio(p.air_fraction), p.polytropic_index) * p.C,
        rel=1e-12)
    assert c.V0 < liquid.V0  # the free air softens the mixture
    given = physics_coefficients(p.replace(V0=2 * p.beta * p.C, air_fraction=0.0))
    assert given.beta == pytest.approx(2 * p.beta)  # V0 / C: the same C
    # with free air, the liquid's beta is solved back so that beta_eff(null) C = V0
    aired = p.replace(V0=2 * p.beta * p.C)
    back = physics_coefficients(aired)
    assert mixture_bulk_modulus(null_pressure_abs(aired), back.beta, air_ratio(
        aired.air_fraction), aired.polytropic_index) * p.C == pytest.approx(aired.V0, rel=1e-9)
    assert c.I_vane + c.I_bar == pytest.approx(p.I)
    assert c.I_vane == pytest.approx(p.vane_inertia_share * p.I)


def test_the_array_holds_each_coefficient_at_its_fields_place():
    c = physics_coefficients(NOMINAL)
    assert len(c.array) == len(PHYSICS_FIELDS)
    for name, attr in [("k", c.k), ("V0", c.V0), ("G_int", c.G_int), ("I_bar", c.I_bar),
                       ("Ps", NOMINAL.Ps), ("I", NOMINAL.I)]:
        assert c.array[PHYSICS_FIELDS.index(name)] == attr


@pytest.mark.parametrize("share", [0.0, 0.3, 1.0])
def test_unworn_leakage_is_rl_however_it_is_shared(share):
    p = NOMINAL.replace(leak_external_share=share)
    c = physics_coefficients(p)
    assert c.leakage_resistance == pytest.approx(p.RL, rel=1e-12)
    assert equivalent_linear(p) is p


def test_wear_grows_the_internal_leakage_with_the_cube_of_the_clearance():
    p = NOMINAL.replace(clearance_ratio=1.5)
    c = physics_coefficients(p)
    assert c.G_int == pytest.approx(1.5**3 / p.RL)
    assert equivalent_linear(p).RL == pytest.approx(p.RL / 1.5**3)
    assert equivalent_linear(p).replace(RL=p.RL) == p


def test_a_chamber_volume_that_would_turn_negative_is_refused():
    p = NOMINAL
    with pytest.raises(ParameterError, match="V0"):
        physics_coefficients(p.replace(V0=0.9 * p.D * p.vane_stop_rad))


def test_the_speeds_are_the_orifice_flow_over_the_displacement():
    p = NOMINAL
    span = stall_pressure(p)
    assert span == p.Ps - p.Pr
    assert no_load_speed(p, 2.0) == pytest.approx(p.KS * 2.0 / p.D)
    assert no_load_speed(p, -2.0) == -no_load_speed(p, 2.0)
    c = physics_coefficients(p)
    # half the stall pressure: the flow falls by sqrt(1/2), the leakage takes its share
    half = loaded_speed(p, 2.0, span / 2)
    assert half == pytest.approx((p.KS * 2.0 * math.sqrt(0.5) - c.G_int * span / 2) / p.D)
    # at stall no oil passes the orifices: only the leakage moves the vane
    assert loaded_speed(p, 2.0, span) == pytest.approx(-c.G_int * span / p.D)


def test_the_spool_travel_caps_the_speed():
    p = NOMINAL.replace(current_limit_mA=3.0)
    assert no_load_speed(p, 10.0) == no_load_speed(p, 3.0)
    assert no_load_speed(p, -10.0) == no_load_speed(p, -3.0)


def test_the_closed_form_is_refused_where_it_does_not_hold():
    p = NOMINAL
    with pytest.raises(ParameterError, match="stall"):
        loaded_speed(p, 1.0, 1.01 * stall_pressure(p))
    with pytest.raises(ParameterError, match="leak_external_share"):
        loaded_speed(p.replace(leak_external_share=0.5), 1.0, 0.0)
