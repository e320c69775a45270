"""The loops' matrix cache: filed under everything the matrices follow from, bitwise the
python-control loop, a damaged or foreign file refused and rebuilt, never in the way."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hydroservo.caches import MODEL_CACHE_ENV, model_cache_dir
from hydroservo.model import matrix_cache as mc
from hydroservo.model.loops import ENGINE_LOOPS, fine_loop, servo_loop, valve_loop

BUILDERS = {"servo": servo_loop, "valve": valve_loop, "fine": fine_loop}


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """An empty cache folder of this test's own."""
    monkeypatch.setenv(MODEL_CACHE_ENV, str(tmp_path / "models"))
    return tmp_path / "models"


def _bitwise_equal(a: mc.LoopMatrices, b: mc.LoopMatrices) -> bool:
    same = all(getattr(a, k).dtype == getattr(b, k).dtype and getattr(a, k).shape ==
               getattr(b, k).shape and getattr(a, k).tobytes() == getattr(b, k).tobytes()
               for k in "ABCD")
    return same and (a.states, a.inputs, a.outputs) == (b.states, b.inputs, b.outputs)


def test_the_key_follows_every_parameter_value_but_not_the_name(worn):
    key = mc.cache_key(worn, "servo", False)
    assert mc.cache_key(worn.replace(name="renamed"), "servo", False) == key
    for change in ({"KC": worn.KC * (1 + 2**-52)}, {"PG": worn.PG + 1.0}, {"FG": 0.0},
                   {"update_hz": 1000.0}, {"pressure_limit_psi": 900.0}):
        assert mc.cache_key(worn.replace(**change), "servo", False) != key, change


def test_the_key_follows_the_loop_and_the_contact(worn):
    keys = {mc.cache_key(worn, loop, contact) for loop in ENGINE_LOOPS
            for contact in (False, True)}
    assert len(keys) == 2 * len(ENGINE_LOOPS)


def test_the_key_names_the_library_versions(worn):
    import control
    import scipy

    key = mc.cache_key(worn, "servo", False)
    for version in (f"numpy {np.__version__}", f"scipy {scipy.__version__}",
                    f"control {control.__version__}"):
        assert version in key


def test_the_sources_digest_follows_each_source_that_builds_a_loop(tmp_path):
    package = tmp_path / "hydroservo"
    shutil.copytree(mc.Path(mc.__file__).resolve().parents[1], package)
    digest = mc.sources_digest(package)
    assert digest == mc.sources_digest()
    for name in ("model/plant.py", "model/loops.py", "params.py", "computer/rig_interface.py"):
        path = package / name
        text = path.read_bytes()
        path.write_bytes(text + b"\n# changed\n")
        assert mc.sources_digest(package) != digest, name
        path.write_bytes(text)
    assert mc.sources_digest(package) == digest
    (package / "sweep.py").write_bytes(b"# not a source of the loops\n")
    assert mc.sources_digest(package) == digest


@pytest.mark.parametrize("loop", sorted(ENGINE_LOOPS))
def test_a_cached_loop_is_bitwise_the_python_control_one(folder, worn, loop):
    for contact in (False, True):
        built = mc.LoopMatrices.of(BUILDERS[loop](worn, contact))
        first = mc.cached_loop(worn, loop, contact, BUILDERS[loop])  # builds and files it
        path = mc.cache_path(folder, mc.cache_key(worn, loop, contact), loop, contact)
        assert path.is_file()
        again = mc.cached_loop(worn, loop, contact, _no_build)  # read from the file
        assert _bitwise_equal(first, built) and _bitwise_equal(again, built)
        assert not again.A.flags.writeable


def _no_build(p, contact):
    raise AssertionError("the loop was built although the cache holds it")


def _corruptions(path):
    good = path.read_bytes()
    yield "empty", b""
    yield "truncated", good[:len(good) // 2]
    yield "not a zip", b"hydroservo" * 50
    for at in (len(good) // 3, len(good) // 2, 2 * len(good) // 3):
        flipped = bytearray(good)
        flipped[at] ^= 0x10
        yield f"a bit flipped at byte {at}", bytes(flipped)


def test_a_damaged_file_is_refused_and_rebuilt(folder, worn):
    key = mc.cache_key(worn, "servo", True)
    path = mc.cache_path(folder, key, "servo", True)
    built = mc.LoopMatrices.of(servo_loop(worn, True))
    mc.write_loop(path, key, built)
    for what, damaged in list(_corruptions(path)):
        path.write_bytes(damaged)
        got = mc.read_loop(path, key)
        # a flipped bit in the zip's bookkeeping may leave the arrays whole and readable
        assert got is None or _bitwise_equal(got, built), what
        rebuilt = mc.cached_loop(worn, "servo", True, servo_loop)
        assert _bitwise_equal(rebuilt, built), what
        assert _bitwise_equal(mc.read_loop(path, key), built), what  # the file mended


def test_a_file_filed_under_another_key_is_refused(folder, worn):
    key = mc.cache_key(worn, "servo", False)
    path = mc.cache_path(folder, key, "servo", False)
    other = worn.replace(PG=worn.PG * 2)
    mc.write_loop(path, key, mc.LoopMatrices.of(servo_loop(other, False)))
    assert mc.read_loop(path, key + " ") is None
    # matrices that do not fit their names are refused too
    m = mc.LoopMatrices.of(servo_loop(worn, False))
    mc.write_loop(path, key, mc.LoopMatrices(m.A, m.B, m.C, m.D, m.states[:-1], m.inputs,
                                             m.outputs))
    assert mc.read_loop(path, key) is None


def test_an_unwritable_cache_folder_is_left_alone(tmp_path, monkeypatch, worn):
    blocker = tmp_path / "a file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(MODEL_CACHE_ENV, str(blocker / "models"))
    got = mc.cached_loop(worn, "servo", False, servo_loop)
    assert _bitwise_equal(got, mc.LoopMatrices.of(servo_loop(worn, False)))
    assert blocker.read_text() == "not a folder"


def test_the_cache_can_be_turned_off(tmp_path, monkeypatch, worn):
    monkeypatch.setenv(MODEL_CACHE_ENV, "off")
    assert model_cache_dir() is None
    monkeypatch.chdir(tmp_path)
    got = mc.cached_loop(worn, "valve", False, valve_loop)
    assert _bitwise_equal(got, mc.LoopMatrices.of(valve_loop(worn, False)))
    assert list(tmp_path.iterdir()) == []


#: A digital-rig collision, its engine model and result written as JSON-able bytes; and
#: whether python-control was executed.
_COLLISION = """
import json, sys
import numpy as np
from hydroservo.catalog import load_parameters
from hydroservo.sim import scenarios
from hydroservo.sim.simulate import simulate
from hydroservo.analysis.statics import static_contact_stiffness
p = scenarios.servo_params(load_parameters("worn-calibrated"))
s = scenarios.rig(p, 37, 0.05, 0.002)
sim = simulate(s)
m = s.model
arrays = [m.M, m.C, m.guards, m.scale, m.M_balanced, sim.t, sim.z, sim.mode, sim.memory,
          np.array([static_contact_stiffness(p), m.norm])]
print(json.dumps({"bytes": [a.tobytes().hex() for a in arrays if a is not None],
                  "control_ran": "control.statesp" in sys.modules}))
"""


def _collision(env):
    done = subprocess.run([sys.executable, "-c", _COLLISION], capture_output=True, text=True,
                          env=env, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.slow  # new interpreters
def test_a_run_from_the_cache_is_bitwise_a_run_without_it(tmp_path):
    env = {**os.environ, MODEL_CACHE_ENV: "off"}
    uncached = _collision(env)
    env[MODEL_CACHE_ENV] = str(tmp_path / "models")
    filled = _collision(env)  # builds the loops and files them
    from_cache = _collision(env)
    assert uncached["control_ran"] and filled["control_ran"]
    assert not from_cache["control_ran"]  # the model and the statics came from the files
    assert from_cache["bytes"] == filled["bytes"] == uncached["bytes"]
    assert len(list((tmp_path / "models").glob("*.npz"))) >= 2


def test_the_default_folder_is_beside_the_compiled_engine(monkeypatch):
    monkeypatch.delenv(MODEL_CACHE_ENV, raising=False)
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    import hydroservo

    assert model_cache_dir().parent == hydroservo.numba_cache_dir().parent


def test_cached_arrays_are_filed_by_the_bytes_of_their_inputs(folder):
    M = np.arange(8.0).reshape(2, 2, 2)
    calls = []

    def compute(M=M):
        calls.append(1)
        return {"twice": 2.0 * M}

    first = mc.cached_arrays("test", {"M": M, "h": 0.5}, compute, {"twice": M.shape})
    again = mc.cached_arrays("test", {"M": M.copy(), "h": 0.5}, compute, {"twice": M.shape})
    assert len(calls) == 1 and again["twice"].tobytes() == first["twice"].tobytes()
    for other in ({"M": M + 2.0**-50, "h": 0.5}, {"M": M, "h": 0.25},
                  {"M": M.astype(np.float32), "h": 0.5}):
        mc.cached_arrays("test", other, compute, {"twice": M.shape})
    assert len(calls) == 4
    # a file whose arrays are not the shapes asked for is refused and rebuilt
    mc.cached_arrays("test", {"M": M, "h": 0.5}, compute, {"twice": (3,)})
    assert len(calls) == 5


def test_the_engine_model_from_cached_balancing_and_transitions_is_bitwise_the_same(
        folder, monkeypatch, worn):
    from hydroservo.sim import hybrid

    def arrays(m):
        step, sub, n_sub = m.tables(5e-4)
        return [m.M, m.scale, m.M_balanced, step, sub, np.array([m.norm, n_sub])]

    p = worn.replace(PG=worn.PG * 1.01)  # a model no other test has built in this process
    monkeypatch.setenv(MODEL_CACHE_ENV, "off")
    uncached = arrays(hybrid.build_model(p))
    hybrid._built.cache_clear()
    monkeypatch.setenv(MODEL_CACHE_ENV, str(folder))
    filed = arrays(hybrid.build_model(p))
    hybrid._built.cache_clear()
    assert {f.name.split("-")[0] for f in folder.iterdir()} >= {"balancing", "transitions"}
    read = arrays(hybrid.build_model(p))
    for a, b, c in zip(uncached, filed, read, strict=True):
        assert a.tobytes() == b.tobytes() == c.tobytes()


def test_a_full_folder_loses_its_least_recently_used_files(tmp_path):
    for k in range(12):
        (tmp_path / f"f{k}.npz").write_bytes(b"x")
        os.utime(tmp_path / f"f{k}.npz", (k, k))
    (tmp_path / "other.txt").write_text("not the cache's")
    assert mc.prune(tmp_path, keep=16) == 0
    assert mc.prune(tmp_path, keep=8) == 6
    assert sorted(f.name for f in tmp_path.iterdir()) == sorted(
        [f"f{k}.npz" for k in range(6, 12)] + ["other.txt"])


@pytest.mark.slow  # a new interpreter
def test_the_sources_in_the_key_cover_every_module_a_loop_is_built_from():
    # LOOP_SOURCES is a list kept by hand: a module the loops come to import is caught here
    code = ("import json, sys, hydroservo.model.loops\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('hydroservo.'))))")
    loaded = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True,
                                       text=True, check=True).stdout)
    root = os.path.dirname(mc.__file__).rsplit(os.sep, 1)[0]
    covered = {os.path.relpath(str(p), root) for pattern in mc.LOOP_SOURCES
               for p in Path(root).glob(pattern)}
    # the modules a loop's matrices cannot follow from: messages, the stand-in importer,
    # the cache's own folder, unit parsing at the input boundary, the version string
    allowed = {"errors.py", "lazy.py", "caches.py", "units.py", "version.py"}
    for name in loaded:
        rel = name.removeprefix("hydroservo.").replace(".", os.sep)
        files = {rel + ".py", os.path.join(rel, "__init__.py")}
        if os.path.isdir(os.path.join(root, rel)):
            continue  # a package's __init__ re-exports; its modules are listed themselves
        assert files & (covered | allowed), f"{name} is not in LOOP_SOURCES"


def test_an_array_is_filed_under_the_source_of_the_code_that_computes_it(folder, tmp_path):
    a = np.arange(4.0)
    here = mc.array_key("toy", {"a": a}, __file__)
    other = tmp_path / "other.py"
    other.write_text("# another computation\n")
    assert mc.array_key("toy", {"a": a}, str(other)) != here
    assert mc.array_key("toy", {"a": a}, __file__) == here
    assert mc.machine_key() in here
