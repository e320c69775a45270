"""Parameter sets: the thesis identities, units at the boundary, validation messages."""

import math

import pytest

from hydroservo.catalog import NOMINAL, WORN_AS_READ, load_parameters
from hydroservo.errors import ParameterError


def test_nominal_identities_reproduce_the_printed_wH_zH_KH():
    p = load_parameters("nominal")
    # wH^2 = 2 D^2/(I C); 2 zH wH = 2/(RL C); KH = KS/D: the thesis prints 39.286, 0.5, 2.3.
    assert p.wH**2 == pytest.approx(2 * p.D**2 / (p.I * p.C), rel=1e-12)
    assert 2 * p.zH * p.wH == pytest.approx(2 / (p.RL * p.C), rel=1e-12)
    assert p.KH == pytest.approx(p.KS / p.D, rel=1e-12)
    assert p.wH == pytest.approx(39.286, rel=1e-3)
    assert p.zH == pytest.approx(0.5, rel=1e-3)
    assert p.KH == pytest.approx(2.3, rel=1e-3)


def test_worn_set_as_read_sets_zH_through_the_leakage_resistance():
    assert WORN_AS_READ.zH == pytest.approx(0.9, rel=1e-12)
    assert WORN_AS_READ.wH == pytest.approx(NOMINAL.wH)  # C, D, I unchanged
    assert WORN_AS_READ.RL < NOMINAL.RL  # more leakage


def test_toml_values_with_units_are_converted_once(tmp_path):
    f = tmp_path / "rig.toml"
    f.write_text('base = "nominal"\n[parameters]\npressure_limit_psi = "8.3 MPa"\n'
                 'I = "57.1 lbf*in*s**2"\nKC = "30000 lbf/rad"\n')
    p = load_parameters(f)
    assert p.pressure_limit_psi == pytest.approx(8.3e6 / 6894.757, rel=1e-6)
    assert p.I == pytest.approx(57.1)
    assert p.KC == 30000


def test_bad_value_names_file_line_key_and_rule(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('C = "8.02e-5 in**3/psi"\n\nKC = -3\n')
    with pytest.raises(ParameterError) as err:
        load_parameters(f)
    msg = str(err.value)
    assert "bad.toml:3" in msg and "'KC'" in msg and "must be > 1 and <= 1e+09 lbf/rad" in msg


def test_wrong_unit_is_rejected_with_the_expected_unit():
    with pytest.raises(ParameterError, match="does not convert to psi"):
        NOMINAL.with_overrides({"pressure_limit_psi": "3 m"})


def test_inconsistent_derived_value_breaks_the_identity():
    with pytest.raises(ParameterError, match="wH"):
        NOMINAL.with_overrides({"wH": 50.0})
    # The thesis's own printed value agrees within the tolerance.
    NOMINAL.with_overrides({"wH": 39.286})


def test_optional_limit_can_be_switched_off():
    assert NOMINAL.with_overrides({"pressure_limit_psi": "none"}).pressure_limit_psi is None


def test_unknown_key_lists_the_known_ones():
    with pytest.raises(ParameterError, match="unknown parameter"):
        NOMINAL.with_overrides({"KX": 1})


def test_lead_zero_must_lie_below_the_lag_pole():
    with pytest.raises(ParameterError, match="wD"):
        NOMINAL.replace(wD=700.0)


def test_worn_set_is_made_consistent_by_the_stated_rule():
    from hydroservo import design
    from hydroservo.analysis.poles import contact_poles, min_damping

    worn = load_parameters("worn")
    check = design.worn_seal(WORN_AS_READ)
    assert check.min_damping_as_read < 0  # the set as read is unstable in contact
    assert min_damping(contact_poles(worn)) >= design.WORN_SEAL_MIN_DAMPING
    slightly_less = WORN_AS_READ.with_overrides({"zH": worn.zH - 0.01})
    assert min_damping(contact_poles(slightly_less)) < design.WORN_SEAL_MIN_DAMPING
    assert math.isclose(worn.PG, 30.1) and math.isclose(worn.KC, 30000)


def test_interface_is_part_of_the_set_and_its_fields_are_parameters():
    q = NOMINAL.with_overrides({"shftp": "6", "update_hz": "2 kHz", "delay": "true"})
    assert (q.interface.shftp, q.update_hz, q.interface.delay) == (6, 2000.0, True)
    assert q.to_dict()["shftp"] == 6 and q.interface.period_s == 1 / 2000.0
    with pytest.raises(ParameterError, match="shftp"):
        NOMINAL.with_overrides({"shftp": "2.5"})


def test_toml_interface_table_sets_the_computer(tmp_path):
    path = tmp_path / "rig.toml"
    path.write_text('base = "nominal"\n[parameters]\nKC = 30000\n[interface]\n'
                    'update_hz = 2000\nadc_bits = 10\n')
    p = load_parameters(path)
    assert (p.KC, p.update_hz, p.interface.adc_bits) == (30000.0, 2000.0, 10)


def test_toml_interface_table_refuses_a_field_it_does_not_have(tmp_path):
    path = tmp_path / "rig.toml"
    path.write_text('[interface]\nforce_shift = 3\n')
    with pytest.raises(ParameterError, match=r"rig\.toml:2.*not a field of the interface"):
        load_parameters(path)
