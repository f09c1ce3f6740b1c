"""A latched mechanism in PyBullet: URDF generated from a :class:`TaskSpec`, latch and springs.

PyBullet reads neither springs nor latches from URDF, so :class:`Mechanism` applies them each
simulation step: the springs as joint torques, the latch by switching the opening joint's limits
at run time (``changeDynamics(jointLowerLimit=..., jointUpperLimit=...)``), which held 30 N m in
the measurements of ``DESIGN.md``. Mechanism bodies have visual shapes only (no collision shapes):
the robot meets the mechanism through the grasp constraint alone, so the grasp cannot jam.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pybullet as pb

from torchdoor.backends.pybullet.layout import Command
from torchdoor.tasks.schema import BodySpec, JointSpec, TaskSpec


def _box_inertia(mass: float, size: tuple[float, float, float]) -> tuple[float, float, float]:
    """Principal inertias of a solid box about its centre (kg m^2)."""
    a, b, c = size
    return (
        mass * (b * b + c * c) / 12.0,
        mass * (a * a + c * c) / 12.0,
        mass * (a * a + b * b) / 12.0,
    )


def _fmt(v: tuple[float, ...]) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def _link_xml(name: str, body: BodySpec) -> str:
    ixx, iyy, izz = _box_inertia(body.mass, body.size)
    return f"""  <link name="{name}">
    <inertial>
      <origin xyz="{_fmt(body.offset)}" rpy="0 0 0"/>
      <mass value="{body.mass:.6g}"/>
      <inertia ixx="{ixx:.6e}" ixy="0" ixz="0" iyy="{iyy:.6e}" iyz="0" izz="{izz:.6e}"/>
    </inertial>
    <visual>
      <origin xyz="{_fmt(body.offset)}" rpy="0 0 0"/>
      <geometry><box size="{_fmt(body.size)}"/></geometry>
      <material name="{name}_mat"><color rgba="{_fmt(body.color)}"/></material>
    </visual>
  </link>
"""


def _joint_xml(name: str, parent: str, child: str, joint: JointSpec) -> str:
    n = math.sqrt(sum(a * a for a in joint.axis))
    axis = tuple(a / n for a in joint.axis)
    return f"""  <joint name="{name}" type="{joint.type}">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{_fmt(joint.origin)}" rpy="0 0 0"/>
    <axis xyz="{_fmt(axis)}"/>
    <limit lower="{joint.lower:.6g}" upper="{joint.upper:.6g}" effort="10000" velocity="100"/>
    <dynamics damping="{joint.damping:.6g}" friction="0"/>
  </joint>
"""


def mechanism_urdf(task: TaskSpec) -> str:
    """URDF text of the task's mechanism: a fixed ``frame`` link and two jointed bodies.

    Joint 0 is the proximal joint and joint 1 the distal one (see ``TaskSpec.order``); the distal
    link (index 1) is the one the robot grasps.
    """
    static = (
        '    <inertial><mass value="0"/>'
        '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>\n'
    )
    frame_xml = f'  <link name="frame">\n{static}  </link>\n'
    if task.frame is not None:
        f = task.frame
        frame_xml = f"""  <link name="frame">
{static}    <visual>
      <origin xyz="{_fmt(f.offset)}" rpy="0 0 0"/>
      <geometry><box size="{_fmt(f.size)}"/></geometry>
      <material name="frame_mat"><color rgba="{_fmt(f.color)}"/></material>
    </visual>
  </link>
"""
    if task.order == "opening_first":
        first, second = (
            ("opening", task.opening, task.panel),
            ("handle", task.handle, task.handle_body),
        )
    else:
        first, second = (
            ("handle", task.handle, task.handle_body),
            ("opening", task.opening, task.panel),
        )
    parts = ['<?xml version="1.0"?>\n', f'<robot name="{task.name}">\n', frame_xml]
    parts.append(_link_xml(f"{first[0]}_body", first[2]))
    parts.append(_link_xml(f"{second[0]}_body", second[2]))
    parts.append(_joint_xml(f"{first[0]}_joint", "frame", f"{first[0]}_body", first[1]))
    parts.append(
        _joint_xml(f"{second[0]}_joint", f"{first[0]}_body", f"{second[0]}_body", second[1])
    )
    parts.append("</robot>\n")
    return "".join(parts)


def write_mechanism_urdf(task: TaskSpec) -> Path:
    """Write :func:`mechanism_urdf` to a file (PyBullet loads URDF from paths only): a shared
    cache folder under the system's temporary directory, the file named by a hash of its text, so
    that many worlds and processes reuse one file."""
    text = mechanism_urdf(task)
    folder = Path(tempfile.gettempdir()) / "torchdoor-urdf"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{task.name}-{hashlib.sha1(text.encode()).hexdigest()[:12]}.urdf"
    if not path.is_file() or path.read_text() != text:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)  # atomic: concurrent workers never read a half-written file
    return path


def mechanism_base_pose(
    task: TaskSpec, base_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
) -> tuple[list[float], list[float]]:
    """Pose of the mechanism frame in the robot's base frame: position (m), quaternion (xyzw).

    ``base_position``: where the arm's base sits in the frame task files are written in (the
    robot file's ``base_position``, m); the mechanism is at ``task.position - base_position``.
    """
    yaw = math.radians(task.yaw_deg)
    pos = [p - b for p, b in zip(task.position, base_position, strict=True)]
    return pos, [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]


class Mechanism:
    """The task's mechanism loaded in one PyBullet client, with its latch and springs.

    Joint coordinates are the task's: 0 is closed / at rest, positive opens / unlatches.
    """

    def __init__(
        self,
        client: int,
        task: TaskSpec,
        urdf_path: Path,
        base_position: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        self.client = client
        self.task = task
        pos, orn = mechanism_base_pose(task, base_position)
        self.position = pos  # the mechanism frame in the robot's base frame (m)
        self.body = pb.loadURDF(
            str(urdf_path),
            pos,
            orn,
            useFixedBase=True,
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client,
        )
        first_is_opening = task.order == "opening_first"
        self.opening_joint = 0 if first_is_opening else 1
        self.handle_joint = 1 if first_is_opening else 0
        self.grip_link = 1
        self._joints = [0, 1]
        specs = [None, None]
        specs[self.opening_joint] = task.opening
        specs[self.handle_joint] = task.handle
        self._specs: list[JointSpec] = specs  # type: ignore[assignment]
        # (joint, stiffness, rest) of every joint with a return spring
        self._springs = [
            (j, s.spring_stiffness, s.spring_rest)
            for j, s in enumerate(self._specs)
            if s.spring_stiffness > 0
        ]
        for j in self._joints:
            pb.changeDynamics(
                self.body, j, linearDamping=0.0, angularDamping=0.0, physicsClientId=client
            )
        self._threshold = task.latch.threshold  # read every step: plain floats
        self._relatch_below = task.latch.relatch_below
        self._plugin: int | None = None
        self._latched = True
        self.latch_enabled = True
        self.reset()

    def use_plugin(self, plugin: int) -> None:
        """Hand the springs and the latch to the step plugin loaded in this client: it runs
        :meth:`pre_step` before every step it acts in, and holds the latch's state."""
        from torchdoor.backends.pybullet import stepplugin

        springs = self._springs
        spec = self.task.opening
        values = [*(k for _, k, _ in springs), *(r for _, _, r in springs), self._threshold,
                  self._relatch_below, self.task.latch.play, spec.lower, spec.upper]  # fmt: skip
        ints = [Command.MECHANISM, self.body, self.opening_joint, self.handle_joint,
                len(springs), *(j for j, _, _ in springs), int(self.latch_enabled),
                *stepplugin.as_ints(values)]  # fmt: skip
        if stepplugin.command(self.client, plugin, ints) < 0:
            raise stepplugin.PluginError("the step plugin refused the mechanism")
        self._plugin = plugin
        self.latched = self._latched  # the state as it is now

    @property
    def latched(self) -> bool:
        """Whether the latch holds the opening joint (the plugin's state where it runs)."""
        if self._plugin is None:
            return self._latched
        from torchdoor.backends.pybullet import stepplugin

        return bool(stepplugin.command(self.client, self._plugin, [Command.QUERY]))

    @latched.setter
    def latched(self, value: bool) -> None:
        self._latched = value
        if self._plugin is not None:
            from torchdoor.backends.pybullet import stepplugin

            stepplugin.command(
                self.client, self._plugin, [Command.LATCH, int(value), int(self.latch_enabled)]
            )

    # ------------------------------------------------------------------ state
    def reset(self, latched: bool = True) -> None:
        """Put both joints at 0 (closed, handle at rest), engage the latch, set friction.

        ``latched=False`` starts with the latch disengaged and disabled for the whole roll-out
        (to test what the controller does with a free mechanism).
        """
        for j in self._joints:
            pb.resetJointState(self.body, j, 0.0, 0.0, physicsClientId=self.client)
            pb.setJointMotorControl2(
                self.body,
                j,
                pb.VELOCITY_CONTROL,
                targetVelocity=0.0,
                force=self._specs[j].friction,
                physicsClientId=self.client,
            )
        self.latch_enabled = latched
        if latched:
            self._engage_latch(0.0)
        else:
            self._release_latch()

    def joint_positions(self) -> tuple[float, float, float, float]:
        """(opening, handle, opening velocity, handle velocity) in task coordinates."""
        states = pb.getJointStates(self.body, self._joints, physicsClientId=self.client)
        o, h = states[self.opening_joint], states[self.handle_joint]
        return o[0], h[0], o[1], h[1]

    # ------------------------------------------------------------------ per step
    def pre_step(self) -> None:
        """Update latch and springs before ``stepSimulation`` (once per simulation step).

        The springs' torques ``k (rest - q)`` are sent for the coming step; the latch frees the
        opening joint once the handle reaches ``latch.threshold`` and engages again once the
        handle is back below it with the mechanism below ``latch.relatch_below``. PyBullet is
        called with positional arguments: keyword parsing costs as much as the call itself.
        """
        body, c = self.body, self.client
        s0, s1 = pb.getJointStates(body, self._joints, c)
        pos = (s0[0], s1[0])
        for j, k, rest in self._springs:
            pb.setJointMotorControl2(
                body, j, pb.TORQUE_CONTROL, 0.0, 0.0, -k * (pos[j] - rest), 0.1, 1.0, -1.0, c
            )
        if not self.latch_enabled:
            return
        handle = pos[self.handle_joint]
        if self._latched:
            if handle >= self._threshold:
                self._release_latch()
        elif handle < self._threshold and pos[self.opening_joint] < self._relatch_below:
            self._engage_latch(pos[self.opening_joint])

    def _engage_latch(self, opening: float) -> None:
        spec = self.task.opening
        upper = max(self.task.latch.play, opening)
        pb.changeDynamics(
            self.body,
            self.opening_joint,
            jointLowerLimit=spec.lower,
            jointUpperLimit=upper,
            physicsClientId=self.client,
        )
        self.latched = True

    def _release_latch(self) -> None:
        spec = self.task.opening
        pb.changeDynamics(
            self.body,
            self.opening_joint,
            jointLowerLimit=spec.lower,
            jointUpperLimit=spec.upper,
            physicsClientId=self.client,
        )
        self.latched = False

    def grip_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World pose of the grip point: position (3,) m and the grip link's quaternion (xyzw)."""
        ls = pb.getLinkState(
            self.body, self.grip_link, computeForwardKinematics=True, physicsClientId=self.client
        )
        return self.grip_from_link(ls[4], ls[5])

    def grip_from_link(
        self, pos: Sequence[float], orn: Sequence[float]
    ) -> tuple[np.ndarray, np.ndarray]:
        """The grip point's pose (3,) m, (4,) xyzw from its link's frame ``pos`` (3,), ``orn``
        (4,) xyzw (world frame; PyBullet's ``multiplyTransforms``, as :meth:`grip_pose`)."""
        pos, orn = pb.multiplyTransforms(pos, orn, self.task.grasp.grip, [0, 0, 0, 1])
        return np.asarray(pos), np.asarray(orn)
