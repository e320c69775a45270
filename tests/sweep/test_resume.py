"""Sweeps that resume: each chunk saved as it finishes (atomically, read back exactly), an
interrupted sweep continued to the table an uninterrupted run writes, no chunk computed
twice, and a table of another sweep refused."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hydroservo.errors import SettingError
from hydroservo.sweep import SweepInterrupted, grid, run_sweep, sweep_columns, sweep_command
from hydroservo.sweep import command as sweep_cmd
from hydroservo.sweep.chunk_store import ChunkStore, parts_folder
from hydroservo.sweep.table_files import provenance_sidecar, read_provenance

ROOT = Path(__file__).resolve().parents[2]

# --------------------------------------------------------------------------- chunk files


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def test_a_chunk_of_rows_reads_back_as_it_was(tmp_path):
    store = ChunkStore(tmp_path / "t.parquet", {"experiment": "x"})
    store.start(3, 1)
    rows = [{"a": 1.5, "b": True, "c": "text", "d": 2**70},
            {"a": math.nan, "e": math.inf, "f": -0.0},
            {"error": "the loop is unstable"}]
    store.save(0, rows)
    back = store.load(0)
    assert [list(r) for r in back] == [list(r) for r in rows]
    assert all(_same(back[i][k], rows[i][k]) for i in range(3) for k in rows[i])
    assert math.copysign(1.0, back[1]["f"]) == -1.0


def test_a_chunk_of_columns_reads_back_bit_for_bit(tmp_path):
    store = ChunkStore(tmp_path / "t.parquet", {"experiment": "x"})
    store.start(4, 1)
    cols = {"x": np.array([0.1, np.nan, -0.0, 1e300]), "n": np.arange(4, dtype=np.int32),
            "ok": np.array([True, False, True, True]),
            "period": np.ma.MaskedArray([1.0, 2.0, 3.0, 4.0], mask=[0, 1, 0, 1]),
            "error": np.array(["", "bad", math.nan, None], dtype=object),
            "name": np.array(["a", "bb", "c", "d"])}
    store.save(0, cols)
    back = store.load(0)
    assert list(back) == list(cols)
    for k, v in cols.items():
        got = back[k]
        assert got.dtype == v.dtype and np.ma.isMaskedArray(got) == np.ma.isMaskedArray(v)
        if v.dtype.kind in "fiub":
            assert np.ma.getdata(got).tobytes() == np.ma.getdata(v).tobytes()
        else:
            assert all(_same(a, b) for a, b in zip(got.tolist(), v.tolist(), strict=True))
    assert back["period"].mask.tolist() == [False, True, False, True]
    assert not list(store.folder.glob("*.tmp"))  # the rename left no temporary file


def test_a_chunk_is_never_stored_twice(tmp_path):
    store = ChunkStore(tmp_path / "t.parquet", {"experiment": "x"})
    store.start(1, 1)
    store.save(0, [{"a": 1}])
    with pytest.raises(RuntimeError, match="stored already"):
        store.save(0, [{"a": 1}])


# --------------------------------------------------------------------------- in process

CALLS: list[int] = []


def _square(chunk):
    CALLS.append(chunk[0]["x"])
    return {"y": np.array([c["x"] ** 2 for c in chunk], dtype=float),
            "big": np.array([c["x"] > 5 for c in chunk])}


class _Stop:
    """A case function that interrupts the sweep at its ``k``-th chunk."""

    def __init__(self, k):
        self.k, self.n = k, 0

    def __call__(self, chunk):
        self.n += 1
        if self.n == self.k:
            raise KeyboardInterrupt
        return _square(chunk)


def test_an_interrupted_sweep_resumes_to_the_same_table_computing_each_chunk_once(tmp_path):
    cases = grid({"x": (0, 29, 30)})
    whole = sweep_columns(_square, cases, chunk_size=4, progress=False)
    store = ChunkStore(tmp_path / "t.parquet", {"experiment": "square"})
    store.start(4, 8)
    CALLS.clear()
    with pytest.raises(KeyboardInterrupt):
        sweep_columns(_Stop(4), cases, chunk_size=4, progress=False, store=store)
    assert store.done() == [0, 1, 2] and CALLS == [0, 4, 8]
    CALLS.clear()
    resumed = sweep_columns(_square, cases, chunk_size=4, progress=False, store=store)
    assert CALLS == [12, 16, 20, 24, 28]  # only the chunks missing ran
    assert list(resumed) == list(whole)
    for k in whole:
        assert resumed[k].dtype == whole[k].dtype
        assert resumed[k].tobytes() == whole[k].tobytes()


def _load_steady(tmp_path, **kw):
    return sweep_command("load-steady", ["FG=0.002:0.01:12"], out=tmp_path / "t.parquet",
                         chunk_size=3, progress=False, as_columns=True, **kw)


def test_the_command_resumes_and_refuses_another_sweep(tmp_path, monkeypatch):
    out = tmp_path / "t.parquet"
    whole = _load_steady(tmp_path)
    assert not parts_folder(out).exists()  # removed once the table is written
    reference = out.read_bytes()
    provenance = read_provenance(out)
    assert provenance["experiment"] == "load-steady" and provenance["n_cases"] == 12
    assert provenance["grid"] == {"FG": [0.002, 0.01, 12]} and provenance["version"]
    assert len(provenance["parameter_digest"]) == 64

    # an interrupt in the third chunk: two are saved, the table is not written
    out.unlink()
    real = sweep_cmd.experiment_chunk
    seen = []

    def stop_at_third(name, params, base, chunk):
        seen.append(chunk[0]["FG"])
        if len(seen) == 3:
            raise KeyboardInterrupt
        return real(name, params, base, chunk)

    monkeypatch.setattr(sweep_cmd, "experiment_chunk", stop_at_third)
    with pytest.raises(SweepInterrupted, match=r"2 of 4 chunks \(6 of 12 cases\) are saved"):
        _load_steady(tmp_path)
    assert not out.exists() and len(list(parts_folder(out).glob("chunk-*.npz"))) == 2

    # the same command without --resume would throw the chunks away: refused
    with pytest.raises(SettingError, match="interrupted sweep: run it again with --resume"):
        _load_steady(tmp_path)
    # a different grid, set, parameter set or version: refused, naming what differs
    for kw, words in [({"overrides": {"load_lb": "20"}}, "the --set values"),
                      ({"params": "worn"}, "the parameter set"),
                      ({"chunk_size": 4}, "give --chunk-size 3")]:
        args = {"resume": True, **kw}
        if "chunk_size" in kw:
            with pytest.raises(SettingError, match=words):
                sweep_command("load-steady", ["FG=0.002:0.01:12"], out=out, progress=False,
                              as_columns=True, **args)
            continue
        with pytest.raises(SettingError, match=words):
            _load_steady(tmp_path, **args)
    with pytest.raises(SettingError, match=r"the grid \(--grid\)"):
        sweep_command("load-steady", ["FG=0.002:0.01:13"], out=out, chunk_size=3,
                      progress=False, resume=True)
    monkeypatch.setattr(sweep_cmd, "__version__", "9.9.9")
    with pytest.raises(SettingError, match="the hydroservo version: \"0.1.0\" there, "
                                           "\"9.9.9\" here"):
        _load_steady(tmp_path, resume=True)
    monkeypatch.undo()

    # resumed: only the two missing chunks run, and the file is the uninterrupted one
    ran = []
    monkeypatch.setattr(sweep_cmd, "experiment_chunk",
                        lambda *a: ran.append(a[-1][0]["FG"]) or real(*a))
    notes = []
    resumed = _load_steady(tmp_path, resume=True, notify=notes.append)
    assert len(ran) == 2 and ran == seen[2:] + [ran[-1]] and not set(ran) & set(seen[:2])
    assert "resuming: 2 of 4 chunks" in notes[0]
    assert out.read_bytes() == reference and not parts_folder(out).exists()
    assert all(resumed[k].tobytes() == whole[k].tobytes() for k in whole)
    # resuming a finished sweep runs nothing and gives its table
    ran.clear()
    again = _load_steady(tmp_path, resume=True, notify=notes.append)
    assert not ran and "is complete" in notes[-1] and list(again) == list(whole)


def test_resume_needs_a_table_or_its_chunks(tmp_path):
    with pytest.raises(SettingError, match="nothing to resume"):
        _load_steady(tmp_path, resume=True)
    with pytest.raises(SettingError, match="--resume needs --out"):
        sweep_command("load-steady", ["FG=0.002:0.01:12"], progress=False, resume=True)


def test_a_csv_table_keeps_its_provenance_beside_it(tmp_path):
    out = tmp_path / "t.csv"
    sweep_command("load-steady", ["FG=0.002,0.004"], out=out, progress=False)
    assert provenance_sidecar(out).is_file() and read_provenance(out)["n_cases"] == 2


def test_run_sweep_without_a_store_is_unchanged():
    table = run_sweep(_square, grid({"x": (0, 5, 6)}), chunk_size=2, progress=False)
    assert table["y"].tolist() == [float(x * x) for x in range(6)]


# --------------------------------------------------------------------------- processes

COMMAND = ["sweep", "load-steady", "--grid", "FG=0.001:0.01:400", "--chunk-size", "5",
           "--no-progress"]


def _hydroservo(args, **kw):
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "MPLBACKEND": "Agg"}
    return subprocess.Popen([sys.executable, "-c", "from hydroservo.cli import script; "
                             "script()", *args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


@pytest.mark.slow  # three hydroservo processes, about 15 s
@pytest.mark.parametrize("how", [signal.SIGINT, signal.SIGKILL])
def test_a_sweep_killed_on_the_way_resumes_to_the_identical_table(tmp_path, how):
    reference = tmp_path / "whole.parquet"
    started = time.monotonic()
    whole = _hydroservo([*COMMAND, "--out", str(reference)])
    assert whole.wait(300) == 0, whole.stderr.read()
    t_whole = time.monotonic() - started

    out = tmp_path / "t.parquet"
    proc = _hydroservo([*COMMAND, "--out", str(out)])
    parts = parts_folder(out)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list(parts.glob("chunk-*.npz"))) < 10:
        time.sleep(0.05)
    proc.send_signal(how)  # our own process, by its handle
    code = proc.wait(60)
    err = proc.stderr.read()
    saved = sorted(parts.glob("chunk-*.npz"))
    assert 10 <= len(saved) < 80 and not out.exists()
    if how == signal.SIGINT:
        assert code == 130 and "--resume" in err and "Traceback" not in err, err

    started = time.monotonic()
    resumed = _hydroservo([*COMMAND, "--out", str(out), "--resume"])
    assert resumed.wait(300) == 0
    t_resume = time.monotonic() - started
    note = resumed.stderr.read()
    # the saved chunks were read back (a chunk stored twice would have failed the run)
    assert f"resuming: {len(saved)} of 80 chunks" in note, note
    assert out.read_bytes() == reference.read_bytes()
    assert not parts.exists()
    print(f"\n{how.name}: whole {t_whole:.1f} s, resumed after {len(saved)} chunks "
          f"{t_resume:.1f} s")


def test_a_sweep_that_fails_before_any_chunk_leaves_no_folder(tmp_path, monkeypatch):
    def fails(*args):
        raise RuntimeError("a bug in a case function")

    monkeypatch.setattr(sweep_cmd, "experiment_chunk", fails)
    out = tmp_path / "t.parquet"
    with pytest.raises(RuntimeError, match="a bug"):
        _load_steady(tmp_path)
    assert not parts_folder(out).exists() and not out.exists()
