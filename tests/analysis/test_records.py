"""A measured record read for identification: time first and evenly spaced, each column a
signal and its unit (converted through pint), the inputs naming the loop they drive; each
bad column refused by name."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydroservo.analysis.records import (
    INPUT_SIGNALS,
    SIGNAL_UNITS,
    column_signal,
    read_record,
    record_from_columns,
    unit_factor,
)
from hydroservo.errors import ParameterError
from hydroservo.files import write_trace


def test_a_column_names_its_signal_and_unit():
    assert column_signal("th_rad") == ("th", 1.0)
    assert column_signal("tach_rad_s") == ("iL", 1.0)  # an alias; _s last: per second
    assert column_signal("F_lb") == ("F", 1.0)
    signal, factor = column_signal("th_deg")
    assert signal == "th" and factor == pytest.approx(math.pi / 180)
    assert column_signal("dP_MPa")[1] == pytest.approx(145.0377, rel=1e-5)
    assert unit_factor("x", "th_dot", "rad_per_s", "record") == 1.0
    assert set(INPUT_SIGNALS) <= set(SIGNAL_UNITS)


@pytest.mark.parametrize("column, match", [
    ("speed_rad_s", "names a signal"), ("th", "has no unit in its name"),
    ("th_psi", "does not convert to rad"),
])
def test_a_column_without_a_signal_or_a_unit_is_refused_by_name(column, match):
    with pytest.raises(ParameterError, match=f"column {column!r}: .*{match}"):
        column_signal(column, "run.csv")


def test_a_record_holds_its_inputs_and_outputs_in_internal_units():
    cols = {"t_s": [5.0, 5.001, 5.002, 5.003], "thc_deg": [0.0, 1.0, 1.0, 1.0],
            "th_deg": [0.0, 0.5, 0.9, 1.0], "F_lb": [0.0, 0.0, 2.0, 2.0]}
    rec = record_from_columns(cols, ["thc_deg", "F_lb"], ["th_deg"], source="step.csv")
    assert rec.loop == "servo" and rec.source == "step.csv" and rec.n_samples == 4
    np.testing.assert_allclose(rec.t, [0.0, 1e-3, 2e-3, 3e-3], atol=1e-12)
    assert rec.dt == pytest.approx(1e-3)
    assert set(rec.inputs) == {"thc", "F_load"} and set(rec.outputs) == {"th"}
    assert rec.inputs["thc"][1] == pytest.approx(math.pi / 180)
    assert rec.columns == {"thc": "thc_deg", "F_load": "F_lb", "th": "th_deg"}


def test_a_record_file_reads_back(tmp_path):
    path = tmp_path / "impulse.csv"
    write_trace(path, {"t_s": np.arange(3) * 1e-3, "i_mA": [0.0, 1.0, 0.0],
                       "tach_rad_s": [0.0, 0.5, 0.25]})
    rec = read_record(path, ["i_mA"], ["tach_rad_s"])
    assert rec.loop == "valve" and rec.source == str(path)
    assert rec.outputs["iL"].tolist() == [0.0, 0.5, 0.25]


@pytest.mark.parametrize("change, match", [
    (lambda c: c.update(t_s=[0.0, np.nan, 2e-3, 3e-3]), r"'t_s'.*row 2"),
    (lambda c: c.update(t_s=[0.0, 2e-3, 1e-3, 3e-3]), r"'t_s'.*increase strictly: row 3"),
    (lambda c: c.update(t_s=[0.0, 1e-3, 2.5e-3, 3e-3]), r"'t_s'.*evenly spaced"),
    (lambda c: c.update(th_rad=[0.0, np.inf, 0.0, 0.0]), r"'th_rad'.*row 2"),
    (lambda c: c.update(th_psi=c.pop("th_rad")), r"'th_psi'.*does not convert to rad"),
])
def test_bad_records_name_the_column(change, match):
    cols = {"t_s": [0.0, 1e-3, 2e-3, 3e-3], "i_mA": [0.0, 1.0, 0.0, 0.0],
            "th_rad": [0.0, 0.0, 0.1, 0.2]}
    change(cols)
    outputs = ["th_psi"] if "th_psi" in cols else ["th_rad"]
    with pytest.raises(ParameterError, match=match):
        record_from_columns(cols, ["i_mA"], outputs)


def test_column_units_convert_through_pint():
    cols = {"t_s": [0.0, 1e-3, 2e-3], "i_mA": [0.0, 1.0, 0.0], "th_deg": [0.0, 90.0, 180.0],
            "dP_MPa": [0.0, 1.0, 2.0], "tach_rad_per_s": [0.0, 1.0, 2.0]}
    rec = record_from_columns(cols, ["i_mA"], ["th_deg", "dP_MPa", "tach_rad_per_s"])
    assert rec.outputs["th"][1] == pytest.approx(math.pi / 2)
    assert rec.outputs["dP"][1] == pytest.approx(145.0377, rel=1e-5)
    assert rec.outputs["iL"][2] == 2.0 and rec.loop == "valve"
    with pytest.raises(ParameterError, match="'th_rad'.*no such column.*columns: t_s"):
        record_from_columns(cols, ["i_mA"], ["th_rad"])
    with pytest.raises(ParameterError, match="position command.*valve current"):
        record_from_columns({**cols, "thc_rad": [0.0] * 3}, ["i_mA", "thc_rad"],
                                ["th_deg"])


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_record_with_two_columns_of_one_name_is_refused_naming_both(tmp_path, suffix):
    """pandas renames the second ``tach_rad_s`` of a CSV to ``tach_rad_s.1`` and a fit took
    the first (KH 23.0 or 2.30 by column order): refused, both columns named."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from hydroservo.errors import HydroservoError

    names = ["t_s", "thc_rad", "tach_rad_s", "th_rad", "tach_rad_s"]
    path = tmp_path / f"dup{suffix}"
    rows = [[0.0, 0.0, 0.0, 0.0, 1.0], [0.001, 1.0, 0.5, 0.0, 2.0]]
    if suffix == ".csv":
        path.write_text(",".join(names) + "\n" + "\n".join(",".join(map(str, r))
                                                           for r in rows) + "\n")
    else:
        pq.write_table(pa.Table.from_arrays([pa.array(c) for c in zip(*rows, strict=True)],
                                            names=names), path)
    with pytest.raises(HydroservoError, match="columns 3 and 5 are both named 'tach_rad_s'"):
        read_record(path, ["thc_rad"], ["tach_rad_s"])
