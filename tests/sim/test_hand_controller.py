"""The hand-coordinate controller on one joint is FEEL: the rig's collision, bit for bit."""

import numpy as np

from hydroservo.computer import feel as f
from hydroservo.computer.scaling import feel_memory
from hydroservo.catalog import load_parameters
from hydroservo.sim import scenarios
from hydroservo.sim.hand_controller import HandController, hand_memory
from hydroservo.sim.simulate import simulate


def one_joint_hand(feel_ctrl, axis, gain_shift=10, jinv_shift=8):
    """FEEL's words on hand axis ``axis``: gain 2**(gain_shift - force_shift), the
    identity Jacobian, the surface normal along that axis."""
    mem, _ = feel_ctrl.started()
    iface = feel_ctrl.interface
    G = np.zeros((6, 6), dtype=np.int64)
    G[axis, axis] = 2 ** (gain_shift - iface.force_shift)
    jinv = np.zeros((1, 6), dtype=np.int64)
    jinv[0, axis] = 2 ** jinv_shift

    def on_axis(name):
        w = np.zeros(6, dtype=np.int64)
        w[axis] = mem[getattr(f, name)]
        return w

    comrat = on_axis("COMRAT")
    # FEEL's first cycle steps COMRAT from 0 to its held word (feel_memory): the word held
    comrat[axis] = mem[f.INC]
    words = hand_memory(comrat, G, jinv, on_axis("BIAS"), on_axis("FEDBND"), on_axis("LIMITF"),
                        on_axis("DEDBND"), on_axis("LIMITR"), [mem[f.LIMITC]])
    normal = np.zeros(6)
    normal[axis] = 1.0
    return HandController(iface, words, gain_shift, jinv_shift, tuple(normal), ("thc",),
                          seed=feel_ctrl.seed)


def test_one_joint_is_the_rigs_collision_bitwise():
    p = load_parameters("worn-calibrated")
    s = scenarios.rig(p, 20, 0.4, 0.01, seed=3,
                      memory=feel_memory(20, 0.4, p.interface))
    rig = simulate(s)
    assert np.max(rig.output("F")) > 0  # it reached the barrier
    for axis in (0, 3):
        hand = simulate(s.model, s.t_end, z0=s.z0, schedule=s.schedule,
                        controller=one_joint_hand(s.controller, axis))
        np.testing.assert_array_equal(hand.z, rig.z)
        np.testing.assert_array_equal(hand.mode, rig.mode)
