"""Task files: the schema of a latched mechanism (door, drawer, flap, ...) and its loader.

A mechanism is a fixed frame plus two joints in series, each moving one box-shaped body:

* the **opening** joint (door hinge, drawer slide) moves the ``panel``; its positive direction
  opens the mechanism and the task succeeds when it reaches ``success.target``;
* the **handle** joint (lever, lift, latch bolt) moves the ``handle_body``; its positive direction
  frees the latch once it passes ``latch.threshold``. A linear spring pulls it back to
  ``spring_rest``.

``order`` says which joint is proximal: ``opening_first`` (a handle mounted on the door leaf) or
``handle_first`` (a drawer that lifts on its runners before it slides). The robot grasps the
distal body at ``grasp.grip``. All positions are metres, angles radians unless a key says ``_deg``;
the mechanism frame sits at ``position`` in the robot's base frame, turned by ``yaw_deg`` about z
(any arm: a task file names no arm configuration).
See ``docs/task_schema.md`` for every key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from torchdoor.config import ConfigError, from_mapping, load_yaml, require
from torchdoor.paths import TASKS_DIR

Vec3 = tuple[float, float, float]


def _norm(v: Vec3) -> float:
    return math.sqrt(sum(x * x for x in v))


@dataclass(frozen=True)
class JointSpec:
    """One joint of the mechanism.

    Attributes:
        type: ``revolute`` (radians) or ``prismatic`` (metres).
        origin: joint frame position in its parent body's frame (m).
        axis: joint axis in the parent frame; positive motion opens / unlatches.
        lower, upper: joint limits (rad or m); the closed / rest position is 0.
        damping: viscous damping (N m s/rad or N s/m).
        friction: Coulomb friction (N m or N), applied as a zero-velocity motor's force cap.
        spring_stiffness: return spring (N m/rad or N/m); PyBullet reads no URDF springs, so it
            is applied as a joint torque every step.
        spring_rest: position where the spring force vanishes (rad or m); a rest position above
            ``lower`` gives a preload that holds the joint against its lower limit.
    """

    type: Literal["revolute", "prismatic"]
    origin: Vec3
    axis: Vec3
    lower: float
    upper: float
    damping: float = 0.0
    friction: float = 0.0
    spring_stiffness: float = 0.0
    spring_rest: float = 0.0

    def __post_init__(self) -> None:
        require(self.lower < self.upper, "lower", f"must be below upper ({self.upper})")
        require(self.lower <= 0.0 <= self.upper, "lower", "limits must contain 0 (closed/rest)")
        require(_norm(self.axis) > 1e-9, "axis", "must be a non-zero vector")
        require(self.damping >= 0, "damping", "must be >= 0")
        require(self.friction >= 0, "friction", "must be >= 0")
        require(self.spring_stiffness >= 0, "spring_stiffness", "must be >= 0")
        if self.type == "revolute":
            require(
                self.upper - self.lower <= 2 * math.pi,
                "upper",
                "a revolute range must be at most 2*pi rad",
            )


@dataclass(frozen=True)
class BodySpec:
    """A box-shaped rigid body: ``size`` (m), centre ``offset`` from its joint frame (m), kg."""

    size: Vec3
    offset: Vec3 = (0.0, 0.0, 0.0)
    mass: float = 1.0
    color: tuple[float, float, float, float] = (0.7, 0.6, 0.45, 1.0)

    def __post_init__(self) -> None:
        require(all(s > 0 for s in self.size), "size", "every edge must be > 0 m")
        require(self.mass > 0, "mass", "must be > 0 kg")
        require(all(0 <= c <= 1 for c in self.color), "color", "RGBA values must be in [0, 1]")


@dataclass(frozen=True)
class LatchSpec:
    """The latch on the opening joint.

    Attributes:
        threshold: handle position (rad or m, > 0) past which the latch is free.
        play: opening the latched mechanism still allows (rad or m).
        relatch_below: once the handle returns below ``threshold``, the latch engages again only
            if the opening is below this value (the mechanism is back in its frame).
    """

    threshold: float
    play: float = 0.002
    relatch_below: float = 0.01

    def __post_init__(self) -> None:
        require(self.threshold > 0, "threshold", "must be > 0")
        require(self.play >= 0, "play", "must be >= 0")
        require(self.relatch_below > self.play, "relatch_below", "must exceed play")


@dataclass(frozen=True)
class GraspSpec:
    """Where and how the tool holds the distal body.

    Attributes:
        grip: grasp point in the distal body's joint frame (m).
        approach: tool z axis in the mechanism frame (the direction the flange points).
        tool_x: tool x axis hint in the mechanism frame (made orthogonal to ``approach``).

    Which arm configuration reaches the grip is the robot's business (its robot file's
    ``rest_pose`` seeds the grasp search), so a task file fits every arm.
    """

    grip: Vec3
    approach: Vec3 = (1.0, 0.0, 0.0)
    tool_x: Vec3 = (0.0, 0.0, -1.0)

    def __post_init__(self) -> None:
        require(_norm(self.approach) > 1e-9, "approach", "must be a non-zero vector")
        cross = (
            self.approach[1] * self.tool_x[2] - self.approach[2] * self.tool_x[1],
            self.approach[2] * self.tool_x[0] - self.approach[0] * self.tool_x[2],
            self.approach[0] * self.tool_x[1] - self.approach[1] * self.tool_x[0],
        )
        require(_norm(cross) > 1e-6, "tool_x", "must not be parallel to approach")


@dataclass(frozen=True)
class TaskSpec:
    """A complete mechanism task (one YAML file of ``configs/tasks``)."""

    name: str
    opening: JointSpec
    handle: JointSpec
    panel: BodySpec
    handle_body: BodySpec
    latch: LatchSpec
    grasp: GraspSpec
    target: float
    description: str = ""
    position: Vec3 = (0.6, 0.0, 0.4)
    yaw_deg: float = 0.0
    order: Literal["opening_first", "handle_first"] = "opening_first"
    frame: BodySpec | None = None
    learn_torques: bool = False

    def __post_init__(self) -> None:
        require(
            bool(self.name.strip()) and not any(c in self.name for c in '/\\<>"&'),
            "name",
            "must be non-empty, without / \\ < > \" & (it names the mechanism's URDF file)",
        )
        require(self.target > 0, "target", "must be > 0 (rad or m of opening)")
        require(
            self.target <= self.opening.upper,
            "target",
            f"must not exceed opening.upper ({self.opening.upper})",
        )
        require(
            self.latch.threshold < self.handle.upper,
            "latch.threshold",
            f"must be below handle.upper ({self.handle.upper}) or the latch can never open",
        )
        require(
            self.latch.relatch_below < self.target,
            "latch.relatch_below",
            "must be below target",
        )

    @property
    def measure(self) -> str:
        """``angle`` (rad) for a hinged mechanism, ``distance`` (m) for a sliding one."""
        return "angle" if self.opening.type == "revolute" else "distance"


def task_path(name_or_path: str | Path) -> Path:
    """Resolve a built-in task name (a file of ``configs/tasks``) or a path to a YAML file."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    candidate = TASKS_DIR / f"{name_or_path}.yaml"
    if not candidate.is_file():
        known = sorted(f.stem for f in TASKS_DIR.glob("*.yaml"))
        raise ConfigError(
            f"unknown task '{name_or_path}'; built-in tasks: {', '.join(known)}, "
            "or give a path to a task YAML file",
            source=candidate,
        )
    return candidate


def load_task(name_or_path: str | Path) -> TaskSpec:
    """Load and validate a task file. Raises :class:`torchdoor.config.ConfigError`."""
    path = task_path(name_or_path)
    data = load_yaml(path)
    data.setdefault("name", path.stem)
    grasp = data.get("grasp")
    if isinstance(grasp, dict) and "rest_pose" in grasp:
        raise ConfigError(
            "a task no longer names an arm configuration: the rest pose is the robot's "
            "(configs/robots/*.yaml: rest_pose), so that one task file fits every arm",
            source=path,
            key="grasp.rest_pose",
        )
    return from_mapping(TaskSpec, data, source=path)


PAPER_TASKS = ("door", "sliding_door", "cabinet_door", "drawer", "flap")  # Sec. IV, in order


def builtin_tasks() -> list[str]:
    """Names of the task files shipped in ``configs/tasks``: the paper's five in its order, then
    the others alphabetically."""
    names = sorted(f.stem for f in TASKS_DIR.glob("*.yaml"))
    rank = {n: i for i, n in enumerate(PAPER_TASKS)}
    return sorted(names, key=lambda n: (rank.get(n, len(rank)), n))


def expand_tasks(items: list[str] | None) -> list[str]:
    """Task arguments (names, YAML paths, folders) -> names or paths; a folder gives its
    ``*.yaml`` files in name order, no argument the shipped tasks (:func:`builtin_tasks`).
    Raises :class:`ConfigError` for a folder without task files."""
    if not items:
        return builtin_tasks()
    out: list[str] = []
    for item in items:
        path = Path(item)
        if path.is_dir():
            files = sorted(path.glob("*.yaml"))
            if not files:
                raise ConfigError("folder holds no *.yaml task files", source=item)
            out += [str(f) for f in files]
        else:
            out.append(item)
    return out


def yaw_matrix(task: TaskSpec) -> np.ndarray:
    """The rotation (3, 3) of the mechanism's placement: ``task.yaw_deg`` about the base z."""
    yaw = math.radians(task.yaw_deg)
    return np.array(
        [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
    )


def approach_axis(task: TaskSpec) -> np.ndarray:
    """The grasp's approach axis (3,), unit, base frame: the normal into the mechanism's face."""
    z = yaw_matrix(task) @ np.asarray(task.grasp.approach, dtype=float)
    return z / np.linalg.norm(z)


def grasp_frame(task: TaskSpec) -> np.ndarray:
    """The tool's orientation at the grasp (3, 3), base frame: columns the tool's x, y and z
    axes (z the approach axis, x the task's ``tool_x`` hint made orthogonal to it). What a
    robot knows once it holds the handle, whatever the mechanism behind it."""
    z = approach_axis(task)
    x = yaw_matrix(task) @ np.asarray(task.grasp.tool_x, dtype=float)
    x -= z * (x @ z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)
