"""``hydroservo export fmu``: bad input exits 2 with what and why and writes nothing; with
no C compiler it says so, and ``--sources-only`` still writes an FMU of sources."""

import json
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from typer.testing import CliRunner

from hydroservo.cli import app
from hydroservo.fmu.export import export_fmu
from hydroservo.sim import scenarios
from hydroservo.sim.simulate import simulate

runner = CliRunner()


@pytest.mark.parametrize(("args", "words"), [
    (["--controller", "pid"], "--controller 'pid': must be one of analog, feel, feel2"),
    (["--plant", "quadratic"], "--plant 'quadratic': must be linear or nonlinear"),
    (["--controller", "feel2", "--set", "update_hz=2000"], "the loop cannot meet it"),
    (["--set", "PG=-1"], "'PG'"),
    (["--set", "PG=50000"], "must be from"),
    (["--controller", "feel", "--set", "noise_lb=1"], "noise_lb = 1: the FMU has no noise"),
    (["--breakaway-lb", "-3"], "--breakaway-lb -3"),
    (["--params", "no-such-set"], "no-such-set"),
], ids=["controller", "plant", "feel2", "range", "range-high", "noise",
        "breakaway", "params"])
def test_bad_input_exits_2_with_what_and_why(tmp_path, args, words):
    out = tmp_path / "servo.fmu"
    result = runner.invoke(app, ["export", "fmu", "--out", str(out), *args])
    assert result.exit_code == 2, result.output
    assert words in result.stderr
    assert "Traceback" not in result.output
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_an_unstable_set_is_refused_with_its_poles(tmp_path):
    # worn-as-read: the worn seal's gains as printed, unstable in contact
    result = runner.invoke(app, ["export", "fmu", "--out", str(tmp_path / "s.fmu"),
                                 "--params", "worn-as-read"])
    assert result.exit_code == 2
    assert "unstable" in result.stderr and "rad/s" in result.stderr


@pytest.mark.parametrize("path", ["/proc/servo.fmu", "missing/servo.fmu", "servo.zip"])
def test_an_output_that_cannot_be_written_is_refused(tmp_path, path):
    target = path if path.startswith("/") else str(tmp_path / path)
    result = runner.invoke(app, ["export", "fmu", "--out", target])
    assert result.exit_code == 2
    assert "--out" in result.stderr and target in result.stderr


def test_without_a_compiler_it_says_so_and_sources_only_still_writes(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler")
    out = tmp_path / "servo.fmu"
    result = runner.invoke(app, ["export", "fmu", "--out", str(out)])
    assert result.exit_code == 2
    assert "no C compiler" in result.stderr and "--sources-only" in result.stderr
    assert not out.exists()
    result = runner.invoke(app, ["export", "fmu", "--out", str(out), "--sources-only",
                                 "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["binary"] is False
    with zipfile.ZipFile(out) as z:
        names = z.namelist()
    assert "modelDescription.xml" in names and "sources/fmu.c" in names
    assert not any(n.startswith("binaries/") for n in names)


@pytest.mark.slow  # compiles the sources
@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_an_importer_builds_the_sources_it_lists_into_the_engine_s_servo(tmp_path, nominal):
    # What an importer on another platform does with sources/: compile the model
    # description's SourceFiles (plain flags, no hydroservo) and load the library.
    fmpy = pytest.importorskip("fmpy")
    p = nominal.with_overrides({"pressure_limit_psi": None}, source="test")
    out = tmp_path / "servo.fmu"
    export_fmu(out, p, "analog", sources_only=True)
    folder = tmp_path / "unzipped"
    with zipfile.ZipFile(out) as z:
        z.extractall(folder)
    md = fmpy.read_model_description(str(out))
    listed = [f for f in md.buildConfigurations[0].sourceFileSets[0].sourceFiles]
    lib = folder / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    lib.parent.mkdir(parents=True)
    subprocess.run(["cc", "-shared", "-fPIC", "-O2", "-o", str(lib),
                    *(str(folder / "sources" / f) for f in listed), "-lm"], check=True)
    step_s = 1 / p.update_hz
    got = fmpy.simulate_fmu(str(folder), stop_time=0.2, output_interval=step_s,
                            start_values={"position_command": 0.1}, output=["angle"])
    sim = simulate(scenarios.step(p, 0.1, 0.2, step_s))
    assert np.max(np.abs(got["angle"] - sim.state("th"))) <= 1e-9 * np.ptp(sim.state("th"))
