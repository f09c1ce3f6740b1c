"""The mechanism checks on MuJoCo: one :class:`~torchdoor.backends.mujoco.world.MuJoCoWorlds`
world as a :class:`~torchdoor.rollout.task_checks.ProbeWorld`.

The checks (:mod:`torchdoor.rollout.task_checks`) are the same as on PyBullet; MuJoCo
answers them with its own tool Jacobian (``mj_jacBody`` at the tool body), its joint axes
(``xaxis``, ``xanchor``), and the world's inner step: the affine law of
:func:`~torchdoor.rollout.outer_step.inner_loop_law` with the torque ``tau`` and the damping,
gravity compensated and clipped at the torque limits by the motors, the latch and the springs as
torchdoor's rules — what a MuJoCo roll-out runs.
"""

from __future__ import annotations

import mujoco
import numpy as np

from torchdoor.backends.mujoco.world import MuJoCoWorlds, grasp_search
from torchdoor.backends.pybullet.world import GraspError
from torchdoor.interface import PhysicsSettings, RolloutConfig
from torchdoor.robots import RobotSpec, load_robot
from torchdoor.rollout import task_checks as checks
from torchdoor.rollout.outer_step import inner_loop_law
from torchdoor.rollout.task_checks import MechanismReport, UnreachableError
from torchdoor.tasks.schema import TaskSpec


class MuJoCoProbe:
    """One MuJoCo world of ``task`` on ``robot`` for the checks (the grasp configuration and
    limits as its roll-outs have them).

    Args:
        task, robot: the files. physics: gravity, solver; dt: the inner step (s).
    """

    def __init__(
        self,
        task: TaskSpec,
        robot: RobotSpec,
        physics: PhysicsSettings | None = None,
        dt: float = RolloutConfig.dt,
    ) -> None:
        physics = physics or PhysicsSettings()
        try:
            self.worlds = MuJoCoWorlds(task, robot, physics, dt, 1)
        except GraspError as exc:
            raise UnreachableError(str(exc)) from exc
        w = self.worlds
        self.task, self.robot_spec, self.dt = task, robot, dt
        self.q_grasp = w.q_grasp[0]
        self.lower, self.upper = w.limits.lower, w.limits.upper
        self.velocity_limits = w.limits.velocity
        self.grasp_quality = grasp_search(task, robot, physics, dt)[2]  # the same grasp
        self._n = len(w.ix.arm_q)

    def reset(self, latched: bool = True) -> None:
        self.worlds.set_latch_enabled(latched)
        self.worlds.reset()

    def _row(self) -> dict[str, np.ndarray]:
        return self.worlds.readout(0)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        r = self._row()
        return r["q"].copy(), r["qd"].copy()

    def tool_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        J = self._row()["jacobian"].reshape(6, self._n)
        return J[:3].copy(), J[3:].copy()

    def inner_step(self, tau: np.ndarray, damping: np.ndarray) -> None:
        bias, gain = inner_loop_law(np.asarray(tau, dtype=float)[None], damping)
        self.worlds.step(np.zeros(1, dtype=int), bias, gain, 1, None)

    def joint_positions(self) -> tuple[float, float]:
        r = self._row()
        return float(r["opening"][0]), float(r["handle"][0])

    @property
    def latched(self) -> bool:
        return bool(self.worlds.latched[0])

    def grasp_error(self) -> float:
        r = self._row()
        return float(np.linalg.norm(r["tool"] - r["grip"]))

    def _joint(self, which: str) -> int:
        ix = self.worlds.ix
        return ix.opening_joint if which == "opening" else ix.handle_joint

    def joint_axis(self, which: str) -> tuple[np.ndarray, np.ndarray]:
        d, j = self.worlds.datas[0], self._joint(which)  # poses of the last readout
        return d.xaxis[j].copy(), self._row()["grip"] - d.xanchor[j]

    def joint_is_revolute(self, which: str) -> bool:
        jtype = self.worlds.models[0].jnt_type[self._joint(which)]
        return bool(jtype == mujoco.mjtJoint.mjJNT_HINGE)

    def close(self) -> None:
        self.worlds.close()


def make_probe(task: TaskSpec, robot: RobotSpec) -> MuJoCoProbe:
    """A fresh MuJoCo probe of ``task`` on ``robot`` (:class:`UnreachableError` where the arm
    cannot grasp it)."""
    return MuJoCoProbe(task, robot)


def check_mechanism(
    task: TaskSpec,
    robot: RobotSpec | None = None,
    *,
    world: MuJoCoProbe | None = None,
    only: list[str] | None = None,
    stop_at_first: bool = False,
) -> MechanismReport:
    """:func:`torchdoor.rollout.task_checks.check_mechanism` on MuJoCo."""
    return checks.check_mechanism(
        task,
        robot or load_robot(),
        make_probe,
        world=world,
        only=only,
        stop_at_first=stop_at_first,
    )


__all__ = ["MuJoCoProbe", "check_mechanism", "make_probe"]
