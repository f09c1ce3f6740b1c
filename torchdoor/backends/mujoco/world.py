"""K MuJoCo worlds of one task as one :class:`~torchdoor.rollout.protocol.Worlds`.

Each world is its own :class:`mujoco.MjModel` copy and :class:`mujoco.MjData` of the scene of
:func:`~torchdoor.backends.mujoco.scene.build_spec` (a copy each, because the latch switches the
opening joint's range in the model, as PyBullet's latch switches its joint limits). At every
inner step of ``dt`` a world runs, before ``mj_step``, what PyBullet's inner loop runs:

* the arm: ``tau = bias + gain [q; qdot]`` (numpy's arithmetic, in numpy's order), minus the
  speed guard's damping on the speed above its onset, as the motors' controls; MuJoCo adds the
  exact gravity compensation ``g(q)`` (``gravcomp``) and clips the total at the torque limits;
* the mechanism: each return spring's force ``-k (q - rest)`` on its joint; the latch freed
  once the handle reaches ``latch.threshold`` (the opening joint's full range) and engaged again
  once the handle is back below it with the opening below ``latch.relatch_below`` (its range
  cut to ``[lower, max(play, opening)]``).

The grasp configuration and the arm's limits are those PyBullet's worlds use (one PyBullet
world of the task per process finds them, :func:`grasp_and_limits`), so both engines start a
roll-out from the same configuration under the same limits.
"""

from __future__ import annotations

import copy
import ctypes
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import torch

from torchdoor.backends.mujoco import stepper
from torchdoor.backends.mujoco.rules import MechanismRules
from torchdoor.backends.mujoco.scene import SceneNames, build_spec
from torchdoor.interface import PhysicsSettings
from torchdoor.robots import RobotSpec
from torchdoor.rollout.protocol import ArmLimits, StepState
from torchdoor.tasks.schema import TaskSpec

_GRASPS: dict[tuple, tuple[np.ndarray, ArmLimits, Any]] = {}


def grasp_search(
    task: TaskSpec, robot: RobotSpec, physics: PhysicsSettings, dt: float
) -> tuple[np.ndarray, ArmLimits, Any]:
    """The grasp configuration (n,) rad, the arm's :class:`ArmLimits` and the grasp search's
    margin (:class:`~torchdoor.backends.pybullet.grasp.GraspMargin`, or None), as PyBullet's
    worlds have them (its grasp search, its reading of the URDF and the robot file); once per
    process and task. Raises :class:`~torchdoor.backends.pybullet.world.GraspError` where the
    arm cannot reach the handle."""
    key = (task, robot, physics, dt)
    if key not in _GRASPS:
        from torchdoor.backends.pybullet.world import World

        w = World(task, physics, dt=dt, robot=robot)
        try:
            r = w.robot
            limits = ArmLimits(r.lower, r.upper, r.velocity_limits, r.torque_limits)
            _GRASPS[key] = (np.asarray(w.q_grasp, dtype=float).copy(), limits, w.grasp_quality)
        finally:
            w.close()
    q, limits, quality = _GRASPS[key]
    return q.copy(), limits, quality


def grasp_and_limits(
    task: TaskSpec, robot: RobotSpec, physics: PhysicsSettings, dt: float
) -> tuple[np.ndarray, ArmLimits]:
    """The grasp configuration (n,) rad and the arm's :class:`ArmLimits` of
    :func:`grasp_search`."""
    q, limits, _ = grasp_search(task, robot, physics, dt)
    return q, limits


def grasp_weld_data(d: mujoco.MjData, tool: int, grip_body: int, grip: np.ndarray) -> np.ndarray:
    """A grasp weld's data (11,) for an arm where ``d`` holds it now, between the bodies
    ``tool`` (body 1) and ``grip_body`` (body 2, ids): anchored at the grip point ``grip`` (3,) m
    of the grip body, that point held where it is now in the tool body's frame, the grip body's
    orientation relative to the tool's (quaternion wxyz), torque scale 1."""
    p1, p2 = d.xpos[tool], d.xpos[grip_body]
    rel_q, inv = np.zeros(4), np.zeros(4)
    mujoco.mju_negQuat(inv, d.xquat[tool])
    mujoco.mju_mulQuat(rel_q, inv, d.xquat[grip_body])
    anchor = p2 + d.xmat[grip_body].reshape(3, 3) @ grip
    rel_p = d.xmat[tool].reshape(3, 3).T @ (anchor - p1)
    return np.concatenate([grip, rel_p, rel_q, [1.0]])


def weld_data(d: mujoco.MjData, ix: _Indices, grip: np.ndarray) -> np.ndarray:
    """:func:`grasp_weld_data` of a scene's tool and grip bodies."""
    return grasp_weld_data(d, ix.tool, ix.grip, grip)


class _Indices:
    """Where a scene's arm, mechanism and grasp live in its model's arrays."""

    def __init__(self, model: mujoco.MjModel, names: SceneNames) -> None:
        arm = [model.joint(j) for j in names.arm_joints]
        self.arm_q = np.array([int(model.jnt_qposadr[j.id]) for j in arm])
        self.arm_v = np.array([int(model.jnt_dofadr[j.id]) for j in arm])
        self.actuators = np.array([model.actuator(a).id for a in names.actuators])
        o, h = model.joint(names.opening_joint), model.joint(names.handle_joint)
        self.opening_joint, self.handle_joint = o.id, h.id
        self.opening_q, self.handle_q = int(model.jnt_qposadr[o.id]), int(model.jnt_qposadr[h.id])
        self.opening_v, self.handle_v = int(model.jnt_dofadr[o.id]), int(model.jnt_dofadr[h.id])
        self.tool = model.body(names.tool_body).id
        self.grip = model.body(names.grip_body).id
        self.weld = model.equality(names.grasp).id


class MuJoCoWorlds:
    """K MuJoCo worlds of ``task`` on ``robot``, stepped together.

    Args:
        task, robot: the task and the arm's files. physics: gravity, solver iterations.
        dt: the inner loop's step (s). n_worlds: K.
    """

    def __init__(
        self,
        task: TaskSpec,
        robot: RobotSpec,
        physics: PhysicsSettings,
        dt: float,
        n_worlds: int,
    ) -> None:
        if n_worlds < 1:
            raise ValueError(f"n_worlds must be >= 1, got {n_worlds}")
        self.task, self.robot, self.n_worlds = task, robot, n_worlds
        q_grasp, self.limits = grasp_and_limits(task, robot, physics, dt)
        spec, self.names = build_spec(task, robot, physics, dt, self.limits)
        model = spec.compile()
        self.models = [copy.deepcopy(model) for _ in range(n_worlds)]
        self.datas = [mujoco.MjData(m) for m in self.models]
        self.ix = _Indices(model, self.names)
        self.q_grasp = np.tile(q_grasp, (n_worlds, 1))
        self._grip = np.asarray(task.grasp.grip, dtype=float)
        self._rules = [MechanismRules(m, task, self.ix.opening_joint, self.ix.handle_joint)
                       for m in self.models]  # fmt: skip
        self._springs = self._rules[0].springs
        self.latched = np.ones(n_worlds, dtype=bool)
        self.latch_enabled = True
        n = len(self.ix.arm_q)
        self._layout = stepper.readout_layout(n)
        self._rows = np.zeros((n_worlds, stepper.readout_size(n)))  # each world's readout
        # the inner loop in C where it builds (physics.inner_loop), in Python otherwise
        self._lib = stepper.load(physics.inner_loop)
        self._params = (stepper.WorldParams * n_worlds)()
        for k in range(n_worlds):
            self._fill_params(self._params[k])
        self._model_ptrs = (ctypes.c_void_p * n_worlds)(*(m._address for m in self.models))
        self._data_ptrs = (ctypes.c_void_p * n_worlds)(*(d._address for d in self.datas))

    def _fill_params(self, p: stepper.WorldParams) -> None:
        """One world's indices and rules for the compiled inner loop."""
        ix, task = self.ix, self.task
        n = len(ix.arm_q)
        p.n = n
        p.qadr[:n], p.vadr[:n], p.act[:n] = (
            ix.arm_q.tolist(),
            ix.arm_v.tolist(),
            ix.actuators.tolist(),
        )
        p.opening_q, p.opening_v, p.handle_q, p.handle_v = (
            ix.opening_q,
            ix.opening_v,
            ix.handle_q,
            ix.handle_v,
        )
        p.opening_jnt = ix.opening_joint
        p.n_springs = len(self._springs)
        for s, (adr_q, adr_v, k, rest) in enumerate(self._springs):
            p.spring_q[s], p.spring_v[s], p.spring_k[s], p.spring_rest[s] = adr_q, adr_v, k, rest
        latch, spec = task.latch, task.opening
        p.latch_enabled, p.latched = int(self.latch_enabled), 1
        p.threshold, p.relatch_below, p.play = latch.threshold, latch.relatch_below, latch.play
        p.lower, p.upper = spec.lower, spec.upper
        p.tool, p.grip_body, p.weld = ix.tool, ix.grip, ix.weld
        p.grip[:3] = self._grip.tolist()

    # ------------------------------------------------------------------ latch
    def _set_latch(self, k: int, latched: bool, opening: float = 0.0) -> None:
        self._rules[k].set_latch(self.models[k], latched, opening)
        self.latched[k] = latched
        self._params[k].latched = int(latched)

    def _mechanism_rules(self, k: int) -> None:
        """The springs' forces for the coming step and the latch's rule (PyBullet's
        ``Mechanism.pre_step``; :class:`~torchdoor.backends.mujoco.rules.MechanismRules`)."""
        rules = self._rules[k]
        if rules.apply(self.models[k], self.datas[k], self.latch_enabled):
            self.latched[k] = rules.latched
            self._params[k].latched = int(rules.latched)

    def set_latch_enabled(self, enabled: bool) -> None:
        """Whether the latch works (from the next reset: ``False`` leaves every mechanism
        free, as the checks' ``controller_opens_free`` wants it)."""
        self.latch_enabled = enabled
        for p in self._params:
            p.latch_enabled = int(enabled)

    def readout(self, k: int) -> dict[str, np.ndarray]:
        """World ``k``'s readout at its last step or reset, by name (views into the row:
        ``q``, ``qd``, ``tool``, ``quat``, ``jacobian`` (6 n), ``grip``, ``wrench``, ``opening``,
        ``handle``; :func:`~torchdoor.backends.mujoco.stepper.readout_layout`)."""
        row = self._rows[k]
        return {name: row[sl] for name, sl in self._layout.items()}

    # ------------------------------------------------------------------ Worlds
    def reset(self) -> tuple[np.ndarray, np.ndarray]:
        """Mechanism closed and latched (free where :meth:`set_latch_enabled` turned the latch
        off), the arm at the grasp configuration at rest, the grasp welded at the tool's pose
        relative to the grip there."""
        ix = self.ix
        for k, (m, d) in enumerate(zip(self.models, self.datas, strict=True)):
            mujoco.mj_resetData(m, d)
            d.qpos[ix.arm_q] = self.q_grasp[k]
            self._set_latch(k, self.latch_enabled, 0.0)
            m.eq_active0[ix.weld] = 0
            d.eq_active[ix.weld] = 0
            mujoco.mj_forward(m, d)
            m.eq_data[ix.weld, :11] = weld_data(d, ix, self._grip)
            d.eq_active[ix.weld] = 1
            mujoco.mj_forward(m, d)
            self._readout(k)
        L = self._layout
        return self._rows[:, L["q"]].copy(), self._rows[:, L["qd"]].copy()

    def step(
        self,
        rows: np.ndarray,
        bias: np.ndarray,
        gain: np.ndarray,
        n_steps: int,
        guard: tuple[np.ndarray, np.ndarray] | None,
    ) -> StepState:
        ix = self.ix
        run = [int(k) for k in rows]
        if self._lib is not None:
            self._step_in_c(run, bias, gain, n_steps, guard)
            return self.state(run)
        n = len(ix.arm_q)
        x = np.empty((len(run), 2 * n))
        for _ in range(n_steps):
            for i, k in enumerate(run):
                d = self.datas[k]
                x[i, :n] = d.qpos[ix.arm_q]
                x[i, n:] = d.qvel[ix.arm_v]
            tau = bias + (gain * x[:, None, :]).sum(-1)
            if guard is not None:
                qd = x[:, n:]
                excess = np.abs(qd) - guard[0]
                if np.fmax.reduce(excess, axis=None) > 0:
                    tau = tau - guard[1] * np.sign(qd) * np.maximum(excess, 0.0)
            for i, k in enumerate(run):
                m, d = self.models[k], self.datas[k]
                d.ctrl[ix.actuators] = tau[i]
                self._mechanism_rules(k)
                mujoco.mj_step(m, d)
        for k in run:
            self._readout(k)
        return self.state(run)

    def _step_in_c(
        self,
        run: list[int],
        bias: np.ndarray,
        gain: np.ndarray,
        n_steps: int,
        guard: tuple[np.ndarray, np.ndarray] | None,
    ) -> None:
        """:meth:`step` with the compiled loop: one call for all worlds and ``n_steps``, the
        readouts included."""
        index = np.asarray(run, dtype=np.intc)
        bias = np.ascontiguousarray(bias, dtype=np.float64)
        gain = np.ascontiguousarray(gain, dtype=np.float64)
        onset = gdamp = None
        if guard is not None:
            onset = np.ascontiguousarray(guard[0], dtype=np.float64)
            gdamp = np.ascontiguousarray(guard[1], dtype=np.float64)
        code = self._lib.torchdoor_mj_step_worlds(  # type: ignore[union-attr]
            self._model_ptrs,
            self._data_ptrs,
            self._params,
            index.ctypes.data,
            len(run),
            bias.ctypes.data,
            gain.ctypes.data,
            None if onset is None else onset.ctypes.data,
            None if gdamp is None else gdamp.ctypes.data,
            n_steps,
            self._rows.ctypes.data,
        )
        if code != 0:
            raise stepper.StepperError(f"the compiled inner loop refused world {run[-1 - code]}")
        for k in run:
            self.latched[k] = bool(self._params[k].latched)
            self._rules[k].latched = bool(self.latched[k])

    def _readout(self, k: int) -> None:
        """World ``k``'s readout row now (``torchdoor_mj_readout`` of ``stepper.c``, in C where
        it built, else the same numbers in Python)."""
        m, d, ix, row = self.models[k], self.datas[k], self.ix, self._rows[k]
        if self._lib is not None:
            code = self._lib.torchdoor_mj_readout(m._address, d._address,
                                                  ctypes.byref(self._params[k]),
                                                  row.ctypes.data)  # fmt: skip
            if code != 0:
                raise stepper.StepperError(f"the compiled readout refused world {k}")
            return
        L = self._layout
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacBody(m, d, jacp, jacr, ix.tool)
        rotated = np.zeros(3)
        mujoco.mju_mulMatVec3(rotated, d.xmat[ix.grip], self._grip)
        row[L["q"]], row[L["qd"]] = d.qpos[ix.arm_q], d.qvel[ix.arm_v]
        row[L["tool"]], row[L["quat"]] = d.xpos[ix.tool], d.xquat[ix.tool]
        row[L["jacobian"]] = np.concatenate([jacp[:, ix.arm_v], jacr[:, ix.arm_v]]).ravel()
        row[L["grip"]] = d.xpos[ix.grip] + rotated
        row[L["wrench"]] = self._grip_wrench(k)
        row[L["opening"]], row[L["handle"]] = d.qpos[ix.opening_q], d.qpos[ix.handle_q]

    def state(self, rows: Sequence[int]) -> StepState:
        """The :class:`StepState` of the worlds ``rows`` at their last step or reset."""
        r, L = self._rows[list(rows)], self._layout
        tool = r[:, L["tool"]]
        return StepState(
            q=r[:, L["q"]],
            qd=r[:, L["qd"]],
            tool=tool,
            grasp_error=np.linalg.norm(tool - r[:, L["grip"]], axis=1),
            grip_wrench=r[:, L["wrench"]],
            opening=r[:, L["opening"].start],
            handle=r[:, L["handle"].start],
            latched=self.latched[list(rows)].copy(),
        )

    def tool_kinematics(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The K tool poses and Jacobians at the worlds' current configurations, from MuJoCo's
        own kinematics (the readout after each step), float32 as the outer loop takes them:
        position (K, 3) m, orientation (K, 4) wxyz (its largest component positive, as
        pytorch-kinematics' ``matrix_to_quaternion`` picks the sign), Jacobian (K, 6, n) rows
        ``[linear; angular]``, base frame (the arm's base is MuJoCo's world origin)."""
        r, L, n = self._rows[: self.n_worlds], self._layout, len(self.ix.arm_q)
        quat = r[:, L["quat"]].copy()
        big = np.take_along_axis(quat, np.abs(quat).argmax(1)[:, None], 1)
        quat *= np.where(big < 0, -1.0, 1.0)
        jac = r[:, L["jacobian"]].reshape(-1, 6, n)
        # numpy's float64 -> float32 rounds as torch's does (to nearest): the same tensors as
        # torch.tensor(x, dtype=float32), without its slower conversion
        f32 = np.float32
        return (torch.from_numpy(r[:, L["tool"]].astype(f32)), torch.from_numpy(quat.astype(f32)),
                torch.from_numpy(jac.astype(f32)))  # fmt: skip

    def _grip_wrench(self, k: int) -> np.ndarray:
        """The weld's force and torque on the grip body (6,) N, N m, world frame: what the arm
        exerts on the mechanism (MuJoCo's constraint force on body 2 of the weld, negated)."""
        d = self.datas[k]
        rows = np.flatnonzero(
            (d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (d.efc_id == self.ix.weld)
        )
        if len(rows) != 6:
            return np.zeros(6)
        return -np.asarray(d.efc_force[rows], dtype=float)

    def first(self, m: int) -> MuJoCoWorlds:
        """The first ``m`` worlds (their models and data shared with these)."""
        if m == self.n_worlds:
            return self
        view = copy.copy(self)
        view.n_worlds = m
        view.models, view.datas = self.models[:m], self.datas[:m]
        view.q_grasp, view.latched = self.q_grasp[:m], self.latched[:m]
        view._rows = self._rows[:m]  # a view: the steps of either fill it
        return view

    def close(self) -> None:
        self.models, self.datas = [], []


def export_scene(
    task: TaskSpec,
    robot: RobotSpec,
    path: Path,
    physics: PhysicsSettings | None = None,
    dt: float = 0.002,
) -> Path:
    """Write the MuJoCo scene of ``task`` on ``robot`` to ``path`` (MJCF) as a user's own tools
    load it: the grasp welded at the arm's grasp configuration, kept as the keyframe ``home``;
    the latch open and the springs absent (torchdoor's per-step rules; the header says their
    numbers)."""
    physics = physics or PhysicsSettings()
    q_grasp, limits = grasp_and_limits(task, robot, physics, dt)
    spec, names = build_spec(task, robot, physics, dt, limits)
    model = spec.compile()
    data = mujoco.MjData(model)
    ix = _Indices(model, names)
    data.qpos[ix.arm_q] = q_grasp
    mujoco.mj_forward(model, data)
    weld = next(e for e in spec.equalities if e.name == names.grasp)
    weld.data[:11] = weld_data(data, ix, np.asarray(task.grasp.grip, dtype=float))
    spec.add_key(name="home", qpos=list(data.qpos))
    springs = [
        f"{name}: {s.spring_stiffness:g} per unit about rest {s.spring_rest:g}"
        for name, s in (("opening", task.opening), ("handle", task.handle))
        if s.spring_stiffness > 0
    ]
    latch = task.latch
    spec.comment = (
        f" torchdoor task '{task.name}' on the {robot.name}. Applied by torchdoor at every step, "
        f"not in this file: the latch (the opening joint {names.opening_joint} held within "
        f"[{task.opening.lower:g}, {latch.play:g}] until the handle joint {names.handle_joint} "
        f"reaches {latch.threshold:g}; relatched below it with the opening below "
        f"{latch.relatch_below:g}) and the return springs ({'; '.join(springs) or 'none'}). "
    )
    spec.compile()
    path.write_text(spec.to_xml())
    return path


__all__ = [
    "MuJoCoWorlds",
    "export_scene",
    "grasp_and_limits",
    "grasp_search",
    "grasp_weld_data",
    "weld_data",
]
