"""The mechanism checks on PyBullet: one :class:`~torchdoor.backends.pybullet.world.World` as a
:class:`~torchdoor.rollout.task_checks.ProbeWorld`.

The checks themselves (what each one simulates and asks) are
:mod:`torchdoor.rollout.task_checks`, the same for every backend. Here a PyBullet world
answers them: the tool Jacobian is PyBullet's (``calculateJacobian`` at the tool link), the inner
step is :meth:`World.inner_step` (gravity compensation, the torque limits, the latch and the
springs of the step plugin or the Python loop). ``tests/test_mechanisms.py`` runs them on every
shipped task and variant for every shipped arm, and ``torchdoor.apps.generate`` keeps only the
sampled mechanisms they pass. The functions below take a :class:`World` or a probe.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pybullet as pb

from torchdoor.backends.pybullet.world import GraspError, World
from torchdoor.robots import RobotSpec, load_robot
from torchdoor.rollout import task_checks as checks
from torchdoor.rollout.task_checks import (
    CHECKS,
    TORQUE_CHECKS,
    CheckFailure,
    MechanismReport,
    Run,
    UnreachableError,
)
from torchdoor.tasks.schema import TaskSpec


class PyBulletProbe:
    """A PyBullet :class:`World` as the checks' :class:`~torchdoor.rollout.task_checks.
    ProbeWorld` (the world's own calls, unchanged: the checks' figures are PyBullet's)."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.task = world.task
        self.robot_spec = world.robot_spec
        self.dt = world.dt
        self.q_grasp = world.q_grasp
        self.lower, self.upper = world.robot.lower, world.robot.upper
        self.velocity_limits = world.robot.velocity_limits
        self.grasp_quality = world.grasp_quality

    def reset(self, latched: bool = True) -> None:
        self.world.reset(latched=latched)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.world.robot.state()

    def tool_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w, zeros = self.world, self.world.robot._zeros
        lin, ang = pb.calculateJacobian(
            w.robot.body, w.robot.tool_link, [0, 0, 0], q.tolist(), zeros, zeros,
            physicsClientId=w.client,
        )  # fmt: skip
        return np.asarray(lin), np.asarray(ang)

    def inner_step(self, tau: np.ndarray, damping: np.ndarray) -> None:
        self.world.inner_step(tau, damping)

    def joint_positions(self) -> tuple[float, float]:
        opening, handle, _, _ = self.world.mechanism.joint_positions()
        return opening, handle

    @property
    def latched(self) -> bool:
        return bool(self.world.mechanism.latched)

    def grasp_error(self) -> float:
        return self.world.grasp_error()

    def _joint(self, which: str) -> int:
        m = self.world.mechanism
        return m.opening_joint if which == "opening" else m.handle_joint

    def joint_axis(self, which: str) -> tuple[np.ndarray, np.ndarray]:
        w, m, j = self.world, self.world.mechanism, self._joint(which)
        info = pb.getJointInfo(m.body, j, physicsClientId=w.client)
        link = pb.getLinkState(m.body, j, computeForwardKinematics=True, physicsClientId=w.client)
        rot = np.asarray(pb.getMatrixFromQuaternion(link[5])).reshape(3, 3)
        grip, _ = m.grip_pose()
        return rot @ np.asarray(info[13]), grip - np.asarray(link[4])

    def joint_is_revolute(self, which: str) -> bool:
        m = self.world.mechanism
        info = pb.getJointInfo(m.body, self._joint(which), physicsClientId=self.world.client)
        return bool(info[2] == pb.JOINT_REVOLUTE)

    def close(self) -> None:
        self.world.close()


def probe(w: World | PyBulletProbe) -> PyBulletProbe:
    """``w`` as a probe (a probe is returned as it is)."""
    return w if isinstance(w, PyBulletProbe) else PyBulletProbe(w)


def make_probe(task: TaskSpec, robot: RobotSpec) -> PyBulletProbe:
    """A fresh PyBullet world of ``task`` on ``robot`` as a probe; :class:`UnreachableError`
    where the grasp search fails."""
    try:
        return PyBulletProbe(World(task, robot=robot))
    except GraspError as exc:
        raise UnreachableError(str(exc)) from exc


def check_mechanism(
    task: TaskSpec,
    robot: RobotSpec | None = None,
    *,
    world: World | PyBulletProbe | None = None,
    only: Sequence[str] | None = None,
    stop_at_first: bool = False,
) -> MechanismReport:
    """:func:`torchdoor.rollout.task_checks.check_mechanism` on PyBullet: ``task`` held by
    ``robot`` (default: the LWR4), in a fresh world or in ``world`` (reused, not closed)."""
    return checks.check_mechanism(
        task,
        robot or load_robot(),
        make_probe,
        world=None if world is None else probe(world),
        only=only,
        stop_at_first=stop_at_first,
    )


def joint_direction(w: World | PyBulletProbe, which: str) -> np.ndarray:
    """:func:`torchdoor.rollout.task_checks.joint_direction` of a PyBullet world."""
    return checks.joint_direction(probe(w), which)


def joint_axis(w: World | PyBulletProbe, which: str) -> tuple[np.ndarray, np.ndarray]:
    """World axis (3,) of joint ``which`` and the grip's lever arm (3,) from a point on it."""
    return probe(w).joint_axis(which)


def handle_is_turned(w: World | PyBulletProbe) -> bool:
    """:func:`torchdoor.rollout.task_checks.handle_is_turned` of a PyBullet world."""
    return checks.handle_is_turned(probe(w))


def handle_wrench(w: World | PyBulletProbe, force: float, torque: float) -> np.ndarray:
    """:func:`torchdoor.rollout.task_checks.handle_wrench` of a PyBullet world."""
    return checks.handle_wrench(probe(w), force, torque)


def apply_forces(
    w: World | PyBulletProbe,
    force: Callable[[Any, float], np.ndarray],
    duration: float,
    stop_at_target: bool,
    damping: np.ndarray,
    until: Callable[[Any], bool] | None = None,
) -> Run:
    """:func:`torchdoor.rollout.task_checks.apply_forces` on a PyBullet world (``force``
    and ``until`` receive its probe)."""
    return checks.apply_forces(probe(w), force, duration, stop_at_target, damping, until)


__all__ = [
    "CHECKS",
    "TORQUE_CHECKS",
    "CheckFailure",
    "MechanismReport",
    "PyBulletProbe",
    "apply_forces",
    "check_mechanism",
    "handle_is_turned",
    "handle_wrench",
    "joint_axis",
    "joint_direction",
    "make_probe",
    "probe",
]
