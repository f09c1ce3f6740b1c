"""Every task file of ``configs/tasks`` and of the variant suite ``configs/tasks/variants``, held
by every shipped arm, passes the mechanism checks of
:mod:`torchdoor.backends.pybullet.feasibility` (the same function the mechanism generator
rejects its samples with): it loads, is grasped, holds while latched, opens once the handle has
moved past its threshold, opens with the Niemeyer–Slotine controller alone once free, relatches
when let go; a knob only turns under a torque (paper Sec. II and IV).

An arm that cannot do one of these for a task is listed in :data:`KNOWN_MISSES`, with its reason
(measured, docs/robot_schema.md): the test then checks that the miss is still the one
recorded, so a change that cures it or breaks something else shows.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest
import torch

from torchdoor.backends.pybullet.feasibility import (
    CHECKS,
    check_mechanism,
    handle_is_turned,
    joint_direction,
)
from torchdoor.backends.pybullet.world import GraspError, World
from torchdoor.paths import ROBOTS_DIR, TASKS_DIR
from torchdoor.robots import load_robot
from torchdoor.tasks.schema import TaskSpec, builtin_tasks, load_task

VARIANTS_DIR = TASKS_DIR / "variants"  # test suite of other mechanisms (docs/task_schema.md)
VARIANTS = sorted(VARIANTS_DIR.glob("*.yaml"))
TASKS = sorted(p.stem for p in TASKS_DIR.glob("*.yaml")) + [str(p) for p in VARIANTS]
ROBOTS = sorted(p.stem for p in ROBOTS_DIR.glob("*.yaml"))
PAPER_TASKS = {"door", "sliding_door", "cabinet_door", "drawer", "flap"}
KNOWN_MISSES: dict[tuple[str, str], set[str]] = {
    # the low drawer grasped from above: 0.63 m up at the Panda's mount, beyond its reach with
    # the tool pointing down (the mount that reaches the shipped tasks' handles;
    # docs/robot_schema.md)
    ("panda", "drawer_press_in"): {"reach"},
    # the iiwa: 6 N at the handle opens the door turned 15 degrees only to 0.09 of 0.45 rad in
    # 6 s (the controller and the learner push up to 40 N; docs/robot_schema.md)
    ("iiwa", "cabinet_door_yaw15"): {"handle_force_opens"},
    # the FR3 at the Panda's mount: the same low drawer out of reach; the flap hinged at its
    # bottom turns joint 5 past its FR3 limit (+-2.81 rad, the Panda's +-2.90) as it opens
    ("fr3", "drawer_press_in"): {"reach"},
    ("fr3", "flap_bottom_hinge"): {"handle_force_opens", "controller_opens_free"},
}
"""(robot, variant) -> the checks that arm is known to fail there, and why (measured). The shipped
tasks have none: every arm passes every check on them."""


def _id(name: str) -> str:
    return f"variants/{Path(name).stem}" if name.endswith(".yaml") else name


@pytest.fixture(scope="module")
def worlds() -> Iterator[Callable[[str, str], World | None]]:
    """One World per (robot, task) for the whole module (the grasp IK is solved once); None
    where the arm cannot reach the task."""
    cache: dict[tuple[str, str], World] = {}

    def get(robot: str, name: str) -> World | None:
        if (robot, name) not in cache:
            try:
                cache[(robot, name)] = World(load_task(name), robot=load_robot(robot))
            except GraspError:
                cache[(robot, name)] = None
        return cache[(robot, name)]

    yield get
    for w in cache.values():
        if w is not None:
            w.close()


# ---------------------------------------------------------------------------- the files
def test_the_papers_five_tasks_are_shipped() -> None:
    assert set(builtin_tasks()) >= PAPER_TASKS


def test_the_three_arms_are_shipped() -> None:
    assert {"lwr4", "iiwa", "panda"} <= set(ROBOTS)


def test_variants_are_named_apart_from_shipped_tasks() -> None:
    """``load_task`` names a variant by its file stem, which must not be a shipped task's name."""
    stems = [p.stem for p in VARIANTS]
    assert len(stems) >= 14
    assert not set(stems) & set(builtin_tasks())


@pytest.mark.parametrize("name", TASKS, ids=_id)
def test_task_loads_and_validates(name: str) -> None:
    task = load_task(name)
    assert isinstance(task, TaskSpec)
    assert task.name == Path(name).stem  # a variant is given by path and named by its stem
    assert task.description
    assert 0 < task.target <= task.opening.upper
    assert 0 < task.latch.threshold < task.handle.upper
    assert task.latch.play < task.latch.relatch_below < task.target
    assert task.measure == ("angle" if task.opening.type == "revolute" else "distance")


TORQUE_TASKS = [t for t in sorted(p.stem for p in TASKS_DIR.glob("*.yaml"))
                if load_task(t).learn_torques]  # fmt: skip


def test_torque_tasks_are_shipped() -> None:
    """At least two mechanisms that only a torque unlatches (issue 13)."""
    assert len(TORQUE_TASKS) >= 2


# ---------------------------------------------------------------------------- the checks
def _check_cases() -> list:
    """(robot, task) pairs: the LWR4 on the shipped tasks in the fast tier, the other arms and the
    variants in the slow one."""
    return [
        pytest.param(
            robot,
            name,
            id=f"{robot}-{_id(name)}",
            marks=() if robot == "lwr4" and name in SHIPPED else pytest.mark.slow,
        )
        for robot in ROBOTS
        for name in TASKS
    ]


SHIPPED = {p.stem for p in TASKS_DIR.glob("*.yaml")}


@pytest.mark.parametrize(("robot", "name"), _check_cases())
def test_mechanism_checks_pass(robot: str, name: str, worlds) -> None:
    world = worlds(robot, name)
    task = load_task(name)
    report = check_mechanism(task, load_robot(robot), world=world)
    if world is None:  # unreachable: the one check that ran says so
        assert [f.check for f in report.failures] == ["reach"]
        assert KNOWN_MISSES.get((robot, task.name)) == {"reach"}, report.failures[0].message
        return
    expected = {"reach", "holds_pull", "holds_push", "weak_force_keeps_latch",
                "handle_force_opens", "controller_opens_free", "spring_relatches"}  # fmt: skip
    if load_task(name).learn_torques:
        expected |= {"knob_cannot_be_forced", "capped_torque_unlatches"}
    assert set(report.checked) == expected
    failed = {f.check for f in report.failures}
    known = KNOWN_MISSES.get((robot, Path(name).stem), set())
    assert failed == known, "\n".join(map(str, report.failures))


def test_a_check_failure_names_the_check() -> None:
    """A mechanism that does not latch (its latch frees at the handle's rest position... here:
    a threshold the handle's spring preload already passes) fails with the check's name and
    what went wrong, and ``stop_at_first`` returns at that check."""
    import dataclasses

    task = load_task("door")
    weak = dataclasses.replace(task, name="door_weak_latch",
                               latch=dataclasses.replace(task.latch, threshold=0.01))  # fmt: skip
    report = check_mechanism(weak, stop_at_first=True)
    assert not report.passed
    first = report.failures[0]
    assert first.check in CHECKS and first.check != "reach"
    assert first.message and str(first).startswith(first.check + ": ")
    assert report.checked[-1] == first.check  # nothing ran after it


def test_an_unreachable_mechanism_fails_reach() -> None:
    import dataclasses

    far = dataclasses.replace(load_task("door"), name="door_far", position=(3.0, 0.0, 0.45))
    report = check_mechanism(far)
    assert [f.check for f in report.failures] == ["reach"]
    assert "cannot reach" in report.failures[0].message


# ---------------------------------------------------------------------------- kinematics
@pytest.mark.parametrize("name", ["door", "drawer", "knob_door"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_tool_pose_matches_kinematics(robot: str, name: str, worlds) -> None:
    """PyBullet's tool frame equals the robot file's kinematics while the arm moves."""
    w = worlds(robot, name)
    assert w is not None
    kin = w.robot_spec.kinematics(torch.float64)
    damping = np.asarray(w.robot_spec.joint_damping)
    w.reset(latched=False)
    zeros = w.robot._zeros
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
        w.inner_step(np.asarray(lin).T @ (6.0 * joint_direction(w, "opening")), damping)
    assert checked == 6
    assert w.mechanism.joint_positions()[0] > 0.01, "the arm did not move"


@pytest.mark.parametrize("name", TORQUE_TASKS)
@pytest.mark.parametrize("robot", ROBOTS)
def test_a_torque_tasks_handle_is_a_knob(robot: str, name: str, worlds) -> None:
    assert handle_is_turned(worlds(robot, name))
