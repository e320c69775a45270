"""popeye-rmrc and popeye-bandwidth: bad input refused with what and why."""

from __future__ import annotations

import pytest

from hydroservo.errors import SettingError
from hydroservo.experiments import run_experiment


def test_bad_rates_and_an_empty_line_are_refused():
    with pytest.raises(SettingError, match="compare_rates_hz"):
        run_experiment("popeye-rmrc", overrides={"compare_rates_hz": "fast"})
    with pytest.raises(SettingError, match="no line"):
        run_experiment("popeye-rmrc", overrides={"reach_in": "0", "sweep_in": "0",
                                                 "lift_in": "0"})


def test_unknown_gains_choice_is_refused():
    with pytest.raises(SettingError, match="gains_at"):
        run_experiment("popeye-bandwidth", overrides={"gains_at": "somewhere"})
