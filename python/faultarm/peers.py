"""Peers for cross-checks: the same robot in an implementation nobody here wrote.

:func:`pinocchio_model` builds a Pinocchio model of a faultarm robot from its modified
Denavit-Hartenberg description; the tests compare H, C q̇, g, the inverse dynamics, the frame
poses and the motorised forward dynamics against it, and the benchmarks time it. Pinocchio
(``pip install pin``) is needed only here.
"""

from __future__ import annotations

import numpy as np

from faultarm.kinematics.geometry import rot_x, rot_z  # the MDH rotations, written once
from faultarm.robot import Robot


def pinocchio_model(robot: Robot, motors: bool = False):
    """A ``pinocchio.Model`` of ``robot``: one revolute-z joint per MDH joint, placed at
    Rot_x(alpha) Trans_x(d) Rot_z(theta) Trans_z(r) in its parent (Rot_z(q) commutes with
    Trans_z(r), so this is exact), each link's inertia about its centre of mass, the file's
    gravity. With ``motors`` the reflected rotor inertia Ia N² is the joint armature, so
    Pinocchio's ``crba`` and ``aba`` include it (the viscous friction N² Fv q̇ is not part of
    the model: subtract it from the torque)."""
    try:
        import pinocchio as pin
    except ImportError as e:  # pragma: no cover - pinocchio is a test dependency
        raise ImportError("faultarm.peers needs Pinocchio: pip install pin") from e
    spec = robot.to_dict()
    model = pin.Model()
    model.name = spec["name"]
    parent = 0
    for i, j in enumerate(spec["joints"]):
        alpha, theta = np.radians(j["alpha_deg"]), np.radians(j["theta_deg"])
        rot = rot_x(alpha) @ rot_z(theta)
        pos = rot_x(alpha) @ np.array([j["d"], 0.0, 0.0]) + rot @ np.array([0.0, 0.0, j["r"]])
        jid = model.addJoint(parent, pin.JointModelRZ(), pin.SE3(rot, pos), f"joint{i + 1}")
        link = j["link"]
        inertia = pin.Inertia(link["mass"], np.array(link["com"]), np.array(link["inertia"]))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent = jid
    model.gravity = pin.Motion(np.r_[spec["gravity"], 0.0, 0.0, 0.0])
    if motors:
        model.armature = np.array(robot.motors.armature, dtype=float)
    return model
