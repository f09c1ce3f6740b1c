"""The interface any world implements: what the outer step needs from an engine or a real arm.

A backend (PyBullet, MuJoCo, a Franka over libfranka) provides, for K worlds of one task:

* :class:`Worlds` — reset to the grasped, latched start; apply an inner-loop law for one outer
  step to some of the worlds and report the :class:`StepState` after it; its arm's limits; close.
* :class:`Backend` — the factory a command asks for by name (``--backend``): the simulator that
  runs a learner's plans (in worker processes where that helps), the mechanism checks, and the
  check that the arm reaches the task's handle at all.

The inner-loop law is affine in the arm's state
(:func:`torchdoor.rollout.outer_step.inner_loop_law`):
``tau = clip(bias + gain [q; qdot] + g(q) - guard)``, held for the outer period, so a backend
evaluates it at its own inner rate (a physics step, a 1 kHz torque callback) without calling
back into Python. Everything here is numpy (float64) or torch; nothing imports an engine.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from torchdoor.controller import ControllerConfig
from torchdoor.interface import PhysicsSettings, RolloutConfig, RolloutPlan, RolloutResult
from torchdoor.robots import RobotSpec, load_robot
from torchdoor.rollout.agent import PolicyConfig
from torchdoor.tasks.schema import TaskSpec


@dataclass(frozen=True)
class SimSetup:
    """Everything a backend needs to build its worlds and run roll-outs (picklable: it crosses
    into worker processes). ``robot``: the arm (default: the LWR4's robot file)."""

    task: TaskSpec
    physics: PhysicsSettings
    rollout: RolloutConfig
    controller: ControllerConfig
    policy: PolicyConfig
    robot: RobotSpec = field(default_factory=load_robot)


@dataclass(frozen=True)
class ArmLimits:
    """The limits of an arm of n joints as the worlds enforce them (numpy, (n,) each).

    Attributes:
        lower, upper: joint position limits (rad; m for a prismatic joint).
        velocity: joint speed limits (rad/s).
        torque: joint torque limits (N m): the inner loop clips every command to them.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray


@dataclass
class StepState:
    """The state of w worlds after an outer step (numpy float64 unless stated).

    Attributes:
        q: joint positions (w, n) rad. qd: joint speeds (w, n) rad/s.
        tool: the tool point (w, 3) m, world frame.
        grasp_error: tool-to-grip distance (w,) m (grasp slip; 0 where a world cannot tell).
        grip_wrench: the wrench [F; M] the arm exerted on the mechanism through the grasp
            (w, 6) N and N m, base frame; zeros where a world does not measure it.
        opening, handle: the mechanism's coordinates (w,) rad or m, where the world knows them
            (a simulator); NaN where it does not (a real door has no encoder).
        latched: whether the latch holds (w,) bool (False where unknown).
        fault: the faults the world itself raised during the step (w,) ``FAULT_*`` codes (a
            real arm's client-side safety, a reflex, a lost connection), or None where it
            raises none; the outer step's own tests apply as well.
    """

    q: np.ndarray
    qd: np.ndarray
    tool: np.ndarray
    grasp_error: np.ndarray
    grip_wrench: np.ndarray
    opening: np.ndarray
    handle: np.ndarray
    latched: np.ndarray
    fault: np.ndarray | None = None


class Worlds(Protocol):
    """K worlds of one task and arm, stepped together
    (:func:`torchdoor.rollout.episode.run_rollouts`).

    Attributes:
        n_worlds: K. task: the mechanism. robot: the arm's robot file.
        limits: the arm's :class:`ArmLimits`.
        q_grasp: the grasp configuration of each world (K, n) rad, the null-space posture target.

    Optional: a world whose engine computes the tools' poses and Jacobians anyway may offer
    ``tool_kinematics() -> (pos (K, 3) m, quat (K, 4) wxyz, J (K, 6, n))``, float32 torch
    tensors in the base frame at the state of the last reset or step (as
    :meth:`torchdoor.kinematics.ArmKinematics.forward_and_jacobian` returns them);
    :func:`~torchdoor.rollout.episode.run_rollouts` then skips its own forward kinematics
    (MuJoCo's worlds do).
    """

    n_worlds: int
    task: TaskSpec
    robot: RobotSpec
    limits: ArmLimits
    q_grasp: np.ndarray

    def reset(self) -> tuple[np.ndarray, np.ndarray]:
        """Every world to the grasped, latched start; the arms' ``(q, qd)`` (K, n) there."""
        ...

    def step(
        self,
        rows: np.ndarray,
        bias: np.ndarray,
        gain: np.ndarray,
        n_steps: int,
        guard: tuple[np.ndarray, np.ndarray] | None,
    ) -> StepState:
        """Run the worlds ``rows`` (w,) for ``n_steps`` inner steps under the affine law
        ``bias`` (w, n) N m, ``gain`` (w, n, 2n), the speed guard ``(onset, damping)`` (n,) each
        or None; their state after it."""
        ...

    def first(self, m: int) -> Worlds:
        """The first ``m`` worlds as a :class:`Worlds` of their own (sharing their state)."""
        ...

    def close(self) -> None: ...


class Simulator(Protocol):
    """Runs one roll-out per row of a plan (E rows, or fewer for a replay of some experiments)
    and returns the results in the plan's order: what the learner talks to."""

    def run(self, plan: RolloutPlan) -> RolloutResult: ...


class Backend(Protocol):
    """An engine (or a real arm) that commands find by name (:func:`torchdoor.backends.get`).

    Attributes:
        name: the name ``--backend`` takes.
        factory: ``factory(setup, K)`` builds K :class:`Worlds` of a setup (a module-level
            function: worker processes receive it pickled).
    """

    name: str
    factory: Any

    def simulator(self, setup: SimSetup, n_worlds: int, n_workers: int) -> Any:
        """A :class:`Simulator` of ``n_worlds`` worlds on ``n_workers`` processes (0: this one);
        it has ``run(plan)``, ``load(setup)`` and ``close()``."""
        ...

    def worlds(self, setup: SimSetup, n_worlds: int) -> Worlds:
        """``n_worlds`` worlds of ``setup`` in this process (a replay, the gymnasium env)."""
        ...

    def check_reach(self, setup: SimSetup) -> None:
        """Raise a :class:`torchdoor.config.ConfigError`-like error, in one clear line, where the
        arm cannot grasp the task's handle."""
        ...

    def check_mechanism(self, task: TaskSpec, robot: RobotSpec | None, **kwargs: Any) -> Any:
        """The mechanism checks of ``task`` on ``robot`` (a report with ``passed``)."""
        ...


__all__ = ["ArmLimits", "Backend", "SimSetup", "Simulator", "StepState", "Worlds"]
