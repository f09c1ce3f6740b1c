"""Lock-stepped roll-outs of K worlds with one batched torch controller call per outer step.

:func:`run_rollouts` is what a worker process runs for one learning cycle: reset its K worlds,
then repeat, for every outer step of ``outer_dt``: read all arms' joint states, compute tool
poses and Jacobians for all K at once (pytorch-kinematics), let the :class:`torchdoor.agent.Agent`
choose the wrench, map it to joint torques (12), and run ``outer_dt / dt`` inner steps (1)-(2) in
each world. Signals are recorded at the learning rate ``learn_dt`` and returned as tensors.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from torchdoor.agent import Agent, PolicyConfig, RolloutPlan
from torchdoor.config import require
from torchdoor.controller import ControllerConfig, OuterLoop, joint_torque
from torchdoor.kinematics import ArmKinematics, nullspace_projector
from torchdoor.sim.world import World

FAULT_NONE, FAULT_NONFINITE, FAULT_VELOCITY, FAULT_JOINT_LIMIT, FAULT_GRASP = 0, 1, 2, 3, 4
FAULT_NAMES = {
    FAULT_NONE: "none",
    FAULT_NONFINITE: "non-finite state",
    FAULT_VELOCITY: "joint velocity over its limit",
    FAULT_JOINT_LIMIT: "joint limit reached",
    FAULT_GRASP: "grasp slipped",
}


@dataclass(frozen=True)
class RolloutConfig:
    """Timing and safety limits of a roll-out.

    Attributes:
        episode_length: maximum roll-out duration (s).
        dt: inner loop / simulation step (s); paper: 0.002.
        outer_dt: outer loop period (s); paper: 0.05.
        learn_dt: learning-signal period (s); paper: 0.1.
        joint_damping: inner-loop damping D per joint (N m s/rad).
        joint_limit_margin: a joint closer than this to its limit ends the roll-out (rad).
        velocity_factor: a joint faster than this times its limit ends the roll-out.
        max_grasp_error: tool-to-grip distance that counts as a torn grasp (m).
    """

    episode_length: float = 6.0
    dt: float = 0.002
    outer_dt: float = 0.05
    learn_dt: float = 0.1
    joint_damping: tuple[float, ...] = (2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.04)
    joint_limit_margin: float = 0.02
    velocity_factor: float = 1.0
    max_grasp_error: float = 0.03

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
        require(self.max_grasp_error > 0, "max_grasp_error", "must be > 0 m")
        require(self.joint_limit_margin >= 0, "joint_limit_margin", "must be >= 0 rad")
        require(len(self.joint_damping) == 7, "joint_damping", "needs 7 values")
        require(all(d >= 0 for d in self.joint_damping), "joint_damping", "must be >= 0")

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
        kin: batched kinematics of the arm (float32).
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
    outer = OuterLoop(K, controller, rollout.outer_dt)
    agent = Agent(
        plan,
        policy,
        rollout.episode_length,
        rollout.learn_dt,
        controller.max_force,
        controller.max_torque,
    )
    damping = list(rollout.joint_damping)
    q_pref_np = np.stack([w.q_grasp for w in worlds])
    k_null, d_null = controller.null_stiffness, controller.null_damping
    lower = worlds[0].robot.lower + rollout.joint_limit_margin
    upper = worlds[0].robot.upper - rollout.joint_limit_margin
    vel_lim = worlds[0].robot.velocity_limits * rollout.velocity_factor

    rec = {
        "wrench": torch.zeros(K, T, 6),
        "policy_wrench": torch.zeros(K, T, 6),
        "speed": torch.zeros(K, T),
        "ang_speed": torch.zeros(K, T),
        "distance": torch.zeros(K, T),
        "phase": torch.zeros(K, T),
        "phase_mean": torch.zeros(K, T),
        "controller": torch.zeros(K, T),
        "opening": torch.zeros(K, T),
        "handle": torch.zeros(K, T),
        "latched": torch.zeros(K, T, dtype=torch.bool),
        "tool_pos": torch.zeros(K, T, 3),
    }
    length = torch.full((K,), T, dtype=torch.long)
    success = torch.zeros(K, dtype=torch.bool)
    t_open = torch.full((K,), rollout.episode_length)
    max_open = torch.zeros(K)
    fault = torch.zeros(K, dtype=torch.long)
    grasp_err = torch.zeros(K)
    active = [True] * K
    acc_wrench = torch.zeros(K, 6)
    acc_policy = torch.zeros(K, 6)
    acc = {k: torch.zeros(K) for k in ("speed", "ang_speed", "controller", "phase")}
    n_outer = T * rollout.outer_per_learn
    q = np.zeros((K, 7))
    qd = np.zeros((K, 7))
    applied: torch.Tensor | None = None

    for step in range(n_outer):
        t = step * rollout.outer_dt
        for i, w in enumerate(worlds):
            q[i], qd[i] = w.robot.state()
        q_t = torch.as_tensor(q, dtype=torch.float32)
        pos, quat_wxyz, J = kin.forward_and_jacobian(q_t)
        obs = outer.observe(pos, quat_wxyz, applied)
        wrench, s_a, use_ctrl = agent.act(t, obs, rollout.outer_dt)
        applied = wrench
        tau_c = joint_torque(J, wrench).tolist()
        n_t = nullspace_projector(J, damping=controller.pinv_damping).transpose(-1, -2).numpy()

        acc_wrench += wrench
        acc_policy += agent.policy_wrench
        acc["speed"] += obs["speed"]
        acc["ang_speed"] += obs["ang_speed"]
        acc["controller"] += use_ctrl.float()
        acc["phase"] += s_a
        last_of_interval = (step + 1) % rollout.outer_per_learn == 0

        for i, w in enumerate(worlds):
            if not active[i]:
                continue
            for _ in range(rollout.inner_per_outer):
                w.inner_step(tau_c[i], damping, (n_t[i], q_pref_np[i], k_null, d_null))
        # state after this outer step, for success and fault checks
        for i, w in enumerate(worlds):
            if not active[i]:
                continue
            opening, handle, _, _ = w.mechanism.joint_positions()
            max_open[i] = max(float(max_open[i]), opening)
            qi, qdi = w.robot.state()
            err = w.grasp_error()
            grasp_err[i] = max(float(grasp_err[i]), err)
            code = FAULT_NONE
            if not (
                np.all(np.isfinite(qi)) and np.all(np.isfinite(qdi)) and math.isfinite(opening)
            ):
                code = FAULT_NONFINITE
            elif np.any(np.abs(qdi) > vel_lim):
                code = FAULT_VELOCITY
            elif np.any(qi < lower) or np.any(qi > upper):
                code = FAULT_JOINT_LIMIT
            elif err > rollout.max_grasp_error:
                code = FAULT_GRASP
            k = step // rollout.outer_per_learn
            if last_of_interval or code != FAULT_NONE or opening >= task.target:
                n = (step % rollout.outer_per_learn) + 1
                rec["wrench"][i, k] = acc_wrench[i] / n
                rec["policy_wrench"][i, k] = acc_policy[i] / n
                rec["speed"][i, k] = acc["speed"][i] / n
                rec["ang_speed"][i, k] = acc["ang_speed"][i] / n
                rec["controller"][i, k] = acc["controller"][i] / n
                rec["distance"][i, k] = agent.nu[i]
                rec["phase"][i, k] = s_a[i]
                rec["phase_mean"][i, k] = acc["phase"][i] / n
                rec["opening"][i, k] = opening if math.isfinite(opening) else 0.0
                rec["handle"][i, k] = handle if math.isfinite(handle) else 0.0
                rec["latched"][i, k] = w.mechanism.latched
                tp, _ = w.robot.tool_pose()
                rec["tool_pos"][i, k] = torch.as_tensor(np.nan_to_num(tp), dtype=torch.float32)
            if code != FAULT_NONE:
                fault[i] = code
                active[i] = False
                length[i] = k + 1
            elif opening >= task.target:
                success[i] = True
                t_open[i] = t + rollout.outer_dt
                active[i] = False
                length[i] = k + 1
        if on_outer_step is not None:
            on_outer_step(step, t + rollout.outer_dt)
        if last_of_interval:
            acc_wrench.zero_()
            acc_policy.zero_()
            for v in acc.values():
                v.zero_()
        if not any(active):
            break

    # pad every per-sample signal with its last recorded value
    idx = torch.arange(T).unsqueeze(0)
    last = (length - 1).clamp_min(0)
    pad = idx >= length.unsqueeze(1)  # (K, T)
    for key, val in rec.items():
        gather_idx = last.view(K, *([1] * (val.ndim - 1))).expand(K, 1, *val.shape[2:])
        last_val = val.gather(1, gather_idx)
        mask = pad.view(K, T, *([1] * (val.ndim - 2)))
        rec[key] = torch.where(mask, last_val.expand_as(val), val)
    final_open = rec["opening"][torch.arange(K), last]
    return RolloutResult(
        **rec,
        length=length,
        success=success,
        time_to_open=t_open,
        max_opening=max_open,
        final_opening=final_open,
        fault=fault,
        max_grasp_error=grasp_err,
    )
