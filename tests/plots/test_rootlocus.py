"""Root-locus and pole-zero drawings (hydroservo.plots.rootlocus), from small arrays."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from hydroservo.analysis.rootlocus import RootLocusData
from hydroservo.plots.rootlocus import pole_zero_plot, root_locus_plot

#: Two branches from -1 and -3 that meet at -2 and leave the axis, and a zero at -5.
LOCI = np.array([[-1 + 0j, -3 + 0j], [-1.5 + 0j, -2.5 + 0j], [-2 + 1j, -2 - 1j],
                 [-2 + 2j, -2 - 2j]])
DATA = RootLocusData(gains=np.array([0.0, 0.25, 2.0, 5.0]), loci=LOCI,
                     open_loop_poles=np.array([-1 + 0j, -3 + 0j]), zeros=np.array([-5 + 0j]))


def _line(ax, label):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return line


def test_each_branch_is_a_line_through_its_poles():
    ax = root_locus_plot(DATA).axes[0]
    branches = [ln for ln in ax.get_lines() if ln.get_color() == "C0"]
    assert len(branches) == 2
    for j, line in enumerate(branches):
        np.testing.assert_array_equal(line.get_xdata(), LOCI[:, j].real)
        np.testing.assert_array_equal(line.get_ydata(), LOCI[:, j].imag)


def test_poles_zeros_and_marked_poles_are_drawn_where_they_are():
    marked = np.array([-2 + 1.5j, -2 - 1.5j])
    ax = root_locus_plot(DATA, marked_poles={"K = 3": marked}, title="toy").axes[0]
    poles = _line(ax, "open-loop poles")
    assert poles.get_marker() == "x" and list(poles.get_xdata()) == [-1.0, -3.0]
    zeros = _line(ax, "zeros")
    assert zeros.get_marker() == "o" and list(zeros.get_xdata()) == [-5.0]
    mark = _line(ax, "K = 3")
    np.testing.assert_array_equal(mark.get_ydata(), marked.imag)
    # the window holds every point drawn, with a margin
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 < -5 and x1 > 0 and y0 < -1.5 and y1 > 1.5
    assert ax.get_title() == "toy"


def test_damping_lines_are_rays_at_their_angle():
    ax = root_locus_plot(DATA, zeta_lines=(0.5,)).axes[0]
    rays = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
    assert len(rays) == 2
    for ray in rays:
        (x0, x1), (y0, y1) = ray.get_xdata(), ray.get_ydata()
        assert (x0, y0) == (0.0, 0.0) and x1 < 0
        assert abs(y1 / x1) == pytest.approx(np.sqrt(1 - 0.25) / 0.5)  # tan(acos zeta)
    assert [t.get_text() for t in ax.texts] == ["ζ = 0.5"]
    with pytest.raises(ValueError, match="zeta"):
        root_locus_plot(DATA, zeta_lines=1.5)


def test_marked_gains_need_the_open_loop():
    with pytest.raises(ValueError, match="data.sys"):
        root_locus_plot(DATA, marked_gains=[1.0])


def test_a_given_axes_and_limits_are_used():
    fig = Figure()
    ax = fig.add_subplot()
    assert pole_zero_plot([-1 + 2j, -1 - 2j], ax=ax, xlim=(-4, 1), ylim=(-3, 3),
                          label="closed loop") is fig
    assert ax.get_xlim() == (-4, 1) and ax.get_ylim() == (-3, 3)
    line = _line(ax, "closed loop")
    assert list(line.get_ydata()) == [2.0, -2.0]
    assert not [ln for ln in ax.get_lines() if ln.get_label() == "zeros"]  # none given
