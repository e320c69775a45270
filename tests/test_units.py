"""Units at the input boundary (hydroservo.units): the one parser of a user's value."""

import math

import pytest

from hydroservo.errors import ParameterError
from hydroservo.units import (
    MAX_TEXT,
    MAX_UNIT_POWER,
    check_range,
    parse_number,
    parse_quantity,
    parse_value,
    range_text,
)


def test_a_number_is_digits_a_point_and_an_exponent_only():
    for text in ("12", "-0.5", ".5", "+3.", "1e-3", " 2E+2 "):
        assert parse_number(text) == float(text)
    for text in ("nan", "inf", "infinity", "1_000", "0x10", "1,5", "", "1 2",
                 "1" * (MAX_TEXT + 1)):
        assert parse_number(text) is None, text
    assert parse_number("1e999") == math.inf  # a number, too large: the callers refuse it


@pytest.mark.parametrize("value, unit", [(3, "psi"), (2.5, "rad/s"), ("2.5", "rad/s")])
def test_a_bare_number_is_in_the_internal_unit(value, unit):
    assert parse_quantity(value, unit, "k") == float(value)


def test_a_value_with_a_unit_converts_by_the_units_own_ratios():
    q = parse_quantity
    assert q("1 MPa", "psi", "k") == pytest.approx(1000 * q("1 kPa", "psi", "k"))
    assert q("2 kHz", "Hz", "k") == 2000.0 and q("1 update/s", "Hz", "k") == 1.0
    assert q("1 ft", "inch", "k") == pytest.approx(12.0)
    assert q("1 in**3/(mA*s)", "inch**3/(mA*s)", "k") == 1.0


def test_an_angle_is_a_dimension_and_a_hertz_a_cycle_per_second():
    q = parse_quantity
    assert q("1 turn", "rad", "k") == pytest.approx(2 * math.pi)
    assert q("180 deg", "rad", "k") == pytest.approx(math.pi)
    assert q("80 Hz", "rad/s", "k") == pytest.approx(2 * math.pi * 80)
    assert q("60 rpm", "rad/s", "k") == pytest.approx(2 * math.pi)
    # and back: a rate in rad/s as Hz
    assert q(f"{2 * math.pi * 80!r} rad/s", "Hz", "k") == pytest.approx(80.0)
    for text, unit in (("80 Hz", "1/s"), ("1 rad", ""), ("1 1/s", "Hz")):
        with pytest.raises(ParameterError, match="an angle is a dimension of its own"):
            q(text, unit, "k")


@pytest.mark.parametrize("text, says", [
    ("3 psi", "does not convert to inch"),
    ("2*3 inch", "no arithmetic"),
    ("3 inch**9", f"up to {MAX_UNIT_POWER}"),
    ("3 inch**", "ends with an operator"),
    ("3 furlong*", "ends with an operator"),
    ("3 2 inch", "a number inside the unit"),
    ("3 inches of water", "unknown unit"),
    ("3\u00a0inch", "non-ASCII space"),
    ("nan", "not a finite number"),
    ("-infinity", "not a finite number"),
    ("1e999 inch", "not a finite number"),
    ("inch", "not a number"),
    ("1" * (MAX_TEXT + 1), f"longer than {MAX_TEXT}"),
])
def test_what_is_no_number_with_a_unit_is_refused_saying_why(text, says):
    with pytest.raises(ParameterError, match=says) as got:
        parse_quantity(text, "inch", "KC", "file.toml:3")
    assert (got.value.key, got.value.value, got.value.source) == ("KC", text, "file.toml:3")
    assert str(got.value).startswith("file.toml:3: parameter 'KC'")


def test_booleans_other_types_and_huge_integers_are_no_quantities():
    for value, says in ((True, "boolean"), ([1], "list"), (10**400, "finite")):
        with pytest.raises(ParameterError, match=says):
            parse_quantity(value, "psi", "k")


def test_a_range_is_checked_inclusively_or_open_at_the_low_end():
    check_range("k", 0.0, 0.0, 1.0)
    check_range("k", 1.0, 0.0, 1.0)
    with pytest.raises(ParameterError, match=r"> 0 and <= 1 psi \(the supply\)"):
        check_range("k", 0.0, 0.0, 1.0, low_open=True, doc="the supply", unit="psi")
    with pytest.raises(ParameterError, match="<= 1"):
        check_range("k", 1.5, None, 1.0)
    assert range_text(0, 10, unit="rad/s") == "from 0 to 10 rad/s"
    assert range_text(0, None, low_open=True, unit="psi") == "> 0 psi"
    assert range_text(None, 5) == "<= 5" and range_text(None, None) == "a finite number"


def test_parse_value_reads_each_kind():
    assert parse_value("12", "", "n", kind="int") == 12
    assert parse_value(12.0, "", "n", kind="int") == 12
    assert type(parse_value(12.0, "", "n", kind="int")) is int
    for text in ("yes", "on", "TRUE", "1"):
        assert parse_value(text, "", "b", kind="bool") is True
    for text in ("no", "off", "false", "0"):
        assert parse_value(text, "", "b", kind="bool") is False
    assert parse_value("none", "psi", "p", optional=True) is None
    assert parse_value(None, "psi", "p", optional=True) is None
    assert parse_value(" exact ", "", "m", kind="str", choices=("exact", "rk4")) == "exact"
    assert parse_value("8.3 MPa", "psi", "p") == parse_quantity("8.3 MPa", "psi", "p")


@pytest.mark.parametrize("value, kind, says", [
    ("12.5", "int", "whole number"), ("12 s", "int", "whole number"),
    (True, "int", "not a boolean"), ("maybe", "bool", "true or false"),
    (3, "str", "must be a string"), ("euler", "str", "one of exact, rk4"),
    ("none", "float", "not a number"),
])
def test_parse_value_refuses_a_value_of_another_kind(value, kind, says):
    with pytest.raises(ParameterError, match=says):
        parse_value(value, "", "k", kind=kind, choices=("exact", "rk4"))


def test_the_range_applies_after_the_unit_and_before_the_integer():
    with pytest.raises(ParameterError, match="from 0 to 1000 psi"):
        parse_value("8.3 MPa", "psi", "p", low=0.0, high=1000.0)
    with pytest.raises(ParameterError, match="from 2 to 18"):
        parse_value("20", "", "bits", kind="int", low=2, high=18)
