"""Time traces (hydroservo.plots.time): axes, labels and line data from small arrays."""

import numpy as np
import pytest

from hydroservo.plots.time import label_from_name, mark_pressure_limit, time_traces_plot

T = np.linspace(0.0, 1.0, 11)


@pytest.mark.parametrize(("name", "label"), [
    ("th_rad", "th [rad]"), ("force_lb", "force [lb]"), ("dP_psi", "dP [psi]"),
    ("t_s", "t [s]"), ("th_ref_rad", "th_ref [rad]"), ("w_rad_s", "w [rad/s]"),
    ("rate_rad_per_s", "rate [rad/s]"), ("mode", "mode"), ("valve_state", "valve_state"),
])
def test_axis_label_takes_the_unit_from_the_column_name(name, label):
    assert label_from_name(name) == label


def test_time_traces_plot_stacks_one_axis_per_column_sharing_time():
    fig = time_traces_plot({"t_s": T, "th_rad": T, "force_lb": 2 * T, "dP_psi": 3 * T},
                           title="toy")
    axes = fig.get_axes()
    assert [ax.get_ylabel() for ax in axes] == ["th [rad]", "force [lb]", "dP [psi]"]
    assert axes[-1].get_xlabel() == "t [s]"
    assert axes[0].get_shared_x_axes().joined(axes[0], axes[-1])
    assert fig.get_suptitle() == "toy"
    assert axes[-1].get_xlim() == (0.0, 1.0)


def test_each_line_is_its_column_against_time():
    trace = {"t_s": T, "th_rad": np.sin(T), "force_lb": T**2}
    fig = time_traces_plot(trace)
    for ax, name in zip(fig.get_axes(), ["th_rad", "force_lb"], strict=True):
        (line,) = ax.get_lines()
        np.testing.assert_array_equal(line.get_xdata(), T)
        np.testing.assert_array_equal(line.get_ydata(), trace[name])
        assert line.get_label() == name.split("_")[0]


def test_time_traces_plot_overlays_a_group_of_columns_on_one_axis():
    fig = time_traces_plot({"t_s": T, "thc_rad": T, "th_rad": T},
                           columns=[("thc_rad", "th_rad")])
    (ax,) = fig.get_axes()
    assert [line.get_label() for line in ax.get_lines()] == ["thc", "th"]
    assert ax.get_legend() is not None and ax.get_ylabel() == "thc [rad]"


def test_without_t_s_the_first_column_is_time_and_raw_names_label_the_axes():
    fig = time_traces_plot({"time": T, "th_rad": T}, units_from_names=False)
    (ax,) = fig.get_axes()
    assert ax.get_xlabel() == "time" and ax.get_ylabel() == "th_rad"
    np.testing.assert_array_equal(ax.get_lines()[0].get_xdata(), T)


def test_a_missing_column_or_nothing_to_draw_is_refused():
    with pytest.raises(KeyError, match="'nope' not in trace"):
        time_traces_plot({"t_s": T, "th_rad": T}, columns=["nope"])
    with pytest.raises(ValueError, match="no columns"):
        time_traces_plot({"t_s": T})


def test_the_pressure_limit_is_drawn_at_both_signs_and_named_when_passed():
    fig = time_traces_plot({"t_s": T, "th_rad": T, "dP_psi": 3000 * T})
    mark_pressure_limit(fig, 1200.0, 1, peak_psi=3000.0)
    ax = fig.axes[1]
    levels = sorted(line.get_ydata()[0] for line in ax.get_lines()[1:])
    assert levels == [-1200.0, 1200.0]
    (text,) = ax.texts
    assert "2.5 ×" in text.get_text() and "1200 psi limit" in text.get_text()
    quiet = time_traces_plot({"t_s": T, "dP_psi": T})
    mark_pressure_limit(quiet, None, 0)
    mark_pressure_limit(quiet, 1200.0, 0, peak_psi=1.0)
    assert len(quiet.axes[0].get_lines()) == 3 and not quiet.axes[0].texts
