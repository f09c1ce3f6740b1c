"""The torque-controlled LWR4 in one PyBullet client: motors off, gravity compensation, limits."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pybullet as pb

from torchdoor.paths import LWR4_URDF


class Robot:
    """KUKA LWR4 loaded from ``urdf/lwr4.urdf`` with its base at the world origin.

    The default velocity motors are switched off once; :meth:`apply_torque` then sends
    ``TORQUE_CONTROL`` every step (PyBullet torques last one step). Torques are clipped to the
    data-sheet limits. Angles are radians, torques N m, the base frame is the world frame.
    """

    N_JOINTS = 7

    def __init__(self, client: int, urdf: str | Path = LWR4_URDF) -> None:
        path = Path(urdf)
        if not path.is_file():
            raise FileNotFoundError(f"robot URDF not found: {path}")
        self.client = client
        self.body = pb.loadURDF(
            str(path),
            [0, 0, 0],
            [0, 0, 0, 1],
            useFixedBase=True,
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client,
        )
        self.joints = list(range(self.N_JOINTS))
        info = [pb.getJointInfo(self.body, j, physicsClientId=client) for j in self.joints]
        self.lower = np.array([i[8] for i in info])
        self.upper = np.array([i[9] for i in info])
        self.torque_limits = np.array([i[10] for i in info])
        self.velocity_limits = np.array([i[11] for i in info])
        self.tool_link = pb.getNumJoints(self.body, physicsClientId=client) - 1
        pb.setJointMotorControlArray(
            self.body,
            self.joints,
            pb.VELOCITY_CONTROL,
            forces=[0.0] * self.N_JOINTS,
            physicsClientId=client,
        )
        self._zeros = [0.0] * self.N_JOINTS

    def add_armature(self, joint: int, inertia: float) -> None:
        """Add a reflected motor inertia (kg m^2) to ``joint``'s link about the joint axis.

        PyBullet has no armature; the link carries a thin-disk rotor instead: ``inertia``
        about its own axis (the URDF puts every LWR4 joint axis on its link's local z) and half
        of it about the two others, which keeps the tensor physical (``Ixx + Iyy >= Izz``, as
        PyBullet's inverse dynamics demands). Gravity, and so the gravity compensation, does not
        change (mass and centre of mass stay).
        """
        info = pb.getDynamicsInfo(self.body, joint, physicsClientId=self.client)
        ixx, iyy, izz = info[2]
        pb.changeDynamics(
            self.body,
            joint,
            localInertiaDiagonal=[ixx + inertia / 2, iyy + inertia / 2, izz + inertia],
            physicsClientId=self.client,
        )

    def reset(self, q: np.ndarray) -> None:
        """Teleport to configuration ``q`` (7,) rad at rest."""
        for j, qj in zip(self.joints, q, strict=True):
            pb.resetJointState(self.body, j, float(qj), 0.0, physicsClientId=self.client)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (7,) rad and velocities (7,) rad/s."""
        states = pb.getJointStates(self.body, self.joints, physicsClientId=self.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque (7,) N m: ``calculateInverseDynamics(q, 0, 0)``."""
        return np.asarray(
            pb.calculateInverseDynamics(
                self.body, q.tolist(), self._zeros, self._zeros, physicsClientId=self.client
            )
        )

    def apply_torque(self, tau: np.ndarray) -> np.ndarray:
        """Command joint torques (7,) N m for the next step, clipped to the limits; returns them."""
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
