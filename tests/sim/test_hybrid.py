"""The hybrid model (hydroservo.sim.hybrid): names and positions in z, equilibria, the
transition tables, the stability check, what the nonlinear plant does not have."""

import numpy as np
import pytest

from hydroservo.catalog import NOMINAL, WORN_AS_READ
from hydroservo.errors import SettingError, UnstableDesignError
from hydroservo.sim.hybrid import CONTACT, FREE, Mode, build_model


@pytest.fixture(scope="module")
def model():
    return build_model(NOMINAL)


def test_z_is_the_states_the_inputs_and_a_one(model):
    z = model.initial_z(states={"th": 0.2}, inputs={"thc": 0.5})
    assert model.nz == len(model.states) + len(model.inputs) + 1 and z[-1] == 1.0
    assert z[model.index("th")] == 0.2 and z[model.index("thc")] == 0.5
    assert np.count_nonzero(z) == 3
    with pytest.raises(KeyError, match="neither a state nor an input"):
        model.index("nope")


def test_each_output_row_reads_its_signal_in_every_mode(model):
    z = model.initial_z(states={"th": 0.01, "dP": 30.0})
    for m in range(len(model.modes)):
        assert model.output_rows("th")[m] @ z == pytest.approx(0.01)
        assert model.output_rows("dP")[m] @ z == pytest.approx(30.0)
    assert model.output_rows("F").shape == (len(model.modes), model.nz)


@pytest.mark.parametrize("mode", [Mode(FREE), Mode(CONTACT)])
def test_the_equilibrium_is_at_rest_with_its_inputs_held(model, mode):
    inputs = {"thc": 0.03, "thB": 0.01, "F_load": 2.0}
    z = model.equilibrium(mode, inputs)
    n = len(model.states)
    rates = model.M[model.mode_index(mode)] @ z
    assert np.max(np.abs(rates[:n])) < 1e-9 * max(1.0, np.max(np.abs(z)))
    assert all(z[model.index(k)] == v for k, v in inputs.items())
    assert z[model.index("th_dot")] == pytest.approx(0.0, abs=1e-12)


def test_in_free_space_the_arm_rests_at_its_command(model):
    z = model.equilibrium(Mode(FREE), {"thc": 0.03, "thB": 1.0})
    assert z[model.index("th")] == pytest.approx(0.03, rel=1e-9)


def test_a_step_transition_is_its_substep_taken_n_times(model):
    step, sub, n_sub = model.tables(1e-3)
    assert n_sub >= 1 and step.shape == sub.shape == model.M.shape
    for m in range(len(model.modes)):
        np.testing.assert_allclose(np.linalg.matrix_power(sub[m], n_sub), step[m],
                                   rtol=1e-9, atol=1e-12)
    assert model.tables(1e-3)[0] is step  # cached by the step


def test_equal_sets_share_one_model_whatever_their_names(model):
    assert build_model(NOMINAL.replace(name="another name")) is model
    assert build_model(NOMINAL.replace(PG=20.0)) is not model
    with pytest.raises(ValueError, match="plant must be one of"):
        build_model(NOMINAL, plant="hydraulic")


def test_an_unstable_contact_mode_is_refused_unless_allowed(model):
    assert model.unstable_poles() == {}
    model.check_stable()
    worn = build_model(WORN_AS_READ)
    bad = worn.unstable_poles()
    assert list(bad) == [Mode(CONTACT)] and all(p.real > 0 for p in bad[Mode(CONTACT)])
    with pytest.raises(UnstableDesignError, match="in contact"):
        worn.check_stable()
    build_model(WORN_AS_READ, allow_unstable=True).check_stable()


def test_the_nonlinear_plant_has_neither_transitions_nor_a_linear_equilibrium(model):
    nl = build_model(NOMINAL, plant="nonlinear")
    assert (nl.plant, model.plant) == ("nonlinear", "linear")
    assert model.is_linear and not nl.is_linear
    assert nl.unstable_poles() == {}
    with pytest.raises(SettingError, match="no exact transitions"):
        nl.tables(1e-3)
    with pytest.raises(SettingError, match="equilibrium"):
        nl.equilibrium(Mode(FREE))
