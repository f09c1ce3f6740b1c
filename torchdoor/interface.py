"""The interface between the learner and the simulator, importable without PyBullet.

What a learner hands a simulator and gets back, and the settings both sides read:

* :class:`RolloutPlan` — the policy weights, noise and phase tables of one learning cycle,
  (K, D, M) tensors;
* :class:`RolloutResult` — the recorded signals of K roll-outs at the learning rate, (K, T, ...);
* :class:`RolloutConfig` — timing and safety limits of a roll-out; :class:`PhysicsSettings` —
  the simulator's step, solver and grasp settings;
* the fault codes ``FAULT_*`` and their names :data:`FAULT_NAMES`.

:mod:`torchdoor.learner` depends on this module, never on :mod:`torchdoor.sim`; the simulator
(:mod:`torchdoor.sim.rollout`, :mod:`torchdoor.sim.world`) implements it and re-exports these
names for existing imports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import torch
from torch import Tensor

from torchdoor.config import require

FLANGE_INERTIA = 8.8e-5  # kg m^2: the URDF's last link (a 0.11 kg flange) about its axis
FAULT_NONE, FAULT_NONFINITE, FAULT_VELOCITY, FAULT_JOINT_LIMIT, FAULT_GRASP = 0, 1, 2, 3, 4
FAULT_NAMES = {
    FAULT_NONE: "none",
    FAULT_NONFINITE: "non-finite state",
    FAULT_VELOCITY: "joint velocity over its limit",
    FAULT_JOINT_LIMIT: "joint limit reached",
    FAULT_GRASP: "grasp slipped",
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
        return RolloutPlan(**tensors, greedy=self.greedy, clock=clock)


@dataclass(frozen=True)
class RolloutConfig:
    """Timing and safety limits of a roll-out.

    Attributes:
        episode_length: maximum roll-out duration (s).
        dt: inner loop / simulation step (s); paper: 0.002. The last joint's speed guard
            bounds it (see ``speed_guard_damping``): 0.0025 with 1.5 there is the measured
            faster candidate (README: departures).
        outer_dt: outer loop period (s); paper: 0.05.
        learn_dt: learning-signal period (s); paper: 0.1.
        joint_damping: inner-loop damping D per joint (N m s/rad).
        torque_joint_damping: D in tasks that learn torques, whose wrist carries
            ``PhysicsSettings.wrist_armature``: the last joint is damped like the others, so
            that a tool torque M turns it at most at about M / D (see :meth:`damping_for`).
        joint_limit_margin: a joint closer than this to its limit ends the roll-out (rad).
        velocity_factor: a joint faster than this times its limit ends the roll-out.
        speed_guard: the inner loop damps every joint turning faster than this fraction of its
            velocity limit by ``speed_guard_damping`` on the excess speed, at every inner step
            (0 = off, the paper's inner loop (1)-(2)). Whatever drives the arm (a learned push,
            exploration noise, the controller, a mechanism's spring), a joint nearing its limit
            meets a resistance that grows with the excess instead of a velocity fault.
        speed_guard_damping: the guard's damping per joint (N m s/rad): 5 x ``joint_damping``
            on joints 1-6 and 2.0 on the last joint, which carries
            ``PhysicsSettings.wrist_armature`` (``wrist_armature_everywhere``): 2.0 removes the
            room door's velocity faults. The guard is an explicit, switched damping: it settles
            only while the last joint's total damping (guard + D, up to 0.5 in torque tasks)
            stays below I / dt (2.54 N m s/rad at 2 ms, 2.04 at 2.5 ms; at 2.5 ms 2.0 chattered
            between 0.69 and 0.83 of the limit), and a value past it is refused. The bare
            flange (``wrist_armature_everywhere: false``) makes explicit damping stable only
            below 2 I / dt with its 8.8e-5 kg m^2 (0.088 N m s/rad at 2 ms): then the last
            value must stay below that (0: unguarded, the previous default). A free wrist
            joint 6 driven by 2 N m settles at 0.93 of its limit with 1.5 and oscillates with
            6; the armature-loaded last joint driven by 0.5 N m settles at 0.76 of its limit
            with 2.0.
        max_grasp_error: tool-to-grip distance that counts as a torn grasp (m).
    """

    episode_length: float = 6.0
    dt: float = 0.002
    outer_dt: float = 0.05
    learn_dt: float = 0.1
    joint_damping: tuple[float, ...] = (2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.04)
    torque_joint_damping: tuple[float, ...] = (2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.5)
    joint_limit_margin: float = 0.02
    velocity_factor: float = 1.0
    max_grasp_error: float = 0.03
    speed_guard: float = 0.7
    speed_guard_damping: tuple[float, ...] = (10.0, 10.0, 5.0, 5.0, 2.5, 1.5, 2.0)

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
        require(len(self.speed_guard_damping) == 7, "speed_guard_damping", "needs 7 values")
        require(
            all(0 <= d < math.inf for d in self.speed_guard_damping),
            "speed_guard_damping",
            "must be finite and >= 0",
        )
        require(self.max_grasp_error > 0, "max_grasp_error", "must be > 0 m")
        require(self.joint_limit_margin >= 0, "joint_limit_margin", "must be >= 0 rad")
        require(len(self.joint_damping) == 7, "joint_damping", "needs 7 values")
        require(
            all(0 <= d < math.inf for d in self.joint_damping),
            "joint_damping",
            "must be finite and >= 0",
        )
        require(len(self.torque_joint_damping) == 7, "torque_joint_damping", "needs 7 values")
        require(
            all(0 <= d < math.inf for d in self.torque_joint_damping),
            "torque_joint_damping",
            "must be finite and >= 0",
        )

    def damping_for(self, learn_torques: bool) -> tuple[float, ...]:
        """Inner-loop damping D (7,) N m s/rad of a task that does / does not learn torques."""
        return self.torque_joint_damping if learn_torques else self.joint_damping

    def speed_guard_for(self, velocity_limits: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The inner loop's speed guard ``(onset (7,) rad/s, damping (7,) N m s/rad)`` for an
        arm with these joint velocity limits (rad/s), as numpy arrays; None when it is off."""
        if self.speed_guard <= 0:
            return None
        onset = np.asarray(velocity_limits, dtype=float) * self.speed_guard
        return onset, np.asarray(self.speed_guard_damping, dtype=float)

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
    """PyBullet settings shared by every world.

    The simulation step is the inner loop's, ``RolloutConfig.dt``.

    Attributes:
        solver_iterations: constraint-solver iterations per step.
        gravity: m/s^2 along -z.
        grasp_max_force: force cap of the grasp constraint, N.
        wrist_armature: reflected motor inertia (kg m^2) added to the last joint about its axis
            in worlds of tasks that learn torques (``learn_torques``), and in every world with
            ``wrist_armature_everywhere``. The URDF's last link is a 0.11 kg flange
            (8.8e-5 kg m^2 about its axis): with it, inner-loop damping above 2 I / dt
            (0.088 N m s/rad at 2 ms) is unstable, and 0.3 N m spins the wrist to its speed
            limit within milliseconds (a lever pushed hard by the exploration noise spun it
            through the grasp: the room door's velocity faults). A real LWR4 wrist carries a geared
            motor whose reflected inertia is orders of magnitude larger; 0.005 kg m^2 is a
            conservative share of it, and with it the wrist can be damped (up to
            2 I / dt ~ 5 N m s/rad at 2 ms) like the other joints.
        wrist_armature_everywhere: the armature in force-only tasks too (the default); with the
            last joint's speed guard (``rollout.speed_guard_damping`` 2.0 on joint 7) the room
            door's velocity faults go to 0 (README: the fault-free wrist). Off: force-only tasks
            keep the URDF's bare flange (and the last joint must go unguarded).
    """

    solver_iterations: int = 30
    gravity: float = 9.81
    grasp_max_force: float = 2000.0
    wrist_armature: float = 0.005
    wrist_armature_everywhere: bool = True

    def __post_init__(self) -> None:
        require(self.solver_iterations >= 1, "solver_iterations", "must be >= 1")
        require(self.grasp_max_force > 0, "grasp_max_force", "must be > 0 N")
        require(self.wrist_armature >= 0, "wrist_armature", "must be >= 0 kg m^2")


__all__ = [
    "FAULT_GRASP",
    "FAULT_JOINT_LIMIT",
    "FAULT_NAMES",
    "FAULT_NONE",
    "FAULT_NONFINITE",
    "FAULT_VELOCITY",
    "FLANGE_INERTIA",
    "PhysicsSettings",
    "RolloutConfig",
    "RolloutPlan",
    "RolloutResult",
]
