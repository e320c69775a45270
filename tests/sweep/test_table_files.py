"""A sweep's table written as Parquet or CSV by its suffix, and read back the same; columns
with gaps; a suffix that is neither refused before anything is written."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from hydroservo.errors import SettingError
from hydroservo.sweep.table_files import TABLE_SUFFIXES, table_format, write_table

COLUMNS = {"rate": np.array([0.01, 0.02, 0.03]), "n": np.array([1, 2, 3]),
           "hunts": np.array([True, False, True]),
           "label": np.array(["a", "b", math.nan], dtype=object)}


@pytest.mark.parametrize("name", ["map.parquet", "map.pq", "map.csv", "MAP.CSV"])
def test_columns_round_trip(tmp_path, name):
    path = write_table(COLUMNS, tmp_path / name)
    assert path == tmp_path / name
    back = pd.read_csv(path) if table_format(path) == "csv" else pd.read_parquet(path)
    pd.testing.assert_frame_equal(back, pd.DataFrame(COLUMNS))


@pytest.mark.parametrize("name", ["map.parquet", "map.csv"])
def test_a_data_frame_round_trips(tmp_path, name):
    frame = pd.DataFrame(COLUMNS)
    path = write_table(frame, tmp_path / name)
    back = pd.read_csv(path) if name.endswith(".csv") else pd.read_parquet(path)
    pd.testing.assert_frame_equal(back, frame)


@pytest.mark.parametrize("name", ["gaps.parquet", "gaps.csv"])
def test_masked_entries_are_missing_values(tmp_path, name):
    columns = {"k": np.arange(3),
               "force": np.ma.MaskedArray([1.5, 2.5, 3.5], mask=[False, True, False]),
               "count": np.ma.MaskedArray([1, 2, 3], mask=[True, False, False]),
               "flag": np.ma.MaskedArray([True, False, True], mask=[False, False, True])}
    path = write_table(columns, tmp_path / name)
    back = pd.read_csv(path) if name.endswith(".csv") else pd.read_parquet(path)
    assert back["force"].isna().tolist() == [False, True, False]
    assert back["count"].isna().tolist() == [True, False, False]
    assert back["flag"].isna().tolist() == [False, False, True]
    assert back["force"][0] == 1.5 and back["count"][2] == 3 and bool(back["flag"][0])


def test_the_format_is_the_suffix_and_others_are_refused(tmp_path):
    assert {table_format(tmp_path / f"t{s.upper()}") for s in TABLE_SUFFIXES} == {"parquet",
                                                                               "csv"}
    with pytest.raises(SettingError, match=r"--out '.*t\.xlsx': the file must end in "
                                           r"\.parquet, \.pq, \.csv \(Parquet or CSV\)"):
        write_table(COLUMNS, tmp_path / "t.xlsx")
    assert list(tmp_path.iterdir()) == []
