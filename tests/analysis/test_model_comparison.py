"""Comparing model structures on one record: the structure that made the record is
preferred, a parameter that explains nothing is charged for, and structures the record
cannot tell apart are refused. Every record is made by the engine from a set of the test's
own."""

from __future__ import annotations

import numpy as np
import pytest

from hydroservo.analysis import identify as idf
from hydroservo.analysis import model_comparison as mc
from hydroservo.analysis import records
from hydroservo.errors import ParameterError, ResultError


def record_of(p, columns, inputs, outputs, noise, seed):
    """The engine's record of ``p``, white noise of ``noise`` (internal units) added."""
    blank = {**columns, **{c: np.zeros(len(columns["t_s"])) for c in outputs}}
    y, failed = idf.simulate_record([p], records.record_from_columns(blank, inputs, outputs))
    assert not failed[0]
    rng = np.random.default_rng(seed)
    noisy = {c: y[0, k] + rng.normal(0.0, noise, y.shape[2]) for k, c in enumerate(outputs)}
    return records.record_from_columns({**columns, **noisy}, inputs, outputs)


def step(amplitude, n=300):
    return {"t_s": np.arange(n) * 1e-3,
            "thc_rad": np.where(np.arange(n) >= 10, amplitude, 0.0)}


@pytest.fixture(scope="module")
def plants(nominal):
    return mc.structures_from_settings(nominal, ["wH", "zH"],
                                       [("plant=linear", {"plant": "linear"}),
                                        ("plant=nonlinear", {"plant": "nonlinear"})])


def test_the_plant_that_made_the_record_is_preferred(nominal, plants):
    rec = record_of(nominal.replace(plant="nonlinear"), step(0.05), ["thc_rad"], ["th_rad"],
                    2e-5, seed=1)
    c = mc.compare_structures(rec, plants)
    assert [s.label for s in c.structures] == ["plant=linear", "plant=nonlinear"]
    assert c.preferred == 1 and c.margin >= mc.BIC_SEPARATION
    assert c.fits[1].adequate and not c.fits[0].adequate
    d = c.to_dict()
    assert d["preferred"] == "plant=nonlinear" and d["preferred_adequate"] is True
    assert [r["structure"] for r in d["comparison"]] == ["plant=linear", "plant=nonlinear"]
    assert d["comparison"][1]["delta_bic"] == 0.0
    assert d["comparison"][0]["fit"]["residuals"]["th_rad"]["white"] is False


def test_a_parameter_that_explains_nothing_is_charged_for(nominal):
    """A valve-pulse record of a linear plant whose zH is off: freeing the valve's
    frequency beside zH lowers the misfit a little, and the criterion charges ln N for
    it. Both fits are white; the one without the extra parameter is preferred."""
    truth = idf.apply_free(nominal, {"zH": 0.62})
    n = 300
    i = np.zeros(n)
    i[1:4] = 15.0
    rec = record_of(truth, {"t_s": np.arange(n) * 1e-3, "i_mA": i}, ["i_mA"],
                    ["tach_rad_s"], 0.02, seed=4)
    c = mc.compare_structures(rec, [mc.Structure("zH", nominal, ("zH",)),
                                    mc.Structure("zH+wV", nominal, ("zH", "wV"))])
    lean, rich = c.fits
    assert lean.adequate and rich.adequate
    misfit = [f.bic - (f.n_parameters + 1) * np.log(n) for f in c.fits]
    assert misfit[1] <= misfit[0] + 1e-9  # the extra parameter never fits worse...
    assert c.preferred == 0  # ... but does not pay for itself


def test_structures_the_record_cannot_separate_are_refused(nominal, plants):
    # At 0.001 rad the nonlinear plant is its linearization: both explain the record.
    rec = record_of(nominal.replace(plant="nonlinear"), step(0.001), ["thc_rad"],
                    ["th_rad"], 2e-5, seed=1)
    with pytest.raises(ResultError, match=r"cannot separate plant=linear and "
                                          r"plant=nonlinear.*BIC differ by"):
        mc.compare_structures(rec, plants)
    # A setting the linear plant does not read: refused before any fit.
    same = mc.structures_from_settings(nominal, ["zH"], [("Ps=1000", {"Ps": "1000"}),
                                                         ("Ps=1100", {"Ps": "1100"})])
    with pytest.raises(ResultError, match="simulate it the same"):
        mc.compare_structures(rec, same)


def test_one_structure_or_the_same_twice_is_refused(nominal, plants):
    rec = record_of(nominal, step(0.05), ["thc_rad"], ["th_rad"], 2e-5, seed=1)
    with pytest.raises(ParameterError, match="1 structure: name at least two"):
        mc.compare_structures(rec, plants[:1])
    with pytest.raises(ParameterError, match="the same structure"):
        mc.compare_structures(rec, [plants[0], mc.Structure("again", nominal, ("wH", "zH"))])


def test_a_structure_whose_fit_fails_is_named(nominal, plants):
    rec = record_of(nominal, step(0.05), ["thc_rad"], ["th_rad"], 2e-5, seed=1)
    with pytest.raises(ResultError, match="^plant=linear: the fit did not converge"):
        mc.compare_structures(rec, plants, max_nfev=1)
