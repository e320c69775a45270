"""The POPEYE arm's 6-axis wrist force sensor: stiffness, full scale, A/D words, noise.

Axes in the hand frame, forces then torques: ``(Fx, Fy, Fz, Mx, My, Mz)``, lbf and
lbf in. The sensor is a spring between wrist and end effector (diagonal stiffness
matrix :func:`sensor_stiffness`); each axis is read by an A/D converter of
``sensor_adc_bits`` whose range is ``sensor_range_over_full_scale`` times the axis's
full scale, as the rig's 12-bit converter spans 144 lb over its 110 lb sensor. The
converter is the rig's own (:func:`hydroservo.computer.interface.adc_count`: rounded,
saturated), so one axis reads bit for bit as the rig's sensor does. Defaults and their
reasons: the ``sensor`` group of :mod:`hydroservo.arm` (``hydroservo params popeye``).
"""

from __future__ import annotations

import numpy as np

from ..arm import ArmDescription
from ..computer.interface import adc_count

__all__ = ["AXES", "sensor_stiffness", "sensor_full_scale", "sensor_units_per_count",
           "sensor_counts", "sensor_reading"]

#: The six axes, hand frame: forces then torques.
AXES = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


def sensor_stiffness(arm: ArmDescription) -> np.ndarray:
    """The sensor's 6 x 6 stiffness matrix (diagonal: lbf/in on the force axes,
    lbf in/rad on the torque axes)."""
    return np.diag([arm.sensor_force_stiffness_lb_in] * 3
                   + [arm.sensor_torque_stiffness_lb_in_rad] * 3)


def sensor_full_scale(arm: ArmDescription) -> np.ndarray:
    """Full scale per axis (6,): lbf, then lbf in."""
    return np.array([arm.sensor_force_full_scale_lb] * 3
                    + [arm.sensor_torque_full_scale_lb_in] * 3)


def sensor_units_per_count(arm: ArmDescription) -> np.ndarray:
    """One A/D count per axis (6,): the range (full scale times the range ratio) over the
    ``2**(bits - 1)`` counts of one sign."""
    top = 2.0 ** (int(arm.sensor_adc_bits) - 1)
    return sensor_full_scale(arm) * arm.sensor_range_over_full_scale / top


def sensor_counts(wrench, arm: ArmDescription, rng: np.random.Generator | None = None
                  ) -> np.ndarray:
    """The six A/D counts for a wrench (6,), with the noise option.

    Parameters
    ----------
    wrench : array_like (6,)
        The wrench the sensor carries, hand frame.
    arm : ArmDescription
    rng : numpy.random.Generator, optional
        Draws the noise (``sensor_noise_counts`` standard deviation, in counts) when the
        option is on; without it a noisy sensor is refused (no hidden seed).

    Returns
    -------
    numpy.ndarray
        ``int64`` counts (6,), rounded and saturated as the rig's converter does.
    """
    w = np.asarray(wrench, dtype=float).reshape(6)
    per = sensor_units_per_count(arm)
    noise = np.zeros(6)
    if arm.sensor_noise_counts > 0:
        if rng is None:
            raise ValueError("sensor_counts: sensor_noise_counts > 0 needs an rng")
        noise = rng.normal(0.0, arm.sensor_noise_counts, 6) * per
    bits = int(arm.sensor_adc_bits)
    return np.array([adc_count(w[k] + noise[k], per[k], 0.0, bits) for k in range(6)],
                    dtype=np.int64)


def sensor_reading(wrench, arm: ArmDescription, rng: np.random.Generator | None = None
                   ) -> np.ndarray:
    """The wrench as the computer sees it (6,): counts times the unit per count."""
    return sensor_counts(wrench, arm, rng) * sensor_units_per_count(arm)
