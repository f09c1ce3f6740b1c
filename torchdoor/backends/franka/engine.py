"""A Franka over libfranka's protocol as a :class:`torchdoor.rollout.protocol.Backend`.

``--backend franka --host ADDRESS``: one real arm (or its twin, ``python -m torchdoor.twin``),
so one world; the roll-outs of a learning cycle run one after another
(:class:`SequentialSimulator`), each from a reset without a person (the arm returns along the
last roll-out's path). The learner, the agent and the outer step are the simulators' code;
progress is measured by the arm alone (``rollout.progress: arm``): a real door has no encoder.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from torchdoor.config import ConfigError
from torchdoor.interface import RolloutPlan, RolloutResult
from torchdoor.robots import RobotSpec
from torchdoor.rollout.episode import run_rollouts
from torchdoor.rollout.protocol import SimSetup
from torchdoor.tasks.schema import TaskSpec

ROBOTS = ("fr3",)
"""The arms libfranka 0.21 (franky-control 2) speaks to; a Panda needs libfranka 0.9.x."""

ARM_MARGIN = 0.15
"""``rollout.arm_margin`` on a real arm: the arm calls a mechanism open 15 % past its target.
Chosen on the seven shipped tasks at seeds 0-4 (LWR4, MuJoCo, 20 x 20: on every task the arm's
call and the mechanism's joint agree on at least 99.0 % of the roll-outs, 99.65 % of 28,000);
seeds 5-9: 99.56 %, six tasks at 99.5 % or more, the door 98.3 % (the arm-only estimator's blind
spot, which no margin moves: docs/method.md)."""


def arm_overrides(overrides: list[str]) -> list[str]:
    """``overrides`` (``KEY=VALUE`` settings) with what a run on a real arm needs where they do
    not say otherwise: progress measured by the arm alone (a real door has no encoder), with
    :data:`ARM_MARGIN`."""
    out = list(overrides)
    if not any(o.startswith("rollout.progress=") for o in out):
        out.append("rollout.progress=arm")
    if not any(o.startswith("rollout.arm_margin=") for o in out):
        out.append(f"rollout.arm_margin={ARM_MARGIN}")
    return out


class SequentialSimulator:
    """The learner's simulator on one arm: the rows of a plan one after another, each a
    roll-out from a reset (:class:`~torchdoor.backends.franka.world.FrankaWorlds`)."""

    n_workers = 0

    def __init__(self, setup: SimSetup, options: Any) -> None:
        from torchdoor.backends.franka.world import FrankaWorlds

        self.setup = setup
        self.worlds = FrankaWorlds(setup, options)
        self.kin = self.worlds.kin

    def run(self, plan: RolloutPlan) -> RolloutResult:
        s = self.setup
        parts = [
            run_rollouts(self.worlds, self.kin, plan.select([i]), s.rollout, s.controller, s.policy)
            for i in range(plan.n_worlds)
        ]
        return RolloutResult.concat(parts)

    def load(self, setup: SimSetup) -> None:
        if setup != self.setup:
            raise ConfigError("a real arm runs one task per connection: start a new run")

    def close(self) -> None:
        self.worlds.close()


class FrankaBackend:
    """A Franka FR3 at ``host`` (:class:`~torchdoor.backends.franka.world.FrankaOptions`).

    Args:
        host: the robot's or the twin's address (required). folder: the run folder (the grasp
            is kept there). grasp: a grasp file. Other keywords: :class:`FrankaOptions` fields.
    """

    name = "franka"
    factory = None  # no worker processes: one arm

    def __init__(
        self,
        host: str | None = None,
        folder: Path | None = None,
        grasp: Path | None = None,
        **options: Any,
    ) -> None:
        self.host, self.folder, self.grasp, self.extra = host, folder, grasp, options

    def options(self) -> Any:
        from torchdoor.backends.franka.world import FrankaOptions

        if not self.host:
            raise ConfigError("the franka backend needs the robot's address: --host ADDRESS")
        known = {f.name for f in dataclasses.fields(FrankaOptions)}
        wrong = sorted(set(self.extra) - known)
        if wrong:
            raise ConfigError(f"unknown franka option(s) {wrong}; known: {sorted(known)}")
        return FrankaOptions(host=self.host, folder=self.folder, grasp=self.grasp, **self.extra)

    def check_reach(self, setup: SimSetup) -> None:
        """The arm must be one libfranka speaks to, and progress measured by the arm."""
        if setup.robot.name not in ROBOTS:
            raise ConfigError(
                f"the franka backend drives an FR3 (--robot fr3), not the {setup.robot.name}"
            )
        if setup.rollout.progress != "arm":
            raise ConfigError(
                "a real arm has no encoder on the mechanism: --set rollout.progress=arm"
            )
        self.options()

    def simulator(self, setup: SimSetup, n_worlds: int, n_workers: int) -> SequentialSimulator:
        self.check_reach(setup)
        return SequentialSimulator(setup, self.options())

    def worlds(self, setup: SimSetup, n_worlds: int) -> Any:
        from torchdoor.backends.franka.world import FrankaWorlds

        if n_worlds != 1:
            raise ConfigError(f"a real arm is one world, not {n_worlds}")
        self.check_reach(setup)
        return FrankaWorlds(setup, self.options())

    def check_mechanism(self, task: TaskSpec, robot: RobotSpec | None, **kwargs: Any) -> Any:
        raise ConfigError(
            "the mechanism checks run in a simulator: --backend pybullet or "
            "mujoco (a real door's mechanism is unknown)"
        )


__all__ = ["ROBOTS", "FrankaBackend", "SequentialSimulator"]
