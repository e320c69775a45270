"""One rule for every output flag: checked before any work, the user's path and flag in
the message, a missing folder refused the same way for each; `list` fits 80 columns."""

import pytest
from typer.testing import CliRunner

from hydroservo.cli import app

runner = CliRunner()

#: Every output flag, as a command line with the path last.
OUTPUT_FLAGS = [
    (["run", "gross-frequency", "--plot"], "bode.png", "--plot"),
    (["run", "gross-step", "--csv"], "step.csv", "--csv"),
    (["run", "gross-step", "--parquet"], "step.parquet", "--parquet"),
    (["sweep", "load-steady", "--grid", "load_lb=10,20", "--no-progress", "--out"],
     "m.parquet", "--out"),
    (["report", "--only", "gross-design", "--no-progress", "--out"], "r", "--out"),
    (["export", "fmu", "--out"], "servo.fmu", "--out"),
]


@pytest.mark.parametrize(("args", "name", "flag"), OUTPUT_FLAGS,
                         ids=[" ".join(a[:2]) + " " + f for a, _, f in OUTPUT_FLAGS])
def test_a_missing_folder_is_refused_naming_the_flag_and_the_path(tmp_path, args, name,
                                                                  flag):
    path = tmp_path / "missing" / name
    result = runner.invoke(app, [*args, str(path)])
    assert result.exit_code == 2
    assert flag in result.stderr and str(path) in result.stderr
    assert "does not exist" in result.stderr
    assert not (tmp_path / "missing").exists()  # refused, never created


@pytest.mark.parametrize(("args", "name", "flag"), OUTPUT_FLAGS,
                         ids=[" ".join(a[:2]) + " " + f for a, _, f in OUTPUT_FLAGS])
def test_an_unwritable_folder_is_refused_before_any_work(args, name, flag):
    path = f"/proc/{name}"
    result = runner.invoke(app, [*args, path])
    assert result.exit_code == 2
    assert flag in result.stderr and path in result.stderr
    assert ".tmp" not in result.stderr  # never an internal temporary file's name


def test_list_is_one_line_per_experiment_at_80_columns():
    from hydroservo.experiments import experiments

    result = runner.invoke(app, ["list"], env={"COLUMNS": "80"}, terminal_width=80)
    lines = result.stdout.rstrip("\n").split("\n")
    assert len(lines) == 1 + len(experiments())
    assert all(len(line) <= 80 for line in lines)


def test_run_help_lists_the_experiments_settings():
    result = runner.invoke(app, ["run", "touch", "--help"], env={"COLUMNS": "80"})
    assert result.exit_code == 0
    assert "force_setpoint_lb" in result.stdout and "settings of touch" in result.stdout


@pytest.mark.slow  # pdoc renders every module: seconds
def test_docs_writes_the_api_reference_from_the_docstrings(tmp_path):
    from typer.testing import CliRunner

    from hydroservo.cli import app

    out = tmp_path / "api"
    result = CliRunner().invoke(app, ["docs", "--out", str(out)])
    assert result.exit_code == 0, result.stderr
    page = (out / "hydroservo" / "sim" / "simulate.html").read_text()
    assert "def simulate(" in page or "simulate(" in page
    assert (out / "index.html").is_file()
