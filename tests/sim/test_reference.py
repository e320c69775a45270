"""The engine against a tight solve_ivp reference: peak force and trajectories to 1e-6.

The reference (:func:`hydroservo.sim.reference.simulate_reference`) integrates the engine's own
mode matrices ``model.M[mode]`` with DOP853 or Radau at rtol 1e-10 to 1e-12, stops at
each guard crossing (a terminal ``solve_ivp`` event) and restarts in the new mode; on the
digital rig it restarts at every update and runs FEEL in Python between the restarts.
"""

from __future__ import annotations

import numpy as np
import pytest

from hydroservo.catalog import NOMINAL, load_parameters
from hydroservo.computer import feel
from hydroservo.computer.interface import DEFAULT_INTERFACE, FeelController
from hydroservo.sim.hybrid import CONTACT, build_model
from hydroservo.sim.reference import simulate_reference
from hydroservo.sim.simulate import simulate

RTOL = 1e-6


def feel_controller(memory, seed=0, **interface):
    """FEEL behind the default interface with some fields changed (force_shift, noise...)."""
    return FeelController(DEFAULT_INTERFACE.replace(**interface), memory, seed=seed)


def _relative_errors(sim, ref, names):
    """max |engine - reference| / max |reference| per signal."""
    out = {}
    for name in names:
        a, b = sim.signal(name), ref.signal(name)
        out[name] = float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))
    return out


def _check(sim, ref, names):
    np.testing.assert_array_equal(sim.t, ref.t)
    F, F_ref = sim.output("F"), ref.output("F")
    assert F.max() == pytest.approx(F_ref.max(), rel=RTOL)
    errors = _relative_errors(sim, ref, names)
    assert max(errors.values()) < RTOL, errors
    # the same contact history, sample by sample
    np.testing.assert_array_equal(sim.mode, ref.mode)


CONTINUOUS_SIGNALS = ("th", "th_dot", "dP", "xs", "xs_dot", "iv", "iL", "iF", "thc", "F", "i")


@pytest.mark.parametrize("method, rtol", [("DOP853", 1e-12), ("Radau", 1e-10)])
def test_continuous_collision(method, rtol):
    p = NOMINAL.replace(pressure_limit_psi=None)
    model = build_model(p, "fine")
    z0 = model.initial_z(inputs={"thc_rate": 0.25, "thB": 0.05})
    sim = simulate(model, 0.5, 1e-3, z0)
    ref = simulate_reference(model, 0.5, 1e-3, z0, method=method, rtol=rtol)
    assert any(model.modes[m].contact == CONTACT for m in sim.mode)  # it does collide
    _check(sim, ref, CONTINUOUS_SIGNALS)


def test_continuous_collision_at_the_pressure_limit():
    # FG = FG1 = 0: nothing stops the push, the load pressure rides its 1200 psi limit
    p = NOMINAL.replace(FG=0.0, FG1=0.0)
    model = build_model(p, "fine")
    z0 = model.initial_z(inputs={"thc_rate": 0.25, "thB": 0.05})
    sim = simulate(model, 0.5, 1e-3, z0)
    ref = simulate_reference(model, 0.5, 1e-3, z0, rtol=1e-12)
    assert any(model.modes[m].pressure for m in sim.mode)
    _check(sim, ref, CONTINUOUS_SIGNALS)


DIGITAL_SIGNALS = ("th", "th_dot", "dP", "xs", "xs_dot", "iv", "iL", "thc", "F", "i")


@pytest.mark.parametrize("controller", [
    feel_controller(feel.initial_memory(BIAS=-50), force_shift=4),
    feel_controller(feel.initial_memory(BIAS=-100), force_shift=4, delay=True, hum_lb=0.5),
    # the rig's inferred interface, FEEL commanding a constant 0.1 rad/s (COMRAT 37)
    feel_controller(feel.initial_memory(APL=0o377777, INC=37, RATDLY=0o377777, DEDBND=0,
                                   FEDBND=0), force_shift=4, noise_lb=0.2, seed=3),
], ids=["collision", "pressure-limit-delay-hum", "constant-rate-noise"])
def test_digital_rig_collision(controller):
    p = load_parameters("worn")  # the worn-as-read set is unstable in contact
    model = build_model(p, "servo")
    dt = 1.0 / p.update_hz  # 2000 updates/s
    z0 = model.initial_z(inputs={"thB": 0.01})
    sim = simulate(model, 0.5, dt, z0, controller=controller)
    ref = simulate_reference(model, 0.5, dt, z0, controller=controller, rtol=1e-12)
    assert any(model.modes[m].contact == CONTACT for m in sim.mode)
    _check(sim, ref, DIGITAL_SIGNALS)
    # FEEL saw the same A/D counts at every update: its memory ends identical
    np.testing.assert_array_equal(sim.memory, ref.memory)
    np.testing.assert_array_equal(sim.io, ref.io)
