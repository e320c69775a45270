"""simulate_batch runs each case exactly as simulate does, in bounded memory."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hydroservo.catalog import NOMINAL, WORN_AS_READ
from hydroservo.computer import feel
from hydroservo.computer.interface import DEFAULT_INTERFACE, FeelController
from hydroservo.errors import SettingError, SimulationDivergedError, UnstableDesignError
from hydroservo.sim.batch import BatchChunk, signal_rows, simulate_batch
from hydroservo.sim.hybrid import CONTACT, build_model
from hydroservo.sim.simulate import simulate

T_END = 0.25


def feel_controller(memory, seed=0, **interface):
    """FEEL behind the default interface with some fields changed (force_shift, noise...)."""
    return FeelController(DEFAULT_INTERFACE.replace(**interface), memory, seed=seed)


@pytest.fixture(scope="module")
def rig(worn):
    model = build_model(worn, "servo")
    z0 = model.initial_z(inputs={"thB": 0.01})
    controllers = [
        feel_controller(feel.initial_memory(BIAS=-50), force_shift=4),
        feel_controller(feel.initial_memory(BIAS=-100), force_shift=4),  # hits the pressure limit
        feel_controller(feel.initial_memory(BIAS=-30), force_shift=3, noise_lb=0.3, seed=7,
                   delay=True),
        feel_controller(feel.initial_memory(BIAS=-70, APL=40, INC=2), force_shift=5, hum_lb=0.5,
                   adc_offset_counts=0.3, adc_bits=10),
    ]
    return model, z0, controllers, 1.0 / worn.update_hz


def test_digital_rig_batch_is_bitwise_simulate(rig):
    model, z0, controllers, dt = rig
    z0s = np.stack([z0] * len(controllers))
    res = simulate_batch(model, T_END, dt, z0s, controllers, record="full", chunk_size=3)
    assert not res.diverged.any()
    for i, c in enumerate(controllers):
        sim = simulate(model, T_END, dt, z0, controller=c)
        np.testing.assert_array_equal(res.z[i], sim.z)
        np.testing.assert_array_equal(res.mode[i], sim.mode)
        np.testing.assert_array_equal(res.memory_end[i], sim.memory)
        np.testing.assert_array_equal(res.z_end[i], sim.z[-1])
        np.testing.assert_array_equal(res.simulation(i).output("F"), sim.output("F"))
    # the cases differ (the batch does not hand one case's state to another)
    assert len({float(res.z_end[i, 0]) for i in range(len(controllers))}) == len(controllers)
    assert CONTACT in [model.modes[m].contact for m in res.mode[1]]


def test_reduced_record_is_the_same_signals(rig):
    model, z0, controllers, dt = rig
    res = simulate_batch(model, T_END, dt, [z0] * len(controllers), controllers,
                         record=("F", "th", "thc", "contact", "mode"), record_every=2)
    assert res.z is None
    for i, c in enumerate(controllers):
        sim = simulate(model, T_END, dt, z0, controller=c, record_every=2)
        np.testing.assert_array_equal(res.t, sim.t)
        np.testing.assert_array_equal(res.signals["F"][i], sim.output("F"))
        np.testing.assert_array_equal(res.signals["th"][i], sim.state("th"))
        np.testing.assert_array_equal(res.signals["thc"][i], sim.signal("thc"))
        np.testing.assert_array_equal(res.signals["contact"][i], sim.in_contact())
        np.testing.assert_array_equal(res.signals["mode"][i], sim.mode)


def test_one_thread_and_many_agree(rig):
    model, z0, controllers, dt = rig
    a = simulate_batch(model, T_END, dt, [z0] * 4, controllers, threads=1)
    b = simulate_batch(model, T_END, dt, [z0] * 4, controllers, threads=2, chunk_size=1)
    np.testing.assert_array_equal(a.signals["F"], b.signals["F"])
    np.testing.assert_array_equal(a.memory_end, b.memory_end)


def test_one_controller_for_all_cases_starts_each_from_its_memory(rig):
    model, z0, controllers, dt = rig
    z0s = np.stack([model.initial_z(inputs={"thB": thB}) for thB in (0.005, 0.01, 0.02)])
    res = simulate_batch(model, T_END, dt, z0s, controllers[0], record=())
    assert res.signals == {}
    for i in range(3):
        sim = simulate(model, T_END, dt, z0s[i], controller=controllers[0], record_every=0)
        np.testing.assert_array_equal(res.z_end[i], sim.z[-1])
        np.testing.assert_array_equal(res.memory_end[i], sim.memory)


def test_continuous_cases_with_schedule_and_rk4():
    model = build_model(NOMINAL, "fine")
    rates = (0.1, 0.25, 0.6)
    z0s = np.stack([model.initial_z(inputs={"thc_rate": r, "thB": 0.05}) for r in rates])
    schedule = [(0.3, "F_set", 10.0), (0.4, "thc_rate", 0.0)]
    for method in ("exact", "rk4"):
        res = simulate_batch(model, 0.5, 1e-3, z0s, record="full", schedule=schedule,
                             method=method)
        for i in range(len(rates)):
            sim = simulate(model, 0.5, 1e-3, z0s[i], schedule=schedule, method=method)
            np.testing.assert_array_equal(res.z[i], sim.z)
            np.testing.assert_array_equal(res.mode[i], sim.mode)


def test_cases_are_grouped_by_parameter_set(worn):
    # zH swept: the plant differs, so each zH has its own model (and tables)
    sets = [worn.with_overrides({"zH": zH}) for zH in (1.9, 2.5, 1.9, 3.0, 2.5)]
    ctrl = feel_controller(feel.initial_memory(BIAS=-60), force_shift=4)
    z0 = build_model(worn, "servo").initial_z(inputs={"thB": 0.01})
    res = simulate_batch(sets, T_END, 1 / worn.update_hz, [z0] * 5, ctrl, record="full")
    assert res.models[0] is res.models[2] and res.models[1] is res.models[4]
    assert len({id(m) for m in res.models}) == 3
    assert res.models[0] is build_model(sets[0])
    for i, p in enumerate(sets):
        sim = simulate(build_model(p, "servo"), T_END, 1 / worn.update_hz, z0, controller=ctrl)
        np.testing.assert_array_equal(res.z[i], sim.z)
    assert not np.array_equal(res.z[0], res.z[1])


def test_metric_streams_chunks_and_keeps_only_metrics(rig):
    model, z0, controllers, dt = rig
    seen = []

    def peak(chunk: BatchChunk):
        seen.append(len(chunk))
        assert chunk.signals["F"].shape == (len(chunk), len(chunk.t))
        return {"F_peak": np.max(chunk.signals["F"], axis=1),
                "touched": np.any(chunk.signals["contact"] > 0, axis=1)}

    res = simulate_batch(model, T_END, dt, [z0] * 4, controllers, metric=peak,
                         record=("F", "contact"), chunk_size=3)
    assert seen == [3, 1]
    assert res.signals == {}
    full = simulate_batch(model, T_END, dt, [z0] * 4, controllers)
    np.testing.assert_array_equal(res.metrics["F_peak"], full.signals["F"].max(axis=1))
    assert res.metrics["touched"].dtype == bool
    frame = res.to_frame()
    assert list(frame.columns) == ["F_peak", "touched", "diverged"]

    def rows(chunk):
        return [{"case": int(c)} for c in chunk.cases]

    res = simulate_batch(model, T_END, dt, [z0] * 4, controllers, metric=rows, chunk_size=2)
    np.testing.assert_array_equal(res.metrics["case"], np.arange(4))


def test_divergence_and_unstable_modes_are_flagged_or_raised(worn):
    stable = build_model(worn.replace(pressure_limit_psi=None), "servo")
    # a negative stiffness on the arm: the free mode grows like exp(60 t)
    M = stable.M.copy()
    M[:, stable.index("th_dot"), stable.index("th")] += 1e4
    model = dataclasses.replace(stable, M=M, M_balanced=M, scale=np.ones_like(stable.scale),
                                norm=float(np.abs(M).sum(axis=1).max()), allow_unstable=True,
                                _tables={})
    ctrl = feel_controller(feel.initial_memory(BIAS=-50), force_shift=4)
    z0 = model.initial_z(states={"th": -1e-3}, inputs={"thB": 0.005})  # away: free
    res = simulate_batch([model, stable], 1.0, 1 / 2000, [z0, z0], ctrl)
    assert res.diverged.tolist() == [True, False]
    assert not res.unstable.any()
    assert np.isnan(res.signals["F"][0, -1]) and np.isfinite(res.signals["F"][1]).all()
    # the records a metric sees: finite up to the divergence, NaN after it (each case
    # writes its own tail: the chunk's buffer is not filled beforehand)
    seen = simulate_batch([model, stable], 1.0, 1 / 2000, [z0, z0], ctrl,
                          metric=lambda c: {"n_finite": np.isfinite(c.signals["F"]).sum(1),
                                            "n_nan": np.isnan(c.signals["F"]).sum(1)})
    n_rec = len(res.t)
    assert seen.metrics["n_finite"].tolist() == [res.steps[0], n_rec]
    assert seen.metrics["n_nan"].tolist() == [n_rec - res.steps[0], 0]
    with pytest.raises(SimulationDivergedError, match="case 0"):
        simulate_batch([model, stable], 1.0, 1 / 2000, [z0, z0], ctrl, on_divergence="raise")
    # the worn set as read is unstable in contact (parameters.py says so): without
    # allow_unstable the engine refuses it; the batch flags those cases
    as_read = WORN_AS_READ.replace(pressure_limit_psi=None)
    res = simulate_batch([stable, as_read, stable], 0.1, 1 / 2000, [z0] * 3, ctrl,
                         metric=lambda c: {"F_end": c.signals["F"][:, -1]})
    assert res.unstable.tolist() == [False, True, False]
    assert res.diverged.tolist() == [False, True, False]
    assert np.isnan(res.metrics["F_end"][1]) and np.isfinite(res.metrics["F_end"][[0, 2]]).all()
    with pytest.raises(UnstableDesignError, match="case 1"):
        simulate_batch([stable, as_read], 0.1, 1 / 2000, [z0] * 2, ctrl, on_divergence="raise")


def test_bad_arguments_are_refused(rig):
    model, z0, controllers, dt = rig
    with pytest.raises(ValueError, match="2 rows for 4 cases"):
        simulate_batch([model] * 4, T_END, dt, [z0, z0], controllers)
    with pytest.raises(ValueError, match="3 controllers for 2 cases"):
        simulate_batch(model, T_END, dt, [z0, z0], controllers[:3])
    with pytest.raises(KeyError, match="no signal 'nope'"):
        simulate_batch(model, T_END, dt, [z0], controllers[0], record=("nope",))
    with pytest.raises(ValueError, match="method"):
        simulate_batch(model, T_END, dt, [z0], method="euler")
    with pytest.raises(ValueError, match="cannot be told"):
        simulate_batch(model, T_END, dt)
    for bad in (0, -3, 2.5):
        with pytest.raises(ValueError, match="chunk_size"):
            simulate_batch(model, T_END, dt, [z0], chunk_size=bad)


def test_signal_rows_pseudo_signals(rig):
    model = rig[0]
    rows = signal_rows(model, ("contact", "mode", "thB"))
    z = model.initial_z(inputs={"thB": 0.3})
    for k, mode in enumerate(model.modes):
        assert rows[0, k] @ z == (1.0 if mode.contact == CONTACT else 0.0)
        assert rows[1, k] @ z == k
        assert rows[2, k] @ z == 0.3


def test_a_batch_of_models_with_different_state_counts_names_them():
    servo, fine = build_model(NOMINAL, "servo"), build_model(NOMINAL, "fine")
    assert servo.nz != fine.nz
    with pytest.raises(SettingError, match=r"case 0: nz = \d+ \(servo loop.*case 2: nz = "
                                           r"\d+ \(fine loop"):
        simulate_batch([servo, servo, fine], 0.01, dt=1e-3)
