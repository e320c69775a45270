"""The limit-cycle map: its grid of COMRAT words and force shifts, its shape, and that its
cells and calibration rows are what the rig realises and the classification says."""

import math

import numpy as np
import pytest

from hydroservo.analysis.rig_map import limit_cycle_map, map_grid
from hydroservo.catalog import load_parameters
from hydroservo.computer.scaling import CALIBRATION_RUNS, physical_fg, rate_per_comrat
from hydroservo.errors import SettingError


@pytest.fixture(scope="module")
def worn():
    return load_parameters("worn")


def test_the_grid_is_distinct_words_and_shifts_downwards(worn):
    unit = rate_per_comrat(worn.interface)
    words, shifts = map_grid(worn, 0.0135, 0.0324, 6, 5, 4)
    assert words == sorted(set(words)) and words[0] == round(0.0135 / unit) \
        and words[-1] == round(0.0324 / unit)
    assert shifts == [5, 4, 3, 2]
    assert len(map_grid(worn, 0.0135, 0.0135, 6, 5, 1)[0]) == 1  # duplicates dropped


@pytest.mark.parametrize("args, says", [
    ((0.0, 0.0324, 6, 5, 4), "rate_min = 0.0"),
    ((0.0324, 0.0135, 6, 5, 4), "rate_min <= rate_max"),
    ((1e-4, 0.0324, 6, 5, 4), "below half a COMRAT count"),
    ((0.0135, 10.0, 6, 5, 4), "rate_max.*LIMITR"),
    ((0.0135, 0.0324, 6, 2, 4), "negative shifts"),
])
def test_a_grid_feel_cannot_run_is_refused(worn, args, says):
    with pytest.raises(SettingError, match=says):
        map_grid(worn, *args)


def test_the_map_s_shape_and_its_cells(worn):
    words, shifts = [5, 12], [4, 2]
    m = limit_cycle_map(worn, words, shifts, 0.005, 1, 1.0)
    unit = rate_per_comrat(worn.interface)
    assert (m.words, m.shifts) == (words, shifts)
    assert m.rates_rad_s == [w * unit for w in words]
    assert m.fg_values == [physical_fg(worn.interface, s) for s in shifts]
    for grid in (m.fraction, m.amplitude_lb, m.period_s, m.rule, m.map_fraction,
                 m.limit_cycle):
        assert np.shape(grid) == (2, 2)
    assert m.n_cells == 4
    assert m.n_limit_cycle_cells == int(m.limit_cycle.sum())
    # one placement: the share is 0 or 1, and it is the verdict
    assert np.array_equal(m.fraction, m.limit_cycle.astype(float))
    # a rate's boundary is the smallest FG of the grid that limit-cycles
    for i in range(2):
        cycling = [m.fg_values[j] for j in range(2) if m.limit_cycle[i, j]]
        assert m.boundary_fg[i] == min(cycling) if cycling else math.isnan(m.boundary_fg[i])
    # the rule cycles above its boundary FG, for every rate alike
    for j, fg in enumerate(m.fg_values):
        assert list(m.rule[:, j]) == [fg >= m.rule_boundary_fg] * 2
    assert [c["run"] for c in m.calibration] == [r[0] for r in CALIBRATION_RUNS]
    assert m.agreement_with_calibration == sum(c["simulated"] == c["observed"]
                                               for c in m.calibration)
