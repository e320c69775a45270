"""The one validated-field mechanism: its range wording, its bounds, and that every owner
(the parameter set, the rig interface, FEEL2's interface, the safety layer) speaks it."""

import dataclasses
import math

import numpy as np
import pytest

from hydroservo.computer.feel2_interface import SuccessorInterface
from hydroservo.computer.rig_interface import RigInterface
from hydroservo.computer.safety import SafetyConfig
from hydroservo.errors import InterfaceError, ParameterError
from hydroservo.params import NOMINAL
from hydroservo.validated_fields import check_fields, check_value, field_spec, range_text


@pytest.mark.parametrize("low, high, low_open, high_open, unit, text", [
    (0.0, 10.0, False, False, "rad/s", "from 0 to 10 rad/s"),
    (0.0, 10.0, True, False, "", "> 0 and <= 10"),
    (1e-9, 1.0, False, True, "", ">= 1e-09 and < 1"),
    (0.0, 1.0, True, True, "", "> 0 and < 1"),
    (0.0, None, True, False, "Hz", "> 0 Hz"),
    (2.0, None, False, False, "", ">= 2"),
    (None, 5.0, False, False, "", "<= 5"),
    (None, 5.0, False, True, "", "< 5"),
    (None, None, False, False, "", "a finite number"),
])
def test_range_text(low, high, low_open, high_open, unit, text):
    assert range_text(low, high, low_open, high_open, unit) == text


def test_bounds_are_inclusive_unless_open():
    closed = field_spec("", "x", 0.0, 1.0)
    for ok in (0.0, 0.5, 1.0):
        check_value("x", ok, closed)
    for bad in (-1e-12, 1.0 + 1e-12):
        with pytest.raises(ParameterError, match=r"'x' = .*: must be from 0 to 1 \(x\)"):
            check_value("x", bad, closed)
    opened = field_spec("", "x", 0.0, 1.0, low_open=True, high_open=True)
    check_value("x", 0.5, opened)
    for bad in (0.0, 1.0):
        with pytest.raises(ParameterError, match=r"must be > 0 and < 1 \(x\)"):
            check_value("x", bad, opened)


@pytest.mark.parametrize("spec, value, rule", [
    (field_spec("psi", "supply"), math.nan, "must be a finite number in psi (supply)"),
    (field_spec("", "gain"), "3", "must be a finite number (gain)"),
    (field_spec("", "gain"), True, "must be a finite number (gain)"),
    (field_spec("", "gain"), None, "a value is required (gain)"),
    (field_spec("", "bits", 1, 18, kind="int"), 2.0, "must be a whole number (bits)"),
    (field_spec("", "bits", 1, 18, kind="int"), True, "must be a whole number (bits)"),
    (field_spec("", "switch", kind="bool"), 1, "must be true or false (switch)"),
    (field_spec("", "law", kind="str", choices=("a", "b")), "c", "must be one of a, b (law)"),
    (field_spec("", "law", kind="str", optional=True, choices=("a", "b")), "c",
     "must be none or one of a, b (law)"),
])
def test_what_each_kind_refuses_and_says(spec, value, rule):
    with pytest.raises(ParameterError) as err:
        check_value("k", value, spec, source="here")
    assert (err.value.key, err.value.rule, err.value.source) == ("k", rule, "here")


def test_numpy_values_are_numbers_and_booleans_of_their_kind():
    check_value("n", np.int64(3), field_spec("", "n", 0, 17, kind="int"))
    check_value("x", np.float64(0.5), field_spec("", "x", 0.0, 1.0))
    check_value("b", np.True_, field_spec("", "b", kind="bool"))
    check_value("o", None, field_spec("", "o", 0, 17, kind="int", optional=True))


def test_check_fields_raises_the_owner_s_error_for_the_first_bad_field():
    @dataclasses.dataclass
    class Two:
        a: float = dataclasses.field(default=1.0, metadata=field_spec("", "a", 0.0))
        free: object = None  # no spec: the owner's to check
        b: float = dataclasses.field(default=1.0, metadata=field_spec("", "b", 0.0))

    check_fields(Two(free="anything"))
    with pytest.raises(InterfaceError) as err:
        check_fields(Two(a=-1.0, b=-1.0), InterfaceError, "interface")
    assert (err.value.key, err.value.source) == ("a", "interface")


@pytest.mark.parametrize("build, key, rule", [
    (lambda: NOMINAL.replace(TG=-1.0), "TG", "must be from 0 to 1000 mA*s/rad (rate feedback "
                                             "gain)"),
    (lambda: NOMINAL.replace(KC=0.5), "KC", "must be > 1 and <= 1e+09 lbf/rad"),
    (lambda: RigInterface(shftp=18), "shftp", "must be from 0 to 17 (SHFTP, right shift of "
                                              "COMPOS)"),
    (lambda: RigInterface(update_hz=0.0), "update_hz", "must be > 0 and <= 100000 Hz"),
    (lambda: RigInterface(update_hz=1e9), "update_hz", "must be > 0 and <= 100000 Hz"),
    (lambda: RigInterface(adc_bits=14), "adc_bits", "must be from 2 to 12"),
    (lambda: SuccessorInterface(guard_bits=5), "guard_bits", "must be from 0 to 4 (filter "
                                                             "guard bits)"),
    (lambda: SuccessorInterface(wF=0.0), "wF", "must be >= 1e-09 rad/s (tach lag)"),
    (lambda: SafetyConfig(watchdog_misses=0), "watchdog_misses", "must be from 1 to 1e+06"),
    (lambda: SafetyConfig(limit_fraction=1.0), "limit_fraction", "must be >= 1e-09 and < 1"),
])
def test_every_owner_words_a_range_error_alike(build, key, rule):
    with pytest.raises(ParameterError) as err:
        build()
    assert err.value.key == key and err.value.rule.startswith(rule), err.value.rule


def test_the_interface_s_errors_are_interface_errors_from_the_interface():
    with pytest.raises(InterfaceError) as err:
        NOMINAL.replace(shftp=18)
    assert err.value.source == "interface"
