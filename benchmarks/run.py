"""Benchmarks of hydroservo's one simulation engine against restarted ``solve_ivp``.

Run from the repository root::

    .venv/bin/python -m benchmarks.run            # prints the table, writes results.json

Three measurements, all in the same run on the same machine:

(i) one 0.5 s digital-rig collision at 2000 updates/s (the worn set, FEEL in the loop):
    the engine against ``solve_ivp`` restarted at every update on the same model
    (:func:`hydroservo.sim.reference.simulate_reference`), with the largest difference between
    the two answers; compile time (a fresh numba cache, in a subprocess) apart.
(ii) the issue's 10,000-case limit-cycle map (commanded rate, FEEL's COMRAT, x force
    gain FG, 100 x 100) on this machine's cores: its 10,000 cases are 400 runs (FG is set
    by FEEL's force shift: the 100 values fall on 4), which the batch hook simulates once
    each. Then 10,000 distinct runs (COMRAT x the 4 realised FG x 25 barrier placements):
    wall time, runs/s, the ratio to 10,000 times the per-run ``solve_ivp`` cost of (i),
    and peak memory. The cases are ``rig-collision`` cases run a chunk at a time by its
    batch hook (``get("rig-collision").batch``), each trace classified by the same
    classifier as ``hydroservo run rig-collision`` (the table's rows are that
    experiment's metrics).
(iii) the floating-point work of one update (one nz x nz matvec, 2 nz^2 flops, plus
    FEEL's integer word operations) and the engine's ns per update against a numpy/BLAS
    matvec loop and a compiled bare matvec loop measured here; the engine timed again,
    in rounds alternating with the bare matvec and FEEL loops (one minute for the ratio).
    The engine's target reads the better of (i) and (iii).

(0) the start-up of ``hydroservo --help``, ``list`` and ``params`` against ``python -c
    pass`` and importing typer alone; (ii) also runs the issue's ``hydroservo sweep``
    command of the same 10,000 cases, and the distinct runs, start-up included.
(iv) scale-out: 100,000 distinct runs on a dask LocalCluster of 1 and of 2 worker processes,
    the parallel efficiency and the per-task overhead (``--no-cluster`` skips it).
(v) the nonlinear plant (issue 9, ``plant=nonlinear``): the collision of (i) on it, the
    engine against ``solve_ivp`` restarted at every update on the same equations (the
    engine's own right-hand side), and the map of (ii) on it: wall time and memory.

(vi) the FMU (issue 28, ``hydroservo export fmu``): the collision of (i) in the FEEL FMU
    driven by fmpy, its cost per update against the engine's on the same run (in rounds
    alternating with ``simulate``), with the FMU's state at the end checked against the
    engine's; and the export's time (the C compiled, the model warm).

Targets (issue 5): (i) >= 200 x faster, (ii) < 5 s, memory < 1 GiB. Issue 13: start-up
<= 0.5 s, engine <= 200 ns/update, the map <= 1.0 s in process and <= 2.5 s through the
command line, parallel efficiency >= 85 %. Issue 9: (v) >= 100 x faster, the nonlinear
map's memory < 1 GiB. Issue 24: (v) >= 150 x against DOP853 rtol 1e-8, the nonlinear map
<= 5 s (wall; its CPU time beside it). Issue 28: (vi) the FMU's step <= 2 x the engine's
per update, an export < 10 s. Stricter readings of ours (``STRICTER``): issue 13's 1.0 s and 2.5 s
on the distinct runs too, counted apart in the closing verdict. A missed target is printed
as MISSED, never hidden. Timings are the
best of several repeats (the machine may be shared); the medians are in results.json.
"""

from __future__ import annotations

import functools
import json
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import textwrap
import time
import tracemalloc
from pathlib import Path

import numba
import numpy as np

from hydroservo.catalog import load_parameters
from hydroservo.computer import feel
from hydroservo.computer.interface import FeelController
from hydroservo.computer.scaling import feel_memory, rate_per_comrat
from hydroservo.experiments import get
from hydroservo.sim.batch import simulate_batch
from hydroservo.sim.hybrid import build_model
from hydroservo.sim.reference import simulate_reference
from hydroservo.sim.simulate import simulate
from hydroservo.sweep import grid, run_sweep

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results.json"
T_END = 0.5
TARGET_RATIO = 200.0
TARGET_MAP_S = 5.0
TARGET_MEMORY_B = 2**30
#: Issue 13: the digital rig's update, and the 10,000-case map in this process.
TARGET_NS_PER_UPDATE = 200.0
TARGET_MAP_FAST_S = 1.0
#: Issue 9: the nonlinear plant's collision against solve_ivp on its equations.
TARGET_NONLINEAR_RATIO = 100.0
#: Issue 24 (deliverable 5): against DOP853 rtol 1e-8 at least 150 x (RK45 default
#: tolerances: issue 9's 100 x), and the 10,000-run nonlinear map within TARGET_MAP_S.
TARGET_NONLINEAR_TIGHT_RATIO = 150.0

#: Issue 28: the FMU's cost per update against the engine's, and an export's time.
TARGET_FMU_RATIO = 2.0
TARGET_EXPORT_S = 10.0

#: ``rig-collision``'s batch hook as a sweep case function, on its default set
#: (worn-calibrated).
collision_chunk = functools.partial(get("rig-collision").batch, None)


def _timed(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, float(np.min(times)), float(np.median(times))


def _rig():
    """The worn rig, 10 mrad from the barrier, FEEL commanding 0.1 rad/s (COMRAT 37)."""
    p = load_parameters("worn")
    model = build_model(p, "servo")
    z0 = model.initial_z(inputs={"thB": 0.01})
    ctrl = FeelController(p.interface, feel_memory(37))
    return p, model, z0, ctrl, ctrl.period_s


def _max_relative_difference(sim, ref):
    """max over signals of max |engine - reference| / max |reference|, and for F."""
    names = sim.model.states + ("thc", "F")
    worst = 0.0
    for name in names:
        a, b = sim.signal(name), ref.signal(name)
        worst = max(worst, float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)))
    F, F_ref = sim.output("F"), ref.output("F")
    return worst, float(abs(F.max() - F_ref.max()) / F_ref.max())


_COLD = """
import time
t0 = time.perf_counter()
from hydroservo.catalog import load_parameters
from hydroservo.computer.interface import FeelController
from hydroservo.computer.scaling import feel_memory
from hydroservo.sim.batch import simulate_batch
from hydroservo.sim.hybrid import build_model
from hydroservo.sim.simulate import simulate
t1 = time.perf_counter()
p = load_parameters("worn"); m = build_model(p, "servo"); z0 = m.initial_z(inputs={"thB": 0.01})
c = FeelController(p.interface, feel_memory(37))
t2 = time.perf_counter()
simulate(m, 0.5, z0=z0, controller=c)
t3 = time.perf_counter()
simulate_batch(m, 0.5, z0s=[z0, z0], controllers=c)
t4 = time.perf_counter()
print(t1 - t0, t3 - t2, t4 - t3)
"""


def compile_times():
    """First-call times with an empty numba cache (a subprocess: this one stays warm)."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = subprocess.run([sys.executable, "-c", _COLD], env=env, capture_output=True,
                             text=True, check=True)
    imports, single, batch = (float(x) for x in out.stdout.split())
    return {"import_s": imports, "compile_simulate_s": single, "compile_batch_s": batch}


def single_run():
    """(i): one collision, engine vs solve_ivp restarted at every update."""
    _, model, z0, ctrl, _ = _rig()  # the step is the controller's update period
    t0 = time.perf_counter()
    simulate(model, T_END, z0=z0, controller=ctrl)  # warm (numba cache load)
    warm = time.perf_counter() - t0
    sim, best, median = _timed(lambda: simulate(model, T_END, z0=z0, controller=ctrl), 50)
    n_steps = len(sim.t) - 1
    # the same case through the batch kernel (the same run_steps, inside the prange body)
    one = simulate_batch(model, T_END, z0s=[z0], controllers=[ctrl], record="full")
    assert np.array_equal(one.z[0], sim.z)
    _, b_best, b_median = _timed(
        lambda: simulate_batch(model, T_END, z0s=[z0], controllers=[ctrl], record="full"), 50)
    rows = []
    for label, method, rtol, atol, repeat in (
            ("solve_ivp DOP853 rtol 1e-10", "DOP853", 1e-10, 1e-13, 3),
            ("solve_ivp RK45 default tol", "RK45", 1e-3, 1e-6, 3)):
        ref, r_best, r_median = _timed(
            lambda m=method, r=rtol, a=atol: simulate_reference(
                model, T_END, z0=z0, controller=ctrl, method=m, rtol=r, atol=a), repeat)
        worst, peak = _max_relative_difference(sim, ref)
        rows.append({"solver": label, "best_s": r_best, "median_s": r_median,
                     "per_restart_us": r_best / n_steps * 1e6,
                     "max_rel_difference": worst, "peak_force_rel_difference": peak,
                     "same_modes": bool(np.array_equal(sim.mode, ref.mode)),
                     "same_feel_memory": bool(np.array_equal(sim.memory, ref.memory)),
                     "ratio": r_best / best, "ratio_batch_one": r_best / b_best})
    return {"n_steps": n_steps, "engine_best_s": best, "engine_median_s": median,
            "batch_one_best_s": b_best, "batch_one_median_s": b_median,
            "engine_first_call_s": warm, "engine_ns_per_update": best / n_steps * 1e9,
            "F_peak_lb": float(sim.output("F").max()), "references": rows}


#: The map's COMRAT words and force gains (FG realised by the nearest force shift).
MAP_COMRAT = range(3, 103)
MAP_FG = np.geomspace(1e-3, 1e-2, 100)


def _map_cases():
    """``rig-collision`` cases: COMRAT 3..102 x FG 0.001..0.01 (log), barrier 2 mrad, 0.5 s."""
    p = load_parameters("worn")
    unit = rate_per_comrat(p.interface)
    return grid({"rate": [w * unit for w in MAP_COMRAT], "FG": [float(f) for f in MAP_FG],
                 "barrier_rad": [0.002], "duration_s": [T_END]})


#: The map's realised force gains: one FG per force shift (the 100 of MAP_FG fall on them).
DISTINCT_FG = (0.0012, 0.0024, 0.0048, 0.0096)
#: Barrier placements per (COMRAT, FG) of the map of distinct runs, over one D/A step.
DISTINCT_BARRIERS = 25


def _distinct_cases(barriers=DISTINCT_BARRIERS):
    """``rig-collision`` cases that are each their own run: COMRAT 3..102 x the four
    realised FG x ``barriers`` barrier placements 2 mrad + k q / barriers (q the D/A
    step), 0.5 s: 100 x 4 x 25 = 10,000 runs, none the same as another."""
    p = load_parameters("worn")
    unit = rate_per_comrat(p.interface)
    q = p.interface.rad_per_count
    return grid({"rate": [w * unit for w in MAP_COMRAT], "FG": list(DISTINCT_FG),
                 "barrier_rad": [0.002 + q * k / barriers for k in range(barriers)],
                 "duration_s": [T_END]})


def _runs(table, chunk_size):
    """The runs the sweep simulated: per chunk, its distinct (COMRAT, force shift,
    barrier) cases (the batch hook runs each once a chunk: docs/sweeps.md); a case that
    failed (its row an error, without those numbers) counted as a run of its own."""
    key = table[["comrat", "fg_shift", "first_barrier_rad"]]
    failed = key.isna().any(axis=1)
    return int(sum(len(key.iloc[i:i + chunk_size][~failed.iloc[i:i + chunk_size]]
                       .drop_duplicates()) + int(failed.iloc[i:i + chunk_size].sum())
                   for i in range(0, len(key), chunk_size)))


def _best_map(cases, repeat=3):
    """Best wall time of the sweep of ``cases`` in this process, and its table."""
    walls = []
    table = None
    for _ in range(repeat):  # the best: this machine's speed moves from minute to minute
        t0 = time.perf_counter()
        again = run_sweep(collision_chunk, cases, chunk_size=1000, progress=False)
        walls.append(time.perf_counter() - t0)
        assert table is None or again.equals(table)
        table = again
    return min(walls), walls, table


def limit_cycle_map(per_case_solve_ivp_s):
    """(ii): the issue's 10,000 collisions, rate x FG, in this process on numba's threads,
    and 10,000 distinct runs (rate x FG x barrier): the engine's own throughput."""
    cases = _map_cases()
    # warm: the compiled code, and the sweep's own imports (pandas: 0.2 to 0.5 s, once a
    # process), which a map in a session pays once
    run_sweep(collision_chunk, cases[:4], progress=False)
    issue_best, issue_walls, issue_table = _best_map(cases)
    cases = _distinct_cases()
    best, walls, table = _best_map(cases)
    # memory in a separate run: tracemalloc slows Python's allocations down
    tracemalloc.start()
    run_sweep(collision_chunk, cases, chunk_size=1000, progress=False)
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {"issue": {"cases": len(issue_table), "runs": _runs(issue_table, 1000),
                      "wall_s": issue_best, "walls_s": issue_walls,
                      "distinct_fg_shifts": int(issue_table["fg_shift"].nunique()),
                      "limit_cycles": int(issue_table["limit_cycle"].sum())},
            "cases": len(cases), "runs": _runs(table, 1000),
            "threads": numba.get_num_threads(), "wall_s": best,
            "walls_s": walls, "runs_per_s": len(cases) / best,
            "solve_ivp_estimate_s": per_case_solve_ivp_s * len(cases),
            "ratio": per_case_solve_ivp_s * len(cases) / best,
            "tracemalloc_peak_B": traced_peak, "maxrss_B": maxrss,
            # a run that diverged is an error row (no numbers), saying so
            "diverged": int(table["error"].str.contains("diverged", na=False).sum())
            if "error" in table else 0,
            "limit_cycles": int(table["limit_cycle"].sum()),
            "hunting_da": int((table["da_reversals_after_transient"] >= 2).sum()),
            "distinct_fg_shifts": int(table["fg_shift"].nunique()),
            "F_peak_max_lb": float(table["peak_force_lb"].max())}, table


def nonlinear_single():
    """(v): the collision of (i) on the nonlinear plant, engine vs solve_ivp restarted at
    every update on the same equations."""
    p, _, _, ctrl, _ = _rig()
    model = build_model(p, "servo", plant="nonlinear")
    z0 = model.initial_z(inputs={"thB": 0.01})
    simulate(model, T_END, z0=z0, controller=ctrl)  # warm
    sim, best, median = _timed(lambda: simulate(model, T_END, z0=z0, controller=ctrl), 20)
    n_steps = len(sim.t) - 1
    rows = []
    for label, method, rtol, atol in (("solve_ivp DOP853 rtol 1e-8", "DOP853", 1e-8, 1e-9),
                                      ("solve_ivp RK45 default tol", "RK45", 1e-3, 1e-6)):
        ref, r_best, r_median = _timed(
            lambda m=method, r=rtol, a=atol: simulate_reference(
                model, T_END, z0=z0, controller=ctrl, method=m, rtol=r, atol=a), 2)
        worst, peak = _max_relative_difference(sim, ref)
        rows.append({"solver": label, "best_s": r_best, "median_s": r_median,
                     "per_restart_us": r_best / n_steps * 1e6, "max_rel_difference": worst,
                     "peak_force_rel_difference": peak,
                     "same_feel_memory": bool(np.array_equal(sim.memory, ref.memory)),
                     "ratio": r_best / best})
    return {"n_steps": n_steps, "engine_best_s": best, "engine_median_s": median,
            "engine_us_per_update": best / n_steps * 1e6, "nz": model.nz,
            "F_peak_lb": float(sim.output("F").max()), "references": rows}


def nonlinear_map():
    """(v): the map of (ii) on the nonlinear plant (``plant=nonlinear`` in every case): the
    best wall time of two runs (and their CPU time: on a shared machine the wall time is
    the other work's too), then the memory in a third run under tracemalloc (which slows
    Python's allocations down)."""
    cases = [{**c, "plant": "nonlinear"} for c in _distinct_cases()]
    run_sweep(collision_chunk, cases[:4], progress=False)  # warm, with the sweep's imports
    walls, cpus = [], []
    table = None
    for _ in range(2):
        t0, c0 = time.perf_counter(), time.process_time()
        again = run_sweep(collision_chunk, cases, chunk_size=1000, progress=False)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        assert table is None or again.equals(table)
        table = again
    tracemalloc.start()
    t0 = time.perf_counter()
    run_sweep(collision_chunk, cases, chunk_size=1000, progress=False)
    traced = time.perf_counter() - t0
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    errors = int(table["error"].notna().sum()) if "error" in table else 0
    wall = min(walls)
    return {"cases": len(cases), "wall_s": wall, "walls_s": walls, "cpu_s": cpus,
            "wall_s_traced": traced, "runs_per_s": len(cases) / wall,
            "tracemalloc_peak_B": traced_peak, "maxrss_B": maxrss, "errors": errors,
            "limit_cycles": int(table["limit_cycle"].sum())}


def fmu_step():
    """(vi): the collision of (i) in the FEEL FMU (fmpy's FMU2Slave, one doStep over the run
    and one a communication step of an update) against ``simulate``, in alternating rounds;
    the export's time, best of 3 with the model warm, and its first."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from hydroservo.fmu.export import export_fmu

    p, model, z0, ctrl, h = _rig()
    sim = simulate(model, T_END, z0=z0, controller=ctrl)
    n_steps = len(sim.t) - 1
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "rig.fmu"
        t0 = time.perf_counter()
        done = export_fmu(path, p, "feel")
        first = time.perf_counter() - t0
        _, export_best, _ = _timed(lambda: export_fmu(path, p, "feel"), 3)
        md = read_model_description(str(path))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), Path(tmp) / "x"),
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        fmu.instantiate()

        def run(step):
            fmu.reset()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            # the engine's run: p.interface's own force shift, FEEL's memory for COMRAT 37
            fmu.setInteger([vr["rate_command"], vr["force_shift"]],
                           [37, ctrl.interface.force_shift])
            fmu.setReal([vr["barrier_position"]], [float(z0[model.index("thB")])])
            fmu.exitInitializationMode()
            t = time.perf_counter()
            if step is None:
                fmu.doStep(0.0, n_steps * h)
            else:
                for k in range(n_steps):
                    fmu.doStep(k * h, h)
            return time.perf_counter() - t

        run(None)
        end = fmu.getReal([vr["angle"], vr["load_pressure"]])
        same = end == [float(sim.z[-1, model.index("th")]), float(sim.z[-1, model.index("dP")])]
        fmu_one, engine = [], []
        for _ in range(20):  # rounds: each figure beside the other, seconds apart
            fmu_one.append(min(run(None) for _ in range(10)))
            engine.append(_timed(lambda: simulate(model, T_END, z0=z0, controller=ctrl),
                                 10)[1])
        per_call = min(run(h) for _ in range(3))
        fmu.terminate()
        fmu.freeInstance()
    ratio = float(np.median(np.array(fmu_one) / np.array(engine)))
    return {"n_steps": n_steps, "fmu_ns_per_update": min(fmu_one) / n_steps * 1e9,
            "engine_ns_per_update": min(engine) / n_steps * 1e9, "ratio_median": ratio,
            "fmu_per_call_us": per_call / n_steps * 1e6, "same_end_state": bool(same),
            "export_first_s": first, "export_best_s": export_best,
            "fmu_size_B": done.size_bytes}


def map_on_local_cluster(table):
    """(ii, scale-out): the map of distinct runs on a LocalCluster of 2 single-threaded
    workers."""
    cases = _distinct_cases()
    t0 = time.perf_counter()
    remote = run_sweep(collision_chunk, cases, workers=2, chunk_size=500, progress=False)
    wall = time.perf_counter() - t0
    return {"workers": 2, "wall_s_with_startup": wall, "identical": bool(remote.equals(table))}


@numba.njit(cache=True)
def _bare_matvec_loop(E, z, n):
    nz = z.shape[0]
    out = np.empty(nz)
    for _ in range(n):
        for r in range(nz):
            acc = 0.0
            for c in range(nz):
                acc += E[r, c] * z[c]
            out[r] = acc
        for r in range(nz):
            z[r] = out[r]
    return z


def _feel_ops_per_cycle():
    """pdp9 (was machine18) word operations per FEEL cycle (nested calls included), by
    tracing."""
    code = (
        "import sys, collections\n"
        "from hydroservo.computer import feel\n"
        "mem = feel.initial_memory(BIAS=-50); io = feel.initial_io()\n"
        "feel.feel_cycle(mem, io, 0, 0, 4, 6, 7)\n"
        "n = [0]\n"
        "def prof(frame, event, arg):\n"
        "    if event == 'call' and frame.f_code.co_filename.endswith('pdp9.py'):\n"
        "        n[0] += 1\n"
        "sys.setprofile(prof)\n"
        "for k in range(200):\n"
        "    feel.feel_cycle(mem, io, (-((40 + k % 3) << 6)) & 0o777777, 0, 4, 6, 7)\n"
        "sys.setprofile(None)\n"
        "print(n[0] / 200)\n")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True)
    return float(out.stdout.strip())


def work_per_update(single, batch_map):
    """(iii): flops of one update, and ns per update against matvec baselines."""
    _, model, z0, ctrl, dt = _rig()
    nz = model.nz
    E = model.tables(dt)[0][0].copy()
    z = z0.copy()
    n = 100_000
    _bare_matvec_loop(E, z.copy(), 10)

    def numpy_loop(m=20_000):
        v = z.copy()
        for _ in range(m):
            v = E @ v
        return v

    _, np_best, _ = _timed(numpy_loop, 3)
    mem = feel.initial_memory(BIAS=-50)
    io = feel.initial_io()
    words = np.full(n, (-(45 << 6)) & 0o777777, dtype=np.int64)
    feel.feel_run(mem, io, words[:10], 0, 4, 6, 7, True)
    # The engine again, in rounds alternating with the floor's two parts: the machine's
    # speed drifts by tens of percent between minutes, and engine / floor must compare
    # one minute. The best of each, as timeit reads repeats.
    simulate(model, T_END, z0=z0, controller=ctrl)  # its tables, as (i)'s warm call
    bare_best = feel_best = engine_best = math.inf
    for _ in range(5):
        _, b, _ = _timed(lambda: _bare_matvec_loop(E, z.copy(), n), 1)
        _, f, _ = _timed(lambda: feel.feel_run(mem, io, words, 0, 4, 6, 7, True), 1)
        _, e, _ = _timed(lambda: simulate(model, T_END, z0=z0, controller=ctrl), 10)
        bare_best, feel_best, engine_best = min(bare_best, b), min(feel_best, f), \
            min(engine_best, e)
    flops = 2 * nz * nz
    ns_per_update = engine_best / single["n_steps"] * 1e9
    batch_ns = (batch_map["wall_s"] * batch_map["threads"]
                / (batch_map["cases"] * single["n_steps"]) * 1e9)
    bare_ns = bare_best / n * 1e9
    return {"nz": nz, "flops_per_update": flops,
            "feel_word_ops_per_update": _feel_ops_per_cycle(),
            "numpy_matvec_ns": np_best / 20_000 * 1e9, "compiled_matvec_ns": bare_ns,
            "feel_cycle_ns": feel_best / n * 1e9, "engine_ns_per_update": ns_per_update,
            "batch_core_ns_per_update": batch_ns, "engine_gflops": flops / ns_per_update,
            "compiled_matvec_gflops": flops / bare_ns}


#: Issue 13: the quick commands' start-up, the 10,000-case CLI sweep, scale-out efficiency.
TARGET_STARTUP_S = 0.5
TARGET_CLI_SWEEP_S = 2.5
TARGET_EFFICIENCY = 0.85
#: The quick commands, as a user types them.
STARTUP_COMMANDS = (("--help",), ("list",), ("params",))
#: The issue's sweep command (the map of (ii) through the command line, start-up included).
CLI_SWEEP = ("sweep", "rig-collision", "--grid", "rate=0.0081:0.2754:100", "--grid",
             "FG=0.001:0.01:100", "--set", "barrier_rad=0.002", "--set", "duration_s=0.5",
             "--no-progress")
#: The same command over 10,000 distinct runs (COMRAT x the four realised FG x 25
#: barriers over one D/A step, q = 0.6912 mrad: 2 mrad + q k / 25, a grid of equal
#: steps to 2 mrad + 24 q / 25): what the command line costs when no case repeats
#: another's run, the cases of _distinct_cases (their barriers equal to round-off).
CLI_SWEEP_DISTINCT = ("sweep", "rig-collision", "--grid", "rate=0.0081:0.2754:100", "--grid",
                      "FG=0.0012,0.0024,0.0048,0.0096", "--grid",
                      "barrier_rad=0.002:0.002663552:25", "--set", "duration_s=0.5",
                      "--no-progress")


def _hydroservo(*args: str) -> list[str]:
    """The installed ``hydroservo`` command (beside this Python), with arguments."""
    return [str(Path(sys.executable).with_name("hydroservo")), *args]


def _wall(command: list[str], repeat: int, **kwargs) -> tuple[float, float]:
    """Best and median wall time of a subprocess, s."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(command, capture_output=True, check=True, **kwargs)
        times.append(time.perf_counter() - t0)
    return float(np.min(times)), float(np.median(times))


def startup():
    """The quick commands' wall time, against ``python -c pass`` and importing typer (the
    CLI framework alone), measured in the same run (best of 5)."""
    out = {"python_pass_s": _wall([sys.executable, "-c", "pass"], 5)[0],
           "import_typer_s": _wall([sys.executable, "-c", "import typer, rich.console"], 5)[0],
           "commands": {}}
    for args in STARTUP_COMMANDS:
        best, median = _wall(_hydroservo(*args), 5)
        out["commands"][" ".join(args)] = {"best_s": best, "median_s": median}
    return out


def cli_sweep():
    """The issue's 10,000-case sweep command, wall time with start-up (best of 3), and
    the command's peak memory."""
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "m.parquet"
        best, median = _wall(_hydroservo(*CLI_SWEEP, "--out", str(out)), 3)
        distinct, distinct_median = _wall(_hydroservo(*CLI_SWEEP_DISTINCT, "--out",
                                                      str(out)), 3)
    return {"best_s": best, "median_s": median, "distinct_best_s": distinct,
            "distinct_median_s": distinct_median,
            "maxrss_children_B": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024}


def _noop(chunk):
    return [{} for _ in chunk]


#: The scale-out map: 100,000 rig-collision runs of 0.5 s, each its own (100 COMRAT x 4 FG
#: x 250 barrier placements): 1000 rates x 100 FG would be 400 runs
#: (docs/sweeps.md, "Runs the rig cannot tell apart").
SCALE_CASES = 100_000


def _scale_cases():
    return _distinct_cases(SCALE_CASES // (len(MAP_COMRAT) * len(DISTINCT_FG)))


#: (iv) runs in a fresh interpreter started with ``-c``: the parent's state after (i) to
#: (iii) is not measured, and a spawned dask worker re-imports no main module of ours
#: (this file imports numba, which would then fix its threads before the nanny's env).
_SCALE_OUT = ("import json; from benchmarks.run import scale_out_here; "
              "print(json.dumps(scale_out_here()))")
#: The scale-out's repeats: the 1-worker and the 2-worker clusters in the order 1, 2, 2, 1
#: (a drift in the machine's other load falls on both), the best of each kept.
SCALE_ORDER = (1, 2, 2, 1)


def scale_out():
    """(iv), measured by :func:`scale_out_here` in a fresh interpreter."""
    out = subprocess.run([sys.executable, "-c", _SCALE_OUT], cwd=HERE.parent,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def scale_out_here():
    """(iv): the 100,000-case map on a dask LocalCluster of 1 and of 2 single-threaded
    worker processes: wall time without the cluster's start (each worker warmed by a small
    chunk first), best of two runs each (:data:`SCALE_ORDER`), the parallel efficiency
    T1 / (2 T2), the CPU time the workers and this process (client, scheduler, nannies)
    spent, and the per-task overhead (one-case chunks of a no-op case function through the
    same ``run_sweep``)."""
    from distributed import Client, LocalCluster

    cases = _scale_cases()
    single = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    out = {"cases": len(cases), "chunk_size": 1000, "order": list(SCALE_ORDER)}
    tables = {}
    walls: dict[int, list[float]] = {1: [], 2: []}
    cpu: dict[int, list[tuple[float, float]]] = {1: [], 2: []}
    overhead: dict[int, list[float]] = {1: [], 2: []}
    n_noop = 400
    for workers in SCALE_ORDER:
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=":0", env=single) as cluster, \
                Client(cluster) as client:
            client.run(collision_chunk, cases[:2])  # every worker loads the compiled engine
            worker_cpu = client.run(time.process_time)
            own_cpu = time.process_time()
            t0 = time.perf_counter()
            tables[workers] = run_sweep(collision_chunk, cases, scheduler=client,
                                        chunk_size=out["chunk_size"], progress=False)
            walls[workers].append(time.perf_counter() - t0)
            after = client.run(time.process_time)
            cpu[workers].append((sum(after[w] - worker_cpu[w] for w in after),
                                 time.process_time() - own_cpu))
            t0 = time.perf_counter()
            run_sweep(_noop, cases[:n_noop], scheduler=client, chunk_size=1, progress=False)
            overhead[workers].append((time.perf_counter() - t0) / n_noop)
    for workers in (1, 2):
        best = int(np.argmin(walls[workers]))
        out[f"wall_{workers}_s"] = walls[workers][best]
        out[f"walls_{workers}_s"] = walls[workers]
        out[f"worker_cpu_{workers}_s"], out[f"client_cpu_{workers}_s"] = cpu[workers][best]
        out[f"task_overhead_{workers}_s"] = min(overhead[workers])
    out["efficiency"] = out["wall_1_s"] / (2 * out["wall_2_s"])
    out["identical"] = bool(tables[1].equals(tables[2]))
    return out


def _verdict(ok: bool) -> str:
    return "met" if ok else "MISSED"


#: Targets of ours beyond the issues' text: issue 13's 1.0 s and 2.5 s applied to 10,000
#: distinct runs, where the issue's map is 400 runs. Its 1.0 s is its engine target at
#: full use of both cores (10,000 runs x 1000 updates x 200 ns / 2 = 1.0 s) with nothing
#: else: distinct runs meet it only with the engine well under its own target. Printed
#: with their verdict and counted apart, in the closing verdict's second line.
STRICTER = ("distinct_runs_in_process_le_1_s", "cli_sweep_distinct_runs_le_2.5_s")


def engine_ns(res) -> float:
    """The engine's ns per update: the best of its two measurements, (i)'s 50 runs and
    (iii)'s 50 in rounds with the floor, minutes apart (a slow minute takes one, not
    both)."""
    return min(res["single"]["engine_ns_per_update"], res["work"]["engine_ns_per_update"])


def targets(res) -> dict[str, bool]:
    """Every target the table states, met or not: the rows and the closing verdict both
    read this, so the verdict cannot disagree with a row (:data:`STRICTER` names the ones
    that are readings of ours, not the issues')."""
    s, m = res["single"], res["map"]
    tight, loose = s["references"]
    met = {
        "single_ratio_rtol_1e-10_ge_200": tight["ratio"] >= TARGET_RATIO,
        "single_ratio_default_tol_ge_200": loose["ratio"] >= TARGET_RATIO,
        "batch_one_ratio_rtol_1e-10_ge_200": tight["ratio_batch_one"] >= TARGET_RATIO,
        "batch_one_ratio_default_tol_ge_200": loose["ratio_batch_one"] >= TARGET_RATIO,
        "engine_le_200_ns_per_update": engine_ns(res) <= TARGET_NS_PER_UPDATE,
        "map_under_5_s": m["wall_s"] < TARGET_MAP_S,
        "map_in_process_le_1_s": m["issue"]["wall_s"] <= TARGET_MAP_FAST_S,
        "distinct_runs_in_process_le_1_s": m["wall_s"] <= TARGET_MAP_FAST_S,
        "memory_under_1_GiB": m["maxrss_B"] < TARGET_MEMORY_B,
        **{f"startup_{name.lstrip('-')}_le_0.5_s": c["best_s"] <= TARGET_STARTUP_S
           for name, c in res["startup"]["commands"].items()},
        **({"cli_sweep_le_2.5_s": res["cli_sweep"]["best_s"] <= TARGET_CLI_SWEEP_S,
            "cli_sweep_distinct_runs_le_2.5_s":
                res["cli_sweep"]["distinct_best_s"] <= TARGET_CLI_SWEEP_S,
            "cli_sweep_memory_under_1_GiB":
                res["cli_sweep"]["maxrss_children_B"] < TARGET_MEMORY_B}
           if "cli_sweep" in res else {}),
        **({"scale_out_efficiency_ge_85_pct": res["scale_out"]["efficiency"]
            >= TARGET_EFFICIENCY} if "scale_out" in res else {}),
        **({} if "nonlinear" not in res else {
            "nonlinear_ratio_rtol_1e-8_ge_150": res["nonlinear"]["references"][0]["ratio"]
            >= TARGET_NONLINEAR_TIGHT_RATIO,
            "nonlinear_ratio_default_tol_ge_100": res["nonlinear"]["references"][1]["ratio"]
            >= TARGET_NONLINEAR_RATIO,
            "nonlinear_map_le_5_s": res["nonlinear_map"]["wall_s"] <= TARGET_MAP_S,
            "nonlinear_map_memory_under_1_GiB": res["nonlinear_map"]["maxrss_B"]
            < TARGET_MEMORY_B}),
        **({} if "fmu" not in res else {
            "fmu_step_le_2x_engine": res["fmu"]["ratio_median"] <= TARGET_FMU_RATIO,
            "fmu_export_under_10_s": res["fmu"]["export_first_s"] < TARGET_EXPORT_S}),
    }
    # a misspelt STRICTER name would move a target of ours into the issues' line unseen
    unknown = [k for k in STRICTER if k not in met and not (k.startswith("cli_sweep")
                                                            and "cli_sweep" not in res)]
    if unknown:
        raise KeyError(f"STRICTER names no target: {', '.join(unknown)}")
    return met


def closing_verdict(met: dict[str, bool]) -> str:
    """Two lines: the issues' targets, met or which missed; then the stricter readings
    (:data:`STRICTER`) the same way."""
    lines = []
    for label, keys in (("the issues' targets", [k for k in met if k not in STRICTER]),
                        ("stricter readings of ours (distinct runs)",
                         [k for k in met if k in STRICTER])):
        missed = [k for k in keys if not met[k]]
        lines.append(textwrap.fill(f"{label}: {len(missed)} of {len(keys)} missed: "
                                   + ", ".join(missed) if missed
                                   else f"{label}: all {len(keys)} met", 80))
    return "\n".join(lines)


def _rows(res) -> list[tuple[str, str, str]]:
    """The table's rows: (measurement, value, notes); a section title has no value."""
    s, m, w, c = res["single"], res["map"], res["work"], res["compile"]
    tight, loose = s["references"]
    cluster = res.get("cluster")
    met = targets(res)
    floor = w["compiled_matvec_ns"] + w["feel_cycle_ns"]
    st = res["startup"]
    lines = [("(0) start-up of the command line, best of 5 runs", "", ""),
             ("python -c pass", f"{st['python_pass_s'] * 1e3:.0f} ms", "the interpreter"),
             ("python -c 'import typer, rich.console'", f"{st['import_typer_s'] * 1e3:.0f} ms",
              "the CLI framework alone")]
    for name, cmd in st["commands"].items():
        ok = met[f"startup_{name.lstrip('-')}_le_0.5_s"]
        lines.append((f"hydroservo {name}", f"{cmd['best_s'] * 1e3:.0f} ms",
                      f"median {cmd['median_s'] * 1e3:.0f} ms; target <= "
                      f"{TARGET_STARTUP_S:.1f} s: {_verdict(ok)}"))
    lines += [
        ("(i) one 0.5 s digital-rig collision, 2000 updates/s (1000 updates)", "", ""),
        ("hydroservo engine (simulate, warm)", f"{s['engine_best_s'] * 1e3:.3f} ms",
         f"{s['engine_ns_per_update']:.0f} ns/update (median "
         f"{s['engine_median_s'] / s['n_steps'] * 1e9:.0f}); again in (iii): "
         f"{w['engine_ns_per_update']:.0f}; the best, {engine_ns(res):.0f}, target <= "
         f"{TARGET_NS_PER_UPDATE:.0f}: {_verdict(met['engine_le_200_ns_per_update'])}"),
    ]
    lines.append(("the same run as a one-case simulate_batch",
                  f"{s['batch_one_best_s'] * 1e3:.3f} ms",
                  f"{s['batch_one_best_s'] / s['n_steps'] * 1e9:.0f} ns/update; bitwise equal"))
    for ref in (tight, loose):
        lines.append((f"{ref['solver']}, restarted at every update",
                      f"{ref['best_s'] * 1e3:.1f} ms",
                      f"{ref['per_restart_us']:.0f} us/restart; max rel diff "
                      f"{ref['max_rel_difference']:.1e}; same modes/FEEL "
                      f"{'yes' if ref['same_modes'] and ref['same_feel_memory'] else 'NO'}"))
    lines += [
        ("speed-up of simulate vs solve_ivp rtol 1e-10", f"{tight['ratio']:.0f} x",
         f"target >= {TARGET_RATIO:.0f} x: {_verdict(met['single_ratio_rtol_1e-10_ge_200'])}"),
        ("speed-up of simulate vs solve_ivp default tol", f"{loose['ratio']:.0f} x",
         f"target >= {TARGET_RATIO:.0f} x: {_verdict(met['single_ratio_default_tol_ge_200'])}"),
        ("speed-up of one-case batch vs rtol 1e-10 / default",
         f"{tight['ratio_batch_one']:.0f} x / {loose['ratio_batch_one']:.0f} x",
         f"target >= {TARGET_RATIO:.0f} x: "
         f"{_verdict(met['batch_one_ratio_rtol_1e-10_ge_200'])} / "
         f"{_verdict(met['batch_one_ratio_default_tol_ge_200'])}"),
        ("compile (empty numba cache): simulate / batch",
         f"{c['compile_simulate_s']:.1f} s / {c['compile_batch_s']:.1f} s",
         f"first call with the cache warm {s['engine_first_call_s'] * 1e3:.0f} ms"),
        (f"(ii) limit-cycle maps of 0.5 s collisions, in process (numba prange on "
         f"{m['threads']} threads)", "", ""),
        ("the issue's map: rate (COMRAT) x FG = 100 x 100 = 10,000 cases",
         f"{m['issue']['wall_s']:.2f} s",
         f"{m['issue']['runs']:,} runs: the 100 FG fall on {m['issue']['distinct_fg_shifts']} "
         "force shifts, so the cases repeat (COMRAT, shift) runs, each simulated once a "
         f"chunk; {m['issue']['limit_cycles']} LC; target <= {TARGET_MAP_FAST_S:.1f} s: "
         f"{_verdict(met['map_in_process_le_1_s'])}"),
        ("10,000 distinct runs: COMRAT x the 4 realised FG x 25 barriers",
         f"{m['wall_s']:.2f} s",
         f"{m['runs']:,} runs, {m['runs_per_s']:,.0f} runs/s; target < {TARGET_MAP_S:.0f} s: "
         f"{_verdict(met['map_under_5_s'])}; <= {TARGET_MAP_FAST_S:.1f} s (stricter: "
         f"the issue's figure on runs): {_verdict(met['distinct_runs_in_process_le_1_s'])}"),
        ("rig-collision's batch hook, set-up and classifier included",
         f"{m['limit_cycles']} LC",
         f"limit cycles classified in the distinct runs; {m['hunting_da']} with the D/A "
         f"hunting, {m['diverged']} diverged"),
        ("vs 10,000 x restarted solve_ivp (rtol 1e-10)", f"{m['ratio']:.0f} x",
         f"the distinct runs; {m['solve_ivp_estimate_s']:.0f} s estimated from (i)"),
        ("peak memory (process maxrss / tracemalloc in map)",
         f"{m['maxrss_B'] / 2**20:.0f} MiB",
         f"{m['tracemalloc_peak_B'] / 2**20:.0f} MiB traced; target < 1 GiB: "
         f"{_verdict(met['memory_under_1_GiB'])}"),
    ]
    if "cli_sweep" in res:
        cs = res["cli_sweep"]
        lines.append(("the issue's map through the command line (hydroservo sweep)",
                      f"{cs['best_s']:.2f} s",
                      f"start-up and Parquet included; target <= {TARGET_CLI_SWEEP_S:.1f} s: "
                      f"{_verdict(met['cli_sweep_le_2.5_s'])}; peak memory "
                      f"{cs['maxrss_children_B'] / 2**20:.0f} MiB: target < 1 GiB: "
                      f"{_verdict(met['cli_sweep_memory_under_1_GiB'])}"))
        lines.append(("the distinct runs through the command line",
                      f"{cs['distinct_best_s']:.2f} s",
                      f"median {cs['distinct_median_s']:.2f} s; <= "
                      f"{TARGET_CLI_SWEEP_S:.1f} s (stricter: the issue's figure on runs): "
                      f"{_verdict(met['cli_sweep_distinct_runs_le_2.5_s'])}"))
    if cluster is not None:
        lines.append(("the distinct runs on LocalCluster(2 workers x 1 thread)",
                      f"{cluster['wall_s_with_startup']:.2f} s",
                      f"incl. cluster start; table identical: "
                      f"{'yes' if cluster['identical'] else 'NO'}"))
    if "scale_out" in res:
        so = res["scale_out"]
        lines += [
            (f"(iv) scale-out: {so['cases']:,} distinct runs of 0.5 s on a dask "
             "LocalCluster", "", ""),
            ("1 worker process x 1 thread", f"{so['wall_1_s']:.1f} s",
             f"{so['cases'] / so['wall_1_s']:,.0f} runs/s; chunks of {so['chunk_size']}; "
             "cluster start excluded"),
            ("2 worker processes x 1 thread", f"{so['wall_2_s']:.1f} s",
             f"{so['cases'] / so['wall_2_s']:,.0f} runs/s; tables identical: "
             f"{'yes' if so['identical'] else 'NO'}"),
            ("parallel efficiency T1 / (2 T2)", f"{100 * so['efficiency']:.0f} %",
             f"target >= {100 * TARGET_EFFICIENCY:.0f} %: "
             f"{_verdict(met['scale_out_efficiency_ge_85_pct'])}"),
            ("worker CPU, 1 / 2 workers (client's CPU)",
             f"{so['worker_cpu_1_s']:.1f} s",
             f"/ {so['worker_cpu_2_s']:.1f} s (the client, scheduler and nannies "
             f"{so['client_cpu_1_s']:.1f} s / {so['client_cpu_2_s']:.1f} s); fresh "
             "interpreter, best of 2 each"),
            ("per-task overhead (no-op tasks, 1 / 2 workers)",
             f"{so['task_overhead_1_s'] * 1e3:.1f} ms",
             f"/ {so['task_overhead_2_s'] * 1e3:.1f} ms a task: "
             f"{so['cases'] // so['chunk_size']} tasks cost about "
             f"{so['task_overhead_2_s'] * so['cases'] / so['chunk_size']:.2f} s"),
        ]
    lines += [
        ("(iii) work per update", "", ""),
        (f"one {w['nz']}x{w['nz']} matvec (2 nz^2) + FEEL", f"{w['flops_per_update']} flops",
         f"+ {w['feel_word_ops_per_update']:.0f} FEEL 18-bit word ops"),
        ("numpy/BLAS matvec loop (E @ z, Python loop)", f"{w['numpy_matvec_ns']:.0f} ns",
         "per matvec"),
        ("compiled bare matvec loop (numba)", f"{w['compiled_matvec_ns']:.0f} ns",
         f"per matvec, {w['compiled_matvec_gflops']:.2f} GFLOP/s"),
        ("FEEL cycle alone (compiled)", f"{w['feel_cycle_ns']:.0f} ns", "per update"),
        ("floor: bare matvec + FEEL cycle", f"{floor:.0f} ns",
         f"engine / floor = {w['engine_ns_per_update'] / floor:.2f}"),
        ("engine, one run (in rounds with the floor's two)",
         f"{w['engine_ns_per_update']:.0f} ns",
         f"per update = {w['engine_ns_per_update'] / w['compiled_matvec_ns']:.1f} bare "
         f"matvecs = {w['engine_ns_per_update'] / w['numpy_matvec_ns']:.1f} numpy matvec "
         "calls"),
        ("engine in the map (wall x threads / updates)",
         f"{w['batch_core_ns_per_update']:.0f} ns", "per update, Python set-up included"),
    ]
    if "nonlinear" in res:
        n, nm = res["nonlinear"], res["nonlinear_map"]
        lines += [("(v) the nonlinear plant (plant=nonlinear): the collision of (i), the map "
                   "of (ii)", "", ""),
                  (f"engine (RK4 by the step rule, nz {n['nz']})",
                   f"{n['engine_best_s'] * 1e3:.2f} ms",
                   f"{n['engine_us_per_update']:.1f} us/update; peak F {n['F_peak_lb']:.1f} lbf")]
        for ref, key, target in zip(
                n["references"], ("nonlinear_ratio_rtol_1e-8_ge_150",
                                  "nonlinear_ratio_default_tol_ge_100"),
                (TARGET_NONLINEAR_TIGHT_RATIO, TARGET_NONLINEAR_RATIO), strict=True):
            lines.append((f"{ref['solver']}, restarted at every update",
                          f"{ref['best_s'] * 1e3:.0f} ms",
                          f"{ref['ratio']:.0f} x slower (target >= "
                          f"{target:.0f} x: {_verdict(met[key])}); max rel "
                          f"diff {ref['max_rel_difference']:.1e}"))
        lines.append(("10,000 distinct nonlinear runs (rig-collision hook)",
                      f"{nm['wall_s']:.1f} s",
                      f"{nm['runs_per_s']:,.0f} runs/s, target <= {TARGET_MAP_S:.0f} s: "
                      f"{_verdict(met['nonlinear_map_le_5_s'])}; CPU "
                      f"{min(nm['cpu_s']):.1f} s; {nm['wall_s_traced']:.1f} s with tracemalloc; "
                      f"{nm['errors']} errors, {nm['limit_cycles']} LC"))
        lines.append(("peak memory after it (process maxrss / traced)",
                      f"{nm['maxrss_B'] / 2**20:.0f} MiB",
                      f"{nm['tracemalloc_peak_B'] / 2**20:.0f} MiB traced; target < 1 GiB: "
                      f"{_verdict(met['nonlinear_map_memory_under_1_GiB'])}"))
    if "fmu" in res:
        f = res["fmu"]
        lines += [("(vi) the FMU (hydroservo export fmu): the collision of (i) through fmpy",
                   "", ""),
                  ("FMU, one doStep over the run", f"{f['fmu_ns_per_update']:.0f} ns",
                   f"per update; the engine beside it {f['engine_ns_per_update']:.0f}; "
                   f"FMU / engine {f['ratio_median']:.2f} (median of 20 rounds), target <= "
                   f"{TARGET_FMU_RATIO:.0f}: {_verdict(met['fmu_step_le_2x_engine'])}; end "
                   f"state the engine's: {'yes' if f['same_end_state'] else 'NO'}"),
                  ("FMU, one doStep an update (fmpy's call each)",
                   f"{f['fmu_per_call_us']:.2f} us", "per update: the importer's call"),
                  ("export (C compiled), first / best of 3", f"{f['export_first_s']:.2f} s",
                   f"/ {f['export_best_s']:.2f} s; {f['fmu_size_B']:,} bytes; target < "
                   f"{TARGET_EXPORT_S:.0f} s: {_verdict(met['fmu_export_under_10_s'])}")]
    return lines


def report(res) -> str:
    """The table as plain text, 80 columns: each measurement and its value on a line, the
    notes wrapped below it."""
    value_width = 14
    name_width = 80 - 2 - 1 - value_width
    out = []
    for a, b, d in _rows(res):
        if not b and not d:
            out.extend(textwrap.wrap(a, 80))
            continue
        width = min(name_width, 80 - 3 - len(b))  # a long value takes from the name
        names = textwrap.wrap(a, width) or [""]
        out.extend(f"  {n}" for n in names[:-1])
        out.append(f"  {names[-1]:<{width}} {b:>{80 - 3 - width}}")
        out.extend(textwrap.wrap(d, 80, initial_indent=" " * 6, subsequent_indent=" " * 6))
    return "\n".join(out)


def _print_table(res) -> None:
    m = res["machine"]
    print(f"hydroservo benchmarks: {m['cpus']} cores, load average "
          f"{m.get('load_average_start', math.nan):.1f} at the start, "
          f"{m.get('load_average_end', math.nan):.1f} at the end")
    print(report(res))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if "--only" in argv:
        return _only(argv[argv.index("--only") + 1:][:1])
    skip_cluster = "--no-cluster" in argv
    res = {"machine": {"python": platform.python_version(), "numpy": np.__version__,
                       "numba": numba.__version__, "cpus": os.cpu_count(),
                       "platform": platform.platform(),
                       # other work on the machine: every figure is measured beside it
                       "load_average_start": os.getloadavg()[0]}}
    res["startup"] = startup()
    res["compile"] = compile_times()
    res["single"] = single_run()
    per_case = res["single"]["references"][0]["best_s"]
    res["map"], table = limit_cycle_map(per_case)
    res["machine"]["numba_threading_layer"] = numba.threading_layer()
    if "--no-cli" not in argv:
        res["cli_sweep"] = cli_sweep()
    if not skip_cluster:
        res["cluster"] = map_on_local_cluster(table)
        res["scale_out"] = scale_out()
    res["work"] = work_per_update(res["single"], res["map"])
    res["machine"]["load_average_end"] = os.getloadavg()[0]
    res["nonlinear"] = nonlinear_single()
    res["nonlinear_map"] = nonlinear_map()
    res["fmu"] = fmu_step()
    res["targets"] = targets(res)
    res["table"] = report(res)
    RESULTS.write_text(json.dumps(res, indent=2) + "\n", encoding="utf-8")
    _print_table(res)
    print(closing_verdict(res["targets"]))
    print(f"results written to {RESULTS}")
    return 0


def _only(which: list[str]) -> int:
    """``--only arm``: the arm's rows alone, written under ``"arm"`` in ``results.json``
    (the other entries kept)."""
    if which == ["peg"]:
        return _only_peg()
    if which != ["arm"]:
        print("--only takes: arm, peg", file=sys.stderr)
        return 2
    from .arm import arm_rows, arm_table

    res = json.loads(RESULTS.read_text(encoding="utf-8")) if RESULTS.exists() else {}
    load = os.getloadavg()[0]
    row = arm_rows()
    row["load_average"] = [load, os.getloadavg()[0]]
    res["arm"] = row
    RESULTS.write_text(json.dumps(res, indent=2) + "\n", encoding="utf-8")
    print(arm_table(row))
    print(f"results written to {RESULTS}")
    return 0


def _only_peg() -> int:
    """``--only peg``: the peg-in-hole's rows, written under ``"peg"`` in ``results.json``."""
    from .peg import peg_rows, peg_table

    res = json.loads(RESULTS.read_text(encoding="utf-8")) if RESULTS.exists() else {}
    row = peg_rows()
    res["peg"] = row
    RESULTS.write_text(json.dumps(res, indent=2) + "\n", encoding="utf-8")
    print(peg_table(row))
    print(f"results written to {RESULTS}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
