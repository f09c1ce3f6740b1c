"""A task file and a robot file compiled to one MuJoCo scene (an :class:`mujoco.MjSpec`).

The same files PyBullet reads, no MuJoCo-specific task files:

* **the arm**: the robot file's URDF as :func:`torchdoor.robots.robot_urdf` prepares it (held
  joints fixed, the tool link added), imported by MuJoCo with its base at the world origin and
  static bodies kept (``fusestatic`` off, so the tool frame stays a body); every arm body
  gravity-compensated through its joint's actuator (``gravcomp`` 1, ``actuatorgravcomp``), one
  torque motor per joint whose total force, gravity compensation included, is clipped at the
  joint's torque limit — the PyBullet inner loop's ``clip(law + g(q))``; the robot file's
  armature on each joint; no joint damping or friction of its own (the inner loop damps);
* **the mechanism**: a fixed frame at the task's position and yaw (in the arm's base frame,
  :func:`torchdoor.tasks.schema.yaw_matrix`) carrying the task's two bodies in its order, each
  with its joint (hinge or slide, the task's axis, limits, damping; Coulomb friction as
  ``frictionloss``), the task's box masses and inertias at their offsets, and visual boxes;
* **the grasp**: a weld equality between the tool body and the grip body, anchored at the grip
  point; its relative pose is set when a world grasps (:mod:`torchdoor.backends.mujoco.world`);
* no contacts at all (the arm meets the mechanism through the grasp alone, as in PyBullet).

The springs and the latch are torchdoor's rules, applied by the world at every step (a return
spring as a joint force, the latch by switching the opening joint's range), so the scene a user
exports (:func:`torchdoor.backends.mujoco.world.export_scene`) has its latch open and no springs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from torchdoor.interface import PhysicsSettings
from torchdoor.robots import RobotSpec, load_robot, robot_urdf
from torchdoor.rollout.protocol import ArmLimits
from torchdoor.tasks.schema import BodySpec, JointSpec, TaskSpec

MECHANISM_PREFIX = "torchdoor_"
GRASP = MECHANISM_PREFIX + "grasp"
LIMIT_SOLREF = [0.005, 1.0]
"""The mechanism's joint limits and the latch (time constant s, damping ratio): stiffer than
MuJoCo's default 0.02 s, whose soft limit let a pushed handle pass its stop by 0.1 rad (PyBullet's
limits are hard); 0.005 s is 2.5 steps of 2 ms, the stiffest MuJoCo keeps stable."""
LIMIT_SOLIMP = [0.99, 0.999, 0.001, 0.5, 2.0]
"""The same limits' impedance (d at the stop, d past ``width`` m or rad, width, midpoint, power):
MuJoCo's default (0.9, 0.95) lets a constraint give way by a tenth of the force pressing it,
so the flap's bolt, pressed on its lower stop by its spring's preload and the arm, sank 0.4-0.75
mm past it, and the controller, which follows whatever moves, pushed into the stop; with d = 0.99
it sinks 0.05 mm (PyBullet: none)."""
WELD_SOLREF = [0.005, 1.0]
"""The grasp's weld (s, ratio): 0.03-0.05 mm of slip at 20-40 N (MuJoCo's default 0.02 s let it
slip 0.5-0.7 mm)."""


@dataclass(frozen=True)
class SceneNames:
    """The names the worlds find things by in the compiled model.

    Attributes:
        arm_joints: the arm's joints, base to tool. actuators: their motors (same order).
        tool_body: the tool frame's body. opening_joint, handle_joint: the mechanism's joints.
        grip_body: the body the robot grasps (the task's distal one). grasp: the weld.
    """

    arm_joints: tuple[str, ...]
    actuators: tuple[str, ...]
    tool_body: str
    opening_joint: str
    handle_joint: str
    grip_body: str
    grasp: str = GRASP


def _box_inertia(body: BodySpec) -> list[float]:
    """Principal inertias (3,) kg m^2 of the task's solid box about its centre."""
    a, b, c = body.size
    m = body.mass
    return [m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12]


def _yaw_quat(yaw_deg: float) -> list[float]:
    """The quaternion (wxyz) of a rotation by ``yaw_deg`` about z."""
    h = math.radians(yaw_deg) / 2
    return [math.cos(h), 0.0, 0.0, math.sin(h)]


def _add_mechanism_body(
    parent: mujoco.MjsBody, name: str, joint: JointSpec, body: BodySpec
) -> mujoco.MjsBody:
    """One jointed body of the mechanism: the joint at the body's origin (its frame is the
    joint frame, as in the URDF PyBullet loads), the task's mass and box inertia at its offset."""
    child = parent.add_body(name=MECHANISM_PREFIX + name + "_body", pos=list(joint.origin))
    child.mass = body.mass
    child.ipos = list(body.offset)
    child.inertia = _box_inertia(body)
    child.explicitinertial = True
    axis = np.asarray(joint.axis, dtype=float)
    kind = mujoco.mjtJoint.mjJNT_HINGE if joint.type == "revolute" else mujoco.mjtJoint.mjJNT_SLIDE
    child.add_joint(
        name=MECHANISM_PREFIX + name + "_joint",
        type=kind,
        axis=list(axis / np.linalg.norm(axis)),
        range=[joint.lower, joint.upper],
        limited=mujoco.mjtLimited.mjLIMITED_TRUE,
        damping=[joint.damping, 0.0, 0.0],  # viscous (the polynomial's linear term)
        frictionloss=joint.friction,
        solref_limit=LIMIT_SOLREF,
        solimp_limit=LIMIT_SOLIMP,
    )
    half = [s / 2 for s in body.size]
    child.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        pos=list(body.offset),
        rgba=list(body.color),
        contype=0,
        conaffinity=0,
        mass=0.0,
    )
    return child


def build_spec(
    task: TaskSpec,
    robot: RobotSpec | None = None,
    physics: PhysicsSettings | None = None,
    dt: float = 0.002,
    limits: ArmLimits | None = None,
) -> tuple[mujoco.MjSpec, SceneNames]:
    """The MuJoCo scene of ``task`` on ``robot`` (default the LWR4) and the names in it.

    Args:
        task: the mechanism. robot: the arm's robot file.
        physics: gravity (m/s^2 along -z) and solver iterations. dt: the time step (s), the
            inner loop's ``RolloutConfig.dt``.
        limits: the arm's limits (position ranges and torque limits set on its joints; the
            total joint force, gravity compensation included, is clipped at the torque limit).
    """
    robot = robot or load_robot()
    physics = physics or PhysicsSettings()
    spec = mujoco.MjSpec.from_file(str(robot_urdf(robot)))
    # the URDF import discards visual geoms (its default), which would discard the mechanism's
    # boxes too (no contacts: they are visual only); the URDF's own visuals are not imported
    spec.compiler.discardvisual = False
    spec.compiler.fusestatic = False
    spec.compiler.inertiafromgeom = (
        mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE
        if robot.inertia == "collision"
        else mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    )
    spec.option.timestep = dt
    spec.option.gravity = [0.0, 0.0, -physics.gravity]
    spec.option.iterations = physics.solver_iterations
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    joints = {j.name: j for j in spec.joints}
    names = list(robot.joint_names)
    missing = [n for n in names if n not in joints]
    if missing:
        raise ValueError(f"MuJoCo's import of {robot.name}'s URDF lacks joints {missing}")
    for body in spec.bodies:
        if body.name != "world":
            body.gravcomp = 1.0
    armature = list(robot.armature or ()) + [0.0] * len(names)
    actuators = []
    for i, name in enumerate(names):
        j = joints[name]
        j.damping, j.frictionloss, j.armature = [0.0, 0.0, 0.0], 0.0, float(armature[i])
        j.actgravcomp = True
        if limits is not None:
            j.range = [float(limits.lower[i]), float(limits.upper[i])]
            j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            j.actfrcrange = [-float(limits.torque[i]), float(limits.torque[i])]
            j.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act = spec.add_actuator(name=f"{MECHANISM_PREFIX}motor_{i}", target=name)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuators.append(act.name)
    pos = [p - b for p, b in zip(task.position, robot.base_position, strict=True)]
    frame = spec.worldbody.add_body(
        name=MECHANISM_PREFIX + "frame", pos=pos, quat=_yaw_quat(task.yaw_deg)
    )
    if task.frame is not None:
        f = task.frame
        frame.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[s / 2 for s in f.size],
                       pos=list(f.offset), rgba=list(f.color), contype=0, conaffinity=0,
                       mass=0.0)  # fmt: skip
    parts = [("opening", task.opening, task.panel), ("handle", task.handle, task.handle_body)]
    if task.order == "handle_first":
        parts.reverse()
    first = _add_mechanism_body(frame, *parts[0])
    second = _add_mechanism_body(first, *parts[1])
    tool = robot.tool_frame
    weld = spec.add_equality(
        name=GRASP, type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY
    )
    weld.name1, weld.name2 = tool, second.name
    weld.solref = WELD_SOLREF
    scene = SceneNames(
        arm_joints=tuple(names),
        actuators=tuple(actuators),
        tool_body=tool,
        opening_joint=MECHANISM_PREFIX + "opening_joint",
        handle_joint=MECHANISM_PREFIX + "handle_joint",
        grip_body=second.name,
    )
    return spec, scene


__all__ = ["GRASP", "LIMIT_SOLREF", "WELD_SOLREF", "SceneNames", "build_spec"]
