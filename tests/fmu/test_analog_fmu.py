"""The analog servo's FMU: valid for fmpy, linked to libc and libm only, every parameter in
its description, and the thesis's step equal to the engine's at any communication step."""

import shutil
import subprocess
import zipfile

import numpy as np
import pytest

from hydroservo.fmu.export import export_fmu
from hydroservo.params import DERIVED, describe
from hydroservo.sim import scenarios
from hydroservo.sim.simulate import simulate

from .runs import engine_traces, largest_differences

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

# Each module compiles one FMU (seconds): the slow tier.
pytestmark = [pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler"),
              pytest.mark.slow]

#: The thesis's gross step: the experiment's amplitude, duration and output step (the FMU's
#: update interval, 1 / update_hz).
AMPLITUDE, DURATION, STEP = 1.047, 0.5, 1e-3


@pytest.fixture(scope="module")
def step_case(tmp_path_factory, nominal):
    # The thesis's linear step: scenarios.step drops the pressure and current limits.
    p = nominal.with_overrides({"update_hz": 1 / STEP, "pressure_limit_psi": None,
                                "current_limit_mA": None}, source="test")
    done = export_fmu(tmp_path_factory.mktemp("fmu") / "step.fmu", p, "analog")
    sim = simulate(scenarios.step(p, AMPLITUDE, DURATION, STEP))
    return p, done, sim


def _run(done, interval):
    return fmpy.simulate_fmu(str(done.path), stop_time=DURATION, output_interval=interval,
                             start_values={"position_command": AMPLITUDE},
                             output=["angle", "rate", "load_pressure", "force",
                                     "valve_current", "mode", "in_contact"])


def test_fmpy_finds_no_problem(step_case):
    assert validate_fmu(str(step_case[1].path)) == []


def test_the_library_links_only_libc_and_libm(step_case, tmp_path):
    with zipfile.ZipFile(step_case[1].path) as z:
        z.extract("binaries/linux64/hydroservo_servo.so", tmp_path)
    lib = tmp_path / "binaries/linux64/hydroservo_servo.so"
    dynamic = subprocess.run(["readelf", "-d", str(lib)], capture_output=True, text=True,
                             check=True).stdout
    needed = {line.split("[")[1].rstrip("]") for line in dynamic.splitlines()
              if "(NEEDED)" in line}
    assert needed <= {"libc.so.6", "libm.so.6"} and "libc.so.6" in needed
    if shutil.which("ldd"):
        linked = subprocess.run(["ldd", str(lib)], capture_output=True, text=True).stdout
        names = {line.split()[0] for line in linked.splitlines() if line.strip()}
        assert {n for n in names if not n.startswith(("linux-vdso", "/lib64/ld-linux"))} \
            <= {"libc.so.6", "libm.so.6"}


def test_it_holds_sources_a_binary_and_every_parameter_with_its_unit(step_case):
    p, done, _ = step_case
    assert {"modelDescription.xml", "sources/fmu.c", "sources/engine.c", "sources/feel.c",
            "sources/model_data.h", "sources/fmi2Functions.h",
            "binaries/linux64/hydroservo_servo.so"} <= set(done.files)
    md = fmpy.read_model_description(str(done.path))
    by_name = {v.name: v for v in md.modelVariables}
    units = {u.name for u in md.unitDefinitions}
    rows = {r["name"]: r for r in describe()}
    rows.update({name: {"unit": unit} for name, (unit, _) in DERIVED.items()})
    for name, value in p.to_dict().items():
        if name in ("name", "plant") or value is None:
            continue
        v = by_name[name]
        assert v.start is not None
        if isinstance(value, float):
            assert float(v.start) == value
            if rows.get(name, {}).get("unit"):
                assert v.unit == rows[name]["unit"] and v.unit in units
    assert {"position_command", "barrier_position", "external_load"} == {
        v.name for v in md.modelVariables if v.causality == "input"}


def test_the_thesis_step_is_the_engine_s(step_case):
    _, done, sim = step_case
    got = _run(done, STEP)
    want = engine_traces(sim, controller=False)
    assert np.allclose(got["time"], sim.t, rtol=0, atol=1e-12)
    worst = largest_differences(got, want)
    assert max(worst.values()) <= 1e-9, worst
    assert np.array_equal(got["mode"], want["mode"])


def test_a_longer_communication_step_runs_every_update_inside_it(step_case):
    _, done, sim = step_case
    got = _run(done, 5 * STEP)
    want = engine_traces(sim, controller=False)
    assert len(got) == len(sim.t[::5])
    assert max(largest_differences(got, want, slice(None, None, 5)).values()) <= 1e-9


def test_a_shorter_communication_step_holds_the_last_update(step_case):
    _, done, sim = step_case
    got = _run(done, STEP / 4)
    want = engine_traces(sim, controller=False)
    # the output at t is the engine's record at the last update at or before t
    last = np.floor(got["time"] / STEP + 1e-6).astype(int)
    assert max(largest_differences(got, want, last).values()) <= 1e-9
