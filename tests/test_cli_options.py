"""``--set key=value`` read into a dict (a bad item or a key given twice refused naming
``--set``), and comma-separated names."""

from __future__ import annotations

import doctest

import pytest
import typer

from hydroservo import cli_options
from hydroservo.cli_options import check_sets, comma_names, parse_sets
from hydroservo.errors import HydroservoError


def test_sets_are_read_with_whitespace_dropped_and_values_kept_as_text():
    assert parse_sets([" PG = 20", "pressure_limit_psi=8.3 MPa", "x=a=b"]) == {
        "PG": "20", "pressure_limit_psi": "8.3 MPa", "x": "a=b"}
    assert parse_sets(None) == {} and parse_sets([]) == {}


@pytest.mark.parametrize("item", ["PG", "=20", " =20"])
def test_an_item_without_a_key_or_an_equals_sign_is_refused(item):
    with pytest.raises(typer.BadParameter, match="is not key=value") as info:
        parse_sets([item])
    assert info.value.param_hint == "'--set'"
    with pytest.raises(typer.BadParameter):
        check_sets([item])


def test_a_key_given_twice_is_refused():
    with pytest.raises(typer.BadParameter, match="key 'PG' given twice"):
        parse_sets(["PG=20", " PG=30"])


def test_the_callback_returns_the_items_unchanged():
    items = ["PG=20", "zH=0.9"]
    assert check_sets(items) is items and check_sets(None) is None


def test_comma_names_drop_blanks_and_refuse_none():
    assert comma_names("wH, zH ,KH", "--free") == ["wH", "zH", "KH"]
    with pytest.raises(HydroservoError, match=r"^--output ' , ': give one or more names"):
        comma_names(" , ", "--output")


def test_the_modules_examples_hold():
    assert doctest.testmod(cli_options).failed == 0
