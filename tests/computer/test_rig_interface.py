"""RigInterface (hydroservo.computer.rig_interface): validated fields and derived values."""

import dataclasses

import numpy as np
import pytest

from hydroservo.computer.rig_interface import DEFAULT_INTERFACE, INTERFACE_KEYS, RigInterface
from hydroservo.errors import InterfaceError, ParameterError, SettingError


def test_the_derived_values_follow_from_the_fields():
    i = RigInterface(update_hz=500.0, adc_bits=10, lb_per_count=0.5, rad_per_count=0.002,
                     read_shift=8)
    assert i.period_s == 1 / 500.0
    assert i.rad_per_upcom == 0.002 / 4
    assert i.adc_full_scale_lb == (2 ** 9 - 1) * 0.5


def test_every_field_but_the_force_shift_is_a_parameter():
    names = [f.name for f in dataclasses.fields(RigInterface)]
    assert INTERFACE_KEYS == tuple(n for n in names if n != "force_shift")


def test_replace_makes_a_validated_copy():
    i = DEFAULT_INTERFACE.replace(shftp=3)
    assert i.shftp == 3 and DEFAULT_INTERFACE.shftp != 3
    assert i.replace(shftp=DEFAULT_INTERFACE.shftp) == DEFAULT_INTERFACE
    with pytest.raises(InterfaceError):
        DEFAULT_INTERFACE.replace(shftp=18)


@pytest.mark.parametrize("key, value, says", [
    ("update_hz", 0.0, "> 0"),                 # an open low end
    ("adc_bits", 1, "from 2 to 18"),
    ("shftp", True, "whole number"),           # a boolean is no shift
    ("read_shift", 2.0, "whole number"),
    ("lb_per_count", float("nan"), "finite"),
    ("delay", 1, "true or false"),
    ("adc_bits", 13, "fit the 18-bit"),        # 13 bits shifted left by 6 overflow 18
])
def test_a_bad_field_is_refused_naming_it(key, value, says):
    with pytest.raises(InterfaceError, match=says) as got:
        RigInterface(**{key: value})
    assert got.value.key == key and repr(got.value.value) == repr(value)
    # an interface error is both a parameter error and a setting error
    assert isinstance(got.value, ParameterError) and isinstance(got.value, SettingError)


def test_a_numpy_boolean_is_a_boolean():
    assert RigInterface(delay=np.bool_(True)).delay
    assert RigInterface(adc_bits=12, read_shift=6) == DEFAULT_INTERFACE
