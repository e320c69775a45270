"""The arm's benchmark rows (issue 25, deliverable 11): ``python -m benchmarks.run --only arm``.

One 0.5 s six-joint run at 2000 updates/s (every joint's servo sized and its gains set by
the stated rules, ``model.arm_servos``, ``design.arm_gains``; a step command on every joint
at t = 0; gravity) through the engine (:func:`hydroservo.sim.simulate.simulate`, the arm's
plant block), against ``solve_ivp`` restarted at every update on the same equations with
pinocchio's forward dynamics (:func:`hydroservo.sim.arm_model.arm_reference`), measured in
the same run; ns per update; and a 1000-case arm sweep (the elevation's step from 0.01 to
0.2 rad) through :func:`hydroservo.sim.batch.simulate_batch` on the machine's cores.
"""

from __future__ import annotations

import gc
import os
import time

import numpy as np

from hydroservo.arm import JOINTS, POPEYE
from hydroservo.design.arm_gains import joint_gains
from hydroservo.model import arm_pinocchio
from hydroservo.model.arm_dynamics import pack_arm
from hydroservo.model.arm_servos import size_arm
from hydroservo.params import NOMINAL
from hydroservo.sim.arm_model import arm_reference, build_arm_model
from hydroservo.sim.batch import simulate_batch
from hydroservo.sim.simulate import kernel_arguments, simulate

__all__ = ["TARGET_ARM_RATIO", "TARGET_ARM_SWEEP_S", "arm_rows"]

#: The issue's targets: the engine against restarted solve_ivp, and the 1000-case sweep, s.
TARGET_ARM_RATIO = 100.0
TARGET_ARM_SWEEP_S = 10.0

DT = 1.0 / 2000.0
T_END = 0.5
#: The step commands, rad (every joint at t = 0).
STEPS = {"shoulder_azimuth": 0.05, "shoulder_elevation": 0.1, "elbow": -0.1,
         "wrist_roll": 0.05, "wrist_pitch": 0.05, "wrist_yaw": 0.05}


def _arm():
    sets = [joint_gains(r.params).params for r in size_arm(POPEYE, NOMINAL)]
    model = build_arm_model(sets, pack_arm(POPEYE), JOINTS)
    schedule = [(0.0, f"{j}.thc", v) for j, v in STEPS.items()]
    return model, schedule


def _cpu_time(call):
    """``(seconds, call())``: the process's CPU time of the call, with the garbage
    collector run before and held off during it (as ``timeit`` does): otherwise the
    collection of what one side left behind (RK45's Python objects) lands in the other's
    time."""
    gc.collect()
    gc.disable()
    try:
        t0 = time.process_time()
        out = call()
        return time.process_time() - t0, out
    finally:
        gc.enable()


def _relative_difference(z, z_ref) -> float:
    """The largest difference relative to each state's peak in ``z_ref``."""
    scale = np.max(np.abs(z_ref), axis=0)
    scale[scale == 0] = 1.0
    return float(np.max(np.abs(z - z_ref) / scale))


#: Repetitions of each side of the ratio, interleaved (engine, RK45, engine, ...).
REPEATS = 5
#: The engine's runs in one timed window: 50 runs of about 3 ms, as long as one RK45 run
#: (0.15 to 0.2 s), so that both sides' windows see the shared machine alike (a 3 ms
#: window far more often falls between other processes' bursts than a 0.2 s one).
ENGINE_RUNS_PER_WINDOW = 50


def arm_rows() -> dict[str, object]:
    """The rows, as the ``"arm"`` entry of ``results.json``.

    The ratio's two sides are timed the same way: whole calls (the engine's ``simulate``,
    a run's set-up and records included; the model's step tables, about 27 ms, are built
    once per model in the warm-up and cached, as a sweep's cases share them, and not
    timed; :data:`ENGINE_RUNS_PER_WINDOW` runs a window so that a
    window lasts as long as RK45's; ``arm_reference`` with RK45, its restarts included),
    by the process's CPU time with the garbage collector held off (:func:`_cpu_time`),
    :data:`REPEATS` windows each, the two interleaved, and the ratio is the best of one
    against the best of the other. (It was the best of 5
    wall-clock engine runs of 3 ms against one RK45 run of 0.2 s: on the shared machine the
    ratio swung from 39 to 120 between consecutive runs, by whatever else ran during the
    one long run.) The median of each side's runs gives a second ratio, printed beside.
    """
    model, schedule = _arm()
    z0 = model.initial_z()
    n_updates = int(round(T_END / DT))
    simulate(model, 0.01, DT, z0, schedule=schedule)  # compile
    pm, _, _ = arm_pinocchio.build_model(POPEYE)
    def engine_window():
        for _ in range(ENGINE_RUNS_PER_WINDOW):
            out = simulate(model, T_END, DT, z0, schedule=schedule)
        return out

    times, rk45_times = [], []
    for _ in range(REPEATS):
        seconds, sim = _cpu_time(engine_window)
        times.append(seconds / ENGINE_RUNS_PER_WINDOW)
        seconds, (_, z_rk45, _) = _cpu_time(lambda: arm_reference(
            model, pm, T_END, DT, z0, schedule, rtol=1e-3, atol=1e-6, method="RK45"))
        rk45_times.append(seconds)
    best = min(times)
    dop_s, (_, z_dop, _) = _cpu_time(lambda: arm_reference(
        model, pm, T_END, DT, z0, schedule, rtol=1e-10, atol=1e-12, method="DOP853"))
    refs = [{"method": "RK45", "rtol": 1e-3, "runs": REPEATS, "best_s": min(rk45_times),
             "median_s": float(np.median(rk45_times)), "ratio": min(rk45_times) / best,
             "max_relative_difference": _relative_difference(sim.z, z_rk45)},
            # the accuracy reference, timed once (no target on it)
            {"method": "DOP853", "rtol": 1e-10, "runs": 1, "best_s": dop_s,
             "median_s": dop_s, "ratio": dop_s / best,
             "max_relative_difference": _relative_difference(sim.z, z_dop)}]
    runs = [z_rk45, z_dop]
    # accuracy: the engine and the baseline it is compared with, each against DOP853
    accuracy = {"engine_vs_dop853": refs[1]["max_relative_difference"],
                "rk45_vs_dop853": _relative_difference(runs[0], runs[1])}
    # the sweep: 1000 cases, the elevation's step from 0.01 to 0.2 rad
    n = 1000
    z0s = np.repeat(z0[None], n, axis=0)
    cmd = model.index("shoulder_elevation.thc")
    z0s[:, cmd] = np.linspace(0.01, 0.2, n)
    others = [e for e in schedule if e[1] != "shoulder_elevation.thc"]
    simulate_batch(model, 0.01, DT, z0s=z0s[:4], record=("shoulder_elevation.th",),
                   schedule=others)  # compile the batch loops
    t0 = time.perf_counter()
    batch = simulate_batch(model, T_END, DT, z0s=z0s, record=("shoulder_elevation.th",),
                           schedule=others)
    sweep_s = time.perf_counter() - t0
    ratio = refs[0]["ratio"]
    return {
        "case": "0.5 s six-joint step at 2000 updates/s, sized POPEYE servos, gravity",
        "nz": model.nz, "updates": n_updates,
        # the arm's own step (sim/arm_plant.arm_advance): exact joint loops, ETD3RK on
        # the rest with its last stage carried, two forward dynamics a sub-step
        "arm_substeps_per_update": int(kernel_arguments(model, DT)[0].linear_part.n_rk),
        "engine_best_s": best, "engine_median_s": float(np.median(times)),
        "engine_runs_s": times, "rk45_runs_s": rk45_times, "timing": "process CPU time",
        "engine_runs_per_window": ENGINE_RUNS_PER_WINDOW,
        "ns_per_update": best / n_updates * 1e9,
        "references": refs,
        "ratio_medians": float(np.median(rk45_times) / np.median(times)),
        "accuracy": accuracy,
        "ratio_vs_solve_ivp": ratio,
        "sweep_cases": n, "sweep_1000_s": sweep_s,
        "sweep_diverged": int(np.sum(batch.diverged)),
        "cores": os.cpu_count(),
        "targets": {"ratio_ge_100": ratio >= TARGET_ARM_RATIO,
                    "sweep_1000_le_10_s": sweep_s <= TARGET_ARM_SWEEP_S},
    }


def arm_table(row: dict[str, object]) -> str:
    """The rows as printed lines (80 columns)."""
    def verdict(ok):
        return "met" if ok else "MISSED"
    lines = [f"arm: {row['case']}",
             f"  engine {row['engine_best_s'] * 1e3:.2f} ms a run, {row['ns_per_update']:.0f} ns "
             f"an update ({row['arm_substeps_per_update']} arm step(s) each)",
             f"  each side: best of {REPEATS} windows (the engine's of "
             f"{ENGINE_RUNS_PER_WINDOW} runs), CPU time, interleaved"]
    for r in row["references"]:
        lines.append(f"  solve_ivp {r['method']} rtol {r['rtol']:g}: {r['best_s']:.3f} s "
                     f"(of {r['runs']}), ratio {r['ratio']:.1f}, max diff "
                     f"{r['max_relative_difference']:.1e}")
    acc = row["accuracy"]
    lines.append(f"  against DOP853: engine {acc['engine_vs_dop853']:.1e}, RK45 "
                 f"{acc['rk45_vs_dop853']:.1e} (engine no less accurate: "
                 f"{'yes' if acc['engine_vs_dop853'] <= acc['rk45_vs_dop853'] else 'NO'})")
    lines.append(f"  ratio vs RK45 {row['ratio_vs_solve_ivp']:.1f}, the medians' "
                 f"{row['ratio_medians']:.1f} (target >= {TARGET_ARM_RATIO:g}): "
                 f"{verdict(row['targets']['ratio_ge_100'])}")
    lines.append(f"  1000-case sweep {row['sweep_1000_s']:.1f} s on {row['cores']} cores "
                 f"(target <= {TARGET_ARM_SWEEP_S:g} s): "
                 f"{verdict(row['targets']['sweep_1000_le_10_s'])}")
    return "\n".join(lines)
