"""A sweep's grid: the Cartesian product of its axes, last key fastest; ``--grid`` arguments
read as ranges or lists, each error naming the key or the argument."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

from hydroservo.errors import LimitError, SettingError
from hydroservo.sweep import grids
from hydroservo.sweep.grids import (
    MAX_CASES,
    grid,
    is_whole_number,
    parse_grid_arg,
    parse_grid_args,
)


def test_a_range_of_three_and_a_list():
    assert parse_grid_arg("a=0:1:3") == ("a", (0, 1, 3))
    assert grid(parse_grid_args(["a=0:1:3"])) == [{"a": 0.0}, {"a": 0.5}, {"a": 1.0}]
    assert parse_grid_arg("b=1,2.5,x") == ("b", [1, 2.5, "x"])
    spec = parse_grid_args(["a=0:1:3", "b=1,2"])
    assert [tuple(c.values()) for c in grid(spec)] == [
        (0.0, 1), (0.0, 2), (0.5, 1), (0.5, 2), (1.0, 1), (1.0, 2)]


def test_a_grid_beyond_the_most_cases_is_refused_before_it_is_built():
    with pytest.raises(LimitError, match=f"1001 x 1000.*at most {MAX_CASES:,}"):
        grid({"a": (0, 1, 1001), "b": list(range(1000))})


def test_whole_numbers_are_ints_not_bools_nor_floats():
    assert is_whole_number(3) and is_whole_number(np.int64(3))
    assert not is_whole_number(True) and not is_whole_number(3.0)


def test_the_modules_examples_hold():
    assert doctest.testmod(grids).failed == 0


def test_grid_is_the_product_last_key_fastest():
    cases = grid({"a": (0.0, 1.0, 3), "b": [10, 20]})
    assert cases == [{"a": 0.0, "b": 10}, {"a": 0.0, "b": 20}, {"a": 0.5, "b": 10},
                     {"a": 0.5, "b": 20}, {"a": 1.0, "b": 10}, {"a": 1.0, "b": 20}]


def test_grid_keeps_integers_integral():
    assert grid({"n": (3, 7, 3)}) == [{"n": 3}, {"n": 5}, {"n": 7}]
    assert all(isinstance(c["n"], int) for c in grid({"n": (3, 7, 3)}))
    # integer ends but fractional steps: floats
    assert grid({"n": (0, 1, 3)}) == [{"n": 0.0}, {"n": 0.5}, {"n": 1.0}]
    assert grid({"x": np.array([1.5, 2.5])}) == [{"x": 1.5}, {"x": 2.5}]


@pytest.mark.parametrize("spec, message", [
    ({"a": (0, 1)}, "'a'.*start, stop, num"),
    ({"a": (0, 1, 0)}, "'a'.*num = 0"),
    ({"a": (0, 1, 2.5)}, "'a'.*num = 2.5"),
    ({"a": (0, float("nan"), 3)}, "'a'.*stop"),
    ({"a": []}, "'a'.*empty"),
    ({"a": "0:1:3"}, "'a'"),
])
def test_grid_errors_name_the_key(spec, message):
    with pytest.raises(SettingError, match=message):
        grid(spec)


def test_parse_grid_arg_forms():
    assert parse_grid_arg("FG=0.001:0.003:3") == ("FG", (0.001, 0.003, 3))
    assert parse_grid_arg(" BIAS = -3 : -102 : 100 ") == ("BIAS", (-3, -102, 100))
    assert parse_grid_arg("adc_bits=10,12") == ("adc_bits", [10, 12])
    assert parse_grid_arg("duration_s=200 ms,0.3") == ("duration_s", ["200 ms", 0.3])
    assert parse_grid_arg("zH=1e0:2e0:2") == ("zH", (1.0, 2.0, 2))
    spec = parse_grid_args(["a=0:1:2", "b=5"])
    assert grid(spec) == [{"a": 0, "b": 5}, {"a": 1, "b": 5}]


@pytest.mark.parametrize("arg, message", [
    ("FG", "expected key=start:stop:num"),
    ("=0:1:2", "key before '='"),
    ("my key=0:1:2", "key before '='"),
    ("FG=", "no values"),
    ("FG=0:1", "three fields, got 2"),
    ("FG=0:1:2:3", "three fields, got 4"),
    ("FG=a:1:2", "start 'a' is not a number"),
    ("FG=0:b:2", "stop 'b' is not a number"),
    ("FG=0:1:x", "num 'x' is not a number"),
    ("FG=0:1:2.5", "num = '2.5' must be a whole number"),
    ("FG=0:1:0", "num = '0' must be a whole number >= 1"),
    ("FG=0:inf:3", "must be finite"),
    ("FG=1,,2", "empty value"),
])
def test_parse_grid_arg_errors_name_the_argument(arg, message):
    with pytest.raises(SettingError, match=message) as info:
        parse_grid_arg(arg)
    assert f"--grid {arg!r}" in str(info.value)


def test_a_key_swept_twice_is_refused():
    with pytest.raises(SettingError, match="'FG' is already swept"):
        parse_grid_args(["FG=0:1:2", "FG=3,4"])
