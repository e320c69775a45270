"""The wrist sensor: its defaults from the rig's sensor, its converter the rig's."""

import numpy as np
import pytest

from hydroservo.arm import POPEYE
from hydroservo.computer.interface import adc_count
from hydroservo.errors import ParameterError
from hydroservo.model import wrist_sensor as ws
from hydroservo.params import NOMINAL


def test_force_axes_read_as_the_rigs_sensor():
    rig = NOMINAL
    per = ws.sensor_units_per_count(POPEYE)
    assert per[0] == pytest.approx(rig.interface.lb_per_count, rel=1e-12)
    assert POPEYE.sensor_force_stiffness_lb_in == pytest.approx(rig.KC / rig.R)
    rng = np.random.default_rng(1)
    for F in rng.uniform(-150.0, 150.0, 200):
        c = ws.sensor_counts([F, 0, 0, 0, 0, 0], POPEYE)[0]
        assert c == adc_count(F, rig.interface.lb_per_count, 0.0, rig.interface.adc_bits)


def test_quantization_and_full_scale():
    per = ws.sensor_units_per_count(POPEYE)
    fs = ws.sensor_full_scale(POPEYE)
    w = np.array([3.3, -7.1, 50.0, 100.0, -300.0, 731.0])
    assert np.all(np.abs(ws.sensor_reading(w, POPEYE) - w) <= per / 2 + 1e-12)
    # Full scale reads inside the converter's range; ten times it saturates.
    top = 2 ** (int(POPEYE.sensor_adc_bits) - 1)
    assert np.all(np.abs(ws.sensor_counts(fs, POPEYE)) < top)
    assert np.all(ws.sensor_counts(10 * fs, POPEYE) == top - 1)
    K = ws.sensor_stiffness(POPEYE)
    # The torque axes turn at full scale by the angle the force axes' full scale bends
    # the rig's bar (the stated rule of the default).
    np.testing.assert_allclose(fs[3] / K[3, 3], fs[0] / (K[0, 0] * 30.0))


def test_noise_needs_an_rng_and_full_scale_zero_is_refused():
    noisy = POPEYE.replace(sensor_noise_counts=2.0)
    with pytest.raises(ValueError, match="rng"):
        ws.sensor_counts(np.zeros(6), noisy)
    c = ws.sensor_counts(np.zeros(6), noisy, np.random.default_rng(0))
    assert c.dtype == np.int64
    with pytest.raises(ParameterError, match="sensor_force_full_scale_lb"):
        POPEYE.replace(sensor_force_full_scale_lb=0.0)
    with pytest.raises(ParameterError, match="whole"):
        POPEYE.replace(sensor_adc_bits=11.5)
