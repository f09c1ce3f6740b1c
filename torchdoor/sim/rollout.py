"""Lock-stepped roll-outs of K worlds with one batched torch controller call per outer step.

:func:`run_rollouts` is what a worker process runs for one learning cycle: reset its K worlds,
then repeat, for every outer step of ``outer_dt``: read all arms' joint states, compute tool
poses and Jacobians for all K at once (pytorch-kinematics), let the :class:`torchdoor.agent.Agent`
choose the wrench, map it to joint torques (12), and run ``outer_dt / dt`` inner steps (1)-(2) in
each world. Signals are recorded at the learning rate ``learn_dt`` and returned as tensors.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import torch

from torchdoor.agent import Agent, PolicyConfig
from torchdoor.controller import ControllerConfig, OuterLoop, joint_torque
from torchdoor.interface import (  # the simulator side of the interface, re-exported
    FAULT_GRASP,
    FAULT_JOINT_LIMIT,
    FAULT_NAMES,
    FAULT_NONE,
    FAULT_NONFINITE,
    FAULT_VELOCITY,
    RolloutConfig,
    RolloutPlan,
    RolloutResult,
)
from torchdoor.kinematics import ArmKinematics, nullspace_projector
from torchdoor.phase import pad_after
from torchdoor.sim.world import World, approach_axis, inner_loop_law, step_worlds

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


def _finite_or_zero(x: np.ndarray) -> np.ndarray:
    """``x`` with every NaN and infinity replaced by 0 (``np.nan_to_num`` to 0, in two ufuncs)."""
    return np.where(np.isfinite(x), x, 0.0)


def run_rollouts(
    worlds: list[World],
    kin: ArmKinematics,
    plan: RolloutPlan,
    rollout: RolloutConfig,
    controller: ControllerConfig,
    policy: PolicyConfig,
    on_outer_step: Callable[[int, float], None] | None = None,
) -> RolloutResult:
    """Run one roll-out in each of the K worlds (lock-stepped) and record it.

    Args:
        worlds: K worlds of the same task.
        kin: batched kinematics of the worlds' arm (float32, ``RobotSpec.kinematics``).
        plan: the learner's plan for these K worlds.
        rollout, controller, policy: configuration.
        on_outer_step: called as ``f(step, t)`` after every outer step (e.g. to grab frames).

    Returns:
        The recorded :class:`RolloutResult`.
    """
    K = len(worlds)
    if plan.n_worlds != K:
        raise ValueError(f"plan has {plan.n_worlds} worlds, got {K} worlds")
    T = rollout.n_learn
    task = worlds[0].task
    for w in worlds:
        w.reset()
    robot = worlds[0].robot
    damping = np.asarray(robot.spec.damping_for(task.learn_torques), dtype=float)
    max_torque = controller.max_torque
    if task.learn_torques:
        # a task that learns torques gets the torque law (11) as its exploration process too,
        # and every commanded torque is capped where the damped wrist turns below its limits
        controller = dataclasses.replace(controller, torques=True)
        max_torque = min(max_torque, safe_torque(damping, robot.velocity_limits))
    outer = OuterLoop(K, controller, rollout.outer_dt)
    face = None
    if policy.hold_face != "whole":
        face = torch.tensor(approach_axis(task), dtype=torch.float32).expand(K, 3)
    agent = Agent(
        plan,
        policy,
        rollout.episode_length,
        rollout.learn_dt,
        controller.max_force,
        max_torque,
        face_normal=face,
    )
    q_pref = np.stack([w.q_grasp for w in worlds])
    k_null, d_null = controller.null_stiffness, controller.null_damping
    lower = robot.lower + rollout.joint_limit_margin
    upper = robot.upper - rollout.joint_limit_margin
    vel_lim = robot.velocity_limits * rollout.velocity_factor
    guard = rollout.speed_guard_for(robot.velocity_limits, robot.spec.speed_guard_damping)
    opl = rollout.outer_per_learn

    # recorded signals, numpy while stepping (per-world tensor indexing costs more than physics)
    rec = {
        "wrench": np.zeros((K, T, 6), np.float32),
        "policy_wrench": np.zeros((K, T, 6), np.float32),
        "speed": np.zeros((K, T), np.float32),
        "ang_speed": np.zeros((K, T), np.float32),
        "distance": np.zeros((K, T), np.float32),
        "phase": np.zeros((K, T), np.float32),
        "phase_mean": np.zeros((K, T), np.float32),
        "controller": np.zeros((K, T), np.float32),
        "opening": np.zeros((K, T), np.float32),
        "handle": np.zeros((K, T), np.float32),
        "latched": np.zeros((K, T), bool),
        "tool_pos": np.zeros((K, T, 3), np.float32),
        "grip_wrench": np.zeros((K, T, 6), np.float32),
    }
    length = np.full(K, T, dtype=np.int64)
    success = np.zeros(K, dtype=bool)
    t_open = np.full(K, rollout.episode_length, dtype=np.float32)
    max_open = np.zeros(K, dtype=np.float32)
    fault = np.zeros(K, dtype=np.int64)
    grasp_err = np.zeros(K, dtype=np.float32)
    active = np.ones(K, dtype=bool)
    n_outer = T * opl
    n_j = robot.N_JOINTS
    q = np.zeros((K, n_j))
    qd = np.zeros((K, n_j))
    for i, w in enumerate(worlds):
        q[i], qd[i] = w.joint_state()
    applied: torch.Tensor | None = None

    # no autograd bookkeeping in the loop: inference mode makes every small torch op cheaper
    with torch.inference_mode():
        # per-interval sums: wrench (6), policy wrench (6), speed, ang. speed, controller, phase
        acc = torch.zeros(K, 16)
        grip_acc = np.zeros((K, 6))  # the grasp's wrench at the end of each outer step
        for step in range(n_outer):
            t = step * rollout.outer_dt
            q_t = torch.as_tensor(q, dtype=torch.float32)
            pos, quat_wxyz, J = kin.forward_and_jacobian(q_t)
            obs = outer.observe(pos, quat_wxyz, applied)
            wrench, s_a, use_ctrl = agent.act(t, obs, rollout.outer_dt)
            applied = wrench
            tau_c = joint_torque(J, wrench).double().numpy()
            n_t = nullspace_projector(J, damping=controller.pinv_damping).transpose(-1, -2)
            acc += torch.cat(
                [
                    wrench,
                    agent.policy_wrench,
                    obs["speed"][:, None],
                    obs["ang_speed"][:, None],
                    use_ctrl.float()[:, None],
                    s_a[:, None],
                ],
                dim=1,
            )
            last_of_interval = (step + 1) % opl == 0

            idx = np.flatnonzero(active)
            bias, gain = inner_loop_law(
                tau_c[idx], damping, (n_t.double().numpy()[idx], q_pref[idx], k_null, d_null)
            )
            run = [worlds[i] for i in idx]
            step_worlds(run, rollout.inner_per_outer, bias, gain, guard)

            # state after this outer step, for success and fault checks (World.after_step)
            after = np.array([w.after_step() for w in run])  # (len(idx), 15 + 2 n)
            tool = after[:, 2:5]
            errs = np.linalg.norm(tool - after[:, 5:8], axis=1)
            q[idx], qd[idx] = after[:, 8 : 8 + n_j], after[:, 8 + n_j : 8 + 2 * n_j]
            grip_acc[idx] += after[:, 8 + 2 * n_j : 14 + 2 * n_j]
            opening, handle = after[:, 0], after[:, 1]
            qi, qdi = q[idx], qd[idx]
            max_open[idx] = np.fmax(max_open[idx], opening)  # a NaN never replaces a value
            grasp_err[idx] = np.fmax(grasp_err[idx], errs)
            code = fault_codes(
                qi, qdi, opening, errs, lower, upper, vel_lim, rollout.max_grasp_error
            )
            with np.errstate(invalid="ignore"):
                opened = (code == FAULT_NONE) & (opening >= task.target)
            k = step // opl
            write = np.ones(len(idx), bool) if last_of_interval else (code != FAULT_NONE) | opened
            if write.any():
                rows = idx[write]
                mean = (acc[rows] / ((step % opl) + 1)).numpy()
                rec["wrench"][rows, k] = mean[:, 0:6]
                rec["policy_wrench"][rows, k] = mean[:, 6:12]
                rec["speed"][rows, k] = mean[:, 12]
                rec["ang_speed"][rows, k] = mean[:, 13]
                rec["controller"][rows, k] = mean[:, 14]
                rec["phase_mean"][rows, k] = mean[:, 15]
                rec["distance"][rows, k] = agent.nu[rows].numpy()
                rec["phase"][rows, k] = s_a[rows].numpy()
                rec["opening"][rows, k] = _finite_or_zero(opening[write])
                rec["handle"][rows, k] = _finite_or_zero(handle[write])
                rec["latched"][rows, k] = after[write, -1] != 0.0
                rec["tool_pos"][rows, k] = np.nan_to_num(tool[write])
                grip = grip_acc[rows] / ((step % opl) + 1)
                rec["grip_wrench"][rows, k] = np.nan_to_num(grip, posinf=0.0, neginf=0.0)
            ended = idx[(code != FAULT_NONE) | opened]
            fault[idx] = np.where(code != FAULT_NONE, code, fault[idx])
            success[idx[opened]] = True
            t_open[idx[opened]] = t + rollout.outer_dt
            active[ended] = False
            length[ended] = k + 1
            if on_outer_step is not None:
                on_outer_step(step, t + rollout.outer_dt)
            if last_of_interval:
                acc.zero_()
                grip_acc[:] = 0.0
            if not active.any():
                break

    rec = {key: torch.from_numpy(val) for key, val in rec.items()}
    length = torch.from_numpy(length)
    # pad every per-sample signal with its last recorded value (a world faulted before its first
    # sample holds its first, as-yet-empty one)
    rec = {key: pad_after(val, length.clamp_min(1)) for key, val in rec.items()}
    final_open = rec["opening"][:, -1]
    return RolloutResult(
        **rec,
        length=length,
        success=torch.from_numpy(success),
        time_to_open=torch.from_numpy(t_open),
        max_opening=torch.from_numpy(max_open),
        final_opening=final_open,
        fault=torch.from_numpy(fault),
        max_grasp_error=torch.from_numpy(grasp_err),
    )


__all__ = [
    "FAULT_GRASP",
    "FAULT_JOINT_LIMIT",
    "FAULT_NAMES",
    "FAULT_NONE",
    "FAULT_NONFINITE",
    "FAULT_VELOCITY",
    "RolloutConfig",
    "RolloutResult",
    "fault_codes",
    "run_rollouts",
    "safe_torque",
]
