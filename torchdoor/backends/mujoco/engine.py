"""MuJoCo as a :class:`torchdoor.rollout.protocol.Backend`: the task files compiled to MJCF
(:mod:`~torchdoor.backends.mujoco.scene`), K worlds per process
(:class:`~torchdoor.backends.mujoco.world.MuJoCoWorlds`), in this process or in worker processes."""

from __future__ import annotations

from typing import Any

from torchdoor.backends.mujoco.world import MuJoCoWorlds, grasp_and_limits
from torchdoor.robots import RobotSpec
from torchdoor.rollout.protocol import SimSetup
from torchdoor.tasks.schema import TaskSpec


def make_worlds(setup: SimSetup, n_worlds: int) -> MuJoCoWorlds:
    """``n_worlds`` MuJoCo worlds of ``setup`` (what a worker process builds)."""
    return MuJoCoWorlds(setup.task, setup.robot, setup.physics, setup.rollout.dt, n_worlds)


class MuJoCoBackend:
    """MuJoCo worlds (``pip install mujoco``) in ``n_workers`` processes."""

    name = "mujoco"
    factory = staticmethod(make_worlds)  # K worlds of a setup, pickled into worker processes

    def simulator(self, setup: SimSetup, n_worlds: int, n_workers: int) -> Any:
        from torchdoor.backends.workers import BatchedSimulator

        return BatchedSimulator(setup, n_worlds, n_workers=n_workers, worlds=self.factory)

    def worlds(self, setup: SimSetup, n_worlds: int) -> MuJoCoWorlds:
        return make_worlds(setup, n_worlds)

    def check_reach(self, setup: SimSetup) -> None:
        grasp_and_limits(setup.task, setup.robot, setup.physics, setup.rollout.dt)

    def check_mechanism(self, task: TaskSpec, robot: RobotSpec | None, **kwargs: Any) -> Any:
        from torchdoor.backends.mujoco.probe import check_mechanism

        return check_mechanism(task, robot, **kwargs)


__all__ = ["MuJoCoBackend", "make_worlds"]
