"""The arm's model in pinocchio: the oracle of the compiled dynamics.

pinocchio (``pip install pin``, the ``arm`` extra) builds the rigid-body model from the same
placements and bodies as :func:`hydroservo.model.arm_dynamics.pack_arm`
(:func:`~hydroservo.model.arm_dynamics.body_layout`): joint ``k`` is a revolute joint about
its axis, the wrist point an operational frame on the last joint. The functions below give
M(q), the Coriolis matrix, the bias and gravity torques, the wrist point's Jacobian and
pose, the quantities the tests compare with the compiled ones, and which analyses that do
not run in the hot loop may use.

``build_model(arm, load_kg=0.0) -> (model, data, frame_id)``;
``mass_matrix(model, data, q)``, ``coriolis_matrix(model, data, q, qd)``,
``bias_torques(model, data, q, qd)`` (``pin.nonLinearEffects``),
``gravity_torques(model, data, q)``, ``hand_jacobian(model, data, frame_id, q)`` (rows
``[v; omega]``, ``LOCAL_WORLD_ALIGNED``), ``hand_pose(model, data, frame_id, q)``,
``forward_dynamics(model, data, q, qd, tau)`` (``pin.aba``).
"""

from __future__ import annotations

import numpy as np

from ..arm import JOINTS, ArmDescription
from ..lazy import optional_import
from .arm_dynamics import body_layout

__all__ = ["pin", "WRIST_POINT", "build_model", "mass_matrix", "coriolis_matrix",
           "bias_torques", "gravity_torques", "hand_jacobian", "hand_pose",
           "forward_dynamics"]

# pinocchio is an optional dependency (the ``arm`` extra): imported at first use.
pin = optional_import("pinocchio", "arm")

#: The name of the wrist point's frame.
WRIST_POINT = "wrist_point"


def build_model(arm: ArmDescription, load_kg: float = 0.0):
    """The pinocchio model of the arm, its data, and the wrist point's frame id.

    Parameters
    ----------
    arm : ArmDescription
    load_kg : float
        A point load at the wrist point, kg.

    Returns
    -------
    model : pinocchio.Model
    data : pinocchio.Data
    frame_id : int
    """
    joints, tool = body_layout(arm, load_kg)
    model = pin.Model()
    model.name = arm.name
    parent = 0
    for name, j in zip(JOINTS, joints, strict=True):
        placement = pin.SE3(np.asarray(j["rotation"], float), np.asarray(j["origin"], float))
        parent = model.addJoint(parent, pin.JointModelRevoluteUnaligned(
            np.asarray(j["axis"], float)), placement, name)
        model.appendBodyToJoint(parent, pin.Inertia(float(j["mass"]), np.asarray(
            j["com"], float), np.asarray(j["inertia"], float)), pin.SE3.Identity())
    frame = model.addFrame(pin.Frame(WRIST_POINT, parent, pin.SE3(np.eye(3), np.asarray(
        tool, float)), pin.FrameType.OP_FRAME))
    model.gravity.linear = np.array([0.0, 0.0, -386.089])
    return model, model.createData(), frame


def mass_matrix(model, data, q) -> np.ndarray:
    """M(q), symmetric (pinocchio's CRBA fills the upper triangle)."""
    M = pin.crba(model, data, np.asarray(q, float)).copy()
    return np.triu(M) + np.triu(M, 1).T


def coriolis_matrix(model, data, q, qd) -> np.ndarray:
    """C(q, qd), with ``C qd`` the Coriolis and centrifugal torques."""
    return pin.computeCoriolisMatrix(model, data, np.asarray(q, float),
                                     np.asarray(qd, float)).copy()


def bias_torques(model, data, q, qd) -> np.ndarray:
    """``C(q, qd) qd + g(q)``."""
    return pin.nonLinearEffects(model, data, np.asarray(q, float), np.asarray(qd, float)).copy()


def gravity_torques(model, data, q) -> np.ndarray:
    """g(q)."""
    return pin.computeGeneralizedGravity(model, data, np.asarray(q, float)).copy()


def hand_jacobian(model, data, frame_id, q) -> np.ndarray:
    """The wrist point's Jacobian (6, n), rows ``[v; omega]`` in world-aligned axes."""
    q = np.asarray(q, float)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    return pin.getFrameJacobian(model, data, frame_id,
                                pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).copy()


def hand_pose(model, data, frame_id, q):
    """The wrist point's rotation (3, 3) and position (3,) in the world."""
    pin.framesForwardKinematics(model, data, np.asarray(q, float))
    placement = data.oMf[frame_id]
    return placement.rotation.copy(), placement.translation.copy()


def forward_dynamics(model, data, q, qd, tau) -> np.ndarray:
    """``qdd`` by pinocchio's articulated-body algorithm."""
    return pin.aba(model, data, np.asarray(q, float), np.asarray(qd, float),
                   np.asarray(tau, float)).copy()
