"""Files out (hydroservo.files): atomic writes, JSON of numpy and complex values, traces
as CSV or Parquet and back; the output paths a user gives, checked before any work, each
failure naming the flag and the user's path; figures saved atomically, one file each."""

from __future__ import annotations

import dataclasses
import doctest
import json
import os
from pathlib import Path

import numpy as np
import pytest

from hydroservo import files
from hydroservo.errors import HydroservoError
from hydroservo.files import (
    PLOT_FORMATS,
    atomic_path,
    check_output,
    check_plot_suffix,
    check_suffix,
    dumps_json,
    figure_paths,
    read_trace,
    save_figures,
    to_jsonable,
    trace_format,
    trace_paths,
    write_atomic,
    write_trace,
    write_traces,
    writing,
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


# --------------------------------------------------------------------------- output paths


def test_no_path_is_no_check():
    check_output(None, "--out")
    check_plot_suffix(None)


def test_a_file_in_an_existing_folder_passes_and_nothing_is_created(tmp_path):
    check_output(tmp_path / "m.csv", "--out")
    check_output(tmp_path / "report", "--out", directory=True)
    assert list(tmp_path.iterdir()) == []


def test_a_missing_folder_is_refused_and_never_created(tmp_path):
    target = tmp_path / "nope" / "m.csv"
    with pytest.raises(HydroservoError, match=r"^--out .*m\.csv: the folder .*nope does not "
                                              "exist; create it first$"):
        check_output(target, "--out")
    assert not (tmp_path / "nope").exists()


def test_a_folder_given_for_a_file_and_a_file_for_a_folder_are_refused(tmp_path):
    with pytest.raises(HydroservoError, match="is a folder; give a file name"):
        check_output(tmp_path, "--plot")
    (tmp_path / "f").write_text("x")
    with pytest.raises(HydroservoError, match="exists and is not a folder"):
        check_output(tmp_path / "f", "--out", directory=True)


def test_a_plot_must_end_with_a_figure_format():
    for suffix in PLOT_FORMATS:
        check_plot_suffix(Path(f"step{suffix.upper()}"))
    with pytest.raises(HydroservoError, match=r"--plot 'step\.jpg': the file must end with "
                                              r"one of \.png, \.svg, \.pdf"):
        check_plot_suffix(Path("step.jpg"))


def test_a_failed_write_names_the_users_path_and_flag():
    with pytest.raises(HydroservoError) as info, writing(Path("out.toml"), "--out"):
        raise PermissionError(13, "Permission denied", "/tmp/.out.toml.x.tmp")
    assert str(info.value) == "--out out.toml: cannot write it (Permission denied)"
    with writing(Path("out.toml"), "--out"):  # no error: nothing happens
        pass


def test_figures_go_to_the_file_or_to_numbered_files():
    assert figure_paths(Path("d/step.png"), 1) == [Path("d/step.png")]
    assert figure_paths(Path("d/step.svg"), 3) == [Path("d/step-1.svg"), Path("d/step-2.svg"),
                                                   Path("d/step-3.svg")]


class _Figure:
    """What save_figures asks of a matplotlib figure."""

    def __init__(self, text: str):
        self.text = text
        self.calls = []

    def savefig(self, path, format, dpi):
        self.calls.append((format, dpi))
        Path(path).write_text(self.text)


def test_save_figures_writes_each_figure_in_the_suffixs_format(tmp_path):
    figs = [_Figure("a"), _Figure("b")]
    written = save_figures(figs, tmp_path / "fit.PDF")
    assert written == [tmp_path / "fit-1.PDF", tmp_path / "fit-2.PDF"]
    assert [p.read_text() for p in written] == ["a", "b"]
    assert figs[0].calls == [("pdf", 120)]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fit-1.PDF", "fit-2.PDF"]  # no tmp


def test_the_modules_examples_hold():
    assert doctest.testmod(files).failed == 0


def test_an_output_must_end_with_its_suffix_in_any_case():
    check_suffix(None, ".csv", "--csv")
    check_suffix(Path("t.CSV"), ".csv", "--csv")
    with pytest.raises(HydroservoError, match=r"^--out set\.tml: the file must end with "
                                              r"\.toml$"):
        check_suffix(Path("set.tml"), ".toml", "--out")
