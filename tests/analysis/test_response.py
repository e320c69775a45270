"""Response metrics against closed-form first- and second-order responses."""

import doctest

import control as ct
import numpy as np
import pytest

import hydroservo.analysis.response as metrics
from hydroservo.analysis.response import (
    bandwidth_hz,
    frequency_metrics,
    frequency_response,
    phase_crossing_hz,
    rolloff_db_per_decade,
    step_metrics,
)

F = np.logspace(-3, 3, 3001)  # Hz
W = 2 * np.pi * F
HALF_POWER_DB = 10 * np.log10(2)


def first_order(tau):
    return 1 / (1j * W * tau + 1)


def second_order(wn, zeta):
    s = 1j * W
    return wn**2 / (s**2 + 2 * zeta * wn * s + wn**2)


def second_order_step(t, wn, zeta):
    wd = wn * np.sqrt(1 - zeta**2)
    phi = np.arccos(zeta)
    return 1 - np.exp(-zeta * wn * t) * np.sin(wd * t + phi) / np.sqrt(1 - zeta**2)


# ---------------------------------------------------------------- frequency response


@pytest.mark.parametrize("tau", [0.01, 0.1, 1.0])
def test_first_order_bandwidth_is_one_over_two_pi_tau(tau):
    h = first_order(tau)
    assert bandwidth_hz(W, np.abs(h), drop_db=HALF_POWER_DB) == pytest.approx(
        1 / (2 * np.pi * tau), rel=1e-4
    )
    # the default drop is 3.000 dB, a hair less than half power: sqrt(10^0.3 - 1) = 0.9976
    m = frequency_metrics(W, np.abs(h), np.angle(h), errors="nan")
    assert m["bandwidth_hz"] == pytest.approx(np.sqrt(10**0.3 - 1) / (2 * np.pi * tau), rel=1e-4)


def test_first_order_rolls_off_at_minus_20_db_per_decade_above_corner():
    tau = 0.1
    fc = 1 / (2 * np.pi * tau)
    h = first_order(tau)
    m = frequency_metrics(W, np.abs(h), np.angle(h), rolloff_band=(10 * fc, 100 * fc), errors="nan")
    assert m["rolloff_db_per_decade"] == pytest.approx(-20.0, abs=0.1)


def test_default_rolloff_band_is_the_decade_above_the_bandwidth():
    h = first_order(0.1)
    m = frequency_metrics(W, np.abs(h), np.angle(h), errors="nan")
    bw = m["bandwidth_hz"]
    assert m["rolloff_db_per_decade"] == rolloff_db_per_decade(W, np.abs(h), (bw, 10 * bw))
    assert -20.0 < m["rolloff_db_per_decade"] < -10.0  # slope runs from -10 to -19.8 there


def test_default_rolloff_band_is_cut_at_the_top_of_the_range():
    sel = F <= 20.0  # the thesis's 0.1 to 20 Hz
    h = first_order(1 / (2 * np.pi * 5.0))[sel]
    m = frequency_metrics(W[sel], np.abs(h), np.angle(h), errors="nan")
    bw = m["bandwidth_hz"]
    assert m["rolloff_db_per_decade"] == rolloff_db_per_decade(W[sel], np.abs(h), (bw, 20.0))


def test_rolloff_needs_a_quarter_decade_above_the_bandwidth():
    sel = F <= 6.0
    h = (first_order(1 / (2 * np.pi * 5.0)) * np.exp(-0.05j * W))[sel]  # lag and delay
    with pytest.raises(ValueError, match="quarter decade"):
        frequency_metrics(W[sel], np.abs(h), np.angle(h), rolloff_band=None, errors="raise")


def test_second_order_rolls_off_at_minus_40_db_per_decade_above_resonance():
    h = second_order(10.0, 0.5)
    m = frequency_metrics(W, np.abs(h), np.angle(h), rolloff_band=(100.0, 1000.0))
    assert m["rolloff_db_per_decade"] == pytest.approx(-40.0, abs=0.1)


@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.9])
def test_second_order_phase_is_minus_90_deg_at_natural_frequency(zeta):
    wn = 25.0
    h = second_order(wn, zeta)
    assert phase_crossing_hz(W, np.angle(h)) == pytest.approx(wn / (2 * np.pi), rel=1e-4)
    m = frequency_metrics(W, np.abs(h), np.angle(h))
    assert m["phase90_hz"] == pytest.approx(wn / (2 * np.pi), rel=1e-4)


def test_second_order_resonance_peak_matches_closed_form():
    wn, zeta = 10.0, 0.2
    m = frequency_metrics(W, np.abs(second_order(wn, zeta)), np.angle(second_order(wn, zeta)))
    assert m["resonant_hz"] == pytest.approx(wn * np.sqrt(1 - 2 * zeta**2) / (2 * np.pi), rel=1e-3)
    assert m["peak_db"] == pytest.approx(
        20 * np.log10(1 / (2 * zeta * np.sqrt(1 - zeta**2))), abs=1e-3
    )
    assert m["dc_gain_db"] == pytest.approx(0.0, abs=1e-5)


def test_no_resonance_gives_nan_resonant_frequency_and_dc_peak():
    h = first_order(0.1)
    m = frequency_metrics(W, np.abs(h), np.angle(h), errors="nan")
    assert np.isnan(m["resonant_hz"]) and m["peak_db"] == m["dc_gain_db"]


def test_dc_gain_is_the_gain_at_lowest_frequency():
    h = 2.0 * second_order(10.0, 0.7)
    m = frequency_metrics(W, np.abs(h), np.angle(h))
    assert m["dc_gain_db"] == pytest.approx(20 * np.log10(2.0), abs=1e-6)


def test_missing_crossings_raise_or_give_nan():
    h = first_order(0.1)
    with pytest.raises(ValueError, match="-90 deg"):
        frequency_metrics(W, np.abs(h), np.angle(h))  # a lag never gets to -90 deg
    narrow = F < 0.5  # below the 1.6 Hz corner
    with pytest.raises(ValueError, match="does not fall"):
        bandwidth_hz(W[narrow], np.abs(h[narrow]))
    m = frequency_metrics(W[narrow], np.abs(h[narrow]), np.angle(h[narrow]), errors="nan")
    assert np.isnan(m["bandwidth_hz"]) and np.isnan(m["rolloff_db_per_decade"])
    with pytest.raises(ValueError, match="already"):
        phase_crossing_hz(W, np.angle(h / (1j * W)))  # an integrator starts at -90 deg


def test_phase_crossing_ignores_wrapping_by_whole_turns():
    h = second_order(10.0, 0.5)
    assert phase_crossing_hz(W, np.angle(h) - 4 * np.pi) == pytest.approx(
        10 / (2 * np.pi), rel=1e-4
    )


def test_bad_frequency_inputs_are_refused():
    with pytest.raises(ValueError, match="increasing"):
        bandwidth_hz(W[::-1], np.abs(first_order(0.1))[::-1])
    with pytest.raises(ValueError, match="positive"):
        bandwidth_hz(W, -np.abs(first_order(0.1)))
    with pytest.raises(ValueError, match="errors"):
        frequency_metrics(W, np.ones_like(W), np.zeros_like(W), errors="ignore")


def test_frequency_response_returns_magnitude_and_unwrapped_phase():
    sys = ct.tf([1], [1, 3, 3, 1])  # (s + 1)^-3, phase runs to -270 deg
    f = np.logspace(-3, 2, 400)
    w, mag, ph = frequency_response(sys, f)
    h = 1 / (1j * 2 * np.pi * f + 1) ** 3
    np.testing.assert_allclose(w, 2 * np.pi * f)
    np.testing.assert_allclose(mag, np.abs(h), rtol=1e-10)
    np.testing.assert_allclose(ph, -3 * np.arctan(2 * np.pi * f), atol=1e-10)


def test_frequency_metrics_of_control_system_match_closed_form():
    wn, zeta = 30.0, 0.7
    w, mag, ph = frequency_response(ct.tf([wn**2], [1, 2 * zeta * wn, wn**2]), F)
    m = frequency_metrics(w, mag, ph)
    assert m["phase90_hz"] == pytest.approx(wn / (2 * np.pi), rel=1e-4)
    # closed form -3 dB (half power) bandwidth of a second-order lag
    x = 1 - 2 * zeta**2
    bw = wn * np.sqrt(x + np.sqrt(x**2 + 1)) / (2 * np.pi)
    assert bandwidth_hz(w, mag, drop_db=HALF_POWER_DB) == pytest.approx(bw, rel=1e-4)


# ---------------------------------------------------------------- step response


@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.7])
def test_second_order_overshoot_is_exp_of_minus_pi_zeta_over_sqrt(zeta):
    wn = 10.0
    t = np.linspace(0, 3.0, 30001)
    m = step_metrics(t, second_order_step(t, wn, zeta), final_value=1.0)
    expected = 100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2))
    assert m["overshoot_pct"] == pytest.approx(expected, rel=1e-5)
    assert m["peak_time_s"] == pytest.approx(np.pi / (wn * np.sqrt(1 - zeta**2)), abs=2e-4)
    assert m["peak_value"] == pytest.approx(1 + expected / 100, rel=1e-6)


def test_settling_time_is_last_exit_from_the_band():
    wn, zeta, band = 10.0, 0.3, 0.02
    t = np.linspace(0, 5.0, 50001)
    y = second_order_step(t, wn, zeta)
    ts = step_metrics(t, y, final_value=1.0, settling_band=band)["settling_time_s"]
    assert np.all(np.abs(y[t > ts + 1e-4] - 1) <= band)
    assert np.any(np.abs(y[(t < ts) & (t > ts - 1e-3)] - 1) > band)


def test_first_order_rise_time_is_tau_ln9_and_settling_tau_ln50():
    tau = 0.05
    t = np.linspace(0, 1.0, 20001)
    m = step_metrics(t, 1 - np.exp(-t / tau), final_value=1.0)
    assert m["rise_time_s"] == pytest.approx(tau * np.log(9), rel=1e-6)
    assert m["settling_time_s"] == pytest.approx(tau * np.log(50), rel=1e-6)
    assert m["overshoot_pct"] == 0.0


def test_step_of_either_sign_and_offset_gives_same_times():
    t = np.linspace(0, 3.0, 3001)
    y = second_order_step(t, 10.0, 0.4)
    up = step_metrics(t, y)
    down = step_metrics(t + 7.0, 5.0 - 1.047 * y)  # a negative step from 5, starting at t = 7
    for key in ("rise_time_s", "overshoot_pct", "settling_time_s", "peak_time_s"):
        assert down[key] == pytest.approx(up[key], rel=1e-9)
    assert down["final_value"] == pytest.approx(5.0 - 1.047 * y[-1])


def test_unfinished_response_gives_nan_times():
    t = np.linspace(0, 1.0, 1001)
    y = 1 - np.exp(-t / 2.0)  # tau = 2 s, record 1 s
    m = step_metrics(t, y, final_value=1.0)
    assert np.isnan(m["rise_time_s"]) and np.isnan(m["settling_time_s"])


def test_step_metrics_refuse_bad_input():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="no step"):
        step_metrics(t, np.ones_like(t))
    with pytest.raises(ValueError, match="same length"):
        step_metrics(t, t[:-1])
    with pytest.raises(ValueError, match="increasing"):
        step_metrics(t[::-1], t)


def test_step_metrics_of_control_step_response_match_closed_form():
    wn, zeta = 20.0, 0.5
    res = ct.step_response(ct.tf([wn**2], [1, 2 * zeta * wn, wn**2]), np.linspace(0, 1.5, 15001))
    m = step_metrics(res.time, res.outputs, final_value=1.0)
    assert m["overshoot_pct"] == pytest.approx(
        100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2)), rel=1e-4
    )


def test_docstring_examples_run():
    result = doctest.testmod(metrics, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
