"""List settings (``update_rates``, ``wF_values_rad_s``, ``runs``, ``candidates``): one rule,
at most :data:`MAX_LIST_VALUES` values, each given once, counted before any is read; and the
other work a command asks for bounded before it starts (``calibrate --points``, a record)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from hydroservo.analysis import calibration as cal
from hydroservo.analysis.records import MAX_RECORD_SAMPLES, record_from_columns
from hydroservo.catalog import load_parameters
from hydroservo.errors import LimitError, SettingError
from hydroservo.experiments import run_experiment
from hydroservo.experiments.settings import MAX_LIST_VALUES, name_list, number_list


def test_a_list_within_the_rule_reads_as_before():
    assert number_list("490,1000,2000", "wF_values_rad_s", "tach lags").tolist() == \
        [490.0, 1000.0, 2000.0]
    assert number_list("5e3;1e3", "update_rates", "rates", sort=True).tolist() == \
        [1000.0, 5000.0]
    assert name_list(" step, rig ,", "runs") == ("step", "rig")
    assert len(number_list("1..10", "kc_lb_rad", "KC", n_range=400)) == 400


@pytest.mark.parametrize("text, words", [
    ("100,200,100", r"value 3 \(100.0\) repeats value 1"),
    ("1000,1e3", r"value 2 \(1000.0\) repeats value 1"),  # one number, two spellings
    (",".join(str(100 + i) for i in range(MAX_LIST_VALUES + 1)),
     f"{MAX_LIST_VALUES + 1} values; a list takes at most {MAX_LIST_VALUES}"),
    ("1_000", "must be a comma-separated list"), ("nan", "must be"), ("1e999", "must be"),
])
def test_a_list_setting_is_bounded_and_each_value_given_once(text, words):
    with pytest.raises(SettingError, match=words):
        number_list(text, "update_rates", "update rates in Hz")


def test_a_list_is_counted_before_it_is_read():
    started = time.monotonic()
    with pytest.raises(SettingError, match="1,000,001 values"):
        number_list("1," * 1_000_000 + "1", "update_rates", "update rates in Hz")
    assert time.monotonic() - started < 1.0


@pytest.mark.parametrize("name, key, text", [
    ("update-rate-stability", "update_rates", "100,200,100"),
    ("tach-quality", "wF_values_rad_s", "490,490.0"),
    ("nonlinear-effects", "runs", "step,step"),
    ("rig-frequency-fit", "candidates", "zH,zH"),
])
def test_every_list_setting_refuses_a_repeat(name, key, text):
    with pytest.raises(SettingError, match=f"setting '{key}'.*repeats value 1"):
        run_experiment(name, None, {key: text})


def test_a_scan_longer_than_calibrate_takes_is_refused_at_once():
    worn = load_parameters("worn")
    started = time.monotonic()
    with pytest.raises(LimitError, match="1,000,000: a scan takes at most 1,000"):
        cal.scan_values(worn, "zH", points=1_000_000)
    with pytest.raises(LimitError, match=r"1,152,000 collisions \(5 observed runs x 900 scan "
                                         r"points x 256 placements\).*at most 100,000"):
        cal.calibrate(worn, values=np.linspace(1.0, 2.5, 900), n_placements=256,
                      progress=False)
    assert time.monotonic() - started < 2.0


def test_a_record_longer_than_a_fit_reads_is_refused_before_its_columns_are_read():
    n = MAX_RECORD_SAMPLES + 1
    with pytest.raises(LimitError, match=f"{n:,} samples; a record holds at most"):
        record_from_columns({"t_s": np.zeros(n), "i_mA": None, "tach_rad_s": None},
                            ["i_mA"], ["tach_rad_s"])
