"""The fine-motion figures draw from arrays (the diagram's outline is the theory's)."""

import numpy as np

from hydroservo.analysis.whitney import jamming_parallelogram
from hydroservo.plots import popeye_fine as pf


def test_figures_draw_and_the_diagram_outline_is_the_parallelogram():
    corners = jamming_parallelogram(1.5, 0.3)
    fig = pf.plot_jamming_diagram(corners, [0.1], [-2.0], ["a wrench"])
    outline = fig.axes[0].lines[0].get_xydata()
    np.testing.assert_allclose(outline[:4], corners)
    t = np.linspace(0, 1, 50)
    phase = (t > 0.3).astype(int) + (t > 0.6)
    pf.plot_peg_traces(t, t, 0 * t, t, t, phase)
    pf.plot_success_map([0.01, 0.05], [0.2, 0.4], ["inserted", "wedged"], 0.004)
    pf.plot_insertion_frames(t, t, 0 * t, 0 * t + 0.01, 1.0, 1.004, 0.05, [0.0, 0.5])
