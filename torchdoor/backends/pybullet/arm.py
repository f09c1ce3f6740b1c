"""A torque-controlled arm in one PyBullet client: motors off, gravity compensation, limits.

The arm is a robot file (:class:`torchdoor.robots.RobotSpec`): its URDF as
:func:`torchdoor.robots.robot_urdf` prepares it, loaded with its base at the world origin, so
that the world frame is the robot's base frame.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from torchdoor.config import ConfigError
from torchdoor.robots import RobotSpec, load_robot, robot_urdf


class Robot:
    """An arm loaded from its robot file's URDF with its base at the world origin.

    The default velocity motors are switched off once; :meth:`apply_torque` then sends
    ``TORQUE_CONTROL`` every step (PyBullet torques last one step). Limits are the URDF's as
    PyBullet reads them, replaced where the robot file says (data-sheet torques and speeds,
    soft position limits). Angles are radians, torques N m, the base frame is the world frame.

    Attributes:
        spec: the robot file.
        joints: PyBullet indices of the arm's joints, base to tool (n,).
        tool_link: PyBullet index of the tool frame's link.
        lower, upper, torque_limits, velocity_limits: (n,) rad, rad, N m, rad/s.
        wrist_inertia: what the last joint turns, about its axis, with its armature (kg m^2).
    """

    def __init__(self, client: int, spec: RobotSpec | None = None) -> None:
        self.spec = spec = spec or load_robot()
        path = robot_urdf(spec)
        self.client = client
        self.body = pb.loadURDF(
            str(path),
            [0, 0, 0],
            [0, 0, 0, 1],
            useFixedBase=True,
            flags=pb.URDF_USE_INERTIA_FROM_FILE if spec.inertia == "file" else 0,
            physicsClientId=client,
        )
        n_all = pb.getNumJoints(self.body, physicsClientId=client)
        info = [pb.getJointInfo(self.body, j, physicsClientId=client) for j in range(n_all)]
        by_joint = {i[1].decode(): i[0] for i in info}
        by_link = {i[12].decode(): i[0] for i in info}
        movable = [i[0] for i in info if i[2] != pb.JOINT_FIXED]
        self.joints = [by_joint[name] for name in spec.joint_names]
        if movable != self.joints:  # inverse dynamics and the mass matrix take every DOF
            raise ConfigError(
                f"PyBullet sees movable joints {[info[j][1].decode() for j in movable]}, the arm "
                f"is {spec.joint_names}: hold the others (hold_joints)",
                source=spec.name,
                key="hold_joints",
            )
        self.N_JOINTS = n = len(self.joints)
        arm = [info[j] for j in self.joints]
        self.lower = np.array([i[8] for i in arm])
        self.upper = np.array([i[9] for i in arm])
        self.torque_limits = np.array([i[10] for i in arm])
        self.velocity_limits = np.array([i[11] for i in arm])
        for key, attr in (("lower", "lower"), ("upper", "upper"), ("effort", "torque_limits"),
                          ("velocity", "velocity_limits")):  # fmt: skip
            given = getattr(spec.limits, key)
            if given is not None:
                setattr(self, attr, np.asarray(given, dtype=float))
        self.tool_link = by_link[spec.tool_frame]
        pb.setJointMotorControlArray(
            self.body,
            self.joints,
            pb.VELOCITY_CONTROL,
            forces=[0.0] * n,
            physicsClientId=client,
        )
        self._zeros = [0.0] * n
        for j, inertia in zip(self.joints, spec.armature or (), strict=False):
            if inertia > 0:
                self.add_armature(j, inertia)
        # what the last joint turns, about its axis (kg m^2): the same in every pose
        mass = pb.calculateMassMatrix(self.body, list(spec.rest_pose), physicsClientId=client)
        self.wrist_inertia = float(mass[-1][-1])

    def add_armature(self, joint: int, inertia: float) -> None:
        """Add a reflected motor inertia (kg m^2) to ``joint``'s link about the joint axis.

        PyBullet has no armature; the link carries a thin-disk rotor instead: ``inertia``
        about the principal axis of the link's inertia that the joint axis lies along, and half
        of it about the two others, which keeps the tensor physical (``Ixx + Iyy >= Izz``, as
        PyBullet's inverse dynamics demands). Gravity, and so the gravity compensation, does not
        change (mass and centre of mass stay). Raises :class:`ConfigError` where the joint axis
        lies along none of the link's principal axes.
        """
        c = self.client
        info = pb.getDynamicsInfo(self.body, joint, physicsClientId=c)
        axis = np.asarray(pb.getJointInfo(self.body, joint, physicsClientId=c)[13], dtype=float)
        rot = np.asarray(pb.getMatrixFromQuaternion(info[4])).reshape(3, 3)
        local = rot.T @ (axis / np.linalg.norm(axis))  # the axis in the inertial frame
        k = int(np.argmax(np.abs(local)))
        if abs(local[k]) < 1 - 1e-6:
            raise ConfigError(
                f"joint {joint}'s axis is not along a principal axis of its link's inertia: "
                "armature cannot be added there",
                source=self.spec.name,
                key="armature",
            )
        diag = [d + inertia / 2 for d in info[2]]
        diag[k] = info[2][k] + inertia
        pb.changeDynamics(self.body, joint, localInertiaDiagonal=diag, physicsClientId=c)

    def reset(self, q: np.ndarray) -> None:
        """Teleport to configuration ``q`` (n,) rad at rest."""
        for j, qj in zip(self.joints, q, strict=True):
            pb.resetJointState(self.body, j, float(qj), 0.0, physicsClientId=self.client)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (n,) rad and velocities (n,) rad/s."""
        states = pb.getJointStates(self.body, self.joints, physicsClientId=self.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque (n,) N m: ``calculateInverseDynamics(q, 0, 0)``."""
        return np.asarray(
            pb.calculateInverseDynamics(
                self.body, q.tolist(), self._zeros, self._zeros, physicsClientId=self.client
            )
        )

    def apply_torque(self, tau: np.ndarray) -> np.ndarray:
        """Command joint torques (n,) N m for the next step, clipped to the limits; returns them."""
        tau = np.clip(tau, -self.torque_limits, self.torque_limits)
        pb.setJointMotorControlArray(
            self.body,
            self.joints,
            pb.TORQUE_CONTROL,
            forces=tau.tolist(),
            physicsClientId=self.client,
        )
        return tau

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Tool frame position (3,) m and quaternion (4,) xyzw in the world (= base) frame."""
        ls = pb.getLinkState(
            self.body, self.tool_link, computeForwardKinematics=True, physicsClientId=self.client
        )
        return np.asarray(ls[4]), np.asarray(ls[5])


__all__ = ["Robot"]
