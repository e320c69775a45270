"""Pole helpers and static (DC) facts, against their closed forms."""

import math

import numpy as np
import pytest

from hydroservo.analysis import poles as pl
from hydroservo.analysis import response, statics
from hydroservo.model.control_laws import ForceLaw


def test_contact_resonance_is_the_pair_nearest_the_sensor_and_oil_springs(nominal):
    w = pl.sensor_and_oil_rad_s(nominal)
    assert w == pytest.approx(math.sqrt((nominal.R * nominal.KC + nominal.I * nominal.wH**2)
                                        / nominal.I))
    near, far = complex(-5, 0.9 * w), complex(-1, 3 * w)
    poles = [near, near.conjugate(), far, far.conjugate(), -100.0]
    assert pl.contact_resonance(poles, nominal) == near
    assert pl.contact_resonance([-1.0, -2.0], nominal) is None


def test_static_contact_stiffness_is_the_sensor_in_series_with_the_leakage_droop(nominal):
    p = nominal.replace(FG1=0.0, PF=0.0)
    droop = p.R / (p.D * p.RL * p.KS * p.PG)
    assert statics.static_contact_stiffness(p) == pytest.approx(1 / (1 / p.KC + droop),
                                                                rel=1e-9)


def test_static_force_is_the_setpoint_plus_rate_over_FG(nominal):
    assert statics.static_force(nominal, 0.25) == pytest.approx(0.25 / nominal.FG)
    assert statics.static_force(nominal, 0.0, 10.0) == pytest.approx(10.0)
    law = ForceLaw("square", ref_lb=10.0)
    F = statics.static_force(nominal, 0.25, 0.0, law)
    assert law(F) == pytest.approx(0.25 / nominal.FG)
    assert statics.static_force(nominal.replace(FG=0.0), 0.25) == math.inf


def test_load_release_metrics_read_a_ramp_and_its_stop():
    t = np.linspace(0.0, 1.0, 1001)
    v = np.where((t >= 0.2) & (t < 0.6), -0.5, 0.0)
    th = np.concatenate([[0.0], np.cumsum(v[:-1] * np.diff(t))])
    m = response.load_release_metrics(t, th, v, 0.2, 0.6)
    assert m["rate_rad_s"] == pytest.approx(-0.5)
    assert m["drift_after_release_rad"] == pytest.approx(0.0, abs=1e-12)
    assert m["position_at_release_rad"] == pytest.approx(-0.2, rel=1e-2)


def test_setpoint_metrics_measure_overshoot_only_after_contact():
    F = np.array([30.0, 0.0, 5.0, 14.0, 11.0, 10.0])
    contact = np.array([False, False, True, True, True, True])
    m = response.setpoint_metrics(F, contact, 10.0)
    assert (m["final_force_lb"], m["force_error_lb"], m["overshoot_lb"]) == (10.0, 0.0, 4.0)


def test_one_pole_s_hz_and_zeta_are_the_array_helpers_for_a_pole_that_may_be_missing():
    for s in (-3 + 4j, -0.2 + 50j, -7.0 + 0j, 1 + 2j):
        assert pl.pole_hz(s) == pytest.approx(pl.natural_frequency(s) / (2 * math.pi), rel=1e-15)
        assert pl.pole_zeta(s) == pytest.approx(pl.damping_ratio(s), rel=1e-15)
    assert pl.pole_zeta(-3 + 4j) == 0.6
    for missing in (None, complex(math.nan, 1.0), complex(math.inf, 0.0)):
        assert math.isnan(pl.pole_hz(missing)) and math.isnan(pl.pole_zeta(missing))
