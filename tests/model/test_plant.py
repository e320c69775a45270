"""The plant blocks (hydroservo.model.plant) against their equations."""

import control as ct
import numpy as np
import pytest

from hydroservo.catalog import NOMINAL
from hydroservo.model.plant import actuator, force_sensor, servovalve

S = 1j * np.logspace(0, 4, 25)


def test_the_servovalve_is_a_unit_gain_second_order_lag():
    p = NOMINAL
    got = ct.tf(servovalve(p))(S)
    np.testing.assert_allclose(got, p.wV**2 / (S**2 + 2 * p.zV * p.wV * S + p.wV**2),
                               rtol=1e-10)
    poles = servovalve(p).poles()
    np.testing.assert_allclose(np.abs(poles), p.wV, rtol=1e-12)          # |p| = wV
    np.testing.assert_allclose(-np.real(poles) / np.abs(poles), p.zV, rtol=1e-12)


def test_the_actuator_turns_a_torque_into_an_angle_through_the_inertia_and_the_oil():
    p = NOMINAL
    sys = actuator(p)
    assert sys.state_labels == ["th", "th_dot", "dP"]
    # th_dot = th' (the angle integrates the rate)
    np.testing.assert_allclose(ct.tf(sys["th", "xs"])(S), ct.tf(sys["th_dot", "xs"])(S) / S,
                               rtol=1e-9)
    # a torque with the valve shut: I th'' = D dP - T_ext, and the motion builds the
    # pressure dP (s + k/RL) = -k D th' (k = 2/C) that resists it
    k = 2 / p.C
    want = -(S + k / p.RL) / (p.I * S * (S + k / p.RL) + k * p.D**2)
    np.testing.assert_allclose(ct.tf(sys["th_dot", "T_ext"])(S), want, rtol=1e-9)
    dP = -k * p.D / (S + k / p.RL) * want
    np.testing.assert_allclose(ct.tf(sys["dP", "T_ext"])(S), dP, rtol=1e-9)


@pytest.mark.parametrize("contact", [False, True])
def test_the_sensor_is_a_spring_against_the_barrier_only_in_contact(contact):
    p = NOMINAL
    th, th_b, load = 0.012, 0.01, 3.5
    F, T = force_sensor(p, contact).D @ np.array([th, th_b, load])
    want = (p.KC * (th - th_b) if contact else 0.0) + load
    assert F == pytest.approx(want) and T == pytest.approx(p.R * want)
