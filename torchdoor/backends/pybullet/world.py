"""One simulated world: a PyBullet client with an arm, a mechanism and the grasp between them.

:class:`World` owns its own ``DIRECT`` (or ``GUI``) client. :meth:`World.inner_step` is the
paper's inner loop (1)-(2) at ``dt`` = 2 ms: with ``q_d = q`` the stiffness term vanishes and the
commanded torque is ``tau = -D qdot + tau_c + g(q)``, ``tau_c`` being the outer loop's superposed
torque (12), held between outer-loop updates.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence

import numpy as np
import pybullet as pb

from torchdoor.backends.pybullet import grasp, stepplugin
from torchdoor.backends.pybullet.arm import Robot
from torchdoor.backends.pybullet.layout import AFTER_STEP, Command
from torchdoor.backends.pybullet.mechanism import (
    Mechanism,
    mechanism_base_pose,
    write_mechanism_urdf,
)
from torchdoor.interface import PhysicsSettings, RolloutConfig  # PhysicsSettings re-exported
from torchdoor.robots import RobotSpec, load_robot
from torchdoor.rollout.outer_step import inner_loop_law
from torchdoor.tasks.schema import TaskSpec, grasp_frame

_SEARCHED: dict[tuple, tuple[np.ndarray, grasp.GraspMargin]] = {}
"""Grasps found by the seed search of :meth:`World.find_grasp`, per (task, robot, margin,
tolerance):
the K worlds of a process share it (the search takes ~1-3 s, the rest-pose solution ~0.1 s)."""


class GraspError(RuntimeError):
    """No arm configuration reaches the task's handle within the tolerances."""


def _tool_orientation(task: TaskSpec) -> list[float]:
    """Target tool orientation (xyzw, base frame) from the task's approach and tool_x axes."""
    m = grasp_frame(task)
    # rotation matrix -> quaternion (xyzw)
    w = math.sqrt(max(0.0, 1 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    if w > 1e-6:
        return [
            (m[2, 1] - m[1, 2]) / (4 * w),
            (m[0, 2] - m[2, 0]) / (4 * w),
            (m[1, 0] - m[0, 1]) / (4 * w),
            w,
        ]
    # 180-degree rotation: use the largest diagonal element
    i = int(np.argmax(np.diag(m)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(max(0.0, 1 + m[i, i] - m[j, j] - m[k, k])) * 2
    q = [0.0, 0.0, 0.0, 0.0]
    q[i] = s / 4
    q[j] = (m[j, i] + m[i, j]) / s
    q[k] = (m[k, i] + m[i, k]) / s
    q[3] = (m[k, j] - m[j, k]) / s
    return q


class World:
    """Arm + mechanism + grasp in one PyBullet client.

    Args:
        task: the mechanism.
        physics: PyBullet settings.
        gui: open the PyBullet GUI instead of ``DIRECT``.
        grasp_margin: when the rest-pose grasp is good enough (see :meth:`find_grasp`).
        dt: simulation step (s): the inner loop's ``RolloutConfig.dt``.
        robot: the arm's robot file (default: the LWR4).

    Attributes:
        q_grasp: the grasp configuration (n,) rad, also the null-space posture target.
        grasp_quality: its :class:`grasp.GraspMargin` over the mechanism's motion.
    """

    def __init__(
        self,
        task: TaskSpec,
        physics: PhysicsSettings | None = None,
        gui: bool = False,
        grasp_margin: grasp.GraspMarginSpec | None = None,
        dt: float = RolloutConfig.dt,
        robot: RobotSpec | None = None,
    ) -> None:
        self.task = task
        self.robot_spec = robot or load_robot()
        self.grasp_margin = grasp_margin or grasp.GraspMarginSpec()
        self.grasp_quality: grasp.GraspMargin | None = None
        self.physics = physics or PhysicsSettings()
        self.dt = dt
        self._gui = gui
        self._urdf_path = write_mechanism_urdf(task)
        self._connect()
        self.q_grasp = self.find_grasp()
        self.time = 0.0

    def _connect(self) -> None:
        """Open the client and load the arm and the mechanism."""
        self.client = pb.connect(pb.GUI if self._gui else pb.DIRECT)
        pb.setGravity(0, 0, -self.physics.gravity, physicsClientId=self.client)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=self.dt,
            numSolverIterations=self.physics.solver_iterations,
            numSubSteps=0,
            deterministicOverlappingPairs=1,
            physicsClientId=self.client,
        )
        self.robot = Robot(self.client, self.robot_spec)
        self.robot_spec.check_timing(self.dt, self.robot.wrist_inertia)
        self.mechanism = Mechanism(
            self.client, self.task, self._urdf_path, self.robot_spec.base_position
        )
        # the inner loop inside PyBullet (physics.inner_loop), where the step plugin loads
        self.plugin = stepplugin.load(self.client, self.physics.inner_loop)
        if self.plugin is not None:
            arm = [Command.ARM, self.robot.body, len(self.robot.joints), *self.robot.joints]
            if stepplugin.command(self.client, self.plugin, arm) < 0:
                raise stepplugin.PluginError("the step plugin refused the arm")
            self.mechanism.use_plugin(self.plugin)
            self._box = stepplugin.Mailbox(self.client, self.plugin, len(self.robot.joints))
        self.constraint = None
        # what every physics step needs, bound once (the step runs ~10^5 times per roll-out)
        self._arm = (self.robot.body, self.robot.joints, self.robot._zeros, self.client)
        self._pre_step = self.mechanism.pre_step
        self._dt = self.dt
        self._after = AFTER_STEP.slices(len(self.robot.joints))
        self._after_length = AFTER_STEP.length(len(self.robot.joints))

    def _finite(self) -> bool:
        tool, _ = self.robot.tool_pose()
        grip, _ = self.mechanism.grip_pose()
        q, qd = self.robot.state()
        return bool(
            np.isfinite(tool).all()
            and np.isfinite(qd).all()
            and np.isfinite(grip).all()
            and np.isfinite(q).all()
        )

    # ------------------------------------------------------------------ grasp
    def find_grasp(self, tolerance: float = 1e-3) -> np.ndarray:
        """Arm configuration (n,) rad with the tool at the grip point and margin to move.

        Null-space IK seeded with the robot's ``rest_pose`` (:func:`grasp.solve_ik`). That
        solution is kept when its :func:`grasp.motion_margin` over the mechanism's motion meets
        ``self.grasp_margin``; otherwise (or when it does not reach the pose) the seeds of
        :func:`grasp.ik_seeds` are tried and the reaching solution with the largest margin is
        taken (a tie, within 1 %, keeps the earlier seed); where none of them reaches the
        pose, :func:`grasp.random_seeds` follow (the robot file's ``ik_seeds.random``).
        Raises :class:`GraspError` when no seed reaches the pose to ``tolerance`` (m, and
        0.01 rad) inside the joint limits.
        """
        self.mechanism.reset()
        target_pos, _ = self.mechanism.grip_pose()
        target_orn = _tool_orientation(self.task)
        rest = np.asarray(self.robot_spec.rest_pose, dtype=float)
        r, spec = self.robot, self.grasp_margin

        def reached() -> tuple[bool, float, float]:  # the arm where solve_ik left it
            err, ang = grasp.pose_error(r, target_pos, target_orn)
            return err <= tolerance and ang <= 0.01, err, ang

        q = grasp.solve_ik(r, target_pos, target_orn, rest, tolerance=tolerance)
        ok, best_err, best_ang = reached()
        poses = grasp.motion_poses(self.mechanism, target_orn, spec.waypoints)
        if ok:
            self.grasp_quality = grasp.motion_margin(r, q, poses)
            if self.grasp_quality.score(spec) >= 1.0:
                r.reset(q)
                return q
        key = (self.task, self.robot_spec, spec, tolerance)
        if key in _SEARCHED:  # the seeds were tried for this task in this process already
            q, self.grasp_quality = _SEARCHED[key]
            r.reset(q)
            return q.copy()
        # (score, configuration, margin) of the best reaching solution so far
        best = (self.grasp_quality.score(spec), q, self.grasp_quality) if ok else None
        roles = self.robot_spec.ik_seeds
        seeds = iter(grasp.ik_seeds(rest, r.lower, r.upper, roles)[1:])
        spread = grasp.random_seeds(r.lower, r.upper, roles.random)
        while (seed := next(seeds, None)) is not None or (
            # where no spread seed reached the pose, seeds drawn over the joint ranges
            best is None and (seed := next(spread, None)) is not None
        ):
            cand = grasp.solve_ik(r, target_pos, target_orn, seed, tolerance=tolerance)
            ok, err, ang = reached()
            if not ok:
                if err < best_err:
                    best_err, best_ang = err, ang
                continue
            quality = grasp.motion_margin(r, cand, poses)
            score = quality.score(spec)
            # a seed must beat the best so far clearly (1 %): ties keep the earlier, rest-like one
            if best is None or score > best[0] + 0.01 * abs(best[0]):
                best = (score, cand, quality)
        if best is None:
            raise GraspError(
                f"task '{self.task.name}': the {self.robot_spec.name} cannot reach the grip point "
                f"{np.round(target_pos, 3).tolist()} (base frame) with the requested tool "
                f"orientation: best position error {best_err * 1000:.1f} mm, orientation error "
                f"{math.degrees(best_ang):.1f} deg. Move the mechanism ('position', 'yaw_deg'), "
                "change 'grasp.approach', or the robot file's 'rest_pose'."
            )
        _, q, self.grasp_quality = best
        _SEARCHED[key] = (q.copy(), self.grasp_quality)
        r.reset(q)
        return q

    def attach(self) -> None:
        """Fix the tool to the grip link at their current relative pose (JOINT_FIXED)."""
        if self.constraint is not None:
            pb.removeConstraint(self.constraint, physicsClientId=self.client)
        m, r = self.mechanism, self.robot
        # createConstraint frames are relative to each link's centre-of-mass frame.
        tool = pb.getLinkState(
            r.body, r.tool_link, computeForwardKinematics=True, physicsClientId=self.client
        )
        grip = pb.getLinkState(
            m.body, m.grip_link, computeForwardKinematics=True, physicsClientId=self.client
        )
        inv_pos, inv_orn = pb.invertTransform(grip[0], grip[1])
        rel_pos, rel_orn = pb.multiplyTransforms(inv_pos, inv_orn, tool[0], tool[1])
        self.constraint = pb.createConstraint(
            r.body,
            r.tool_link,
            m.body,
            m.grip_link,
            pb.JOINT_FIXED,
            [0, 0, 0],
            [0, 0, 0],
            rel_pos,
            [0, 0, 0, 1],
            rel_orn,
            physicsClientId=self.client,
        )
        pb.changeConstraint(
            self.constraint, maxForce=self.physics.grasp_max_force, physicsClientId=self.client
        )

    def reset(self, latched: bool = True) -> None:
        """Start a roll-out: mechanism closed (latched), arm at the grasp pose, tool attached."""
        self.mechanism.reset(latched)
        self.robot.reset(self.q_grasp)
        if not self._finite():
            # a non-finite state survives resetJointState inside PyBullet: rebuild the client
            self.close()
            self._connect()
            self.mechanism.reset(latched)
            self.robot.reset(self.q_grasp)
        self.attach()
        self.time = 0.0

    # ------------------------------------------------------------------ stepping
    def joint_state(self) -> tuple[list[float], list[float]]:
        """Arm joint positions (n,) rad and velocities (n,) rad/s as lists (one PyBullet call)."""
        states = pb.getJointStates(self.robot.body, self.robot.joints, physicsClientId=self.client)
        return [s[0] for s in states], [s[1] for s in states]

    def step_torque(self, tau: list[float]) -> None:
        """Command arm torques (n,) N m for one step, update latch and springs, step once."""
        body, joints, z, c = self._arm
        # positional arguments: PyBullet's keyword parsing costs as much as the call
        pb.setJointMotorControlArray(body, joints, pb.TORQUE_CONTROL, z, z, tau, z, z, c)
        self._pre_step()
        pb.stepSimulation(c)
        self.time += self._dt

    def inner_step(
        self,
        tau_c: np.ndarray,
        damping: np.ndarray,
        posture: tuple[np.ndarray, np.ndarray, float, float] | None = None,
        guard: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """One inner-loop step (1)-(2) of this world alone (see :func:`step_worlds`).

        Args:
            tau_c: superposed joint torque (n,) N m from the outer loop.
            damping: joint damping D (n,) N m s/rad.
            posture: optional null-space pose keeping of (12) evaluated at this inner step,
                ``(N^T (n, n), q_pref (n,), stiffness, damping)``: adds
                ``N^T (stiffness (q_pref - q) - damping qdot)`` (the numpy form of
                :func:`torchdoor.controller.posture_torque`) with the projector held from
                the outer loop.
            guard: optional speed guard ``(onset (n,) rad/s, damping (n,) N m s/rad)``, as
                :func:`step_worlds` takes it.

        Returns:
            ``(q, qdot)`` read at the start of the step (n,), (n,).
        """
        bias, gain = inner_loop_law(
            np.asarray(tau_c, dtype=float)[None],
            np.asarray(damping, dtype=float),
            None if posture is None else (posture[0][None], posture[1][None], *posture[2:]),
        )
        q, qd = step_worlds([self], 1, bias, gain, guard)
        return q[0], qd[0]

    def grip_wrench(self) -> tuple[float, ...]:
        """The wrench [F; M] (6,) the arm exerted on the mechanism through the grasp in the
        last physics step, N and N m, base frame: the grasp constraint's reaction, negated
        (zeros before the grasp is attached)."""
        if self.constraint is None:
            return (0.0,) * 6
        f = pb.getConstraintState(self.constraint, physicsClientId=self.client)
        return tuple(-x for x in f)

    def after_step(self) -> np.ndarray:
        """The state the roll-out checks after an outer step, one row laid out as
        :data:`~torchdoor.backends.pybullet.layout.AFTER_STEP` (15 + 2n values): the
        mechanism's opening and handle, the tool point and the grip point in the world frame
        (m), the arm's q (rad) and qdot (rad/s), :meth:`grip_wrench`, and whether the latch
        holds (1.0 or 0.0). With the plugin, one command reads it all (the same values as the
        separate calls of the Python path)."""
        row = np.empty(self._after_length)
        at = self._after
        if self.plugin is None:
            opening, handle, _, _ = self.mechanism.joint_positions()
            row[at["opening"]], row[at["handle"]] = opening, handle
            row[at["tool"]] = self.robot.tool_pose()[0]
            row[at["grip"]] = self.mechanism.grip_pose()[0]
            row[at["q"]], row[at["qd"]] = self.joint_state()
            row[at["grip_wrench"]] = self.grip_wrench()
            row[at["latched"]] = float(self.mechanism.latched)
            return row
        a = self._box.read(self.robot.tool_link, self.mechanism.grip_link, self.constraint)
        for name in ("opening", "handle", "tool", "q", "qd", "latched"):
            row[at[name]] = a[name]
        row[at["grip"]] = self.mechanism.grip_from_link(a["grip_origin"], a["grip_quat"])[0]
        row[at["grip_wrench"]] = -a["reaction"] if self.constraint is not None else 0.0
        return row

    def grasp_error(self) -> float:
        """Distance (m) between the tool and the grip point: grasp slip."""
        tool, _ = self.robot.tool_pose()
        grip, _ = self.mechanism.grip_pose()
        return float(np.linalg.norm(tool - grip))

    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        if self.client is not None and self.client >= 0:
            with contextlib.suppress(pb.error):
                pb.disconnect(physicsClientId=self.client)
            self.client = -1

    def __del__(self) -> None:  # pragma: no cover - best effort
        with contextlib.suppress(Exception):
            self.close()


def step_worlds(
    worlds: Sequence[World],
    n_steps: int,
    bias: np.ndarray,
    gain: np.ndarray,
    guard: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``n_steps`` inner steps (1)-(2) of K worlds, lock-stepped, with one batched torque law.

    Each step reads every arm's state, computes ``tau = clip(bias + gain [q; qdot] + g(q))``
    for all K at once (:func:`inner_loop_law`; ``g`` is PyBullet's inverse dynamics at zero
    velocity and acceleration, so gravity compensation is exact; the clip is the data-sheet
    torque limit), and steps each world. The worlds are independent clients, so stepping them
    in turn is the same physics as stepping each alone; each row's arithmetic does not depend
    on K, so results do not depend on how worlds are grouped (the guard skipped below onset can
    leave an exactly zero torque at -0.0 instead of +0.0, which the physics does not tell apart).

    With ``guard = (onset, damping)`` (each (n,)), a joint turning faster than ``onset`` rad/s
    is damped by ``damping`` N m s/rad on the excess, every inner step: the speed guard of
    :class:`torchdoor.interface.RolloutConfig` (``speed_guard``).

    Args:
        worlds: K worlds.
        n_steps: inner steps to run.
        bias: (K, n) N m; gain: (K, n, 2n).
        guard: optional ``(onset (n,) rad/s, damping (n,) N m s/rad)``.

    Returns:
        ``(q, qdot)`` (K, n) read at the start of the last step.
    """
    plugged = [i for i, w in enumerate(worlds) if w.plugin is not None]
    if not plugged:
        return _step_worlds_in_python(worlds, n_steps, bias, gain, guard)
    if len(plugged) == len(worlds):
        return _step_worlds_in_pybullet(worlds, n_steps, bias, gain, guard)
    # a batch of worlds with and without the plugin: each part on its own path (rows are
    # independent, so the results are those of stepping every world alone)
    q, qd = np.empty(bias.shape), np.empty(bias.shape)
    rest = [i for i in range(len(worlds)) if i not in plugged]
    for idx, stepper in ((plugged, _step_worlds_in_pybullet), (rest, _step_worlds_in_python)):
        q[idx], qd[idx] = stepper([worlds[i] for i in idx], n_steps, bias[idx], gain[idx], guard)
    return q, qd


def _step_worlds_in_python(
    worlds: Sequence[World],
    n_steps: int,
    bias: np.ndarray,
    gain: np.ndarray,
    guard: tuple[np.ndarray, np.ndarray] | None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`step_worlds`' inner loop in Python: five PyBullet calls per world and step."""
    limit = worlds[0].robot.torque_limits
    lo = -limit
    minimum, maximum = np.minimum, np.maximum
    zeros = worlds[0].robot._zeros
    arms = [(w.robot.body, w.robot.joints, w.client) for w in worlds]
    steps = [w.step_torque for w in worlds]  # bound once: one attribute lookup per world per call
    get_states, inverse_dynamics = pb.getJointStates, pb.calculateInverseDynamics
    n = len(zeros)
    x = np.empty((len(worlds), 3 * n))
    for _ in range(n_steps):
        rows = []
        for body, joints, client in arms:
            # one C-level transpose of the n joint-state tuples: positions, velocities, ...
            q, qd, _, _ = zip(*get_states(body, joints, client), strict=True)
            # [q; qdot; g(q)] in one row: one array conversion per step for all three
            rows.append(q + qd + inverse_dynamics(body, q, zeros, zeros, 0, client))  # 0: flags
        x = np.array(rows)
        tau = bias + (gain * x[:, None, : 2 * n]).sum(-1) + x[:, 2 * n :]
        if guard is not None:
            qd = x[:, n : 2 * n]
            excess = np.abs(qd) - guard[0]
            # mostly no joint is past its onset: skip four array ops (fmax: a NaN row of a
            # failed world does not hide a healthy world's excess)
            if np.fmax.reduce(excess, axis=None) > 0:
                tau = tau - guard[1] * np.sign(qd) * maximum(excess, 0.0)
        # the clip as two ufuncs: bit-identical to np.clip, without its Python-level wrapper
        tau = minimum(maximum(tau, lo), limit)
        for step, t in zip(steps, tau.tolist(), strict=True):
            step(t)
    return x[:, :n], x[:, n : 2 * n]


def _step_worlds_in_pybullet(
    worlds: Sequence[World],
    n_steps: int,
    bias: np.ndarray,
    gain: np.ndarray,
    guard: tuple[np.ndarray, np.ndarray] | None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`step_worlds` with the law run by each world's step plugin: one command with the
    law, then ``stepSimulation`` only. The same arithmetic, so the same states bit for bit."""
    n = bias.shape[1]
    q, qd = np.empty((len(worlds), n)), np.empty((len(worlds), n))
    step = pb.stepSimulation
    for i, w in enumerate(worlds):
        box = w._box
        box.send_law(bias[i], gain[i], guard, w.robot.torque_limits, n_steps)
        c, dt = w.client, w._dt
        for _ in range(n_steps):
            step(c)
            w.time += dt
        q[i], qd[i] = box.pre_q, box.pre_qd  # at the start of the last step, as the Python loop
    return q, qd


__all__ = [
    "GraspError",
    "PhysicsSettings",
    "World",
    "mechanism_base_pose",
    "step_worlds",
]
