"""Sweeps: grids, --grid parsing, the same table in-process and on a dask LocalCluster."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hydroservo import sweep
from hydroservo.catalog import load_parameters
from hydroservo.computer.scaling import rate_per_comrat, shift_for_fg
from hydroservo.errors import ParameterError, SettingError
from hydroservo.experiments import get, run_experiment, scalar_metrics

# --------------------------------------------------------------------------- running


def _square(chunk):
    return [{"y": c["x"] ** 2, "tag": f"x{c['x']}"} for c in chunk]


def test_run_sweep_in_process_keeps_case_order_and_columns():
    cases = sweep.grid({"x": (0, 9, 10)})
    table = sweep.run_sweep(_square, cases, chunk_size=3, progress=False)
    assert list(table.columns) == ["x", "y", "tag"]
    assert table["y"].tolist() == [x * x for x in range(10)]
    with pytest.raises(ValueError, match="2 rows for chunk 0 of 3"):
        sweep.run_sweep(lambda chunk: chunk[:2], cases, chunk_size=3, progress=False)


def test_progress_bar_runs(capsys):
    sweep.run_sweep(_square, sweep.grid({"x": (0, 3, 4)}), chunk_size=1, progress=True)
    err = capsys.readouterr().err
    # the shared bar (hydroservo.progress): count, and the rate per case (case/s, or s/case
    # when slower than one a second)
    assert "4/4" in err and ("case/s" in err or "s/case" in err)


COLLISIONS = sweep.grid({"rate": [0.0324, 0.1], "FG": (0.001, 0.004, 3),
                         "zH": [1.921, 3.0], "barrier_rad": [0.005], "duration_s": [0.3]})

#: ``rig-collision``'s batch hook as a case function of run_sweep (its default set,
#: worn-calibrated; the cases set zH);
#: a partial of a module-level function, so dask pickles it by reference.
COLLISION_CHUNK = functools.partial(get("rig-collision").batch, None)


@pytest.fixture(scope="module")
def in_process():
    return sweep.run_sweep(COLLISION_CHUNK, COLLISIONS, chunk_size=5, progress=False)


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b and type(a) is type(b)


def test_collision_map_rows_are_rig_collision_runs(in_process):
    """The batch hook gives, case for case, the scalar metrics of run_experiment."""
    table = in_process
    assert len(table) == len(COLLISIONS) == 12
    assert table[["rate", "FG", "zH"]].to_dict("records") == \
        [{k: c[k] for k in ("rate", "FG", "zH")} for c in COLLISIONS]
    for i in (0, 5, 7, 11):
        single = scalar_metrics(run_experiment("rig-collision", None, COLLISIONS[i]).metrics)
        row = table.iloc[i].to_dict()
        for key, value in single.items():
            got = row[f"result_{key}" if key in COLLISIONS[i] else key]
            got = got.item() if isinstance(got, np.generic) else got
            assert _same(got, value), (i, key, got, value)


def test_collision_map_quantises_as_the_experiment_does(in_process):
    p = load_parameters(get("rig-collision").default_params)  # its interface is the rig's
    iface = p.interface
    unit = rate_per_comrat(iface)
    table = in_process
    assert not table["diverged"].any() and "error" not in table
    assert table["comrat"].tolist() == [round(r / unit) for r in table["rate"]]
    assert table["fg_shift"].tolist() == [shift_for_fg(f, iface).setting
                                          for f in table["FG"]]


def test_an_unstable_case_is_recorded_as_a_per_case_sweep_does():
    case = {"rate": 0.0324, "zH": 0.9, "duration_s": 0.3}  # worn-as-read: unstable in contact
    flagged = sweep.chunk_rows(get("rig-collision").batch(None, [case]))[0]
    assert flagged == sweep.experiment_chunk("rig-collision", None, None, [case])[0]
    assert "unstable" in flagged["error"]


@pytest.mark.slow  # a cluster of two worker processes
def test_local_cluster_gives_the_identical_table(in_process):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0", env={"NUMBA_NUM_THREADS": "1"}
                                  ) as cluster:
        on_cluster = sweep.run_sweep(COLLISION_CHUNK, COLLISIONS, chunk_size=5,
                                     scheduler=cluster.scheduler_address, progress=False)
        with distributed.Client(cluster) as client:  # a connected client works too
            via_client = sweep.run_sweep(COLLISION_CHUNK, COLLISIONS, chunk_size=2,
                                         scheduler=client, progress=False)
    pd.testing.assert_frame_equal(on_cluster, in_process, check_exact=True)
    pd.testing.assert_frame_equal(via_client, in_process, check_exact=True)


@pytest.mark.slow  # starts two worker processes
def test_workers_start_and_close_their_own_cluster():
    cases = sweep.grid({"x": (0, 5, 6)})
    table = sweep.run_sweep(_square_top, cases, workers=2, chunk_size=2, progress=False)
    assert table["y"].tolist() == [x * x for x in range(6)]


def _square_top(chunk):  # defined at module level: dask pickles it by reference
    return _square(chunk)


def test_bad_scheduler_address_is_a_setting_error(monkeypatch):
    monkeypatch.setattr(sweep.cluster, "CONNECT_TIMEOUT", 1.0)
    with pytest.raises(SettingError, match="--scheduler"):
        sweep.run_sweep(_square, [{"x": 1}], scheduler="tcp://127.0.0.1:1", progress=False)


def test_write_table_by_suffix(tmp_path, in_process):
    for name in ("map.parquet", "map.csv"):
        path = sweep.write_table(in_process, tmp_path / name)
        back = pd.read_parquet(path) if name.endswith("parquet") else pd.read_csv(path)
        pd.testing.assert_frame_equal(back, in_process, check_dtype=False)
    with pytest.raises(SettingError, match="--out.*Parquet or CSV"):
        sweep.write_table(in_process, tmp_path / "map.xlsx")


# --------------------------------------------------------------------------- the command


@pytest.fixture
def toy_experiments():
    """A per-case experiment and one with a batch hook, registered for the test."""
    registry = pytest.importorskip("hydroservo.experiments")
    from hydroservo.experiments import Experiment, ExperimentResult, Setting

    def run(params, settings):
        return ExperimentResult("toy", metrics={
            "product": settings["gain"] * params.PG, "label": "ok", "vector": [1, 2],
            "flag": settings["gain"] > 1})

    @dataclass(frozen=True)
    class WithBatch(Experiment):
        batch: object = None

    def batch(params, cases):
        return [{"batched": float(c["gain"]) * 2} for c in cases]

    settings = (Setting("gain", 1.0, "", "a gain", low=0.0),)
    registry.register(Experiment("sweep-toy", "a toy", run, settings=settings))
    registry.register(WithBatch("sweep-toy-batch", "a toy", run, settings=settings,
                                batch=batch))
    yield
    registry.unregister("sweep-toy")
    registry.unregister("sweep-toy-batch")


def test_sweep_command_runs_per_case_and_writes(toy_experiments, tmp_path):
    out = tmp_path / "toy.csv"
    table = sweep.sweep_command("sweep-toy", ["gain=0:2:3"], out=out, params="nominal",
                                overrides={"PG": "10"}, progress=False)
    assert list(table.columns) == ["gain", "product", "label", "flag"]  # scalars only
    assert table["product"].tolist() == pytest.approx([0.0, 10.0, 20.0])
    pd.testing.assert_frame_equal(pd.read_csv(out), table)


def test_sweep_command_uses_the_batch_hook(toy_experiments):
    table = sweep.sweep_command("sweep-toy-batch", ["gain=1,2"], progress=False)
    assert table["batched"].tolist() == [2.0, 4.0]


@pytest.mark.parametrize("grid_args, overrides, out, message", [
    (["nope=0:1:2"], None, None, "unknown key 'nope'"),
    (["gain=-1:1:2"], None, None, "setting 'gain'"),
    (["gain=0:1:2"], {"gain": 1}, None, "both give gain"),
    ([], None, None, "--grid: give at least one"),
    (["gain=0:1:2"], None, "table.txt", "--out"),
    (["gain=0:1"], None, None, "three fields"),
])
def test_sweep_command_refuses_bad_input_before_running(toy_experiments, grid_args,
                                                        overrides, out, message):
    with pytest.raises(SettingError, match=message):
        sweep.sweep_command("sweep-toy", grid_args, overrides=overrides, out=out,
                            progress=False)


def test_sweep_command_unknown_experiment(toy_experiments):
    with pytest.raises(SettingError, match="unknown experiment"):
        sweep.sweep_command("no-such-experiment", ["gain=0:1:2"], progress=False)


def test_collision_sweep_checks_every_case_before_running(monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("a case ran before every case was checked")

    monkeypatch.setattr(sweep.command, "run_sweep", never)
    with pytest.raises(SettingError, match="unknown key 'tail_s'"):
        sweep.sweep_command("rig-collision", ["tail_s=-1,0.1"], progress=False)
    with pytest.raises(SettingError, match="setting 'barrier_rad'"):
        sweep.sweep_command("rig-collision", ["barrier_rad=0.002,0.5,0.003"], progress=False)
    with pytest.raises(SettingError, match="setting 'duration_s'"):
        sweep.sweep_command("rig-collision", ["duration_s=0.5,-1,0.5"], progress=False)
    with pytest.raises(ParameterError, match="zH"):
        sweep.sweep_command("rig-collision", ["zH=1.921,-1,2.5"], progress=False)
    # within the setting's range, but above FEEL's LIMITR for a finer D/A: the middle case
    with pytest.raises(SettingError, match="rate = 1.0 rad/s.*LIMITR"):
        sweep.sweep_command("rig-collision", ["rate=0.0324,1.0,0.0324"], progress=False,
                            overrides={"rad_per_count": "1e-4"})
    with pytest.raises(SettingError, match="RATDLY"):
        sweep.sweep_command("rig-collision", ["update_hz=2000,3000,2000"], progress=False,
                            overrides={"duration_s": "50"})


def test_case_functions_are_picklable():
    import pickle

    fn = functools.partial(sweep.experiment_chunk, "sweep-toy", "nominal", {"PG": 10})
    assert pickle.loads(pickle.dumps(fn)).args == fn.args
    hook = pickle.loads(pickle.dumps(COLLISION_CHUNK))
    assert hook.func is COLLISION_CHUNK.func and hook.args == COLLISION_CHUNK.args


def test_a_failed_table_write_leaves_no_partial_file(tmp_path):
    class Broken:
        def to_csv(self, path, index=False):
            Path(path).write_text("half a tab")
            raise OSError("disk full")

    target = tmp_path / "map.csv"
    with pytest.raises(OSError, match="disk full"):
        sweep.write_table(Broken(), target)
    assert list(tmp_path.iterdir()) == []


def _numba_threads(chunk):
    import numba
    return [{"threads": numba.get_num_threads()} for _ in chunk]


def test_a_worker_task_runs_numba_on_the_threads_its_environment_gives(monkeypatch):
    """numba imported before the variable was set (as in a spawned worker whose driver's
    main module imports numba): the task still runs on NUMBA_NUM_THREADS threads."""
    import threading

    monkeypatch.setenv("NUMBA_NUM_THREADS", "1")
    got = []  # set_num_threads holds for the calling thread: a thread of its own
    thread = threading.Thread(target=lambda: got.extend(
        sweep.cluster._chunk_on_worker(_numba_threads, sweep.cluster._Cases([{}, {}]))))
    thread.start()
    thread.join()
    assert got == [{"threads": 1}, {"threads": 1}]


DRIVER = """
import numba  # the driver imports numba first, as a script or the benchmark does
from hydroservo import sweep

def threads(chunk):
    import numba
    return [{"threads": numba.get_num_threads()} for _ in chunk]

if __name__ == "__main__":
    table = sweep.run_sweep(threads, sweep.grid({"x": (0, 3, 4)}), workers=2, chunk_size=1,
                            progress=False)
    print(sorted(set(table["threads"])))
"""


@pytest.mark.slow  # a new interpreter, which starts two workers
def test_local_workers_are_single_threaded_when_the_driver_imported_numba(tmp_path):
    import subprocess
    import sys

    script = tmp_path / "driver.py"
    script.write_text(DRIVER, encoding="utf-8")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=300, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[1]"


def test_an_experiments_own_chunk_size_is_its_sweeps_default(tmp_path):
    registry = pytest.importorskip("hydroservo.experiments")
    from hydroservo.experiments import Experiment, Setting

    seen = []

    def batch(params, cases):
        seen.append(len(cases))
        return [{"x": 1.0} for _ in cases]

    registry.register(Experiment("sweep-toy-chunks", "a toy", lambda p, s: None,
                                 settings=(Setting("gain", 1.0, "", "a gain", low=0.0),),
                                 batch=batch, sweep_chunk_cases=2))
    try:
        sweep.sweep_command("sweep-toy-chunks", ["gain=0:1:5"], progress=False)
        assert seen == [2, 2, 1]
        seen.clear()
        sweep.sweep_command("sweep-toy-chunks", ["gain=0:1:5"], chunk_size=5, progress=False)
        assert seen == [5]  # a given size comes first
        seen.clear()
        sweep.sweep_command("sweep-toy-chunks", ["gain=0:1:5"], out=tmp_path / "t.csv",
                            progress=False)
        assert seen == [2, 2, 1]  # and so with a chunk folder
    finally:
        registry.unregister("sweep-toy-chunks")
