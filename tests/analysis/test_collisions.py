"""Barrier collisions of the digital rig: the set-up realises the nearest machine settings,
the columnar set-up is the per-case one, placements and their verdict add up."""

import math

import numpy as np
import pytest

from hydroservo.analysis import collisions as co
from hydroservo.catalog import load_parameters
from hydroservo.computer.scaling import (
    RATE_HOLD_UPDATES,
    physical_fg,
    rate_per_comrat,
    shift_for_fg,
)
from hydroservo.errors import SettingError
from hydroservo.sim.scenarios import digital_interface, servo_params

BARRIER = 0.005


@pytest.fixture(scope="module")
def worn():
    return load_parameters("worn")


def test_placements_spread_over_one_da_step():
    b = co.placement_barriers(0.005, 8e-4, 4)
    assert b == [0.005 + 8e-4 * j / 4 for j in range(4)]
    assert co.placement_barriers(0.005, 8e-4, 1) == [0.005]


@pytest.mark.parametrize("fg", [0.0011, 0.0024, 0.0035, 0.02])
def test_the_shift_realises_the_fg_nearest_the_requested_one(worn, fg):
    servo, iface, comrat, m, threshold, n_avg = co.prepare_collision(
        co.CollisionCase(worn, 0.0324, fg, BARRIER, 0.5))
    assert servo == servo_params(worn) and servo.FG == 0.0
    assert iface == digital_interface(worn, fg)
    assert m["fg_shift"] == iface.force_shift == shift_for_fg(fg, worn.interface).setting
    assert m["fg_realised"] == physical_fg(iface)
    # nearest in ratio: no other shift is closer, so the realised FG is within sqrt 2
    others = [physical_fg(iface, s) for s in range(18)]
    assert abs(math.log(m["fg_realised"] / fg)) == min(abs(math.log(f / fg)) for f in others)
    assert abs(math.log(m["fg_realised"] / fg)) <= math.log(2) / 2
    # the rate by the nearest COMRAT word
    unit = rate_per_comrat(iface)
    assert m["comrat"] == comrat == round(0.0324 / unit)
    assert m["rate_realised"] == comrat * unit
    assert threshold > 0 and n_avg == 1  # no hum or noise: nothing averaged


def test_a_case_feel_cannot_run_is_refused_before_anything_runs(worn):
    unit = rate_per_comrat(worn.interface)
    with pytest.raises(SettingError, match="half a COMRAT count"):
        co.prepare_collision(co.CollisionCase(worn, 0.4 * unit, 0.0048, BARRIER, 0.5))
    with pytest.raises(SettingError, match="RATDLY"):
        co.prepare_collision(co.CollisionCase(
            worn, 0.0324, 0.0048, BARRIER, RATE_HOLD_UPDATES / worn.update_hz))
    with pytest.raises(SettingError, match="FG = 0"):
        co.prepare_collision(co.CollisionCase(worn, 0.0324, 0.0, BARRIER, 0.5))


def test_the_columnar_set_up_is_the_per_case_one(worn):
    sets = (worn.replace(FG=0.0024), worn.replace(FG=0.0096), worn.replace(FG=0.0030))
    index = np.array([0, 1, 2, 0, 1])
    rate = np.array([0.0324, 0.0135, 0.0324, 0.0135, 0.0324])
    barrier = np.array([0.005, 0.004, 0.006, 0.005, 0.0045])
    n = len(rate)
    cases = co.CollisionArrays(sets, index, rate, barrier, np.full(n, 0.5), np.full(n, 0.5),
                               np.zeros(n, dtype=np.int64), np.ones(n, dtype=np.int64))
    prep = co.prepare_collision_arrays(cases)
    for i in range(n):
        p = sets[index[i]]
        _, iface, _, m, threshold, n_avg = co.prepare_collision(
            co.CollisionCase(p, rate[i], p.FG, barrier[i], 0.5))
        for key in co.PREPARED_METRICS:
            assert prep[key][i] == m[key], (i, key)
        assert prep["interfaces"][prep["iface_key"][i]] == iface
        assert (prep["threshold_lb"][i], prep["n_average"][i]) == (threshold, n_avg)


def test_placed_collisions_judge_a_case_over_its_placements(worn):
    q = worn.interface.rad_per_count
    case = co.CollisionCase(worn, 0.0324, 0.0096, BARRIER, 1.0)
    placed = co.placed_collisions([case], [3])[0]
    each = co.run_collisions([co.CollisionCase(worn, 0.0324, 0.0096, b, 1.0)
                              for b in co.placement_barriers(BARRIER, q, 3)])
    m = placed["metrics"]
    hunting = sum(r["metrics"]["limit_cycle"] for r in each)
    assert (m["n_placements"], m["n_hunting_placements"]) == (3, hunting)
    assert m["limit_cycle_share"] == hunting / 3 and m["limit_cycle"] == (hunting > 0)
    assert m["placement_step_rad"] == q / 3 and m["first_barrier_rad"] == BARRIER
    assert m["barrier_rad"] in co.placement_barriers(BARRIER, q, 3)
    columns = co.placed_collision_columns(co.CollisionArrays(
        (worn.replace(FG=0.0096),), np.zeros(1, dtype=np.int64), np.array([0.0324]),
        np.array([BARRIER]), np.array([1.0]), np.array([0.5]), np.zeros(1, dtype=np.int64),
        np.array([3])))
    assert columns.kind[0] == co.SETTLED_OR_CYCLING
    for key in columns.layouts[co.SETTLED_OR_CYCLING]:
        got, want = columns.values[key][0], m[key]
        assert got == want or (isinstance(want, float) and math.isnan(want)
                               and math.isnan(got)), key
