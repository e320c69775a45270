"""Bounded fuzzing in the normal run: the value parser's round trips, and generated command
lines that must end as a clean run or a clean refusal (``tests/fuzz.py`` has the long
campaign)."""

from __future__ import annotations

import math
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hydroservo.errors import LimitError, ParameterError
from hydroservo.sweep import MAX_CASES, cap_workers, grid
from hydroservo.units import parse_quantity, parse_value
from tests import fuzz

#: Each fuzz case must end within this time (a generous bound: the machine is shared).
TIME_BOUND_S = 60.0
FUZZ = settings(max_examples=25, deadline=None, database=None,
                suppress_health_check=list(HealthCheck))

finite = st.floats(min_value=-1e30, max_value=1e30, allow_nan=False,
                   allow_infinity=False).filter(lambda x: x == 0 or abs(x) > 1e-30)


@given(x=finite, unit_and_factor=st.sampled_from(
    [(internal, name, factor) for internal, rows in fuzz.SAME_UNITS.items()
     for name, factor in rows]))
@settings(max_examples=300, deadline=None)
def test_every_accepted_unit_round_trips_to_the_internal_unit(x, unit_and_factor):
    internal, name, factor = unit_and_factor
    text = f"{x!r} {name}"
    assert math.isclose(parse_quantity(text, internal, "k"), x * factor, rel_tol=1e-9,
                        abs_tol=1e-300)


@given(x=finite, unit=st.sampled_from(sorted(fuzz.SAME_UNITS)))
def test_a_bare_number_is_taken_in_the_internal_unit(x, unit):
    assert parse_quantity(repr(x), unit, "k") == x


@given(text=st.sampled_from(fuzz.NOT_A_VALUE), unit=st.sampled_from(sorted(fuzz.SAME_UNITS)))
def test_expressions_lists_names_and_non_finite_values_are_refused(text, unit):
    started = time.monotonic()
    with pytest.raises(ParameterError):
        parse_quantity(text, unit, "k")
    assert time.monotonic() - started < 1.0


@pytest.mark.parametrize("text, unit", [("5 deg", "lbf"), ("5 percent", "lbf"),
                                        ("5 rad", "inch"), ("5 deg", ""), ("5 1/s", "rad/s"),
                                        ("5 s", "Hz")])
def test_an_angle_is_its_own_dimension(text, unit):
    with pytest.raises(ParameterError, match="does not convert"):
        parse_quantity(text, unit, "k")


def test_a_frequency_in_hz_is_never_multiplied_by_two_pi_on_its_way_to_hz():
    assert parse_quantity("0.0002 MHz", "Hz", "update_hz") == pytest.approx(200.0)
    assert parse_quantity("80 Hz", "rad/s", "wV") == pytest.approx(80 * 2 * math.pi)
    assert parse_quantity(f"{400 * math.pi} rad/s", "Hz", "update_hz") == pytest.approx(200)


@given(n=st.integers(10**15, 10**400))
def test_huge_integers_are_refused_by_the_range_before_any_conversion(n):
    with pytest.raises(ParameterError):
        parse_value(str(n), "", "adc_bits", kind="int", low=1, high=18)
    with pytest.raises(ParameterError):
        parse_value(str(n), "", "sensor_safety_factor", low=1.0, high=1e3)


def test_a_billion_point_grid_is_refused_before_any_work_with_the_count():
    with pytest.raises(LimitError, match="1,000,000,000"):
        grid({"a": (0.0, 1.0, 10**9)})
    with pytest.raises(LimitError, match=f"{MAX_CASES:,}"):
        grid({"a": (0.0, 1.0, 1000), "b": (0.0, 1.0, 1000), "c": [1, 2]})


def test_workers_beyond_the_machine_are_capped_with_a_message():
    import os

    cores = os.cpu_count() or 1
    workers, message = cap_workers(cores + 62)
    assert workers == cores and str(cores + 62) in message
    assert cap_workers(1) == (1, None)


def _assert_clean(case):
    started = time.monotonic()
    cls, reason = fuzz.run_case(case)
    elapsed = time.monotonic() - started
    assert cls in ("run", "refusal"), (cls, reason, fuzz.describe_case(case))
    assert elapsed < TIME_BOUND_S, (elapsed, fuzz.describe_case(case))


@FUZZ
@given(case=fuzz.params_set_cases())
def test_fuzzed_params_set_ends_as_a_clean_run_or_refusal(case):
    _assert_clean(case)


@FUZZ
@given(case=fuzz.file_cases())
def test_fuzzed_parameter_files_end_as_a_clean_run_or_refusal(case):
    _assert_clean(case)


@FUZZ
@given(case=fuzz.sweep_cases())
def test_fuzzed_sweep_grids_end_as_a_clean_run_or_refusal(case):
    _assert_clean(case)


@FUZZ
@given(case=fuzz.output_cases())
def test_fuzzed_output_paths_end_as_a_clean_run_or_refusal(case):
    _assert_clean(case)


@FUZZ
@given(case=fuzz.run_cases())
def test_fuzzed_runs_end_as_a_clean_run_or_refusal(case):
    _assert_clean(case)


def test_every_listed_non_value_is_refused_for_every_unit():
    # the sampled test above draws a few; this walks the whole list (a non-breaking space
    # between number and unit was once let through)
    accepted = []
    for text in fuzz.NOT_A_VALUE:
        for unit in sorted(fuzz.SAME_UNITS):
            try:
                parse_quantity(text, unit, "k")
            except ParameterError:
                continue
            accepted.append((text, unit))
    assert not accepted


# --------------------------------------------------------------------------- issue 30's kinds

FEW = settings(max_examples=12, deadline=None, database=None,
               suppress_health_check=list(HealthCheck))


@FEW
@given(case=fuzz.record_cases())
def test_fuzzed_records_end_as_a_clean_run_or_refusal(case):
    _assert_clean(case)


@FEW
@given(case=fuzz.runs_cases())
def test_fuzzed_runs_tables_end_as_a_clean_run_or_refusal(case):
    _assert_clean(case)


@FEW
@given(case=fuzz.scheduler_cases())
def test_fuzzed_schedulers_are_refused_cleanly_and_at_once(case):
    _assert_clean(case)


@FEW
@given(case=fuzz.list_cases())
def test_fuzzed_list_settings_end_as_a_clean_run_or_refusal(case):
    _assert_clean(case)


@FEW
@given(case=fuzz.retune_cases())
def test_fuzzed_retunes_give_a_stable_set_or_a_refusal(case):
    _assert_clean(case)


@settings(max_examples=200, deadline=None, database=None,
          suppress_health_check=list(HealthCheck))
@given(case=fuzz.api_cases())
def test_fuzzed_api_calls_saturate_or_refuse(case):
    _assert_clean(case)


def test_every_kind_of_case_is_generated():
    """The campaign draws every kind (``python -m tests.fuzz`` reports them by kind)."""
    # 800 draws: a kind is about 1 in 70 of them (list, 5 of 400 at one seed, 0 at another)
    kinds = {fuzz.case_kind(c) for c in fuzz.generate(800, seed=3)}
    assert kinds == set(fuzz.KINDS), set(fuzz.KINDS) - kinds
