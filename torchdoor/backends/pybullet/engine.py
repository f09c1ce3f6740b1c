"""PyBullet as a :class:`torchdoor.rollout.protocol.Backend`: batched worker processes of
:class:`~torchdoor.backends.pybullet.world.World` s, the mechanism checks, the reach check."""

from __future__ import annotations

from typing import Any

from torchdoor.backends.pybullet.batch import WorldBatch
from torchdoor.backends.pybullet.feasibility import check_mechanism
from torchdoor.backends.pybullet.world import World
from torchdoor.backends.workers import BatchedSimulator, pybullet_worlds
from torchdoor.robots import RobotSpec
from torchdoor.rollout.protocol import SimSetup
from torchdoor.tasks.schema import TaskSpec


class PyBulletBackend:
    """PyBullet worlds (each its own ``DIRECT`` client, the inner loop in the step plugin where
    it loads) in ``n_workers`` processes."""

    name = "pybullet"
    factory = staticmethod(pybullet_worlds)  # K worlds of a setup, pickled into worker processes

    def simulator(self, setup: SimSetup, n_worlds: int, n_workers: int) -> BatchedSimulator:
        return BatchedSimulator(setup, n_worlds, n_workers=n_workers)

    def worlds(self, setup: SimSetup, n_worlds: int) -> WorldBatch:
        return WorldBatch(
            [
                World(setup.task, setup.physics, dt=setup.rollout.dt, robot=setup.robot)
                for _ in range(n_worlds)
            ]
        )

    def check_reach(self, setup: SimSetup) -> None:
        """Builds one world: :class:`~torchdoor.backends.pybullet.world.GraspError` where the arm
        cannot grasp the handle."""
        World(setup.task, setup.physics, dt=setup.rollout.dt, robot=setup.robot).close()

    def check_mechanism(self, task: TaskSpec, robot: RobotSpec | None, **kwargs: Any) -> Any:
        return check_mechanism(task, robot, **kwargs)


__all__ = ["PyBulletBackend"]
