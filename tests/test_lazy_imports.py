"""Lazy imports: a sweep's modules load without executing python-control, scipy.signal,
scipy.stats, scipy.optimize or matplotlib, and a lazily imported module works when used."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import types

import pytest

from hydroservo.caches import MODEL_CACHE_ENV
from hydroservo.lazy import lazy_import

#: What a sweep never needs executed (python-control pulls in the rest).
NOT_ON_A_SWEEP = ("control.statesp", "control.iosys", "scipy.signal", "scipy.stats",
                  "scipy.optimize", "matplotlib", "matplotlib.pyplot")

_REPORT = """
import importlib.util, json, sys, types
def report():
    print(json.dumps({"loaded": sorted(m for m in NOT if m in sys.modules),
                      "control": "control" in sys.modules}))
NOT = """ + repr(NOT_ON_A_SWEEP) + "\n"


def _run(code: str, env: dict | None = None) -> dict:
    done = subprocess.run([sys.executable, "-c", _REPORT + code], capture_output=True,
                          text=True, check=True, env=env)
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.slow  # a new interpreter
def test_importing_the_sweep_executes_none_of_them():
    got = _run("import hydroservo.sweep, hydroservo.experiments\nreport()")
    assert got["loaded"] == [] and not got["control"]


@pytest.mark.slow  # a new interpreter
def test_a_rig_collision_sweep_from_the_matrix_cache_executes_none_of_them(tmp_path):
    env = {**os.environ, MODEL_CACHE_ENV: str(tmp_path / "models")}
    code = ("from hydroservo.sweep import sweep_command\n"
            "t = sweep_command('rig-collision', ['rate=0.03,0.06'], overrides={'barrier_rad':"
            " 0.002, 'duration_s': 0.1}, progress=False)\n"
            "assert len(t) == 2 and 'error' not in t\nreport()")
    first = _run(code, env)  # builds the loops with python-control and files them
    assert "control.statesp" in first["loaded"]
    again = _run(code, env)
    assert again["loaded"] == [] and not again["control"]


@pytest.mark.slow  # a new interpreter
def test_a_lazy_module_runs_when_first_used():
    got = _run("from hydroservo.lazy import lazy_import\n"
               "ct = lazy_import('control')\n"
               "before = 'control' in sys.modules\n"
               "sys_ = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])\n"
               "print(json.dumps({'before': before, 'statesp': 'control.statesp' in"
               " sys.modules, 'same': ct.StateSpace is sys.modules['control'].StateSpace,"
               " 'dc': float(ct.dcgain(sys_))}))")
    assert got == {"before": False, "statesp": True, "same": True, "dc": 1.0}


@pytest.mark.slow  # a new interpreter
def test_threads_that_first_use_a_lazy_module_at_once_all_see_it_whole():
    # LazyLoader on Python 3.11 gave some of them AttributeError (gh-114763)
    got = _run("import threading\n"
               "from hydroservo.lazy import lazy_import\n"
               "ct = lazy_import('control')\n"
               "seen, start = [], threading.Barrier(8)\n"
               "def use():\n"
               "    start.wait()\n"
               "    try:\n"
               "        seen.append(ct.interconnect.__name__)\n"
               "    except Exception as e:\n"
               "        seen.append(repr(e))\n"
               "threads = [threading.Thread(target=use) for _ in range(8)]\n"
               "[t.start() for t in threads]; [t.join() for t in threads]\n"
               "print(json.dumps(seen))")
    assert got == ["interconnect"] * 8


@pytest.mark.slow  # a new interpreter
def test_a_failed_first_import_raises_again_and_leaves_nothing_behind(tmp_path):
    (tmp_path / "breaks_once.py").write_text("raise ImportError('not today')\n")
    got = _run("import sys\n"
               f"sys.path.insert(0, {str(tmp_path)!r})\n"
               "from hydroservo.lazy import lazy_import\n"
               "m = lazy_import('breaks_once')\n"
               "errors = []\n"
               "for _ in range(2):\n"
               "    try:\n"
               "        m.anything\n"
               "    except ImportError as e:\n"
               "        errors.append(str(e))\n"
               "print(json.dumps([errors, 'breaks_once' in sys.modules]))")
    assert got == [["not today", "not today"], False]


def test_an_imported_module_is_returned_as_it_is():
    assert lazy_import("json") is json
    assert type(lazy_import("types")) is types.ModuleType


def test_a_missing_module_is_refused_at_once():
    with pytest.raises(ModuleNotFoundError, match="surely_not_a_module"):
        lazy_import("surely_not_a_module")
    with pytest.raises(ValueError, match="top-level"):
        lazy_import("scipy.optimize")


@pytest.mark.slow  # a new interpreter
def test_the_command_line_sweep_of_a_table_of_numbers_imports_no_pandas(tmp_path):
    """pandas takes 0.3 s to import: a sweep whose chunks come as columns of numbers and
    bools is tabulated, written and summed up without it (its Parquet by pyarrow)."""
    out = tmp_path / "m.parquet"
    code = ("from hydroservo.cli import main\n"
            "try:\n"
            "    main()\n"
            "except SystemExit as done:\n"
            "    assert done.code in (0, None), done.code\n"
            "print(json.dumps({'pandas': 'pandas' in sys.modules}))")
    argv = ["sweep", "rig-collision", "--grid", "rate=0.03,0.06", "--set", "barrier_rad=0.002",
            "--set", "duration_s=0.1", "--no-progress", "--out", str(out)]
    done = subprocess.run([sys.executable, "-c", "import json, sys\nsys.argv[1:] = "
                           + repr(argv) + "\n" + code], capture_output=True, text=True,
                          check=True)
    assert json.loads(done.stdout.strip().splitlines()[-1]) == {"pandas": False}
    import pandas as pd

    table = pd.read_parquet(out)
    assert len(table) == 2 and table["limit_cycle"].dtype == bool


# --------------------------------------------------------------------------- in this process
# (the fast tier's tests of lazy_import; the interpreters above see a clean sys.modules)


@pytest.fixture
def module_dir(tmp_path, monkeypatch):
    """A folder on sys.path for modules of the test's own, gone from sys.modules after."""
    monkeypatch.syspath_prepend(str(tmp_path))
    made: list[str] = []
    yield tmp_path, made
    for name in made:
        sys.modules.pop(name, None)


def test_a_deferred_module_imports_at_its_first_attribute_read(module_dir):
    folder, made = module_dir
    (folder / "hs_lazy_probe.py").write_text("import sys\nLOADED = True\nVALUE = 42\n")
    made.append("hs_lazy_probe")
    m = lazy_import("hs_lazy_probe")
    assert type(m).__name__ == "DeferredModule" and repr(m) == \
        "<deferred module 'hs_lazy_probe'>"
    with pytest.raises(AttributeError):
        _ = m.__wrapped__  # what copy, pickle and inspect probe: no import
    assert "hs_lazy_probe" not in sys.modules
    assert m.VALUE == 42
    real = sys.modules["hs_lazy_probe"]
    assert real.LOADED and lazy_import("hs_lazy_probe") is real
    real.VALUE = 7  # reads go through the real module every time
    assert m.VALUE == 7


def test_a_failed_first_import_raises_again_in_this_process(module_dir):
    folder, made = module_dir
    (folder / "hs_lazy_breaks.py").write_text("raise ImportError('not today')\n")
    made.append("hs_lazy_breaks")
    m = lazy_import("hs_lazy_breaks")
    for _ in range(2):
        with pytest.raises(ImportError, match="not today"):
            _ = m.anything
        assert "hs_lazy_breaks" not in sys.modules


def test_an_optional_module_not_installed_says_which_extra_installs_it():
    # the arm's oracle (pinocchio) is an extra: a plain install imports the package and
    # runs the arm's experiments, and only a use of the oracle names the extra
    from hydroservo.errors import SettingError
    from hydroservo.lazy import MissingModule, optional_import

    missing = optional_import("hydroservo_no_such_module", "arm")
    assert isinstance(missing, MissingModule)
    with pytest.raises(SettingError, match=r"\.\[arm\]"):
        getattr(missing, "buildModel")  # noqa: B009
