"""A held load in free space: the rate FEEL drives is the one its arithmetic predicts on
the load's A/D word, at the FG the set's force shift realises."""

import pytest

from hydroservo.analysis.held_load import load_response
from hydroservo.catalog import load_parameters
from hydroservo.computer.scaling import physical_fg, rate_per_comrat
from hydroservo.errors import SettingError
from hydroservo.sim.scenarios import digital_interface


@pytest.fixture(scope="module")
def worn():
    return load_parameters("worn")


@pytest.mark.parametrize("load", [10.0, -5.0])
def test_the_rate_is_feel_s_on_the_held_word(worn, load):
    r = load_response(worn, load, 0.05, 1.0)
    unit = rate_per_comrat(r.interface)
    assert r.interface == digital_interface(worn)
    assert (r.fg_shift, r.fg_realised) == (r.interface.force_shift, physical_fg(r.interface))
    assert r.expected_rate_rad_s == -r.fg_realised * load
    assert r.expected_rate_quantised_rad_s == r.uprate_counts * unit
    assert r.rate_rad_s == pytest.approx(r.expected_rate_quantised_rad_s, abs=0.1 * unit)
    assert r.command_rate_rad_s == pytest.approx(r.rate_rad_s, abs=0.1 * unit)
    assert not r.reached_limitc and r.rate_read_until_s == pytest.approx(1.0)


def test_a_load_after_the_end_is_refused(worn):
    with pytest.raises(SettingError, match="load_on_s = 1 s"):
        load_response(worn, 10.0, 1.0, 1.0)
