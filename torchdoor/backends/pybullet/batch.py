"""K PyBullet worlds as one :class:`~torchdoor.rollout.protocol.Worlds` for the outer step.

:class:`WorldBatch` resets its :class:`~torchdoor.backends.pybullet.world.World` s, steps the rows
it is given with :func:`~torchdoor.backends.pybullet.world.step_worlds` (the step plugin's inner
loop where it loads, the Python loop otherwise) and reads their state after the step by the
names of :data:`~torchdoor.backends.pybullet.layout.AFTER_STEP`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from torchdoor.backends.pybullet.layout import AFTER_STEP
from torchdoor.backends.pybullet.world import World, step_worlds
from torchdoor.robots import RobotSpec
from torchdoor.rollout.protocol import ArmLimits, StepState
from torchdoor.tasks.schema import TaskSpec


class WorldBatch:
    """K worlds of one task and arm (each its own PyBullet client), stepped together.

    Args:
        worlds: the K worlds (built by the caller, who closes them or calls :meth:`close`).
    """

    def __init__(self, worlds: Sequence[World]) -> None:
        if not worlds:
            raise ValueError("a WorldBatch needs at least one world")
        self.members = list(worlds)
        first = self.members[0]
        self.n_worlds = len(self.members)
        self.task: TaskSpec = first.task
        self.robot: RobotSpec = first.robot_spec
        r = first.robot
        self.limits = ArmLimits(r.lower, r.upper, r.velocity_limits, r.torque_limits)
        self._after = AFTER_STEP.slices(r.N_JOINTS)

    @property
    def q_grasp(self) -> np.ndarray:
        """The worlds' grasp configurations (K, n) rad."""
        return np.stack([w.q_grasp for w in self.members])

    def reset(self) -> tuple[np.ndarray, np.ndarray]:
        n = self.members[0].robot.N_JOINTS
        q, qd = np.zeros((self.n_worlds, n)), np.zeros((self.n_worlds, n))
        for w in self.members:
            w.reset()
        for i, w in enumerate(self.members):
            q[i], qd[i] = w.joint_state()
        return q, qd

    def step(
        self,
        rows: np.ndarray,
        bias: np.ndarray,
        gain: np.ndarray,
        n_steps: int,
        guard: tuple[np.ndarray, np.ndarray] | None,
    ) -> StepState:
        run = [self.members[i] for i in rows]
        step_worlds(run, n_steps, bias, gain, guard)
        return self.state(run)

    def state(self, worlds: Sequence[World]) -> StepState:
        """The :class:`StepState` of ``worlds`` now (their :meth:`World.after_step` rows)."""
        after = np.array([w.after_step() for w in worlds])
        at = self._after
        tool = after[:, at["tool"]]
        return StepState(
            q=after[:, at["q"]],
            qd=after[:, at["qd"]],
            tool=tool,
            grasp_error=np.linalg.norm(tool - after[:, at["grip"]], axis=1),
            grip_wrench=after[:, at["grip_wrench"]],
            opening=after[:, at["opening"]][:, 0],
            handle=after[:, at["handle"]][:, 0],
            latched=after[:, at["latched"]][:, 0] != 0.0,
        )

    def first(self, m: int) -> WorldBatch:
        """The first ``m`` worlds (the same :class:`World` objects)."""
        return self if m == self.n_worlds else WorldBatch(self.members[:m])

    def close(self) -> None:
        for w in self.members:
            w.close()


__all__ = ["WorldBatch"]
