"""A sweep's table from its chunks: rows and columns give the same table, in the cases'
order, a metric named like a case key prefixed ``result_``; a chunk as columns read back
as its rows."""

from __future__ import annotations

import numpy as np
import pytest

from hydroservo.sweep.columns import (
    as_chunk,
    assemble_columns,
    chunk_length,
    chunk_rows,
    is_columnar,
)

CASES = [{"x": 1}, {"x": 2}, {"x": 3}]
ROWS = [[{"y": 1.0, "ok": True}, {"y": 4.0, "ok": False}], [{"y": 9.0, "ok": True, "x": 0}]]


def test_rows_and_columns_give_the_same_table():
    from_rows = assemble_columns(CASES, [as_chunk(r) for r in ROWS])
    columns = [{"y": np.array([1.0, 4.0]), "ok": np.array([True, False])},
               {"y": np.array([9.0]), "ok": np.array([True]),
                "x": np.ma.MaskedArray([0], mask=[False])}]
    from_columns = assemble_columns(CASES, [as_chunk(c) for c in columns])
    assert list(from_rows) == list(from_columns) == ["x", "y", "ok", "result_x"]
    for key in ("x", "y", "ok"):
        np.testing.assert_array_equal(from_rows[key], from_columns[key])
        assert from_rows[key].dtype == from_columns[key].dtype
    assert from_columns["y"].tolist() == [1.0, 4.0, 9.0]
    assert from_columns["ok"].dtype == bool


def test_a_chunk_is_rows_or_columns_and_has_a_length():
    assert not is_columnar([{"y": 1}]) and is_columnar({"y": [1, 2]})
    chunk = as_chunk({"y": [1, 2]})
    assert isinstance(chunk["y"], np.ndarray) and chunk_length(chunk) == 2
    assert as_chunk(iter([{"y": 1}])) == [{"y": 1}] and chunk_length([{"y": 1}]) == 1
    with pytest.raises(ValueError, match="unequal lengths"):
        chunk_length({"a": np.arange(2), "b": np.arange(3)})


def test_columns_read_back_as_rows_without_their_masked_entries():
    rows = chunk_rows({"y": np.array([1.5, 2.5]),
                       "hunts": np.ma.MaskedArray([True, False], mask=[False, True])})
    assert rows == [{"y": 1.5, "hunts": True}, {"y": 2.5}]
    assert type(rows[0]["y"]) is float and type(rows[0]["hunts"]) is bool
