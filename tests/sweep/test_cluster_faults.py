"""A sweep on a real dask cluster (``dask scheduler`` and ``dask worker`` processes on
127.0.0.1) that loses a worker gives the table a run without the fault gives; one whose
scheduler goes away ends with a clear message and a table that resumes to that table."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hydroservo.sweep.chunk_store import parts_folder

pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
#: load-steady runs a case in about 10 ms: chunks of 40 take about 0.4 s, so that a worker
#: is killed in the middle of the sweep with chunks still on it.
COMMAND = ["sweep", "load-steady", "--grid", "FG=0.001:0.01:960", "--chunk-size", "40",
           "--no-progress"]
N_CHUNKS = 24


def _env():
    return {**os.environ, "PYTHONPATH": str(ROOT / "src"), "MPLBACKEND": "Agg",
            "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


def _hydroservo(args):
    return subprocess.Popen([sys.executable, "-c", "from hydroservo.cli import script; "
                             "script()", *args], env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


class _Cluster:
    """A scheduler and ``n`` single-threaded workers (no nanny: a worker killed stays
    dead), each a process of this test's own, on 127.0.0.1."""

    def __init__(self, tmp: Path, n: int):
        self.file = tmp / "scheduler.json"
        self.procs: list[subprocess.Popen] = []
        self.scheduler = self._start(["scheduler", "--host", "127.0.0.1", "--port", "0",
                                      "--no-dashboard", "--scheduler-file", str(self.file)])
        self.address = self._read_address(time.monotonic() + 60)
        self.workers = [self._start(["worker", self.address, "--nthreads", "1",
                                     "--no-nanny", "--host", "127.0.0.1", "--no-dashboard"])
                        for _ in range(n)]
        self._wait_for_workers(n)

    def _read_address(self, deadline):
        # The scheduler creates the file before it writes it: read until it parses.
        while time.monotonic() < deadline:
            try:
                return json.loads(self.file.read_text())["address"]
            except (FileNotFoundError, json.JSONDecodeError, KeyError):
                time.sleep(0.1)
        raise AssertionError(f"the scheduler wrote no address to {self.file} in 60 s")

    def _start(self, args):
        proc = subprocess.Popen([str(BIN / "dask"), *args], env=_env(),
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.procs.append(proc)
        return proc

    def _wait_for_workers(self, n):
        from distributed import Client

        with Client(self.address, timeout=30) as client:
            client.wait_for_workers(n, timeout=60)
            # each worker imports the package once before the clock of the sweep starts
            client.run(lambda: __import__("hydroservo.sweep"))

    def close(self):
        for proc in self.procs:  # our own processes, by their handles
            if proc.poll() is None:
                proc.kill()
            proc.wait(30)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The table of the sweep without a cluster, and the time it took (one sweep for the
    module's tests)."""
    out = tmp_path_factory.mktemp("reference") / "reference.parquet"
    started = time.monotonic()
    proc = _hydroservo([*COMMAND, "--out", str(out)])
    assert proc.wait(300) == 0, proc.stderr.read()
    return out.read_bytes(), time.monotonic() - started


def _wait_for_chunks(out: Path, n: int, proc, timeout_s: float = 120.0) -> int:
    parts = parts_folder(out)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        got = len(list(parts.glob("chunk-*.npz"))) if parts.exists() else 0
        if got >= n:
            return got
        time.sleep(0.02)
    raise AssertionError(f"{n} chunks did not come back in {timeout_s} s")


@pytest.mark.slow  # a scheduler, two workers and two sweeps: about 40 s
def test_a_worker_killed_mid_sweep_loses_nothing(tmp_path, reference):
    table, t_reference = reference
    cluster = _Cluster(tmp_path, 2)
    try:
        out = tmp_path / "t.parquet"
        started = time.monotonic()
        proc = _hydroservo([*COMMAND, "--scheduler", cluster.address, "--out", str(out)])
        got = _wait_for_chunks(out, 4, proc)
        cluster.workers[0].send_signal(signal.SIGKILL)  # mid-sweep, with chunks on it
        assert proc.wait(300) == 0, proc.stderr.read()
        t_sweep = time.monotonic() - started
        assert out.read_bytes() == table  # dask reran the lost worker's chunks
        assert got < N_CHUNKS and cluster.workers[0].poll() is not None
    finally:
        cluster.close()
    print(f"\nworker killed after {got} of {N_CHUNKS} chunks: the sweep {t_sweep:.1f} s "
          f"on the cluster, the reference {t_reference:.1f} s in process")


@pytest.mark.slow  # a scheduler, a worker and three sweeps: about 40 s
def test_a_scheduler_that_goes_away_ends_the_sweep_with_a_resumable_table(tmp_path,
                                                                         reference):
    table, _ = reference
    cluster = _Cluster(tmp_path, 1)
    try:
        out = tmp_path / "t.parquet"
        proc = _hydroservo([*COMMAND, "--scheduler", cluster.address, "--out", str(out)])
        got = _wait_for_chunks(out, 3, proc)
        cluster.scheduler.send_signal(signal.SIGKILL)
        started = time.monotonic()
        code = proc.wait(120)
        t_end = time.monotonic() - started
        err = proc.stderr.read()
    finally:
        cluster.close()
    assert code == 2, err
    assert "went away" in err and "--resume" in err and "Traceback" not in err, err
    saved = len(list(parts_folder(out).glob("chunk-*.npz")))
    assert got <= saved < N_CHUNKS and not out.exists()
    started = time.monotonic()
    resumed = _hydroservo([*COMMAND, "--out", str(out), "--resume"])  # in this machine
    assert resumed.wait(300) == 0, resumed.stderr.read()
    t_resume = time.monotonic() - started
    assert out.read_bytes() == table
    print(f"\nscheduler killed after {saved} of {N_CHUNKS} chunks: the sweep ended "
          f"{t_end:.1f} s later; resumed in process in {t_resume:.1f} s")
