"""Grasp configuration with margin over the mechanism's motion
(``torchdoor.backends.pybullet.grasp``).

* the shipped tasks keep the rest-pose IK solution (their grasps, and so their learning results,
  are what they were) and it meets the margin;
* a cabinet door turned 10 degrees toward the robot, whose rest-pose grasp is close to singular
  over the lever's lift, gets a configuration with a larger margin, and there 8 N along the
  lever lifts it much further (the force that unlatches the door facing the robot);
* the margin is sampled on the motion the tool really makes: the sampled poses keep the tool's
  pose relative to the grip link, and tracking them reaches every one;
* settings are validated; ``min_sigma = min_limit = 0`` turns the search off.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pybullet as pb
import pytest

from torchdoor.backends.pybullet import grasp
from torchdoor.backends.pybullet.feasibility import apply_forces, handle_wrench
from torchdoor.backends.pybullet.world import World, _tool_orientation
from torchdoor.config import FieldError
from torchdoor.tasks.schema import load_task

KEEP_REST = grasp.GraspMarginSpec(min_sigma=0.0, min_limit=0.0)
# the inner-loop damping this comparison was measured with (the LWR4's, its wrist at 0.2 N m s/rad)
DAMPING = np.array([2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.2])


def _turned(name: str, yaw_deg: float):
    task = load_task(name)
    return dataclasses.replace(task, name=f"{task.name}_yaw{yaw_deg:+.0f}", yaw_deg=yaw_deg)


def _lever_lift(w: World, force: float, duration: float = 1.0) -> float:
    """Highest handle position reached in ``duration`` s under ``force`` N along the handle's
    direction of motion at the grip, applied as J^T F on gravity compensation."""
    w.reset()
    run = apply_forces(w, lambda w_, t: handle_wrench(w_, force, 0.0), duration, False, DAMPING)
    return run.max_handle


@pytest.mark.parametrize("name", ["door", "sliding_door", "cabinet_door", "drawer", "flap"])
def test_shipped_tasks_keep_the_rest_pose_grasp(name: str) -> None:
    w = World(load_task(name))
    rest = World(load_task(name), grasp_margin=KEEP_REST)
    assert np.array_equal(w.q_grasp, rest.q_grasp)
    assert w.grasp_quality is not None and w.grasp_quality.score(w.grasp_margin) >= 1.0
    w.close()
    rest.close()


def test_turned_cabinet_door_gets_a_grasp_with_margin() -> None:
    task = _turned("cabinet_door", 10.0)
    rest = World(task, grasp_margin=KEEP_REST)
    w = World(task)
    assert not np.allclose(w.q_grasp, rest.q_grasp)
    assert rest.grasp_quality.sigma < w.grasp_margin.min_sigma  # the problem is real
    assert w.grasp_quality.sigma > 1.2 * rest.grasp_quality.sigma
    # the chosen configuration holds the handle as the task asks
    w.robot.reset(w.q_grasp)
    err, ang = grasp.pose_error(w.robot, w.mechanism.grip_pose()[0], _tool_orientation(task))
    assert err < 1e-3 and ang < 0.01
    # and the lever moves: 8 N along it lifts it several times further than from the rest pose
    lift_rest, lift = _lever_lift(rest, 8.0), _lever_lift(w, 8.0)
    assert lift_rest < 0.5 * task.latch.threshold
    assert lift > 3.0 * lift_rest
    rest.close()
    w.close()


def test_motion_poses_follow_the_grip_link() -> None:
    w = World(load_task("cabinet_door"))
    m, orn = w.mechanism, _tool_orientation(w.task)
    p0, o0 = m.grip_pose()
    poses = grasp.motion_poses(m, orn, 4)
    assert len(poses) == 6
    np.testing.assert_allclose(poses[0][0], p0, atol=1e-12)
    # back closed and latched afterwards
    assert m.latched and m.joint_positions()[:2] == (0.0, 0.0)
    # the tool keeps its pose relative to the grip link at the target opening
    pb.resetJointState(m.body, m.handle_joint, w.task.latch.threshold, physicsClientId=w.client)
    pb.resetJointState(m.body, m.opening_joint, w.task.target, physicsClientId=w.client)
    p, o = m.grip_pose()
    r_grip0 = np.asarray(pb.getMatrixFromQuaternion(o0)).reshape(3, 3)
    r_grip = np.asarray(pb.getMatrixFromQuaternion(o)).reshape(3, 3)
    r_tool0 = np.asarray(pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
    np.testing.assert_allclose(poses[-1][0], p, atol=1e-12)
    np.testing.assert_allclose(poses[-1][1], r_grip @ r_grip0.T @ r_tool0, atol=1e-9)
    w.close()


def test_motion_margin_tracks_the_motion_and_measures_it() -> None:
    w = World(load_task("door"))
    poses = grasp.motion_poses(w.mechanism, _tool_orientation(w.task), 6)
    quality = grasp.motion_margin(w.robot, w.q_grasp, poses)
    assert quality.track_error < 1e-5
    # at the grasp itself: the smallest singular value of the tool Jacobian and limit distance
    at_grasp = grasp.motion_margin(w.robot, w.q_grasp, poses[:1])
    q = w.q_grasp
    sigma = np.linalg.svd(grasp._jacobian(w.robot, q), compute_uv=False)[-1]
    assert at_grasp.sigma == pytest.approx(sigma, rel=1e-9)
    limit = np.minimum(q - w.robot.lower, w.robot.upper - q).min()
    assert at_grasp.limit == pytest.approx(limit, rel=1e-9)
    assert quality.sigma <= at_grasp.sigma and quality.limit <= at_grasp.limit
    w.close()


def test_margin_spec_is_validated_and_scores() -> None:
    spec = grasp.GraspMarginSpec(min_sigma=0.1, min_limit=0.2)
    assert grasp.GraspMargin(0.05, 1.0, 0.0).score(spec) == pytest.approx(0.5)
    assert grasp.GraspMargin(0.5, 0.1, 0.0).score(spec) == pytest.approx(0.5)
    assert grasp.GraspMargin(0.5, 1.0, 1.0).score(spec) == -math.inf  # not followed
    assert grasp.GraspMargin(1e-6, 1e-6, 0.0).score(KEEP_REST) == math.inf
    for bad in ({"min_sigma": -1.0}, {"min_limit": -0.1}, {"waypoints": 0}):
        with pytest.raises(FieldError):
            grasp.GraspMarginSpec(**bad)


def test_ik_seeds_stay_inside_the_limits() -> None:
    w = World(load_task("door"))
    rest = np.asarray(w.robot_spec.rest_pose)
    seeds = grasp.ik_seeds(rest, w.robot.lower, w.robot.upper, w.robot_spec.ik_seeds)
    assert len(seeds) == 30
    np.testing.assert_array_equal(seeds[0], rest)
    for s in seeds:
        assert np.all(s >= w.robot.lower + grasp.LIMIT_MARGIN - 1e-12)
        assert np.all(s <= w.robot.upper - grasp.LIMIT_MARGIN + 1e-12)
    w.close()
