"""The interface between the learner and the simulator, importable without PyBullet.

What a learner hands a simulator and gets back, and the settings both sides read:

* :class:`RolloutPlan` — the policy weights, noise and phase tables of one learning cycle,
  (K, D, M) tensors;
* :class:`RolloutResult` — the recorded signals of K roll-outs at the learning rate, (K, T, ...);
* :class:`RolloutConfig` — timing and safety limits of a roll-out; :class:`PhysicsSettings` —
  the simulator's step, solver and grasp settings;
* the fault codes ``FAULT_*`` and their names :data:`FAULT_NAMES`.

:mod:`torchdoor.training.algorithm` depends on this module, never on :mod:`torchdoor.sim`; the
simulator
(:mod:`torchdoor.rollout.episode`, :mod:`torchdoor.backends.pybullet.world`) implements
it and re-exports these names for existing imports.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
import torch
from torch import Tensor

from torchdoor.config import require

FAULT_NONE, FAULT_NONFINITE, FAULT_VELOCITY, FAULT_JOINT_LIMIT, FAULT_GRASP = 0, 1, 2, 3, 4
# a real arm's client-side safety (torchdoor.backends.franka) adds these
FAULT_WORKSPACE, FAULT_WRENCH, FAULT_REFLEX, FAULT_LATE, FAULT_CALLBACK = 5, 6, 7, 8, 9
FAULT_NAMES = {
    FAULT_NONE: "none",
    FAULT_NONFINITE: "non-finite state",
    FAULT_VELOCITY: "joint velocity over its limit",
    FAULT_JOINT_LIMIT: "joint limit reached",
    FAULT_GRASP: "grasp slipped",
    FAULT_WORKSPACE: "tool left the workspace box",
    FAULT_WRENCH: "tool wrench over its limit",
    FAULT_REFLEX: "the robot's reflex or a lost connection",
    FAULT_LATE: "control callback late",
    FAULT_CALLBACK: "control callback raised",
}


@dataclass
class RolloutPlan:
    """What one roll-out of K worlds needs from the learner (all tensors, float32, CPU).

    Attributes:
        weights: policy weights (K, D, M), D = 3 (forces) or 6 (forces and torques).
        time_noise: noise added to the learned wrench at each learning sample (K, D, T), N.
        weight_noise: noise added to the weights for the whole roll-out (K, D, M), N.
        nu_table, s_table: the importance sampler's distance -> phase functions (K, L, T).
        terminal_cost: their terminal costs (K, L), > 0 where valid.
        valid: which sampler entries hold a roll-out (K, L) bool.
        greedy: learned wrench only (no controller, no noise).
        clock: (K,) bool or None: worlds whose travelled distance nu advances by
            ``time_speed`` alone, whatever the tool does, so that the phase follows the tables
            in time (the elite replay on its own clock, ``LearnerConfig.elite_clock``).
        policy_only: (K,) bool or None: exploring worlds that run the policy and its noise
            alone, without the controller (an experiment refining a policy that already works,
            ``LearnerConfig.refine_with_controller``); ignored in a greedy plan.
    """

    weights: Tensor
    time_noise: Tensor
    weight_noise: Tensor
    nu_table: Tensor
    s_table: Tensor
    terminal_cost: Tensor
    valid: Tensor
    greedy: bool = False
    clock: Tensor | None = None
    policy_only: Tensor | None = None

    @property
    def n_worlds(self) -> int:
        return int(self.weights.shape[0])

    TENSOR_FIELDS: ClassVar[tuple[str, ...]] = (
        "weights", "time_noise", "weight_noise", "nu_table", "s_table", "terminal_cost", "valid"
    )  # fmt: skip

    def select(self, idx: slice | list[int] | Tensor) -> RolloutPlan:
        """The plan for a subset of the worlds (e.g. one worker's share)."""
        tensors = {f: getattr(self, f)[idx] for f in self.TENSOR_FIELDS}
        clock = None if self.clock is None else self.clock[idx]
        alone = None if self.policy_only is None else self.policy_only[idx]
        return RolloutPlan(**tensors, greedy=self.greedy, clock=clock, policy_only=alone)


@dataclass(frozen=True)
class RolloutConfig:
    """Timing and safety limits of a roll-out (the same for every arm: what is an arm's own,
    its joint damping and speed guard damping, lives in its robot file,
    :class:`torchdoor.robots.RobotSpec`).

    Attributes:
        episode_length: maximum roll-out duration (s).
        dt: inner loop / simulation step (s); paper: 0.002. The last joint's speed guard
            bounds it (:meth:`torchdoor.robots.RobotSpec.check_timing`).
        outer_dt: outer loop period (s); paper: 0.05.
        learn_dt: learning-signal period (s); paper: 0.1.
        joint_limit_margin: a joint closer than this to its limit ends the roll-out (rad).
        velocity_factor: a joint faster than this times its limit ends the roll-out.
        speed_guard: the inner loop damps every joint turning faster than this fraction of its
            velocity limit by the robot's ``speed_guard_damping`` on the excess speed, at every
            inner step (0 = off, the paper's inner loop (1)-(2)). Whatever drives the arm (a
            learned push, exploration noise, the controller, a mechanism's spring), a joint
            nearing its limit meets a resistance that grows with the excess instead of a
            velocity fault.
        max_grasp_error: tool-to-grip distance that counts as a torn grasp (m).
        progress: what measures how far the mechanism opened, for success and the terminal
            cost: ``mechanism`` — its own joint (a simulator's encoder); ``arm`` — the tool's
            own path alone (:mod:`torchdoor.arm_progress`: the rotation about a hinge fitted
            to it, or the distance along it), as on a real door without an encoder.
        arm_margin: with ``progress: arm``, the arm calls a mechanism open once its reading
            passes the target by this fraction (0.05: 5 % beyond): a roll-out ends at its first
            success, so its reading sits at the target, where the tool's small over-reading (the
            grasp's give, a handle's residual turn) would call a door open a few hundredths of
            a radian short of it.
    """

    episode_length: float = 6.0
    dt: float = 0.002
    outer_dt: float = 0.05
    learn_dt: float = 0.1
    joint_limit_margin: float = 0.02
    velocity_factor: float = 1.0
    max_grasp_error: float = 0.03
    speed_guard: float = 0.7
    progress: Literal["mechanism", "arm"] = "mechanism"
    arm_margin: float = 0.0

    def __post_init__(self) -> None:
        require(self.dt > 0, "dt", "must be > 0")
        require(self.episode_length > 0, "episode_length", "must be > 0")
        ratio = self.outer_dt / self.dt
        require(
            abs(ratio - round(ratio)) < 1e-6 and ratio >= 1, "outer_dt", "must be a multiple of dt"
        )
        ratio = self.learn_dt / self.outer_dt
        require(
            abs(ratio - round(ratio)) < 1e-6 and ratio >= 1,
            "learn_dt",
            "must be a multiple of outer_dt",
        )
        require(self.episode_length >= self.learn_dt, "episode_length", "must be >= learn_dt")
        ratio = self.episode_length / self.learn_dt
        require(
            abs(ratio - round(ratio)) < 1e-6,
            "episode_length",
            f"must be a multiple of learn_dt ({self.learn_dt} s)",
        )
        require(self.velocity_factor > 0, "velocity_factor", "must be > 0")
        require(0 <= self.speed_guard <= 1, "speed_guard", "must be in [0, 1]")
        require(self.max_grasp_error > 0, "max_grasp_error", "must be > 0 m")
        require(self.joint_limit_margin >= 0, "joint_limit_margin", "must be >= 0 rad")
        require(self.progress in ("mechanism", "arm"), "progress", "must be mechanism or arm")
        require(0 <= self.arm_margin < 1, "arm_margin", "must be in [0, 1)")

    def speed_guard_for(
        self, velocity_limits: np.ndarray, damping: tuple[float, ...] | np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """The inner loop's speed guard ``(onset (n,) rad/s, damping (n,) N m s/rad)`` for an
        arm with these joint velocity limits (n,) rad/s and the robot file's guard damping
        (n,) N m s/rad, as numpy arrays; None when it is off."""
        if self.speed_guard <= 0:
            return None
        onset = np.asarray(velocity_limits, dtype=float) * self.speed_guard
        return onset, np.asarray(damping, dtype=float)

    @property
    def n_learn(self) -> int:
        """Learning samples per roll-out (T)."""
        return round(self.episode_length / self.learn_dt)

    @property
    def inner_per_outer(self) -> int:
        return round(self.outer_dt / self.dt)

    @property
    def outer_per_learn(self) -> int:
        return round(self.learn_dt / self.outer_dt)


@dataclass
class RolloutResult:
    """Recorded signals of K roll-outs at the learning rate (T samples).

    Per-sample tensors are (K, T, ...); entries past ``length`` repeat the last recorded value
    (the paper's padding of prematurely finished roll-outs). Units: N, N m, m, m/s, rad, rad/s.
    ``wrench`` is what the controller commands at the tool (its joint torques J^T [F; M], part of
    which the arm's own joint damping absorbs); ``grip_wrench`` is what reaches the mechanism: the
    grasp constraint's force and torque, base frame, sampled at the end of each outer step.
    """

    wrench: Tensor  # (K, T, 6) mean applied [F; M] over each learning interval
    policy_wrench: Tensor  # (K, T, 6) its share from the policy (learned + noise)
    speed: Tensor  # (K, T) tool speed, m/s
    ang_speed: Tensor  # (K, T) tool angular speed, rad/s
    distance: Tensor  # (K, T) travelled distance nu, m
    phase: Tensor  # (K, T) auxiliary phase used at the end of each learning interval
    phase_mean: Tensor  # (K, T) mean auxiliary phase over each learning interval
    controller: Tensor  # (K, T) fraction of the interval the controller acted
    opening: Tensor  # (K, T) rad or m
    handle: Tensor  # (K, T) rad or m
    latched: Tensor  # (K, T) bool
    tool_pos: Tensor  # (K, T, 3) base frame, m
    length: Tensor  # (K,) long: samples recorded before the roll-out ended
    success: Tensor  # (K,) bool
    time_to_open: Tensor  # (K,) s (episode_length where not opened)
    max_opening: Tensor  # (K,)
    final_opening: Tensor  # (K,)
    fault: Tensor  # (K,) long fault code (FAULT_*)
    max_grasp_error: Tensor  # (K,) m
    grip_wrench: Tensor  # (K, T, 6) mean [F; M] the arm exerted on the mechanism at the grip
    # (K,) the mechanism's own largest opening (its joint; NaN where none is known), whatever
    # measured the progress above (``RolloutConfig.progress``)
    max_mechanism_opening: Tensor

    @staticmethod
    def concat(parts: list[RolloutResult]) -> RolloutResult:
        return RolloutResult(
            **{
                f: torch.cat([getattr(p, f) for p in parts], dim=0)
                for f in RolloutResult.__dataclass_fields__
            }
        )

    def select(self, idx: Tensor) -> RolloutResult:
        """The results of the worlds ``idx`` (n,), in that order."""
        return RolloutResult(
            **{f: getattr(self, f)[idx] for f in RolloutResult.__dataclass_fields__}
        )


@dataclass(frozen=True)
class PhysicsSettings:
    """PyBullet settings shared by every world (an arm's own, its armature, live in its robot
    file). The simulation step is the inner loop's, ``RolloutConfig.dt``.

    Attributes:
        solver_iterations: constraint-solver iterations per step.
        gravity: gravitational acceleration along -z (m/s^2).
        grasp_max_force: force cap of the grasp constraint, N.
        inner_loop: where the inner loop (1)-(2), the mechanism's springs and latch run:
            ``auto``, ``plugin`` or ``python``. ``auto`` — inside PyBullet (torchdoor's step
            plugin) where it loads, in Python otherwise (said once); ``plugin`` — inside
            PyBullet or an error; ``python`` — in Python. Both paths give the same roll-outs
            bit for bit; the plugin steps faster.
    """

    solver_iterations: int = 30
    gravity: float = 9.81
    grasp_max_force: float = 2000.0
    inner_loop: Literal["auto", "plugin", "python"] = "auto"

    def __post_init__(self) -> None:
        require(self.solver_iterations >= 1, "solver_iterations", "must be >= 1")
        require(self.grasp_max_force > 0, "grasp_max_force", "must be > 0 N")


__all__ = [
    "FAULT_CALLBACK",
    "FAULT_GRASP",
    "FAULT_JOINT_LIMIT",
    "FAULT_LATE",
    "FAULT_NAMES",
    "FAULT_NONE",
    "FAULT_NONFINITE",
    "FAULT_REFLEX",
    "FAULT_VELOCITY",
    "FAULT_WORKSPACE",
    "FAULT_WRENCH",
    "PhysicsSettings",
    "RolloutConfig",
    "RolloutPlan",
    "RolloutResult",
]
