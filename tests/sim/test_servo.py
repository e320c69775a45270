"""The nonlinear servo's pieces (hydroservo.sim.servo): the regularised orifice root, the
chamber pressures, the physical-range check and the step rule."""

import math

import numpy as np
import pytest

from hydroservo.catalog import NOMINAL
from hydroservo.sim.hybrid import build_model
from hydroservo.sim.servo import (
    RK4_RATE_STEP,
    TRAVEL,
    VIOLATIONS,
    chamber_pressures,
    describe_violation,
    servo_rate,
    servo_substeps,
    servo_violation,
    signed_root,
)
from hydroservo.sim.simulate import check_physical

LAM = 10.0


def test_the_root_is_the_signed_square_root_above_the_laminar_drop():
    for dp in (LAM, 11.0, 600.0):
        assert signed_root(dp, LAM) == math.sqrt(dp)
        assert signed_root(-dp, LAM) == -math.sqrt(dp)


def test_below_it_a_cubic_meets_the_root_in_value_and_slope():
    h = 1e-7
    below = signed_root(LAM - h, LAM)
    assert below == pytest.approx(math.sqrt(LAM), rel=1e-7)
    slope_in = (signed_root(LAM, LAM) - signed_root(LAM - h, LAM)) / h
    slope_out = (signed_root(LAM + h, LAM) - signed_root(LAM, LAM)) / h
    assert slope_in == pytest.approx(slope_out, rel=1e-5)
    assert slope_out == pytest.approx(0.5 / math.sqrt(LAM), rel=1e-5)
    # a finite slope at zero drop, and odd
    assert signed_root(h, LAM) / h == pytest.approx(1.25 / math.sqrt(LAM), rel=1e-6)
    for dp in np.linspace(-LAM, LAM, 21):
        assert signed_root(-dp, LAM) == -signed_root(dp, LAM)


@pytest.fixture(scope="module")
def plant():
    return build_model(NOMINAL, plant="nonlinear")


def _z(plant, **states):
    return plant.initial_z(states=states)


def test_the_chambers_share_the_load_pressure_about_their_mean(plant):
    p = NOMINAL
    z = _z(plant, dP=300.0, P_mean=-50.0)
    p1, p2 = chamber_pressures(z, plant.phys_idx, plant.phys_par)
    assert p1 - p2 == pytest.approx(300.0)
    assert (p1 + p2) / 2 == pytest.approx((p.Ps + p.Pr) / 2 - 50.0)


def test_the_range_check_names_what_left_the_physical_range(plant):
    p, idx, par = NOMINAL, plant.phys_idx, plant.phys_par
    assert servo_violation(_z(plant), idx, par) == 0
    # a chamber below vacuum or above the supply is physics the plant integrates through
    # (physics.md, "Cavitation and over-pressure"), not a violation
    assert servo_violation(_z(plant, dP=p.Ps + 40.0), idx, par) == 0
    assert servo_violation(_z(plant, P_mean=p.Ps), idx, par) == 0
    assert servo_violation(_z(plant, th=p.vane_stop_rad + 1.0), idx, par) == TRAVEL
    for code, words in VIOLATIONS.items():
        assert describe_violation(code) == words
    with pytest.raises(Exception, match="stop"):
        check_physical(plant, _z(plant, th=p.vane_stop_rad + 1.0), 0.5)
    check_physical(plant, _z(plant, dP=p.Ps + 40.0), 0.5)  # cavitating: nothing raised


def test_the_step_rule_takes_the_fewest_substeps_that_keep_h_times_the_rate_small(plant):
    z, idx, par = _z(plant, xs=5.0, dP=400.0), plant.phys_idx, plant.phys_par
    rate = servo_rate(z, idx, par)
    assert rate > 0
    counts = []
    for h in (1e-5, 1e-4, 1e-3, 1e-2):
        n = servo_substeps(z, idx, par, h)
        assert h / n * rate <= RK4_RATE_STEP
        assert n == 1 or h / (n - 1) * rate > RK4_RATE_STEP  # and no fewer would do
        counts.append(n)
    assert counts == sorted(counts) and counts[-1] > counts[0]
    # an open valve against a load is a faster plant than one at rest
    assert rate > servo_rate(_z(plant), idx, par)
