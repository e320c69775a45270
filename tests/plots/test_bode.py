"""Bode plots (hydroservo.plots.bode): magnitude in dB, unwrapped phase, the markers."""

import numpy as np
import pytest

from hydroservo.plots.bode import bode_plot

F = np.logspace(-1, 1, 50)


def test_bode_plot_draws_magnitude_in_db_and_marker_lines():
    fig = bode_plot(F, np.full(50, 0.1), np.full(50, -np.pi / 2),
                    markers={"bandwidth": 4.1, "-90 deg": 3.2, "missing": float("nan")})
    ax_mag, ax_ph = fig.get_axes()
    assert np.allclose(ax_mag.get_lines()[0].get_ydata(), -20.0)
    assert np.allclose(ax_ph.get_lines()[0].get_ydata(), -90.0)
    assert ax_mag.get_xscale() == "log"
    assert len(ax_mag.get_lines()) == 3  # the response and two markers (NaN skipped)


def test_the_response_is_drawn_against_frequency_with_its_phase_unwrapped():
    mag = 1 / np.sqrt(1 + F**2)
    phase = -np.linspace(0, 3 * np.pi, 50)       # past -180 deg twice
    wrapped = np.angle(np.exp(1j * phase))         # as a response would give it
    fig = bode_plot(F, mag, wrapped, title="lag")
    ax_mag, ax_ph = fig.get_axes()
    np.testing.assert_array_equal(ax_mag.get_lines()[0].get_xdata(), F)
    np.testing.assert_allclose(ax_mag.get_lines()[0].get_ydata(), 20 * np.log10(mag))
    np.testing.assert_allclose(ax_ph.get_lines()[0].get_ydata(), np.degrees(phase),
                               atol=1e-9)
    assert (ax_mag.get_ylabel(), ax_ph.get_ylabel(), ax_ph.get_xlabel()) == \
        ("magnitude [dB]", "phase [deg]", "frequency [Hz]")
    assert ax_ph.get_xlim() == pytest.approx((F[0], F[-1]))
    assert fig.get_suptitle() == "lag" and ax_mag.get_legend() is None


def test_a_marker_is_a_line_on_both_axes_named_with_its_frequency():
    fig = bode_plot(F, np.ones(50), np.zeros(50), markers={"bandwidth": 4.1, "none": None})
    ax_mag, ax_ph = fig.get_axes()
    for ax in (ax_mag, ax_ph):
        marker = ax.get_lines()[1]
        assert list(marker.get_xdata()) == [4.1, 4.1]
    assert [t.get_text() for t in ax_mag.get_legend().get_texts()] == ["bandwidth: 4.1 Hz"]


def test_arrays_of_other_lengths_or_a_frequency_not_positive_are_refused():
    with pytest.raises(ValueError, match="one length"):
        bode_plot(F, np.ones(49), np.zeros(50))
    with pytest.raises(ValueError, match="positive"):
        bode_plot(np.array([0.0, 1.0]), np.ones(2), np.zeros(2))
