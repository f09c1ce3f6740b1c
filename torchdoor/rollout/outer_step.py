"""One outer step, written once for every backend and the gymnasium env.

:class:`OuterStep` takes the tool wrench [F; M] (K, 6) an agent (or an RL policy) chose and the
arms' Jacobians, maps it to joint torques with the Jacobian transpose and folds in the null-space
pose keeping of (12) as the affine inner-loop law of (1)-(2) (:func:`inner_loop_law`); a
backend's :class:`~torchdoor.rollout.protocol.Worlds` runs that law for ``outer_dt / dt`` inner
steps; the step then tests every world for faults (:func:`fault_codes`) and success (the
opening reached the task's target). The arithmetic is the same whichever backend steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from torchdoor.controller import ControllerConfig, joint_torque, limit_torque
from torchdoor.interface import (
    FAULT_GRASP,
    FAULT_JOINT_LIMIT,
    FAULT_NONE,
    FAULT_NONFINITE,
    FAULT_VELOCITY,
    RolloutConfig,
)
from torchdoor.kinematics import nullspace_projector
from torchdoor.rollout.protocol import ArmLimits, StepState, Worlds

SAFE_SPEED_FRACTION = 0.9  # of each joint's speed limit


def safe_torque(damping: np.ndarray, velocity_limits: np.ndarray) -> float:
    """Largest tool torque (N m) that cannot drive any joint past ``0.9`` of its speed limit.

    A tool torque M reaches joint j as ``(J_w^T M)_j``, at most ``|M|`` (a revolute joint's
    angular Jacobian column is a unit axis), and a damped joint pushed by a constant torque
    settles at ``tau_j / D_j`` (the armature-loaded wrist settles within ~10 ms). So
    ``|M| <= 0.9 min_j D_j qdot_max,j`` keeps every joint below 0.9 of its limit whatever the
    direction: exploration alone never trips the velocity fault.

    Args:
        damping: inner-loop damping D (n,) N m s/rad.
        velocity_limits: joint speed limits (n,) rad/s.
    """
    return float(SAFE_SPEED_FRACTION * np.min(np.asarray(damping) * np.asarray(velocity_limits)))


def fault_codes(
    q: np.ndarray,
    qd: np.ndarray,
    opening: np.ndarray,
    grasp_error: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    velocity_limit: np.ndarray,
    max_grasp_error: float,
) -> np.ndarray:
    """Fault code (w,) of w worlds after a step: the first that applies, in the order
    non-finite state, joint speed, joint limit, grasp slip (``FAULT_NONE`` if none).

    Args:
        q: joint positions (w, n) rad of w worlds; qd: joint speeds (w, n) rad/s.
        opening: mechanism opening (w,) rad or m (a NaN is a non-finite state).
        grasp_error: tool-to-grip distance (w,) m.
        lower, upper: joint limits with the roll-out's margin (n,) rad.
        velocity_limit: joint speed limits (n,) rad/s. max_grasp_error: m.
    """
    finite = np.isfinite(q).all(1) & np.isfinite(qd).all(1) & np.isfinite(opening)
    with np.errstate(invalid="ignore"):  # NaN compares false: the first test catches it
        code = np.where(grasp_error > max_grasp_error, FAULT_GRASP, FAULT_NONE)
        code = np.where(((q < lower) | (q > upper)).any(1), FAULT_JOINT_LIMIT, code)
        code = np.where((np.abs(qd) > velocity_limit).any(1), FAULT_VELOCITY, code)
        return np.where(finite, code, FAULT_NONFINITE)


def inner_loop_law(
    tau_c: np.ndarray,
    damping: np.ndarray,
    posture: tuple[np.ndarray, np.ndarray, float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The inner loop (1)-(2) with null-space pose keeping (12) as an affine law in (q, qdot).

    With ``q_d = q`` the stiffness term of (1) vanishes and the commanded torque of world k is

        tau_k = tau_c,k - D qdot + N_k^T (stiffness (q_pref,k - q) - damping_n qdot) + g(q)
              = bias_k + gain_k [q; qdot] + g(q),

    with ``bias_k = tau_c,k + stiffness N_k^T q_pref,k`` and
    ``gain_k = [-stiffness N_k^T | -damping_n N_k^T - diag(D)]``: everything that is constant
    over an outer period is folded once, so each inner step is one batched product.

    Args:
        tau_c: outer-loop joint torques (K, n) N m, held for the outer period.
        damping: joint damping D (n,) N m s/rad.
        posture: ``(N^T (K, n, n), q_pref (K, n) rad, stiffness N m/rad, damping N m s/rad)``
            with the projectors held from the outer loop, or ``None``.

    Returns:
        ``bias`` (K, n) N m and ``gain`` (K, n, 2n) (N m/rad | N m s/rad).
    """
    K, n = tau_c.shape
    gain = np.zeros((K, n, 2 * n))
    gain[:, np.arange(n), n + np.arange(n)] = -np.asarray(damping, dtype=float)
    bias = np.array(tau_c, dtype=float)
    if posture is not None:
        nt, q_pref, k, d = posture
        bias += k * np.einsum("kij,kj->ki", nt, q_pref)
        gain[:, :, :n] -= k * nt
        gain[:, :, n:] -= d * nt
    return bias, gain


@dataclass
class StepOutcome:
    """What one outer step of the worlds ``rows`` (w,) gave.

    Attributes:
        rows: the worlds stepped (w,) (indices into the K worlds).
        state: their :class:`StepState` after the step.
        fault: fault codes (w,) (``FAULT_*``). opened: success (w,) bool: no fault and the
            measured opening at or past the task's target.
        progress: the measured opening (w,) rad or m: the mechanism's joint, or what the arm's
            path says (:meth:`OuterStep.measured`, ``RolloutConfig.progress: arm``).
    """

    rows: np.ndarray
    state: StepState
    fault: np.ndarray
    opened: np.ndarray
    progress: np.ndarray


class OuterStep:
    """Wrench -> joint law -> ``outer_dt / dt`` inner steps of a backend -> faults, success.

    Args:
        worlds: the K worlds (their limits, grasp postures and task).
        rollout: timing and safety limits. controller: null-space and pseudo-inverse gains.
        damping: the inner loop's joint damping D (n,) N m s/rad (the task's, from the robot
            file: :meth:`torchdoor.robots.RobotSpec.damping_for`).
    """

    def __init__(
        self,
        worlds: Worlds,
        rollout: RolloutConfig,
        controller: ControllerConfig,
        damping: np.ndarray,
    ) -> None:
        self.worlds = worlds
        self.rollout = rollout
        self.controller = controller
        self.damping = np.asarray(damping, dtype=float)
        limits: ArmLimits = worlds.limits
        self.lower = limits.lower + rollout.joint_limit_margin
        self.upper = limits.upper - rollout.joint_limit_margin
        self.velocity_limit = limits.velocity * rollout.velocity_factor
        self.guard = rollout.speed_guard_for(limits.velocity, worlds.robot.speed_guard_damping)
        self.q_pref = np.asarray(worlds.q_grasp, dtype=float)
        self.target = worlds.task.target
        self.arm_target = self.target * (1.0 + rollout.arm_margin)  # progress: arm

    def joint_law(
        self, J: Tensor, wrench: Tensor, q: np.ndarray | Tensor | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The outer step's torques ``tau_c = J^T [F; M]`` (K, n) N m and the transposed
        null-space projectors ``N^T`` (K, n, n) of (12), float64, for Jacobians ``J`` (K, 6, n)
        (base frame) and wrenches (K, 6) N, N m. With ``controller.limit_gain`` and the joint
        positions ``q`` (K, n) rad, ``tau_c`` also holds the joint-limit avoidance torque
        (:func:`torchdoor.controller.limit_torque`, held over the period), times ``N^T``
        (``controller.limit_space: nullspace``) or as it is (``joint``)."""
        tau_c = joint_torque(J, wrench).double().numpy()
        n_t = nullspace_projector(J, damping=self.controller.pinv_damping).transpose(-1, -2)
        n_t = n_t.double().numpy()
        c = self.controller
        if c.limit_gain > 0 and q is not None:
            tau_lim = limit_torque(
                torch.as_tensor(np.asarray(q), dtype=torch.float64),
                torch.as_tensor(self.lower),
                torch.as_tensor(self.upper),
                c.limit_margin,
                c.limit_gain,
            ).numpy()
            if c.limit_space == "joint":  # on the joints as they are: the wrench yields
                tau_c = tau_c + tau_lim
            else:
                tau_c = tau_c + np.einsum("kij,kj->ki", n_t, tau_lim)
        return tau_c, n_t

    def __call__(self, rows: np.ndarray, tau_c: np.ndarray, n_t: np.ndarray) -> StepOutcome:
        """Step the worlds ``rows`` (w,) one outer period under ``tau_c``, ``n_t`` (rows of the
        K worlds' :meth:`joint_law`); test them for faults and success."""
        c = self.controller
        posture = (n_t[rows], self.q_pref[rows], c.null_stiffness, c.null_damping)
        bias, gain = inner_loop_law(tau_c[rows], self.damping, posture)
        state = self.worlds.step(rows, bias, gain, self.rollout.inner_per_outer, self.guard)
        by_arm = self.rollout.progress == "arm"  # an unknown mechanism state is no fault then
        code = fault_codes(
            state.q,
            state.qd,
            np.zeros(len(rows)) if by_arm else state.opening,
            state.grasp_error,
            self.lower,
            self.upper,
            self.velocity_limit,
            self.rollout.max_grasp_error,
        )
        if state.fault is not None:  # the world's own first, where it raised one
            code = np.where(state.fault != FAULT_NONE, state.fault, code)
        with np.errstate(invalid="ignore"):
            opened = (code == FAULT_NONE) & (state.opening >= self.target) & (not by_arm)
        return StepOutcome(rows, state, code, opened, state.opening)

    def measured(self, out: StepOutcome, progress: np.ndarray) -> None:
        """Judge the step ``out`` by the opening measured from the arm's path, ``progress``
        (w,) rad or m (:class:`torchdoor.arm_progress.ArmProgress`), instead of the
        mechanism's joint: its success (at the target and ``rollout.arm_margin`` beyond) and
        its recorded opening."""
        out.progress = np.asarray(progress, dtype=float)
        out.opened = (out.fault == FAULT_NONE) & (out.progress >= self.arm_target)


__all__ = [
    "OuterStep",
    "StepOutcome",
    "fault_codes",
    "inner_loop_law",
    "safe_torque",
]
