"""The all-software servo against the update rate: sampled-data identities, the limit as
the rate grows, the engine against the analysis, FEEL2's discretisation."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from hydroservo.analysis import sampled
from hydroservo.catalog import NOMINAL
from hydroservo.computer.feel2_interface import SuccessorInterface

RATES = (100.0, 500.0, 2000.0, 5000.0)


def test_the_sampled_servo_follows_a_held_command_exactly():
    """A type-1 loop: DC gain 1 at every update rate."""
    for hz in RATES:
        sys = sampled.software_loop_closed(NOMINAL, hz)
        assert sampled.spectral_radius(sys) < 1.0
        assert float(np.real(ct.dcgain(sys))) == pytest.approx(1.0, rel=1e-9)


def test_sampling_only_takes_margin_away_and_tends_to_the_analog_loops():
    analog = {g: sampled.analog_max_stable_scale(NOMINAL, g) for g in ("PG", "TG")}
    for g in ("PG", "TG"):
        limits = [sampled.software_max_stable_scale(NOMINAL, hz, g) for hz in RATES]
        assert all(a < b for a, b in zip(limits, limits[1:], strict=False)), limits
        assert limits[-1] < analog[g]
        assert limits[-1] == pytest.approx(analog[g], rel=0.03)
    bw = [sampled.discrete_bandwidth_hz(sampled.software_loop_closed(NOMINAL, hz))
          for hz in RATES]
    assert bw[-1] == pytest.approx(sampled.analog_bandwidth_hz(NOMINAL), rel=0.01)


def test_feel2s_coefficients_are_tustins_rule():
    """The discretisation FEEL2 computes is python-control's bilinear transform."""
    for hz in (500.0, 1000.0):
        rig = SuccessorInterface().rig.replace(update_hz=hz)
        k = SuccessorInterface(rig=rig).filter_coefficients()
        lag = ct.sample_system(ct.tf([NOMINAL.wF], [1.0, NOMINAL.wF]), 1.0 / hz, "tustin")
        num, den = (np.ravel(v) for v in ct.tfdata(lag))
        num, den = num / den[0], den / den[0]
        assert num == pytest.approx([k["b"], k["b"]])
        assert den == pytest.approx([1.0, -k["a"]])


def test_the_engine_finds_the_limits_the_analysis_predicts():
    """FEEL2 in the engine (words, quantisation) against the exact sampled loop: the same
    limit to within the engine scan's step (x1.12) and a little for the quantisation."""
    for hz in (200.0, 1000.0):
        for g in ("PG", "TG"):
            engine = sampled.software_max_stable_scale_engine(NOMINAL, hz, g)
            exact = sampled.software_max_stable_scale(NOMINAL, hz, g)
            assert math.isfinite(engine)
            assert 1 / 1.25 < engine / exact < 1.25, (hz, g, engine, exact)


@pytest.mark.slow  # a search over update rates, seconds by itself
def test_the_update_rate_that_matches_the_analog_bandwidth():
    target = sampled.analog_bandwidth_hz(NOMINAL)
    need = sampled.update_rate_for_bandwidth(NOMINAL, target, 0.05)
    assert 100.0 <= need <= 5000.0
    bw = sampled.discrete_bandwidth_hz(sampled.software_loop_closed(NOMINAL, need * 1.01))
    assert abs(bw / target - 1) <= 0.05
