"""Lock-stepped roll-outs of K worlds of any backend, one batched torch call per outer step.

:func:`run_rollouts` is what a worker runs for one learning cycle: reset the K worlds, then,
every outer step of ``outer_dt``: tool poses and Jacobians of all K arms at once
(pytorch-kinematics, or the engine's own where the worlds offer ``tool_kinematics``), the
:class:`~torchdoor.rollout.agent.Agent`'s wrench, and one
:class:`~torchdoor.rollout.outer_step.OuterStep` of the worlds still running; the
:class:`~torchdoor.rollout.recorder.Recorder` keeps the signals at the learning rate.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import torch

from torchdoor.arm_progress import ArmProgress
from torchdoor.controller import ControllerConfig, OuterLoop
from torchdoor.interface import RolloutConfig, RolloutPlan, RolloutResult
from torchdoor.kinematics import ArmKinematics
from torchdoor.rollout.agent import Agent, PolicyConfig
from torchdoor.rollout.outer_step import OuterStep, safe_torque
from torchdoor.rollout.protocol import Worlds
from torchdoor.rollout.recorder import Recorder
from torchdoor.tasks.schema import approach_axis


def make_agent(
    worlds: Worlds,
    plan: RolloutPlan,
    rollout: RolloutConfig,
    controller: ControllerConfig,
    policy: PolicyConfig,
) -> tuple[Agent, OuterLoop, OuterStep]:
    """The agent, the controller's outer loop and the outer step of one roll-out of ``worlds``.

    A task that learns torques gets the torque law (11) as its exploration process too, and
    every commanded torque is capped where the damped wrist turns below its limits
    (:func:`~torchdoor.rollout.outer_step.safe_torque`).
    """
    K, task = worlds.n_worlds, worlds.task
    damping = np.asarray(worlds.robot.damping_for(task.learn_torques), dtype=float)
    max_torque = controller.max_torque
    if task.learn_torques:
        controller = dataclasses.replace(controller, torques=True)
        max_torque = min(max_torque, safe_torque(damping, worlds.limits.velocity))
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
    outer = OuterLoop(K, controller, rollout.outer_dt)
    return agent, outer, OuterStep(worlds, rollout, controller, damping)


def run_rollouts(
    worlds: Worlds,
    kin: ArmKinematics,
    plan: RolloutPlan,
    rollout: RolloutConfig,
    controller: ControllerConfig,
    policy: PolicyConfig,
    on_outer_step: Callable[[int, float], None] | None = None,
) -> RolloutResult:
    """Run one roll-out in each of the K worlds (lock-stepped) and record it.

    Args:
        worlds: K worlds of one task (any backend's :class:`~torchdoor.rollout.protocol.Worlds`).
        kin: batched kinematics of the worlds' arm (float32, ``RobotSpec.kinematics``); not
            used where the worlds offer ``tool_kinematics()`` (their engine's own).
        plan: the learner's plan for these K worlds.
        rollout, controller, policy: configuration.
        on_outer_step: called as ``f(step, t)`` after every outer step (e.g. to grab frames).
    """
    K = worlds.n_worlds
    if plan.n_worlds != K:
        raise ValueError(f"plan has {plan.n_worlds} worlds, got {K} worlds")
    q, _ = worlds.reset()
    agent, outer, step_worlds = make_agent(worlds, plan, rollout, controller, policy)
    opl = rollout.outer_per_learn
    rec = Recorder(K, rollout.n_learn, opl, rollout.episode_length)
    applied: torch.Tensor | None = None
    # a world that reads its tools' poses and Jacobians from its own engine saves the FK pass
    engine_kinematics = getattr(worlds, "tool_kinematics", None)

    def kinematics() -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        if engine_kinematics is not None:
            return engine_kinematics()
        return kin.forward_and_jacobian(torch.as_tensor(q, dtype=torch.float32))

    # no autograd bookkeeping in the loop: inference mode makes every small torch op cheaper
    with torch.inference_mode():
        pos, quat_wxyz, J = kinematics()
        arm = None  # the opening measured from the tool's path (RolloutConfig.progress: arm)
        if rollout.progress == "arm":
            arm = ArmProgress(pos, quat_wxyz, worlds.task.opening.type == "revolute")
        for step in range(rollout.n_learn * opl):
            t = step * rollout.outer_dt
            obs = outer.observe(pos, quat_wxyz, applied)
            wrench, s_a, use_ctrl = agent.act(t, obs, rollout.outer_dt)
            applied = wrench
            tau_c, n_t = step_worlds.joint_law(J, wrench, q)
            rec.add_action(
                wrench, agent.policy_wrench, obs["speed"], obs["ang_speed"], use_ctrl, s_a
            )
            out = step_worlds(np.flatnonzero(rec.active), tau_c, n_t)
            q[out.rows] = out.state.q
            pos, quat_wxyz, J = kinematics()  # after the step: the next step's too
            if arm is not None:
                step_worlds.measured(out, arm.update(pos, quat_wxyz).numpy()[out.rows])
            rec.add_outcome(step, t + rollout.outer_dt, out, agent.nu, s_a)
            if on_outer_step is not None:
                on_outer_step(step, t + rollout.outer_dt)
            if not rec.active.any():
                break
    return rec.result()


__all__ = ["make_agent", "run_rollouts"]
