"""Every task file of ``configs/tasks`` and of the variant suite ``configs/tasks/variants``:
loads, is grasped, holds while latched, opens once the handle has moved past its threshold, and
opens with the Niemeyer–Slotine controller alone once free (paper Sec. II and IV).

The simulations are deterministic (PyBullet ``DIRECT``, no random numbers) and short: each test
simulates at most a few seconds with the inner loop at 2 ms. Forces are applied at the grip point
as ``tau = J^T F`` (PyBullet's tool Jacobian) on top of gravity compensation, through
:meth:`World.inner_step`; the opening and handle directions are the grip point's directions of
motion under each mechanism joint, recomputed from the current mechanism state.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest
import torch

from torchdoor.controller import ControllerConfig, OuterLoop, joint_torque, posture_torque
from torchdoor.kinematics import ArmKinematics
from torchdoor.paths import TASKS_DIR
from torchdoor.sim.task import TaskSpec, builtin_tasks, load_task
from torchdoor.sim.world import World

VARIANTS_DIR = TASKS_DIR / "variants"  # test suite of other mechanisms (docs/task_schema.md)
VARIANTS = sorted(VARIANTS_DIR.glob("*.yaml"))
# shipped tasks by name; variants by path (load_task takes both), with ids like variants/door_push
TASKS = sorted(p.stem for p in TASKS_DIR.glob("*.yaml")) + [
    pytest.param(str(p), id=f"variants/{p.stem}") for p in VARIANTS
]
PAPER_TASKS = {"door", "sliding_door", "cabinet_door", "drawer", "flap"}

DAMPING = np.array([2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.2])  # inner-loop D (N m s/rad)
OUTER_DT = 0.05  # s, paper Sec. IV
LIMIT_MARGIN = 0.05  # rad: no joint may come closer to a limit before the target is reached
HOLD_FORCE = 30.0  # N along the opening direction, against a latched mechanism
HANDLE_FORCE = 8.0  # N along the handle's direction: above every task's unlatch force
OPEN_FORCE = 6.0  # N along the opening direction: above every task's opening force
WEAK_HANDLE_FORCE = 3.0  # N: below every task's unlatch force
HANDLE_TORQUE = 0.6  # N m about a knob's axis: above every torque task's unlatch torque
WEAK_HANDLE_TORQUE = 0.1  # N m: below every torque task's unlatch torque


# ---------------------------------------------------------------------------- helpers
@pytest.fixture(scope="module")
def worlds() -> Iterator[Callable[[str], World]]:
    """One World per task for the whole module (grasp IK is solved once); reset by each test."""
    cache: dict[str, World] = {}

    def get(name: str) -> World:
        if name not in cache:
            cache[name] = World(load_task(name))
        return cache[name]

    yield get
    for w in cache.values():
        w.close()


@pytest.fixture(scope="module")
def kin() -> ArmKinematics:
    return ArmKinematics(dtype=torch.float64)


def joint_direction(w: World, which: str) -> np.ndarray:
    """Unit direction (3,) in which the grip point moves when joint ``which`` increases.

    ``which`` is ``"opening"`` or ``"handle"``. For a revolute joint it is ``a x (grip - o)``,
    ``a`` the world joint axis and ``o`` a point on it (the child link's URDF frame origin); for
    a prismatic joint it is the axis itself.
    """
    m = w.mechanism
    j = m.opening_joint if which == "opening" else m.handle_joint
    info = pb.getJointInfo(m.body, j, physicsClientId=w.client)
    link = pb.getLinkState(m.body, j, computeForwardKinematics=True, physicsClientId=w.client)
    rot = np.asarray(pb.getMatrixFromQuaternion(link[5])).reshape(3, 3)
    axis = rot @ np.asarray(info[13])
    if info[2] == pb.JOINT_REVOLUTE:
        grip, _ = m.grip_pose()
        d = np.cross(axis, grip - np.asarray(link[4]))
    else:
        d = axis
    return d / np.linalg.norm(d)


def joint_axis(w: World, which: str) -> tuple[np.ndarray, np.ndarray]:
    """World axis (3,) of joint ``which`` and the grip's lever arm (3,) from a point on it."""
    m = w.mechanism
    j = m.opening_joint if which == "opening" else m.handle_joint
    info = pb.getJointInfo(m.body, j, physicsClientId=w.client)
    link = pb.getLinkState(m.body, j, computeForwardKinematics=True, physicsClientId=w.client)
    rot = np.asarray(pb.getMatrixFromQuaternion(link[5])).reshape(3, 3)
    grip, _ = m.grip_pose()
    return rot @ np.asarray(info[13]), grip - np.asarray(link[4])


def handle_is_turned(w: World) -> bool:
    """A knob: a revolute handle whose axis passes through the grip, so that turning it moves
    the grip point not at all and only a tool torque about the axis unlatches it."""
    if w.task.handle.type != "revolute":
        return False
    axis, arm = joint_axis(w, "handle")
    return bool(np.linalg.norm(np.cross(axis, arm)) < 1e-3)


def handle_wrench(w: World, force: float, torque: float) -> np.ndarray:
    """The tool wrench (6,) that works the handle: ``force`` N along its direction of motion
    (a lever, knob slid, lift), or ``torque`` N m about its axis for a knob that is turned."""
    wrench = np.zeros(6)
    if handle_is_turned(w):
        axis, _ = joint_axis(w, "handle")
        wrench[3:] = torque * axis / np.linalg.norm(axis)
    else:
        wrench[:3] = force * joint_direction(w, "handle")
    return wrench


def joint_margin(w: World) -> float:
    """Smallest distance (rad) of any arm joint to its limit."""
    q, _ = w.robot.state()
    return float(np.minimum(q - w.robot.lower, w.robot.upper - q).min())


@dataclass
class Run:
    max_opening: float = 0.0
    max_handle: float = 0.0
    released: bool = False
    t_target: float | None = None
    min_margin: float = np.inf  # until the target is reached
    max_grasp_error: float = 0.0


def apply_forces(
    w: World, force: Callable[[World, float], np.ndarray], duration: float, stop_at_target: bool
) -> Run:
    """Apply the grip force ``force(world, t)`` (3,) N, or the wrench (6,) [N; N m], for
    ``duration`` s through the tool Jacobian; record the motion."""
    run = Run()
    zeros = [0.0] * 7
    for k in range(round(duration / w.dt)):
        t = k * w.dt
        q, _ = w.robot.state()
        lin, ang = pb.calculateJacobian(
            w.robot.body, w.robot.tool_link, [0, 0, 0], q.tolist(), zeros, zeros,
            physicsClientId=w.client,
        )  # fmt: skip
        f = np.asarray(force(w, t), dtype=float)
        tau = np.asarray(lin).T @ f[:3]
        if f.shape[0] == 6:
            tau = tau + np.asarray(ang).T @ f[3:]
        w.inner_step(tau, DAMPING)
        opening, handle, _, _ = w.mechanism.joint_positions()
        run.max_opening = max(run.max_opening, opening)
        run.max_handle = max(run.max_handle, handle)
        run.released |= not w.mechanism.latched
        if k % 25 == 0:
            run.max_grasp_error = max(run.max_grasp_error, w.grasp_error())
        if run.t_target is None:
            run.min_margin = min(run.min_margin, joint_margin(w))
            if opening >= w.task.target:
                run.t_target = t + w.dt
                if stop_at_target:
                    break
    run.max_grasp_error = max(run.max_grasp_error, w.grasp_error())
    return run


def unlatch_and_open(w: World, t: float) -> np.ndarray:
    """Move the handle (without pushing the panel back) until the panel is out of its frame;
    pull along the opening direction from 0.3 s on. A knob is turned by a torque instead."""
    d_o = joint_direction(w, "opening")
    wrench = np.zeros(6)
    if w.mechanism.joint_positions()[0] < 2 * w.task.latch.relatch_below:
        if handle_is_turned(w):
            wrench += handle_wrench(w, 0.0, HANDLE_TORQUE)
        else:
            d_h = joint_direction(w, "handle")
            d_h = d_h - (d_h @ d_o) * d_o
            wrench[:3] += HANDLE_FORCE * d_h / np.linalg.norm(d_h)
    if t >= 0.3:
        wrench[:3] += OPEN_FORCE * d_o
    return wrench


def controller_only(
    w: World, kin: ArmKinematics, duration: float, push: float = 8.0, t_push: float = 0.3
) -> Run:
    """The outer loop at 0.05 s: a ``push`` (N) along the opening direction for ``t_push`` s,
    then the Niemeyer–Slotine force (6) alone along the filtered direction of motion (5), plus
    the null-space posture torque toward the grasp pose, composed by (12)."""
    cfg = ControllerConfig(
        kp=50.0, v_d=0.2, lam=100.0, max_force=40.0, null_stiffness=5.0, null_damping=0.5
    )
    outer = OuterLoop(1, cfg, OUTER_DT, dtype=torch.float64)
    q_pref = torch.as_tensor(w.q_grasp, dtype=torch.float64)[None]
    inner = round(OUTER_DT / w.dt)
    run = Run()
    for step in range(round(duration / OUTER_DT)):
        t = step * OUTER_DT
        q, qd = w.robot.state()
        q_t = torch.as_tensor(q)[None]
        pos, quat_wxyz, J = kin.forward_and_jacobian(q_t)
        wrench = outer.observe(pos, quat_wxyz)["wrench"]
        if t < t_push:
            wrench = torch.zeros(1, 6, dtype=torch.float64)
            wrench[0, :3] = torch.as_tensor(push * joint_direction(w, "opening"))
        tau_n = posture_torque(
            q_t, torch.as_tensor(qd)[None], q_pref, cfg.null_stiffness, cfg.null_damping
        )
        tau = joint_torque(J, wrench, tau_n, cfg.pinv_damping)[0].numpy()
        for _ in range(inner):
            w.inner_step(tau, DAMPING)
        opening, handle, _, _ = w.mechanism.joint_positions()
        run.max_opening = max(run.max_opening, opening)
        run.max_handle = max(run.max_handle, handle)
        run.max_grasp_error = max(run.max_grasp_error, w.grasp_error())
        run.min_margin = min(run.min_margin, joint_margin(w))
        if opening >= w.task.target:
            run.t_target = t + OUTER_DT
            break
    return run


# ---------------------------------------------------------------------------- tests
def test_the_papers_five_tasks_are_shipped() -> None:
    assert set(builtin_tasks()) >= PAPER_TASKS


def test_variants_are_named_apart_from_shipped_tasks() -> None:
    """``load_task`` names a variant by its file stem, which must not be a shipped task's name."""
    stems = [p.stem for p in VARIANTS]
    assert len(stems) >= 14
    assert not set(stems) & set(builtin_tasks())


@pytest.mark.parametrize("name", TASKS)
def test_task_loads_and_validates(name: str) -> None:
    task = load_task(name)
    assert isinstance(task, TaskSpec)
    assert task.name == Path(name).stem  # a variant is given by path and named by its stem
    assert task.description
    assert 0 < task.target <= task.opening.upper
    assert 0 < task.latch.threshold < task.handle.upper
    assert task.latch.play < task.latch.relatch_below < task.target
    assert task.measure == ("angle" if task.opening.type == "revolute" else "distance")


@pytest.mark.parametrize("name", TASKS)
def test_grasp_after_reset(name: str, worlds) -> None:
    w = worlds(name)
    w.reset()
    assert w.grasp_error() < 1e-4
    assert joint_margin(w) > 0.3, "the grasp pose is too close to a joint limit"
    opening, handle, _, _ = w.mechanism.joint_positions()
    assert opening == 0.0 and handle == 0.0
    assert w.mechanism.latched


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["pull_open", "push_closed"])
@pytest.mark.parametrize("name", TASKS)
def test_latched_mechanism_holds(name: str, sign: float, worlds) -> None:
    """30 N along (or against) the opening direction for 2 s: the latch only gives its play."""
    w = worlds(name)
    w.reset()
    run = apply_forces(
        w, lambda w_, t: sign * HOLD_FORCE * joint_direction(w_, "opening"), 2.0, False
    )
    assert not run.released
    assert run.max_opening <= w.task.latch.play + 1e-3
    assert run.max_handle < w.task.latch.threshold
    assert run.max_grasp_error < 1e-3


@pytest.mark.parametrize("name", TASKS)
def test_weak_handle_force_keeps_latch(name: str, worlds) -> None:
    w = worlds(name)
    w.reset()
    run = apply_forces(
        w, lambda w_, t: handle_wrench(w_, WEAK_HANDLE_FORCE, WEAK_HANDLE_TORQUE), 1.0, False
    )
    assert run.max_handle < w.task.latch.threshold
    assert not run.released


@pytest.mark.parametrize("name", TASKS)
def test_handle_past_threshold_releases_then_force_opens(name: str, worlds) -> None:
    w = worlds(name)
    w.reset()
    run = apply_forces(w, unlatch_and_open, 6.0, True)
    assert run.max_handle >= w.task.latch.threshold
    assert run.released
    assert run.t_target is not None, f"reached only {run.max_opening:.3f} of {w.task.target}"
    assert run.min_margin > LIMIT_MARGIN
    assert run.max_grasp_error < 0.01


@pytest.mark.parametrize("name", TASKS)
def test_controller_alone_opens_free_mechanism(name: str, worlds, kin) -> None:
    """Paper Sec. II: once free, a short push and then the controller alone open the mechanism."""
    w = worlds(name)
    w.reset(latched=False)
    run = controller_only(w, kin, duration=4.0)
    assert run.t_target is not None, f"reached only {run.max_opening:.3f} of {w.task.target}"
    assert run.min_margin > LIMIT_MARGIN
    assert run.max_grasp_error < 0.01


@pytest.mark.parametrize("name", TASKS)
def test_tool_pose_matches_kinematics(name: str, worlds, kin) -> None:
    """PyBullet's tool frame equals torchdoor.kinematics.forward() while the arm moves."""
    w = worlds(name)
    w.reset(latched=False)
    zeros = [0.0] * 7
    checked = 0
    for k in range(600):
        q, _ = w.robot.state()
        if k % 100 == 0:
            pos, quat_wxyz = kin.forward(torch.as_tensor(q)[None])
            pb_pos, pb_xyzw = w.robot.tool_pose()
            np.testing.assert_allclose(pos[0].numpy(), pb_pos, atol=1e-6)
            pb_wxyz = np.roll(pb_xyzw, 1) / np.linalg.norm(pb_xyzw)  # PyBullet: float32 quaternion
            ours = quat_wxyz[0].numpy() / np.linalg.norm(quat_wxyz[0].numpy())
            angle = 2 * np.arccos(min(1.0, abs(float(ours @ pb_wxyz))))
            assert angle < 1e-5
            checked += 1
        lin, _ = pb.calculateJacobian(
            w.robot.body, w.robot.tool_link, [0, 0, 0], q.tolist(), zeros, zeros,
            physicsClientId=w.client,
        )  # fmt: skip
        w.inner_step(np.asarray(lin).T @ (OPEN_FORCE * joint_direction(w, "opening")), DAMPING)
    assert checked == 6
    assert w.mechanism.joint_positions()[0] > 0.01, "the arm did not move"


@pytest.mark.parametrize("name", TASKS)
def test_spring_returns_handle_and_latch_reengages(name: str, worlds) -> None:
    w = worlds(name)
    w.reset()
    run = apply_forces(w, lambda w_, t: handle_wrench(w_, HANDLE_FORCE, HANDLE_TORQUE), 1.5, False)
    assert run.released
    apply_forces(w, lambda w_, t: np.zeros(3), 1.0, False)
    opening, handle, _, _ = w.mechanism.joint_positions()
    assert handle < 0.1 * w.task.latch.threshold
    assert opening < w.task.latch.relatch_below
    assert w.mechanism.latched


TORQUE_TASKS = [
    t for t in sorted(p.stem for p in TASKS_DIR.glob("*.yaml")) if load_task(t).learn_torques
]


def test_torque_tasks_are_shipped() -> None:
    """At least two mechanisms that only a torque unlatches (issue 13)."""
    assert len(TORQUE_TASKS) >= 2


@pytest.mark.parametrize("name", TORQUE_TASKS)
def test_a_knob_cannot_be_forced_open(name: str, worlds) -> None:
    """A torque task's handle is a knob: the grip sits on its axis, so no force turns it (the
    reason the task needs torques) — 8 N in any of six directions leaves it latched."""
    w = worlds(name)
    assert handle_is_turned(w)
    for direction in np.vstack([np.eye(3), -np.eye(3)]):
        w.reset()
        run = apply_forces(w, lambda w_, t, d=direction: HANDLE_FORCE * d, 1.0, False)
        assert run.max_handle < w.task.latch.threshold
        assert not run.released


@pytest.mark.parametrize("name", TORQUE_TASKS)
def test_torque_past_threshold_without_overspeed(name: str, worlds) -> None:
    """The torque cap of a torque task (``safe_torque``) turns the knob past its threshold, and
    keeps every joint below its speed limit while it does."""
    from torchdoor.interface import RolloutConfig
    from torchdoor.sim.rollout import safe_torque

    w = worlds(name)
    damping = np.asarray(RolloutConfig().damping_for(True))
    cap = safe_torque(damping, w.robot.velocity_limits)
    assert cap > HANDLE_TORQUE  # the unlatching torque is within what exploration may apply
    w.reset()
    zeros = [0.0] * 7
    fastest = 0.0
    for _ in range(500):
        q, qd = w.robot.state()
        _, ang = pb.calculateJacobian(
            w.robot.body, w.robot.tool_link, [0, 0, 0], q.tolist(), zeros, zeros,
            physicsClientId=w.client,
        )  # fmt: skip
        w.inner_step(np.asarray(ang).T @ handle_wrench(w, 0.0, cap)[3:], damping)
        fastest = max(fastest, float(np.max(np.abs(qd) / w.robot.velocity_limits)))
    assert not w.mechanism.latched
    assert fastest < 1.0
