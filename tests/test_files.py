"""The output paths a user gives: checked before any work, each failure naming the flag and
the user's path; figures saved atomically, one file each."""

from __future__ import annotations

import doctest
from pathlib import Path

import pytest

from hydroservo import files
from hydroservo.errors import HydroservoError
from hydroservo.files import (
    PLOT_FORMATS,
    check_output,
    check_plot_suffix,
    check_suffix,
    figure_paths,
    save_figures,
    writing,
)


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
