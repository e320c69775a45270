"""Files out (hydroservo.files): atomic writes, JSON of numpy and complex values, traces
as CSV or Parquet and back."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import numpy as np
import pytest

from hydroservo.errors import HydroservoError
from hydroservo.files import (
    atomic_path,
    dumps_json,
    read_trace,
    to_jsonable,
    trace_format,
    trace_paths,
    write_atomic,
    write_trace,
    write_traces,
)

TRACE = {"t_s": np.linspace(0.0, 0.1, 6), "th_rad": np.array([0, 1e-3, -2.5e-7, 1 / 3, 7, 8.0]),
         "flag": np.array([0.0, 1.0, 0.0, 1.0, 1.0, 0.0])}


# --------------------------------------------------------------------------- atomic writes


def test_write_atomic_failure_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "out.txt"
    write_atomic(target, "old")

    class Boom:
        def __bytes__(self):
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_atomic(target, Boom())
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_an_atomic_path_replaces_the_file_only_when_its_block_ends(tmp_path):
    target = tmp_path / "deep" / "er" / "out.bin"  # parents are created
    with atomic_path(target) as tmp:
        tmp.write_bytes(b"\x00\x01")
        assert tmp.parent == target.parent and not target.exists()
    assert target.read_bytes() == b"\x00\x01" and not tmp.exists()
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask  # the usual mode, not mkstemp's
    assert write_atomic(target, "é", encoding="latin-1") == target
    assert target.read_bytes() == "é".encode("latin-1")


# --------------------------------------------------------------------------- JSON


def test_to_jsonable_turns_numpy_complex_and_nan_into_json_types():
    obj = {"a": np.float64(1.5), "b": np.arange(3), "c": np.complex128(1 - 2j),
           "d": [float("inf"), np.nan], "e": np.bool_(True), "f": (1, 2)}
    out = to_jsonable(obj)
    assert out == {"a": 1.5, "b": [0, 1, 2], "c": [1.0, -2.0], "d": [None, None], "e": True,
                   "f": [1, 2]}
    json.dumps(out, allow_nan=False)


def test_to_jsonable_rejects_unknown_types_naming_them():
    with pytest.raises(TypeError, match="object"):
        to_jsonable(object())


def test_paths_dataclasses_and_objects_with_to_dict_become_their_contents():
    @dataclasses.dataclass
    class Point:
        x: float
        where: Path

    class Named:
        def to_dict(self):
            return {"name": "n", "value": np.float32(0.5)}

    assert to_jsonable(Point(np.float64(2.0), Path("a/b"))) == {"x": 2.0, "where": "a/b"}
    assert to_jsonable(Named()) == {"name": "n", "value": 0.5}
    assert to_jsonable({1: np.array(3.0), "s": {7}}) == {"1": 3.0, "s": [7]}


def test_dumps_json_is_strict_json_that_reads_back_as_to_jsonable():
    obj = {"poles": [complex(-1, 2)], "bw": float("nan"), "n": np.int64(3)}
    text = dumps_json(obj, indent=None)
    assert "NaN" not in text and "\n" not in text
    assert json.loads(text) == to_jsonable(obj)


# --------------------------------------------------------------------------- traces


@pytest.mark.parametrize("suffix", [".csv", ".parquet", ".pq"])
def test_a_trace_reads_back_as_it_was_written(tmp_path, suffix):
    path = write_trace(tmp_path / f"run{suffix}", TRACE)
    back = read_trace(path)
    assert list(back) == list(TRACE)
    for name, values in TRACE.items():
        np.testing.assert_array_equal(back[name], values)  # CSV keeps every float's digits


def test_a_format_overrides_the_suffix_and_the_suffix_chooses_it_otherwise(tmp_path):
    assert [trace_format(f"a{s}") for s in (".csv", ".CSV", ".parquet", ".pq")] == \
        ["csv", "csv", "parquet", "parquet"]
    path = write_trace(tmp_path / "run.data", TRACE, fmt="parquet")
    assert read_trace(path, fmt="parquet").keys() == TRACE.keys()
    with pytest.raises(HydroservoError, match="'xlsx'"):
        trace_format("a.csv", "xlsx")


def test_write_trace_rejects_an_unknown_suffix(tmp_path):
    with pytest.raises(HydroservoError, match=r"\.txt"):
        write_trace(tmp_path / "x.txt", {"t_s": [0, 1]})


def test_write_trace_rejects_columns_of_unequal_length(tmp_path):
    with pytest.raises(HydroservoError, match="rows"):
        write_trace(tmp_path / "x.csv", {"t_s": [0, 1], "y": [1]})
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("columns, says", [
    ({}, "at least one column"), ({"t_s": np.zeros((2, 2))}, "one-dimensional"),
    ({"t_s": [0, 1], "z": np.array([1j, 2])}, "complex"),
])
def test_write_trace_rejects_what_is_no_column_of_reals(tmp_path, columns, says):
    with pytest.raises(HydroservoError, match=says):
        write_trace(tmp_path / "x.csv", columns)


def test_trace_paths_name_several_traces_stem_dash_trace():
    paths = trace_paths("out/run.csv", ["step", "free run"])
    assert [p.name for p in paths.values()] == ["run-step.csv", "run-free_run.csv"]
    assert trace_paths("out/run.csv", ["only"]) == {"only": Path("out/run.csv")}


def test_several_traces_are_written_one_file_each_and_read_back(tmp_path):
    traces = {"step": TRACE, "free run": {"t_s": TRACE["t_s"], "F_lb": -TRACE["th_rad"]}}
    written = write_traces(tmp_path / "rec.csv", traces)
    assert [p.name for p in written] == ["rec-step.csv", "rec-free_run.csv"]
    np.testing.assert_array_equal(read_trace(written[1])["F_lb"], -TRACE["th_rad"])
    with pytest.raises(HydroservoError, match="suffix"):
        write_traces(tmp_path / "rec.txt", traces)
    assert len(list(tmp_path.iterdir())) == 2  # the bad suffix wrote nothing


def test_a_record_that_cannot_be_read_is_refused_naming_the_file_and_cell(tmp_path):
    with pytest.raises(HydroservoError, match="no such file"):
        read_trace(tmp_path / "missing.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,F_lb\n0,1\n0.1,lots\n")
    with pytest.raises(HydroservoError, match=r"column 'F_lb' row 2 is 'lots'"):
        read_trace(bad)
    gaps = tmp_path / "gaps.csv"
    gaps.write_text("t_s,F_lb\n0,1\n0.1,\n")
    assert np.isnan(read_trace(gaps)["F_lb"][1])  # an empty cell is a missing value
    (tmp_path / "junk.parquet").write_bytes(b"not parquet")
    with pytest.raises(HydroservoError, match="cannot read it as parquet"):
        read_trace(tmp_path / "junk.parquet")
