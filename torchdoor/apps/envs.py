"""Gymnasium environments on torchdoor's simulator: one
:class:`~torchdoor.backends.pybullet.world.World`.

:class:`DoorEnv` exposes a task to model-free RL as the same control problem torchdoor's learner
solves: at every outer-loop step (``outer_dt`` = 50 ms) the agent chooses a Cartesian tool force
(and torque with ``learn_torques``); it is mapped to joint torques with the Jacobian transpose
(12), the null-space posture keeping of (12) is evaluated at the inner rate, and the world runs
``outer_dt / dt`` = 25 inner steps (1)-(2) at 2 ms with gravity compensation, exactly as
:func:`torchdoor.rollout.episode.run_rollouts` does. No controller and no learned profile
act: the action is the whole wrench.

Spaces:

* action: ``Box(-max_force, max_force, (3,))`` N per axis, or ``(6,)`` with torques
  (``[-max_torque, max_torque]`` N m on the last three). The applied force is additionally
  norm-capped at ``max_force`` (torque at ``max_torque``), the same cap the RBF policy and the
  controller live under.
* observation (float32): ``q`` (n) rad, ``qdot`` (n) rad/s of the arm's n joints, tool position
  (3) m, tool quaternion (4, wxyz), tool linear (3) m/s and angular (3) rad/s velocity
  (``J qdot``); 2n + 13 values (27 for a 7-joint arm), plus
  mechanism opening and handle (2, rad or m) with ``observe_mechanism``. The bounds are finite
  (joint limits + 0.2 rad, twice the joint speed limits, ...) and observations are clipped to
  them. Agents that want a normalised action space wrap the env in
  ``gymnasium.wrappers.RescaleAction(env, -1, 1)`` (the baselines do).

Rewards are minus torchdoor's costs (:mod:`torchdoor.costs`), so an episode's return is minus the
total cost PI² minimises (up to the sampling of the intermediate cost, 50 ms instead of 100 ms):

* every step: ``-(w_v |v_d - |p_dot|| + R/2 |u|^2) * outer_dt``, ``|p_dot|`` the tool speed over
  the step (finite difference, as the controller measures it), ``u`` the applied wrench;
* on success (opening >= ``task.target``): ``-t_open`` and ``terminated``;
* on a fault (non-finite state, joint speed or limit, grasp slip): ``-(C_fail + w_f)`` plus what
  turns the steps so far into the worst step cost (a faulty roll-out is charged as a tool that
  never moved, as in :func:`torchdoor.costs.rollout_costs`), and ``terminated``;
* at ``episode_length`` without success: ``-(C_fail + w_f (1 - opening / target))`` and
  ``truncated``.

``info`` holds ``is_success``, ``opening``, ``handle``, ``latched``, ``fault`` (code, see
:data:`torchdoor.interface.FAULT_NAMES`), ``time``, and at the end ``time_to_open``
and ``episode_cost``.

Registered ids (:func:`torchdoor.registration.register_envs`, called on ``import torchdoor``,
gymnasium installed): one per shipped task, ``torchdoor/Door-v0``, ``torchdoor/SlidingDoor-v0``,
``torchdoor/CabinetDoor-v0``, ``torchdoor/Drawer-v0``, ``torchdoor/Flap-v0``,
``torchdoor/KnobDoor-v0``, ``torchdoor/DrawerKnob-v0``, each with ``max_episode_steps`` = one
episode (120 steps of 50 ms); ``gymnasium.make(id, robot="iiwa")`` plays it on another arm (a
``configs/robots`` name or a robot YAML). Gymnasium ≥ 1.0 loads no plugin entry points, so a bare
``gymnasium.make("torchdoor/Door-v0")`` finds nothing until torchdoor is imported: ``import
torchdoor`` first, or name a module in the id,
``gymnasium.make("torchdoor.envs:torchdoor/Door-v0")``, which imports it on demand.
:func:`make_env` builds one for any task YAML.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch

from torchdoor.backends.pybullet import pb
from torchdoor.backends.pybullet.batch import WorldBatch
from torchdoor.backends.pybullet.world import World
from torchdoor.costs import CostConfig
from torchdoor.interface import FAULT_NONE
from torchdoor.registration import ENV_IDS, register_envs
from torchdoor.robots import RobotSpec, load_robot
from torchdoor.rollout.outer_step import OuterStep, safe_torque
from torchdoor.rollout.protocol import StepState
from torchdoor.tasks.schema import TaskSpec, load_task

try:  # optional dependency: pip install -e ".[baselines]"
    import gymnasium as gym
    from gymnasium import spaces

    HAVE_GYMNASIUM = True
except ImportError:  # pragma: no cover - exercised only without the extra
    gym = None  # type: ignore[assignment]
    spaces = None  # type: ignore[assignment]
    HAVE_GYMNASIUM = False


def observation_names(n_joints: int) -> tuple[str, ...]:
    """Names of the observation's entries for an arm of ``n_joints`` joints."""
    return (
        *(f"q{i}" for i in range(n_joints)),
        *(f"qdot{i}" for i in range(n_joints)),
        *TOOL_OBS_NAMES,
    )


TOOL_OBS_NAMES: tuple[str, ...] = (
    "tool_x",
    "tool_y",
    "tool_z",
    "tool_qw",
    "tool_qx",
    "tool_qy",
    "tool_qz",
    "tool_vx",
    "tool_vy",
    "tool_vz",
    "tool_wx",
    "tool_wy",
    "tool_wz",
)
MECHANISM_OBS_NAMES: tuple[str, ...] = ("opening", "handle")


def _load_config(config: Any) -> Any:
    """A :class:`torchdoor.training.algorithm.Config` from ``None`` (learn.yaml), a path or a
    Config."""
    from torchdoor.training.settings import DEFAULT_CONFIG, Config, load_config

    if config is None:
        return load_config(DEFAULT_CONFIG)
    if isinstance(config, Config):
        return config
    return load_config(config)


_EnvBase: Any = gym.Env if HAVE_GYMNASIUM else object


class DoorEnv(_EnvBase):
    """A torchdoor task as a Gymnasium environment (one in-process PyBullet world).

    Args:
        task: task name (a file of ``configs/tasks``), path to a task YAML, or a
            :class:`TaskSpec`.
        episode_length: seconds per episode (``None``: the config's ``rollout.episode_length``,
            6 s = 120 steps of 50 ms in the shipped learn.yaml).
        render_mode: ``None`` or ``"rgb_array"`` (PyBullet's TinyRenderer, CPU).
        learn_torques: 6-D action (force and torque) instead of force only; also on when the
            task sets ``learn_torques``.
        observe_mechanism: append the mechanism's opening and handle coordinates.
        config: a :class:`torchdoor.training.algorithm.Config` or a learner YAML (default
            ``configs/learn.yaml``); controller limits, null-space gains, timing, costs and
            physics come from it.
        render_size: ``(width, height)`` of rendered frames.
        robot: the arm: a robot name (a file of ``configs/robots``), a path to a robot YAML, or
            a :class:`RobotSpec` (default: the LWR4).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        task: str | Path | TaskSpec = "door",
        episode_length: float | None = None,
        render_mode: str | None = None,
        learn_torques: bool = False,
        observe_mechanism: bool = False,
        config: Any = None,
        render_size: tuple[int, int] = (320, 240),
        robot: str | Path | RobotSpec | None = None,
    ) -> None:
        if not HAVE_GYMNASIUM:  # pragma: no cover
            raise ImportError(
                "DoorEnv needs gymnasium: pip install -e '.[baselines]' (or pip install gymnasium)"
            )
        super().__init__()
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.task = task if isinstance(task, TaskSpec) else load_task(task)
        self.robot = robot if isinstance(robot, RobotSpec) else load_robot(robot)
        self.cfg = _load_config(config)
        if episode_length is None:
            episode_length = self.cfg.rollout.episode_length
        if episode_length <= 0:
            raise ValueError(f"episode_length must be > 0, got {episode_length}")
        self.episode_length = float(episode_length)
        self.render_mode = render_mode
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self.observe_mechanism = bool(observe_mechanism)
        self.learn_torques = bool(learn_torques or self.task.learn_torques)
        rc, cc = self.cfg.rollout, self.cfg.controller
        self.dt = rc.dt
        self.outer_dt = rc.outer_dt
        self.inner_per_outer = rc.inner_per_outer
        self.max_steps = round(self.episode_length / self.outer_dt)
        self.max_force = float(cc.max_force)
        self.max_torque = float(cc.max_torque)
        # the same inner loop as run_rollouts: the task's damping (and, for a task that learns
        # torques, the wrist armature of its World and the torque cap the damped wrist allows)
        damping = self.robot.damping_for(self.task.learn_torques)
        self.world = World(self.task, self.cfg.physics, dt=self.cfg.rollout.dt, robot=self.robot)
        if self.task.learn_torques:
            self.max_torque = min(
                self.max_torque,
                safe_torque(np.asarray(damping), self.world.robot.velocity_limits),
            )
        self.costs: CostConfig = self.cfg.costs
        self.v_d = float(cc.v_d)
        self.max_wrench = math.hypot(cc.max_force, cc.max_torque)
        self.c_fail = self.costs.failure_offset(self.episode_length, self.v_d, self.max_wrench)
        self.worst_step = self.costs.worst_rate(self.v_d, self.max_wrench) * self.outer_dt

        n_act = 6 if self.learn_torques else 3
        high = np.array([self.max_force] * 3 + [self.max_torque] * (n_act - 3), dtype=np.float32)
        self.action_space = spaces.Box(-high, high, dtype=np.float32)
        self.kin = self.robot.kinematics()
        r = self.world.robot
        # finite observation bounds (observations are clipped to them): joint limits + 0.2 rad,
        # twice the joint speed limits (a fault ends the episode at 1x), 3 m, 10 m/s, 50 rad/s
        lo = [r.lower - 0.2, -2 * r.velocity_limits, [-3.0] * 3, [-1.0] * 4]
        hi = [r.upper + 0.2, 2 * r.velocity_limits, [3.0] * 3, [1.0] * 4]
        lo += [[-10.0] * 3, [-50.0] * 3]
        hi += [[10.0] * 3, [50.0] * 3]
        if self.observe_mechanism:
            o, h = self.task.opening, self.task.handle
            lo.append([o.lower - 0.5, h.lower - 0.5])
            hi.append([o.upper + 0.5, h.upper + 0.5])
        self._obs_low = np.concatenate([np.asarray(v, dtype=np.float64) for v in lo])
        self._obs_high = np.concatenate([np.asarray(v, dtype=np.float64) for v in hi])
        self.observation_space = spaces.Box(
            self._obs_low.astype(np.float32), self._obs_high.astype(np.float32), dtype=np.float32
        )
        self.obs_names = observation_names(self.robot.n_joints) + (
            MECHANISM_OBS_NAMES if self.observe_mechanism else ()
        )
        self.worlds = WorldBatch([self.world])
        # the outer step every roll-out takes: J^T wrench, null space (12), the inner loop,
        # faults and success (torchdoor.rollout.outer_step)
        self.outer = OuterStep(self.worlds, rc, cc, np.asarray(damping, dtype=float))
        self._view: list[float] | None = None
        self._proj: list[float] | None = None
        self._needs_reset = True

    # ------------------------------------------------------------------ internals
    def _state(self, state: StepState) -> None:
        """Keep q, qdot and the mechanism's state of ``state``; tool pose, Jacobian and velocity."""
        self._now = state
        q, qd = state.q[0], state.qd[0]
        self._q, self._qd = q, qd
        q_t = torch.as_tensor(np.nan_to_num(q), dtype=torch.float32).unsqueeze(0)
        pos, quat_wxyz, J = self.kin.forward_and_jacobian(q_t)
        self._pos = pos[0].numpy().astype(np.float64)
        self._quat = quat_wxyz[0].numpy().astype(np.float64)
        self._J = J
        self._twist = J[0].numpy().astype(np.float64) @ np.nan_to_num(qd)

    def _obs(self) -> np.ndarray:
        parts = [self._q, self._qd, self._pos, self._quat, self._twist]
        if self.observe_mechanism:
            parts.append(np.array([self._now.opening[0], self._now.handle[0]]))
        obs = np.nan_to_num(np.concatenate(parts), nan=0.0)
        return np.clip(obs, self._obs_low, self._obs_high).astype(np.float32)

    def _info(self, opening: float, handle: float) -> dict[str, Any]:
        return {
            "is_success": bool(self._success),
            "opening": float(opening),
            "handle": float(handle),
            "latched": bool(self._now.latched[0]),
            "fault": int(self._fault),
            "time": float(self._t),
        }

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Mechanism closed and latched, arm at the grasp pose, tool attached, at rest.

        The simulation is deterministic; ``seed`` seeds ``self.np_random`` (and the action
        space) for callers that want reproducible sampling.
        """
        super().reset(seed=seed)
        if seed is not None:
            self.action_space.seed(seed)
        self.worlds.reset()
        self._t = 0.0
        self._step = 0
        self._cost = 0.0
        self._success = False
        self._fault = FAULT_NONE
        self._needs_reset = False
        self._state(self.worlds.state(self.worlds.members))
        return self._obs(), self._info(self._now.opening[0], self._now.handle[0])

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (and after an episode ends)")
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        a = np.clip(np.nan_to_num(a), self.action_space.low, self.action_space.high)
        wrench = np.zeros(6)
        wrench[: a.shape[0]] = a
        f_norm = np.linalg.norm(wrench[:3])
        if f_norm > self.max_force:
            wrench[:3] *= self.max_force / f_norm
        m_norm = np.linalg.norm(wrench[3:])
        if m_norm > self.max_torque:
            wrench[3:] *= self.max_torque / m_norm

        w_t = torch.as_tensor(wrench, dtype=torch.float32).unsqueeze(0)
        tau_c, n_t = self.outer.joint_law(self._J, w_t, self._q[None])
        pos_before = self._pos.copy()
        out = self.outer(np.zeros(1, dtype=np.int64), tau_c, n_t)
        self._step += 1
        self._t = self._step * self.outer_dt
        self._fault = int(out.fault[0])
        self._state(out.state)
        opening, handle = float(out.state.opening[0]), float(out.state.handle[0])
        speed = float(np.linalg.norm(np.nan_to_num(self._pos - pos_before))) / self.outer_dt
        wrench_sq = min(float(wrench @ wrench), self.max_wrench**2)
        step_cost = self.costs.step_rate(speed, wrench_sq, self.v_d) * self.outer_dt
        if not math.isfinite(step_cost):
            step_cost = self.worst_step
        cost = step_cost
        terminated = truncated = False
        info_extra: dict[str, Any] = {}
        if self._fault != FAULT_NONE:
            # a faulty roll-out costs as if the tool had stood still throughout (costs.py)
            terminated = True
            total_steps = self.worst_step * self.max_steps
            cost = total_steps - self._cost + self.c_fail + self.costs.fail_weight
        elif bool(out.opened[0]):
            terminated = True
            self._success = True
            cost += self._t
            info_extra["time_to_open"] = self._t
        elif self._step >= self.max_steps:
            truncated = True
            progress = min(max(opening / self.task.target, 0.0), 1.0)
            cost += self.costs.failure_cost(progress, self.c_fail)
        self._cost += cost
        if terminated or truncated:
            self._needs_reset = True
            info_extra["episode_cost"] = self._cost
            info_extra.setdefault("time_to_open", self.episode_length)
        info = self._info(opening if math.isfinite(opening) else 0.0, handle)
        info.update(info_extra)
        return self._obs(), -float(cost), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """An RGB frame (H, W, 3) uint8 with ``render_mode="rgb_array"`` (else ``None``)."""
        if self.render_mode != "rgb_array":
            return None
        w, h = self.render_size
        if self._view is None:
            target = list(self.world.mechanism.position)
            target[1] *= 0.5
            self._view = pb.computeViewMatrixFromYawPitchRoll(target, 1.9, -60.0, -25.0, 0.0, 2)
            self._proj = pb.computeProjectionMatrixFOV(50.0, w / h, 0.05, 10.0)
        img = pb.getCameraImage(
            w,
            h,
            self._view,
            self._proj,
            renderer=pb.ER_TINY_RENDERER,
            physicsClientId=self.world.client,
        )
        rgba = np.asarray(img[2], dtype=np.uint8).reshape(h, w, 4)
        return np.ascontiguousarray(rgba[:, :, :3])

    def close(self) -> None:
        world = getattr(self, "world", None)
        if world is not None:
            world.close()


def make_env(task_yaml_path: str | Path | TaskSpec, **kwargs: Any) -> DoorEnv:
    """A :class:`DoorEnv` for any task YAML (or built-in task name); kwargs go to DoorEnv."""
    return DoorEnv(task_yaml_path, **kwargs)


register_envs()

__all__ = ["ENV_IDS", "HAVE_GYMNASIUM", "DoorEnv", "make_env", "observation_names",
           "register_envs"]  # fmt: skip
