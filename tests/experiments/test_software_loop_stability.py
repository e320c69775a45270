"""software-loop-stability: one row per update rate, the analog loops beside them."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hydroservo.errors import SettingError
from hydroservo.experiments import ExperimentResult, captions_for, figures_for, run_experiment


@pytest.fixture(scope="module")
def two_rates():
    return run_experiment("software-loop-stability", None, {"update_rates": "200,1000"})


@pytest.mark.slow  # two_rates runs the experiment: seconds
def test_rows_per_rate_and_the_analog_reference(two_rates):
    m = two_rates.metrics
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


@pytest.mark.slow  # two_rates runs the experiment: seconds
def test_the_figure_draws_the_metrics_read_back_from_json(two_rates):
    saved = json.loads(json.dumps(two_rates.summary()))
    back = ExperimentResult(saved["experiment"], saved["parameters"], saved["settings"],
                            saved["metrics"], {}, saved["notes"])
    (fig,) = figures_for(back)
    assert len(captions_for(back)) == 1
    gains, speed = fig.axes
    m = two_rates.metrics
    drawn = {line.get_label(): line for line in gains.lines + speed.lines}
    for gain in ("pg", "tg"):
        sampled = next(v for k, v in drawn.items() if k.startswith(f"{gain.upper()}: samp"))
        engine = next(v for k, v in drawn.items() if k.startswith(f"{gain.upper()}: engine"))
        assert np.allclose(sampled.get_ydata(), m[f"{gain}_factor_sampled"])
        assert np.allclose(engine.get_ydata(), m[f"{gain}_factor_engine"], equal_nan=True)
        assert np.allclose(sampled.get_xdata(), m["update_rates_hz"])
    software = drawn["software servo (sampled-data)"]
    assert np.allclose(software.get_ydata(), m["bandwidth_software_hz"])
    match = next(v for k, v in drawn.items() if k.startswith("matches the analog"))
    assert math.isclose(match.get_xdata()[0], m["update_rate_to_match_analog_hz"])
