"""What a count means (hydroservo.computer.scaling): the count arithmetic, in round trips."""

import math
from fractions import Fraction

import pytest

from hydroservo.computer import feel
from hydroservo.computer import scaling as sc
from hydroservo.computer.rig_interface import DEFAULT_INTERFACE
from hydroservo.errors import SettingError

I = DEFAULT_INTERFACE
HZ = I.update_hz


def test_the_largest_common_step_divides_every_value_and_no_larger_step_does():
    for values in ([0.0324, 0.0135], [0.25, 1.5, 2.0], [3.0, 7.0]):
        step = sc.largest_common_step(values)
        multiples = [Fraction(repr(v)) / Fraction(repr(step)) for v in values]
        assert all(m.denominator == 1 for m in multiples), (values, step)
        assert math.gcd(*(int(m) for m in multiples)) == 1  # a larger step would leave one out


def test_the_calibration_rates_are_whole_counts_of_the_default_interface():
    unit = sc.rate_per_comrat(I)
    assert unit == pytest.approx(sc.CALIBRATION_RATE_PER_COUNT, rel=1e-12)
    for _, rate, _, _ in sc.CALIBRATION_RUNS:
        assert sc.comrat_for_rate(rate, I).realised == pytest.approx(rate, rel=1e-12)


def test_each_force_shift_halves_fg_and_the_nearest_shift_gives_an_fg_back():
    for shift in range(0, 17):
        fg = sc.physical_fg(I, shift)
        assert sc.physical_fg(I, shift + 1) == pytest.approx(fg / 2, rel=1e-12)
        q = sc.shift_for_fg(fg, I)
        assert (q.setting, q.realised, q.requested) == (shift, fg, fg)
        # between two shifts the nearer in ratio wins (they meet at fg / sqrt 2)
        assert sc.shift_for_fg(fg * 0.75, I).setting == shift
        assert sc.shift_for_fg(fg * 0.65, I).setting == shift + 1
    assert sc.physical_fg(I) == sc.physical_fg(I, I.force_shift)
    with pytest.raises(SettingError, match="FG"):
        sc.shift_for_fg(0.0, I)


def test_a_rate_is_the_nearest_whole_count_up_to_feels_rate_limit():
    unit = sc.rate_per_comrat(I)
    assert unit == HZ * I.rad_per_count / 4 / 2 ** I.shftp
    for k in (-7, 0, 1, 12, sc.LIMITR_COUNTS - 1):
        q = sc.comrat_for_rate(k * unit + 0.3 * unit, I)
        assert q.setting == k and q.realised == k * unit
    top = sc.comrat_for_rate(-sc.LIMITR_COUNTS * unit, I)  # the limit itself is allowed
    assert top.setting == -sc.LIMITR_COUNTS
    with pytest.raises(SettingError, match="LIMITR"):
        sc.comrat_for_rate((sc.LIMITR_COUNTS + 1) * unit, I, setting="rate")
    with pytest.raises(SettingError, match="my_rate"):
        sc.comrat_for_rate(math.nan, I, setting="my_rate")


def test_a_run_may_last_as_many_updates_as_feel_holds_its_rate():
    assert sc.rate_hold_updates(0.5, I) == 1000
    longest = (sc.RATE_HOLD_UPDATES - 1) / HZ
    assert sc.rate_hold_updates(longest, I) == sc.RATE_HOLD_UPDATES - 1
    with pytest.raises(SettingError, match="RATDLY"):
        sc.rate_hold_updates(sc.RATE_HOLD_UPDATES / HZ, I)
    with pytest.raises(SettingError, match="RATDLY"):
        sc.feel_memory(3, duration_s=sc.RATE_HOLD_UPDATES / HZ, interface=I)


def test_feels_memory_for_a_held_rate():
    mem = feel.signed_variables(sc.feel_memory(12, LIMITF=100))
    assert (mem["INC"], mem["APL"], mem["RATDLY"], mem["DEDBND"], mem["FEDBND"]) == \
        (12, sc.MAX_WORD, sc.RATE_HOLD_UPDATES, 0, 0)
    assert mem["LIMITF"] == 100
    with pytest.raises(SettingError, match="negative"):
        sc.feel_memory(-1)


@pytest.mark.parametrize("comrat", [5, 12])
def test_the_integrator_stops_where_fg_times_the_force_is_the_rate(comrat):
    """RFORCE cancels COMRAT at F = rate / FG; with no force the rate passes unchanged."""
    force = comrat * sc.rate_per_comrat(I) / sc.physical_fg(I)
    got = sc.feel_response(I, comrat, force)
    assert got["FORCE"] == round(force / I.lb_per_count)
    assert got["INTFOR"] == got["FORCE"] >> I.force_shift
    assert (got["COMRAT"], got["RFORCE"], got["INTRAT"]) == (comrat, comrat, 0)
    free = sc.feel_response(I, comrat, 0.0)
    assert (free["RFORCE"], free["INTRAT"], free["UPRATE"]) == (0, comrat, comrat)


def test_the_calibration_forces_are_rate_over_fg_once_each_ascending():
    forces = sc.calibration_forces_lb()
    assert list(forces) == sorted(forces) and len(set(forces)) == len(forces)
    assert set(forces) == {rate / fg for _, rate, fg, _ in sc.CALIBRATION_RUNS}


def test_limitc_is_whole_da_counts_of_upcom_units():
    assert sc.limitc_rad(I) == (sc.LIMITC_UNITS // 4) * I.rad_per_count
    assert sc.limitc_rad(I, 7) == sc.limitc_rad(I, 4) == I.rad_per_count


def test_shftp_follows_the_update_rate_one_shift_per_doubling():
    base = sc.shftp_for_update_rate(I)
    assert base == I.shftp  # the default interface is the 2000-update one
    assert sc.shftp_for_update_rate(I.replace(update_hz=2 * HZ)) == base + 1
    assert sc.shftp_for_update_rate(I.replace(update_hz=HZ / 2)) == base - 1
