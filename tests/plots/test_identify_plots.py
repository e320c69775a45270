"""Identification figures (hydroservo.plots.identify): the residual test's panels from
small arrays."""

import numpy as np

from hydroservo.plots.identify import residual_plot


def test_residual_plot_has_an_autocorrelation_and_a_cross_correlation_panel_per_output():
    acf = {"th_rad": np.array([0.9, 0.8, 0.7]), "dP_psi": np.array([0.01, -0.02, 0.0])}
    ccf = {"th_rad": {"thc_rad": np.array([0.1, 0.2, 0.1, 0.0])}, "dP_psi": {}}
    fig = residual_plot(acf, ccf, 0.15, white={"th_rad": False, "dP_psi": True})
    axes = fig.get_axes()
    assert len(axes) == 4
    assert axes[0].get_title() == "th_rad: autocorrelation (NOT white)"
    assert axes[2].get_title() == "dP_psi: autocorrelation (white)"
    assert [line.get_label() for line in axes[1].get_lines()][0] == "thc_rad"
    assert np.allclose(axes[1].get_lines()[0].get_ydata(), [0.1, 0.2, 0.1, 0.0])
    band = axes[0].patches[0].get_extents()  # the shaded bound
    assert band is not None and "0.15" in fig.get_suptitle()
