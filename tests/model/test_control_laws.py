"""The control laws (hydroservo.model.control_laws): blocks against their equations, and
the force laws' normalisation, inverse and compiled form."""

import math

import control as ct
import numpy as np
import pytest

from hydroservo.catalog import NOMINAL
from hydroservo.errors import SettingError
from hydroservo.model.control_laws import (
    FORCE_LAWS,
    ForceLaw,
    computer_model,
    force_law_scalar,
    position_controller,
    rate_feedback,
)

S = 1j * np.logspace(-1, 4, 25)


def test_rate_feedback_is_the_tach_lag_then_the_lead_lag():
    p = NOMINAL
    for tg in (None, 1.0):
        gain = p.TG if tg is None else tg
        got = ct.tf(rate_feedback(p, tg))(S)
        want = p.wF / (S + p.wF) * gain * (p.wG / p.wD) * (S + p.wD) / (S + p.wG)
        np.testing.assert_allclose(got, want, rtol=1e-10)
    assert rate_feedback(p).state_labels == ["iv", "iL"]


def test_the_position_controller_sums_its_inputs_with_the_gains():
    p = NOMINAL.replace(PF=0.002)
    u = np.array([0.3, 0.1, 2.0, 15.0, 40.0, 0.7])  # thc, th, iv, F, dP, extra
    block = position_controller(p, extra="e")
    assert block.input_labels == ["thc", "th", "iv", "F", "dP", "e"]
    i = (block.D @ u).item()
    assert i == pytest.approx(p.PG * (u[0] - u[1]) - u[2] - p.FG1 * u[3] - p.PF * u[4] + u[5])
    zeroed = position_controller(p, PG=0.0, FG1=0.0, PF=0.0)
    assert zeroed.D.tolist() == [[0.0, -0.0, -1.0, -0.0, -0.0]]


def test_the_computer_model_lags_the_force_and_integrates_the_rate():
    p = NOMINAL
    sys = computer_model(p)
    assert sorted(np.real(sys.poles())) == pytest.approx([-p.wUP, 0.0])
    lag = ct.tf(sys["iF", "F"])(S)
    np.testing.assert_allclose(lag, p.wUP / (S + p.wUP), rtol=1e-10)
    # thc' = thc_rate - FG (iF - F_set): the rate integrates, the setpoint adds FG
    np.testing.assert_allclose(ct.tf(sys["thc", "thc_rate"])(S), 1 / S, rtol=1e-10)
    np.testing.assert_allclose(ct.tf(sys["thc", "F_set"])(S), p.FG / S, rtol=1e-10)
    np.testing.assert_allclose(ct.tf(computer_model(p, FG=2.0)["thc", "F_set"])(S), 2 / S,
                               rtol=1e-10)


@pytest.mark.parametrize("kind", FORCE_LAWS)
def test_every_law_gives_the_same_rate_at_the_reference_force_and_is_odd(kind):
    law = ForceLaw(kind, ref_lb=8.0)
    assert law(8.0) == pytest.approx(8.0) and law(-8.0) == pytest.approx(-8.0)
    e = np.linspace(-30, 30, 61)
    np.testing.assert_allclose(law(-e), -law(e))
    assert law(0.0) == 0.0
    assert law.code == FORCE_LAWS.index(kind)


@pytest.mark.parametrize("kind, gain_at_ref", [("linear", 1.0), ("square", 2.0),
                                               ("sqrt", 0.5)])
def test_the_local_gain_is_the_laws_derivative(kind, gain_at_ref):
    law = ForceLaw(kind, ref_lb=5.0)
    assert law.local_gain(5.0) == pytest.approx(gain_at_ref, rel=1e-6)
    e = 12.0
    expected = {"linear": 1.0, "square": 2 * e / 5.0, "sqrt": math.sqrt(5.0 / e) / 2}[kind]
    assert law.local_gain(e) == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("kind", FORCE_LAWS)
def test_the_inverse_undoes_the_law_with_its_deadband(kind):
    law = ForceLaw(kind, ref_lb=10.0, deadband_lb=1.5)
    for value in (0.5, 3.0, 10.0, 44.0):
        e = law.inverse(value)
        assert law(e) == pytest.approx(value, rel=1e-12)
        assert law.inverse(-value) == -e
    assert law.inverse(0.0) == 0.0
    # the deadband is subtracted: no output inside it, and the law is shifted outside it
    assert law(1.5) == 0.0 and law(-1.0) == 0.0
    assert law(4.0) == pytest.approx(ForceLaw(kind, ref_lb=10.0)(2.5))


def test_a_limit_clamps_the_law_and_its_inverse_is_then_infinite():
    law = ForceLaw("square", ref_lb=10.0, limit_lb=20.0)
    assert law(100.0) == 20.0 and law(-100.0) == -20.0
    assert law.inverse(20.0) == math.inf
    assert not law.is_linear and ForceLaw().is_linear
    assert not ForceLaw(deadband_lb=0.1).is_linear


def test_the_compiled_law_is_the_one_the_class_applies():
    for kind in FORCE_LAWS:
        law = ForceLaw(kind, ref_lb=7.0, deadband_lb=0.5, limit_lb=30.0)
        for e in (-50.0, -3.0, 0.2, 2.0, 9.0, 80.0):
            assert force_law_scalar(e, law.code, 7.0, 0.5, 30.0) == law(e)


@pytest.mark.parametrize("fields, says", [
    ({"kind": "cubic"}, "force_law"), ({"ref_lb": 0.0}, "force_ref_lb"),
    ({"deadband_lb": -1.0}, "force_deadband_lb"), ({"limit_lb": 0.0}, "force_limit_lb"),
])
def test_a_bad_law_is_refused_naming_its_setting(fields, says):
    with pytest.raises(SettingError, match=says):
        ForceLaw(**fields)
