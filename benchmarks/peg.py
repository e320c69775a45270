"""The peg-in-hole's benchmark rows (issue 26, deliverable 7): ``python -m benchmarks.run
--only peg``.

Where a ``popeye-peg`` case's time goes, in CPU time (the machine is shared: wall time
grows with the other work, CPU time much less), per 5 ms update of the rig's 200 Hz
computer: MuJoCo's step in free air (the peg's dynamics with the sensor's spring and the
servos' lag, which are MuJoCo actuators), MuJoCo's step in two-point contact (collision
and the friction cones' solve, beyond free air), the computer's update (the A/D, the
accommodation in PDP-9 words, the D/A) and the rest of the loop (Python). Then cases end
to end through the experiment's interface, a sample of the 1000-case sweep's grid, on
the engine's arm (the default, ``servos=arm``: a case's CPU split into the engine's
controller and arm steps, MuJoCo, and the exchange's Python) and a smaller sample on the
old lag stand-in, the sweep's wall time on 2 cores projected from their CPU time, and the
1000-case sweep itself on 2 workers, measured, against the 60 s target.
No baseline: the rows are new (an A/B against main would time the mocap model whose
friction was wrong).
"""

from __future__ import annotations

import os
import textwrap
import time

import numpy as np

__all__ = ["TARGET_PEG_SWEEP_S", "SWEEP_TILTS", "SWEEP_FRICTIONS", "peg_rows", "peg_table"]

#: The issue's target: 1000 cases (start errors x friction) on 2 cores, s.
TARGET_PEG_SWEEP_S = 60.0
#: The 1000-case sweep's grid (docs/popeye-fine-motion.md): 40 tilts x 25 frictions.
SWEEP_TILTS = np.linspace(0.002, 0.06, 40)
SWEEP_FRICTIONS = np.geomspace(0.02, 0.8, 25)


def _step_cpu_us(model, data, steps: int) -> float:
    import mujoco

    t0 = time.process_time()
    mujoco.mj_step(model, data, steps)
    return (time.process_time() - t0) / steps * 1e6


def _steps(case_kw: dict) -> dict[str, float]:
    """MuJoCo's step, CPU us, in free air and wedged in two-point contact."""
    import mujoco

    from hydroservo.sim.peg_contact import M_PER_IN, PegAccommodation, PegCase, peg_model

    acc = PegAccommodation(1605.5, 3.205e5, (0.07, 0.07, 0.5), 12, (0.2, 0.2, 1e-3), 200.0,
                           0.0035, 0.0035 / 36)
    case = PegCase(**case_kw)
    model, data, start = peg_model(case, acc)
    free = _step_cpu_us(model, data, 4000)
    model, data, start = peg_model(case, acc)
    # The hand pushed 0.25 in down at its tilt: the peg wedges in two-point contact.
    per_update = round(1 / (200 * case.timestep_s))
    for k in range(60):
        command = start + np.array([0.0, -M_PER_IN * min(k * 0.005, 0.25), 0.0])
        data.ctrl[:] = np.repeat(command, 2)
        mujoco.mj_step(model, data, per_update)
    contacts = data.ncon
    wedged = _step_cpu_us(model, data, 4000)
    return {"free_air_us_per_step": free, "two_point_us_per_step": wedged,
            "contacts": contacts, "steps_per_update": per_update}


def _computer_us() -> float:
    """The computer's update alone (A/D counts, accommodation in words, D/A), CPU us."""
    from hydroservo.computer.accommodation import hand_accommodation_update
    from hydroservo.computer.interface import adc_count

    counts = np.zeros(6, dtype=np.int64)
    comrat = np.zeros(6, dtype=np.int64)
    gains = np.diag([100, 0, 100, 0, 100, 0]).astype(np.int64)
    jinv = np.zeros((3, 6), dtype=np.int64)
    jinv[0, 0] = jinv[1, 2] = jinv[2, 4] = 256
    ones = np.ones(6, dtype=np.int64)
    zeros = np.zeros(6, dtype=np.int64)
    eiteen = np.zeros(3, dtype=np.int64)
    upcom = np.zeros(3, dtype=np.int64)
    uprate = np.zeros(6, dtype=np.int64)
    limitc = np.full(3, 0o377777, dtype=np.int64)
    n = 3000
    t0 = time.process_time()
    for i in range(n):
        for k in (0, 2, 4):
            counts[k] = adc_count(0.01 * (i % 50), 0.07, 0.0, 12)
        hand_accommodation_update(counts, comrat, gains, 12, jinv, 8, zeros, ones,
                                  ones * 0o10000, ones, ones * 0o1000, eiteen, 6, 7, limitc,
                                  upcom, uprate, True)
        _ = [int(w) for w in upcom]
    return (time.process_time() - t0) / n * 1e6


def measured_sweep() -> dict[str, object]:
    """The 1000-case sweep itself, as ``hydroservo sweep popeye-peg --workers 2`` runs it
    (the cluster's start, the workers' imports and first cases, the table): its wall time,
    outcomes and errors. The projection from the sample's CPU leaves out all of that and
    the two workers' contention, so the verdict is this one's."""
    from hydroservo.sweep import sweep_command

    grid_args = [f"angle_error_rad={SWEEP_TILTS[0]:g}:{SWEEP_TILTS[-1]:g}:{len(SWEEP_TILTS)}",
                 "friction=" + ",".join(f"{mu:.6g}" for mu in SWEEP_FRICTIONS)]
    w0, c0 = time.perf_counter(), time.process_time()
    table = sweep_command("popeye-peg", grid_args, workers=2, overrides={"duration_s": "3"},
                          progress=False)
    wall = time.perf_counter() - w0
    errors = int(table["error"].notna().sum()) if "error" in table else 0
    return {"sweep_1000_s": wall, "sweep_driver_cpu_s": time.process_time() - c0,
            "sweep_inserted": int(table["inserted"].fillna(False).astype(bool).sum()),
            "sweep_errors": errors}


def peg_rows(sample: int = 40) -> dict[str, object]:
    """The rows, as the ``"peg"`` entry of ``results.json``: ``sample`` cases drawn evenly
    from the sweep's grid, end to end, and the sweep itself (:func:`measured_sweep`)."""
    from hydroservo.experiments import run_experiment

    load = os.getloadavg()[0]
    run_experiment("popeye-peg", overrides={"duration_s": "0.05"})  # imports, numba cache
    steps = _steps({"angle_error_rad": 0.03, "lateral_error_in": 0.0, "friction": 0.6})
    round_steps = _steps({"angle_error_rad": 0.03, "lateral_error_in": 0.0, "friction": 0.6,
                          "geometry": "round"})
    computer = _computer_us()
    grid = [(t, f) for t in SWEEP_TILTS for f in SWEEP_FRICTIONS]
    picks = np.linspace(0, len(grid) - 1, sample).round().astype(int)
    cpu, wall, updates, mj_wall, mj_cpu, loop_cpu, outcomes = [], [], [], [], [], [], {}
    engine_cpu, exchange_cpu = [], []
    lag_cpu = []
    for i in picks[::4]:  # the old stand-in, for comparison
        tilt, mu = grid[i]
        c0 = time.process_time()
        run_experiment("popeye-peg", overrides={
            "angle_error_rad": f"{tilt:.6g}", "friction": f"{mu:.6g}", "duration_s": "3",
            "servos": "lag"})
        lag_cpu.append(time.process_time() - c0)
    for i in picks:
        tilt, mu = grid[i]
        c0, w0 = time.process_time(), time.perf_counter()
        m = run_experiment("popeye-peg", overrides={
            "angle_error_rad": f"{tilt:.6g}", "friction": f"{mu:.6g}", "duration_s": "3"}
        ).metrics
        engine_cpu.append(m["engine_cpu_us_per_update"] * m["updates"] * 1e-6)
        exchange_cpu.append(m["exchange_cpu_us_per_update"] * m["updates"] * 1e-6)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
        updates.append(m["updates"])
        mj_wall.append(m["mujoco_us_per_update"] * m["updates"] * 1e-6)
        mj_cpu.append(m["mujoco_cpu_us_per_update"] * m["updates"] * 1e-6)
        loop_cpu.append(m["loop_cpu_us_per_update"] * m["updates"] * 1e-6)
        name = ("inserted" if m["inserted"] else "wedged" if m["wedged"]
                else "jammed" if m["jammed"] else "missed" if m["missed"] else "creeping")
        outcomes[name] = outcomes.get(name, 0) + 1
    per_case_cpu = float(np.mean(cpu))
    projected = len(grid) * per_case_cpu / 2
    sweep = measured_sweep()
    spu = steps["steps_per_update"]
    return {
        "case": "popeye-peg defaults (planar slot, 50 us MuJoCo step, 200 Hz computer), "
                f"{sample} cases of the sweep's 40 tilts x 25 frictions, duration 3 s",
        "load_average": [load, os.getloadavg()[0]],
        "steps_per_update": spu,
        "mujoco_free_air_us_per_update": steps["free_air_us_per_step"] * spu,
        "mujoco_two_point_us_per_update": steps["two_point_us_per_step"] * spu,
        "contact_us_per_update": (steps["two_point_us_per_step"]
                                  - steps["free_air_us_per_step"]) * spu,
        "contacts_two_point": steps["contacts"],
        "round_two_point_us_per_update": round_steps["two_point_us_per_step"] * spu,
        "computer_us_per_update": computer,
        "sample_cases": sample,
        "sample_outcomes": outcomes,
        "case_cpu_s_mean": per_case_cpu,
        "case_wall_s_mean": float(np.mean(wall)),
        "updates_per_case_mean": float(np.mean(updates)),
        "cpu_us_per_update": float(np.sum(cpu) / np.sum(updates) * 1e6),
        "mujoco_share_of_wall": float(np.sum(mj_wall) / np.sum(wall)),
        # A case's CPU: MuJoCo's steps, the rest of the loop (the sensor's words, the
        # accommodation, the D/A, the contact phase, the traces), the case's set-up
        # (the gains at the pose, the MJCF, Whitney's verdicts, the experiment's frame).
        "case_mujoco_cpu_s_mean": float(np.mean(mj_cpu)),
        "case_loop_rest_cpu_s_mean": float(np.mean(loop_cpu) - np.mean(mj_cpu)),
        "case_setup_cpu_s_mean": float(per_case_cpu - np.mean(loop_cpu)),
        # the coupled arm's split of the loop, per update
        "engine_us_per_update": float(np.sum(engine_cpu) / np.sum(updates) * 1e6),
        "mujoco_us_per_update": float(np.sum(mj_cpu) / np.sum(updates) * 1e6),
        "exchange_us_per_update": float(np.sum(exchange_cpu) / np.sum(updates) * 1e6),
        "lag_sample_cases": len(lag_cpu),
        "lag_case_cpu_s_mean": float(np.mean(lag_cpu)),
        "sweep_cases": len(grid),
        "sweep_1000_projected_s_2_cores": projected,
        **sweep,
        "targets": {"sweep_1000_le_60_s": sweep["sweep_1000_s"] <= TARGET_PEG_SWEEP_S
                    and sweep["sweep_errors"] == 0},
    }


def peg_table(row: dict[str, object]) -> str:
    """The rows as printed lines (80 columns)."""
    lines = [*textwrap.wrap(f"peg: {row['case']}", 80, subsequent_indent="  "),
             f"  load average {row['load_average'][0]:.1f} -> {row['load_average'][1]:.1f}"
             " (2 cores); CPU us per 5 ms update:",
             f"  MuJoCo free air (dynamics, sensor, the lag's)  "
             f"{row['mujoco_free_air_us_per_update']:8.0f}  ({row['steps_per_update']} steps)",
             f"  MuJoCo in two-point contact                    "
             f"{row['mujoco_two_point_us_per_update']:8.0f}  ({row['contacts_two_point']} "
             "contacts)",
             f"    of which contact (collision, friction cones)  "
             f"{row['contact_us_per_update']:7.0f}",
             f"    the round bore instead (cylinder in 14 faces) "
             f"{row['round_two_point_us_per_update']:7.0f}",
             f"  computer (A/D, accommodation in words, D/A)    "
             f"{row['computer_us_per_update']:8.0f}",
             f"  a case end to end: {row['case_cpu_s_mean']:.3f} s CPU "
             f"({row['updates_per_case_mean']:.0f} updates, "
             f"{row['cpu_us_per_update']:.0f} us an update), wall {row['case_wall_s_mean']:.3f} s",
             f"  of a case's CPU: MuJoCo {row['case_mujoco_cpu_s_mean'] * 1e3:.1f} ms, "
             f"the loop's rest {row['case_loop_rest_cpu_s_mean'] * 1e3:.1f} ms, set-up "
             f"{row['case_setup_cpu_s_mean'] * 1e3:.1f} ms",
             "  the engine's arm, CPU us an update:",
             f"    engine (controller, arm, sensor spring, the exchange's numpy) "
             f"{row['engine_us_per_update']:.0f}",
             f"    MuJoCo {row['mujoco_us_per_update']:.0f}, exchange (Python) "
             f"{row['exchange_us_per_update']:.0f}",
             f"  the lag stand-in instead: {row['lag_case_cpu_s_mean']:.3f} s CPU a case "
             f"({row['lag_sample_cases']} cases)",
             f"  sample's outcomes: {row['sample_outcomes']}",
             f"  1000-case sweep, projected from the sample's CPU on 2 cores: "
             f"{row['sweep_1000_projected_s_2_cores']:.0f} s",
             f"  1000-case sweep, measured (2 workers): {row['sweep_1000_s']:.1f} s, "
             f"{row['sweep_inserted']} inserted, {row['sweep_errors']} errors",
             f"    (target <= {TARGET_PEG_SWEEP_S:g} s, no errors): "
             + ("met" if row["targets"]["sweep_1000_le_60_s"] else "MISSED")]
    return "\n".join(lines)
