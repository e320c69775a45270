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
    lazy = {name: type(sys.modules[name]) is not types.ModuleType
            for name in ("control",) if name in sys.modules}
    print(json.dumps({"loaded": sorted(m for m in NOT if m in sys.modules), "lazy": lazy}))
NOT = """ + repr(NOT_ON_A_SWEEP) + "\n"


def _run(code: str, env: dict | None = None) -> dict:
    done = subprocess.run([sys.executable, "-c", _REPORT + code], capture_output=True,
                          text=True, check=True, env=env)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_importing_the_sweep_executes_none_of_them():
    got = _run("import hydroservo.sweep, hydroservo.experiments\nreport()")
    assert got["loaded"] == []
    # python-control is in sys.modules as a lazy module, not executed
    assert got["lazy"] == {"control": True}


def test_a_rig_collision_sweep_from_the_matrix_cache_executes_none_of_them(tmp_path):
    env = {**os.environ, MODEL_CACHE_ENV: str(tmp_path / "models")}
    code = ("from hydroservo.sweep import sweep_command\n"
            "t = sweep_command('rig-collision', ['rate=0.03,0.06'], overrides={'barrier_rad':"
            " 0.002, 'duration_s': 0.1}, progress=False)\n"
            "assert len(t) == 2 and 'error' not in t\nreport()")
    first = _run(code, env)  # builds the loops with python-control and files them
    assert "control.statesp" in first["loaded"]
    again = _run(code, env)
    assert again["loaded"] == [] and again["lazy"] == {"control": True}


def test_a_lazy_module_runs_when_first_used():
    got = _run("from hydroservo.lazy import lazy_import\n"
               "ct = lazy_import('control')\n"
               "before = type(sys.modules['control']) is not types.ModuleType\n"
               "sys_ = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])\n"
               "print(json.dumps({'before': before, 'after': type(ct) is types.ModuleType,"
               " 'statesp': 'control.statesp' in sys.modules, 'same': sys.modules['control']"
               " is ct, 'dc': float(ct.dcgain(sys_))}))")
    assert got == {"before": True, "after": True, "statesp": True, "same": True, "dc": 1.0}


def test_an_imported_module_is_returned_as_it_is():
    assert lazy_import("json") is json
    assert type(lazy_import("types")) is types.ModuleType


def test_a_missing_module_is_refused_at_once():
    with pytest.raises(ModuleNotFoundError, match="surely_not_a_module"):
        lazy_import("surely_not_a_module")
