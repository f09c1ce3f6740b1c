"""Grasp configuration of the arm: inverse kinematics and its margin over the mechanism's motion.

The grasp fixes where the arm starts and, through the null-space pose keeping (12), the
configuration it keeps while the mechanism moves. A configuration that reaches the handle can
still be a poor one: turned 10 degrees toward the robot, the cabinet door's rest-seeded grasp
has a Jacobian whose smallest singular value is 0.035-0.06 over the opening (0.14-0.17 facing the
robot), so forces along some directions barely move the tool. :func:`motion_margin` measures
that: the arm follows the grip point through the unlatching and opening motion (damped least
squares from the grasp), and the margin is the smallest singular value of the (6, n) Jacobian and
the smallest distance to a joint limit met on the way. :func:`plan_grasp` keeps the task's
rest-pose solution when its margin is enough and otherwise searches the arm's redundancy
(IK seeds spread over base yaw, upper-arm roll and wrist flip) for the configuration with the
largest margin.

PyBullet only (the world's client); base frame, metres, radians, quaternions xyzw.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from torchdoor.backends.pybullet.arm import Robot
from torchdoor.backends.pybullet.mechanism import Mechanism
from torchdoor.config import require
from torchdoor.robots import IKSeedSpec

LIMIT_MARGIN = 0.1
"""IK solutions stay this far (rad) inside every joint limit."""


@dataclass(frozen=True)
class GraspMarginSpec:
    """When a grasp is good enough, and how the margin is sampled.

    Attributes:
        min_sigma: smallest singular value of the tool Jacobian (6, n) required over the
            motion (mixed units: m/rad for the linear rows, 1 for the angular ones).
        min_limit: smallest distance (rad) to a joint limit required over the motion.
        waypoints: poses sampled along the motion (the unlatched handle, then the opening
            from 0 to the task's target in equal steps).
        max_track_error: a motion the arm follows worse than this (m) counts as unreachable.

    ``min_sigma = min_limit = 0`` keeps the rest-pose solution whatever its margin.
    """

    min_sigma: float = 0.08
    min_limit: float = 0.2
    waypoints: int = 6
    max_track_error: float = 1e-3

    def __post_init__(self) -> None:
        require(self.min_sigma >= 0, "min_sigma", "must be >= 0")
        require(self.min_limit >= 0, "min_limit", "must be >= 0 rad")
        require(self.waypoints >= 1, "waypoints", "must be >= 1")
        require(self.max_track_error > 0, "max_track_error", "must be > 0 m")


@dataclass(frozen=True)
class GraspMargin:
    """Margin of one arm configuration over the mechanism's motion.

    Attributes:
        sigma: smallest singular value of the (6, n) Jacobian met on the way.
        limit: smallest distance to a joint limit met on the way (rad).
        track_error: worst tool-to-grip distance while following the motion (m).
    """

    sigma: float
    limit: float
    track_error: float

    def score(self, spec: GraspMarginSpec) -> float:
        """``min(sigma / min_sigma, limit / min_limit)``: >= 1 is good enough, -inf unreachable."""
        if not self.track_error <= spec.max_track_error:
            return -math.inf
        return min(
            self.sigma / spec.min_sigma if spec.min_sigma > 0 else math.inf,
            self.limit / spec.min_limit if spec.min_limit > 0 else math.inf,
        )


def _matrix(quat_xyzw: list[float] | np.ndarray) -> np.ndarray:
    return np.asarray(pb.getMatrixFromQuaternion(list(quat_xyzw))).reshape(3, 3)


def _jacobian(robot: Robot, q: np.ndarray) -> np.ndarray:
    zeros = [0.0] * robot.N_JOINTS
    lin, ang = pb.calculateJacobian(
        robot.body,
        robot.tool_link,
        [0, 0, 0],
        q.tolist(),
        zeros,
        zeros,
        physicsClientId=robot.client,
    )
    return np.vstack([np.asarray(lin), np.asarray(ang)])


def solve_ik(
    robot: Robot,
    target_pos: np.ndarray,
    target_orn: list[float],
    seed: np.ndarray,
    iterations: int = 200,
    tolerance: float = 1e-3,
) -> np.ndarray:
    """Arm configuration (n,) rad with the tool at ``target_pos`` / ``target_orn`` (xyzw).

    PyBullet's damped least-squares IK seeded with ``seed``, then refined on the full pose with
    the null space pulling toward ``seed``; joints stay ``LIMIT_MARGIN`` inside their limits.
    Leaves the arm at the solution. The caller checks how close it came.
    """
    r = robot
    r.reset(seed.copy())
    lower, upper = r.lower + LIMIT_MARGIN, r.upper - LIMIT_MARGIN
    sol = pb.calculateInverseKinematics(
        r.body,
        r.tool_link,
        target_pos.tolist(),
        target_orn,
        lowerLimits=lower.tolist(),
        upperLimits=upper.tolist(),
        jointRanges=(upper - lower).tolist(),
        restPoses=seed.tolist(),
        maxNumIterations=200,
        residualThreshold=1e-6,
        physicsClientId=r.client,
    )
    q = np.clip(np.asarray(sol[: r.N_JOINTS]), lower, upper)
    r_target = _matrix(target_orn)
    for _ in range(iterations):
        r.reset(q)
        pos, orn = r.tool_pose()
        dpos = target_pos - pos
        r_err = r_target @ _matrix(orn).T  # world-frame rotation taking the tool to the target
        cos = max(-1.0, min(1.0, (np.trace(r_err) - 1) / 2))
        ang = math.acos(cos)
        vee = np.array(
            [r_err[2, 1] - r_err[1, 2], r_err[0, 2] - r_err[2, 0], r_err[1, 0] - r_err[0, 1]]
        )
        drot = vee / (2 * math.sin(ang)) * ang if ang > 1e-9 else 0.5 * vee
        if np.linalg.norm(dpos) < tolerance * 1e-3 and abs(ang) < 1e-6:
            break
        J = _jacobian(r, q)
        pinv = J.T @ np.linalg.inv(J @ J.T + 1e-6 * np.eye(6))
        null = np.eye(r.N_JOINTS) - pinv @ J
        dq = pinv @ np.concatenate([dpos, drot]) + 0.1 * null @ (seed - q)
        q = np.clip(q + dq, lower, upper)
    r.reset(q)
    return q


def pose_error(
    robot: Robot, target_pos: np.ndarray, target_orn: list[float]
) -> tuple[float, float]:
    """(position error m, orientation error rad) of the arm's current tool pose."""
    pos, orn = robot.tool_pose()
    err = float(np.linalg.norm(pos - target_pos))
    ang = 2 * math.acos(min(1.0, abs(float(np.dot(orn, target_orn)))))
    return err, ang


def motion_poses(
    mechanism: Mechanism, tool_orn: list[float], n: int
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Tool poses ``(position (3,), rotation (3, 3))`` along the mechanism's motion.

    The grasp pose, then the handle at its latch threshold with the opening at ``i / n`` of the
    task's target, ``i = 0 .. n``: the tool keeps its pose relative to the grip link (the grasp
    is a fixed constraint). The mechanism is put back closed and latched afterwards.
    """
    task, body, c = mechanism.task, mechanism.body, mechanism.client
    p0, o0 = mechanism.grip_pose()
    tool_in_grip = _matrix(o0).T @ _matrix(tool_orn)
    poses = [(p0, _matrix(tool_orn))]
    for i in range(n + 1):
        pb.resetJointState(
            body, mechanism.handle_joint, task.latch.threshold, 0.0, physicsClientId=c
        )
        pb.resetJointState(
            body, mechanism.opening_joint, task.target * i / n, 0.0, physicsClientId=c
        )
        p, o = mechanism.grip_pose()
        poses.append((p, _matrix(o) @ tool_in_grip))
    mechanism.reset()
    return poses


def motion_margin(
    robot: Robot, q: np.ndarray, poses: list[tuple[np.ndarray, np.ndarray]], steps: int = 50
) -> GraspMargin:
    """Margin of configuration ``q`` (n,) while the tool follows ``poses`` (damped LS from q)."""
    q = np.asarray(q, dtype=float).copy()
    sigma, limit, worst = math.inf, math.inf, 0.0
    for target, rot in poses:
        err = np.zeros(6)
        for _ in range(steps):
            robot.reset(q)
            pos, orn = robot.tool_pose()
            r_err = rot @ _matrix(orn).T
            vee = 0.5 * np.array(
                [r_err[2, 1] - r_err[1, 2], r_err[0, 2] - r_err[2, 0], r_err[1, 0] - r_err[0, 1]]
            )
            err = np.concatenate([target - pos, vee])
            if np.linalg.norm(err) < 1e-6:
                break
            J = _jacobian(robot, q)
            q = np.clip(
                q + J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), err), robot.lower, robot.upper
            )
        worst = max(worst, float(np.linalg.norm(err[:3])))
        sigma = min(sigma, float(np.linalg.svd(_jacobian(robot, q), compute_uv=False)[-1]))
        limit = min(limit, float(np.min(np.minimum(q - robot.lower, robot.upper - q))))
    return GraspMargin(sigma=sigma, limit=limit, track_error=worst)


def random_seeds(lower: np.ndarray, upper: np.ndarray, n: int) -> Iterator[np.ndarray]:
    """``n`` IK seeds (n,) rad drawn uniformly ``LIMIT_MARGIN`` inside the joint limits, the
    same for every call (a generator seeded with 0): the search's last resort for an arm whose
    redundancy the structured seeds of :func:`ik_seeds` do not span."""
    rng = np.random.default_rng(0)
    for _ in range(n):
        yield rng.uniform(lower + LIMIT_MARGIN, upper - LIMIT_MARGIN)


def ik_seeds(
    rest: np.ndarray, lower: np.ndarray, upper: np.ndarray, roles: IKSeedSpec | None = None
) -> list[np.ndarray]:
    """IK seeds spread over the arm's redundancy around ``rest`` (n,) rad, deterministic order.

    Base yaw offsets of 0, +-0.3, +-0.6 rad, upper-arm roll offsets of 0 and +-0.8 rad, and
    each with the wrist flipped (the first and last wrist joints turned by pi, the middle one
    mirrored), the other branch of a spherical wrist; clipped ``LIMIT_MARGIN`` inside the limits.
    ``roles`` names the joints (default: the LWR4's, joints 1 and 3, wrist 5-6-7); an arm
    without ``flip_joints`` gets no flipped seeds.
    """
    roles = roles or IKSeedSpec()
    out = []
    for flip in (False, True) if roles.flip_joints else (False,):
        for d3 in (0.0, 0.8, -0.8):
            for d1 in (0.0, 0.3, -0.3, 0.6, -0.6):
                q = np.asarray(rest, dtype=float).copy()
                q[roles.yaw_joint] += d1
                q[roles.roll_joint] += d3
                if flip:
                    a, b, c = roles.flip_joints
                    q[a] += math.pi if q[a] <= 0 else -math.pi
                    q[b] = -q[b]
                    q[c] += math.pi if q[c] <= 0 else -math.pi
                out.append(np.clip(q, lower + LIMIT_MARGIN, upper - LIMIT_MARGIN))
    return out
