"""popeye-task's physics: the bang-bang bound lies below the planned sweep's time, the plan
is tight on its binding limit, and a task time is read as the settling it names."""

import math

import numpy as np

from hydroservo.arm import ACTUATOR_GROUP, JOINTS, POPEYE
from hydroservo.design.arm_task import ELEVATION, bang_bang_times, plan_sweep, task_time


def test_the_bound_is_below_the_plan_and_the_plan_is_tight():
    k = JOINTS.index(ELEVATION)
    q0, q1 = np.zeros(6), np.zeros(6)
    q0[k], q1[k] = -math.pi / 4, math.pi / 4
    T, binding, tau, rate = plan_sweep(POPEYE, q0, q1)
    lower, against, _, _ = bang_bang_times(POPEYE, np.zeros(6), math.pi / 2)
    assert lower <= T
    assert lower <= against  # gravity's help can only shorten the bang-bang
    rated = np.array([getattr(POPEYE, f"{ACTUATOR_GROUP[j]}_torque_lb_in") for j in JOINTS])
    use = max(float(np.max(tau / rated)), rate / POPEYE.rated_speed_rad_s)
    assert 0.999 <= use <= 1.0 + 1e-9  # the least duration sits on a limit
    assert binding


def test_task_time_is_the_last_entry_into_the_band():
    t = np.linspace(0.0, 1.0, 101)
    x = np.where(t < 0.3, 1.0, 0.0)
    assert task_time(t, x, 0.0, 0.1) == t[30]
    assert task_time(t, 1.0 - t, 0.0, 0.05) is None  # reaches the band only at the end
