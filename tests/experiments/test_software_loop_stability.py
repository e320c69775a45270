"""software-loop-stability: one row per update rate, the analog loops beside them."""

from __future__ import annotations

import pytest

from hydroservo.errors import SettingError
from hydroservo.experiments import run_experiment


def test_rows_per_rate_and_the_analog_reference():
    r = run_experiment("software-loop-stability", None, {"update_rates": "200,1000"})
    m = r.metrics
    assert m["update_rates_hz"] == [200.0, 1000.0]
    for key in ("pg_factor_sampled", "pg_factor_engine", "tg_factor_sampled",
                "tg_factor_engine", "bandwidth_software_hz"):
        assert len(m[key]) == 2
    # Sampling takes margin away: the analog loops' factors bound the sampled ones.
    assert all(v < m["pg_factor_analog"] for v in m["pg_factor_sampled"])
    assert all(v < m["tg_factor_analog"] for v in m["tg_factor_sampled"])
    assert 100.0 <= m["update_rate_to_match_analog_hz"] <= 5000.0


def test_an_update_rate_the_engine_cannot_step_is_refused():
    with pytest.raises(SettingError, match="update_rates"):
        run_experiment("software-loop-stability", None, {"update_rates": "1e9"})
