"""A generator of latched mechanisms over the paper's combination space ("any combination of door
types, handles and latches", Sec. I), each checked before it is kept.

:func:`sample_mechanism` draws one :class:`Combination` — an opening kind, a handle motion, a
side, pull or push, an approach — and builds its task file (:class:`TaskSpec`): sizes, masses,
friction, damping, spring preloads, door closers and placement drawn over physical ranges, the
handle's return spring designed so that the force (torque, for a round knob) that frees the
latch lies between what the mechanism checks call weak and strong. :func:`generate` keeps the
samples that pass every check of
:func:`torchdoor.backends.pybullet.feasibility.check_mechanism` for the chosen arm and records
the others by the check that rejected them. Deterministic: the i-th sample of a seed is the same
whatever is kept.

The space (``docs/task_schema.md``, *The generator*):

* opening kinds :data:`KINDS`: room doors, cabinet doors (hinge left or right; room doors pulled
  or pushed), sliding doors (either way), drawers, top- and bottom-hinged flaps, vertical lifts;
* handle motions :data:`HANDLES`: levers turned down or up (about the approach axis), levers
  lifted or pressed (about a horizontal axis across the face), knobs pushed up or down, bolts
  slid left or right, buttons pressed in, drawers lifted on their runners, round knobs twisted
  either way (a torque: ``learn_torques``);
* approach from the front, or from above (a drawer's button pressed down from above);
* placement: the grip 0.70-0.80 m in front of the base (0.60-0.68 m for a pushed door, whose
  grip moves away), ±0.12 m sideways, 0.33-0.50 m high (0.22-0.30 m from above), the
  mechanism turned by up to ±30 degrees about the vertical.

Frames and units as in ``docs/task_schema.md``: the mechanism frame's x points into the face,
y to the robot's left, z up; metres, radians, kilograms, newtons.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from torchdoor.config import from_mapping, to_dict
from torchdoor.robots import RobotSpec
from torchdoor.tasks.schema import TaskSpec

G = 9.81
KINDS: dict[str, tuple[str, ...]] = {
    "room_door": ("lever_down", "lever_up", "twist_cw", "twist_ccw"),
    "cabinet_door": (
        "lever_lift",
        "lever_press",
        "knob_up",
        "knob_down",
        "bolt_left",
        "bolt_right",
        "button",
        "twist_cw",
        "twist_ccw",
    ),
    "sliding_door": ("knob_up", "knob_down", "button", "twist_cw", "twist_ccw"),
    "drawer": ("drawer_lift", "button", "lever_lift", "twist_cw", "twist_ccw"),
    "flap_top": ("bolt_left", "bolt_right", "knob_up", "knob_down", "button"),
    "flap_bottom": ("knob_up", "knob_down", "bolt_left", "bolt_right", "button"),
    "lift": ("bolt_left", "bolt_right", "button", "twist_cw", "twist_ccw"),
}
"""Each opening kind and the handle motions that latch it."""
HANDLES = sorted({h for hs in KINDS.values() for h in hs})
FRONT = ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0))  # approach, tool_x: from the front
ABOVE = ((0.0, 0.0, -1.0), (-1.0, 0.0, 0.0))  # from above, the tool's x toward the robot
# the window the designed unlatching force (N at the grip) is drawn from: above the checks'
# weak force (3 N), below their handle force (8 N), with margin for friction and dynamics
UNLATCH_FORCE = (4.2, 6.2)
UNLATCH_TORQUE = (0.22, 0.35)  # N m for a round knob: weak 0.1, strong 0.6
OPEN_FORCE_BUDGET = 4.0  # N at the grip to keep the unlatched mechanism moving at its target


@dataclass(frozen=True)
class Combination:
    """What a generated mechanism is: the point of the combination space it was drawn at.

    Attributes:
        kind: opening kind (:data:`KINDS`).
        handle: handle motion (:data:`HANDLES`).
        side: ``left``/``right``: the hinge's side (doors, as the robot sees them) or the way a
            sliding door slides; ``-`` otherwise.
        direction: ``pull`` (toward the robot) or ``push`` (away).
        approach: ``front`` or ``above``.
    """

    kind: str
    handle: str
    side: str = "-"
    direction: str = "pull"
    approach: str = "front"

    def describe(self) -> str:
        """One line naming the combination (a task file's ``description``)."""
        kind = self.kind.replace("_", " ")
        side = {
            "room_door": f"{self.side}-hinged ",
            "cabinet_door": f"{self.side}-hinged ",
            "sliding_door": f"(slides {self.side}) ",
        }.get(self.kind, "")
        handle = {
            "lever_down": "a lever turned down",
            "lever_up": "a lever turned up",
            "lever_lift": "a lever lifted",
            "lever_press": "a lever pressed down",
            "knob_up": "a latch knob pushed up",
            "knob_down": "a latch knob pushed down",
            "bolt_left": "a bolt slid left",
            "bolt_right": "a bolt slid right",
            "button": "a button pressed in",
            "drawer_lift": "the drawer lifted on its runners",
            "twist_cw": "a round knob twisted clockwise",
            "twist_ccw": "a round knob twisted counter-clockwise",
        }[self.handle]
        how = f"{self.direction}ed open" if self.kind in ("room_door",) else "opened"
        above = ", grasped from above" if self.approach == "above" else ""
        return f"Generated {side}{kind} unlatched by {handle}{above}; {how}."


@dataclass
class Sample:
    """One generated mechanism: its combination, its task and the figures it was designed with
    (``unlatch_force`` N or N m at the grip, ``open_force`` N at the target, masses kg, ...)."""

    index: int
    combination: Combination
    task: TaskSpec
    design: dict[str, float] = field(default_factory=dict)


class _Draw:
    """The random numbers of one sample: uniform draws from ranges, choices (numpy Generator)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def u(self, lo: float, hi: float) -> float:
        return float(self.rng.uniform(lo, hi))

    def choice(self, items: Sequence[Any]) -> Any:
        return items[int(self.rng.integers(len(items)))]

    def chance(self, p: float) -> bool:
        return bool(self.rng.uniform() < p)


def _joint(
    type_: str,
    axis: Sequence[float],
    lower: float,
    upper: float,
    origin=(0.0, 0.0, 0.0),
    **kw: float,
) -> dict[str, Any]:
    return {
        "type": type_,
        "origin": list(origin),
        "axis": list(axis),
        "lower": lower,
        "upper": upper,
        **kw,
    }


def _body(size, offset=(0.0, 0.0, 0.0), mass=1.0, color=(0.72, 0.58, 0.42, 1.0)) -> dict:
    return {
        "size": [float(v) for v in size],
        "offset": [float(v) for v in offset],
        "mass": float(mass),
        "color": list(color),
    }


def _spring(force: float, travel: float, preload: float, gravity: float) -> tuple[float, float]:
    """A return spring ``(stiffness, rest)`` whose force along the handle's motion is ``force``
    at ``travel`` (N or N m, m or rad), ``preload`` at rest against the stop, and which carries
    ``gravity`` (the handle's weight along its motion there; > 0 helps the motion)."""
    held = preload + max(gravity, 0.0)  # at rest the spring also holds what gravity pushes
    stiffness = (force + gravity - held) / travel
    stiffness = max(stiffness, 0.2 * force / travel)
    return stiffness, -held / stiffness


_Build = TypeVar("_Build", bound=Callable[..., dict[str, Any]])

OPENING_KINDS: dict[str, Callable[[Combination, _Draw], dict[str, Any]]] = {}
"""The builder of each opening kind of :data:`KINDS` (registered with :func:`opening_kind`):
``build(c, d)`` draws the kind's parts (:func:`_opening`) with ``d``."""


@dataclass(frozen=True)
class HandleMotion:
    """How a handle motion of :data:`HANDLES` is built (registered with :func:`handle_motion`).

    Attributes:
        build: ``opening_first``: ``build(c, leaf, d)``, the handle mounted on the opening
            (:func:`_handle`'s parts); ``handle_first``: ``build(c, d)``, the whole mechanism,
            the handle's joint carrying the opening (:func:`_drawer_lift`).
        order: the task's ``order``: ``opening_first`` (the handle rides on the opening) or
            ``handle_first`` (the handle is the proximal joint).
    """

    build: Callable[..., dict[str, Any]]
    order: str = "opening_first"


HANDLE_MOTIONS: dict[str, HandleMotion] = {}
"""The builder of each handle motion of :data:`HANDLES` (registered with :func:`handle_motion`)."""


def opening_kind(name: str) -> Callable[[_Build], _Build]:
    """Registers the decorated ``build(c, d)`` as the builder of opening kind ``name``."""

    def register(build: _Build) -> _Build:
        if name in OPENING_KINDS:
            raise ValueError(f"opening kind {name!r} is registered twice")
        OPENING_KINDS[name] = build
        return build

    return register


def handle_motion(name: str, order: str = "opening_first") -> Callable[[_Build], _Build]:
    """Registers the decorated function as the builder of handle motion ``name``
    (:class:`HandleMotion`; ``order`` says which of its signatures it has)."""
    if order not in ("opening_first", "handle_first"):
        raise ValueError(f"unknown order {order!r} for handle motion {name!r}")

    def register(build: _Build) -> _Build:
        if name in HANDLE_MOTIONS:
            raise ValueError(f"handle motion {name!r} is registered twice")
        HANDLE_MOTIONS[name] = HandleMotion(build, order)
        return build

    return register


def _opening(kind: str, c: Combination, d: _Draw) -> dict[str, Any]:
    """The opening joint, panel, frame, handle mount point (in the opening joint's frame at 0),
    the leaf's side (``leaf``, ±1 along y), the ``target`` (rad or m), the designed opening force
    (``open_force``, N at the grip) and the panel's mass (kg) of opening ``kind``."""
    try:
        build = OPENING_KINDS[kind]
    except KeyError:
        known = sorted(OPENING_KINDS)
        raise ValueError(f"unknown opening kind {kind!r}; known: {known}") from None
    return build(c, d)


def _handle_motion(name: str) -> HandleMotion:
    """The registered :class:`HandleMotion` of ``name`` (ValueError naming the known ones)."""
    try:
        return HANDLE_MOTIONS[name]
    except KeyError:
        known = sorted(HANDLE_MOTIONS)
        raise ValueError(f"unknown handle motion {name!r}; known: {known}") from None


def _handle(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """The handle joint (at the mount point), its body, the grip in the handle's frame, the
    latch threshold and the designed unlatching force (N; N m for a round knob)."""
    motion = _handle_motion(c.handle)
    if motion.order != "opening_first":
        raise ValueError(f"{c.handle} carries the opening ({motion.order}): see _drawer_lift")
    return motion.build(c, leaf, d)


# --- opening kinds: build(c, d) -> the parts of _opening ------------------------------------


@dataclass(frozen=True)
class _HingedDoor:
    """The ranges a door hinged about the vertical is drawn over: sizes m (a fixed ``height`` is
    not drawn), mass kg, hinge friction N m, damping N m s/rad, targets rad (pulled or pushed);
    the grip ``inset`` m from the free edge, the handle mount ``standoff`` m in front of the
    leaf."""

    width: tuple[float, float]
    height: float | tuple[float, float]
    thick: float
    mass: tuple[float, float]
    friction: tuple[float, float]
    damping: tuple[float, float]
    target_pull: tuple[float, float]
    target_push: tuple[float, float]
    inset: float
    standoff: float


_ROOM_DOOR = _HingedDoor(
    width=(0.75, 0.95),
    height=2.0,
    thick=0.04,
    mass=(8.0, 25.0),
    friction=(0.2, 0.8),
    damping=(0.5, 2.0),
    target_pull=(0.25, 0.35),
    target_push=(0.2, 0.28),
    inset=0.08,
    standoff=0.07,
)
_CABINET_DOOR = _HingedDoor(
    width=(0.35, 0.50),
    height=(0.5, 0.8),
    thick=0.02,
    mass=(1.5, 4.0),
    friction=(0.1, 0.4),
    damping=(0.3, 1.0),
    target_pull=(0.35, 0.5),
    target_push=(0.35, 0.5),
    inset=0.05,
    standoff=0.03,
)


def _hinged_door(c: Combination, d: _Draw, p: _HingedDoor) -> dict[str, Any]:
    """A door hinged on ``c.side`` (as the robot sees it), pulled or pushed (``c.direction``),
    drawn over ``p``; with chance 0.4 a door closer (a spring on the hinge, preloaded shut)."""
    width = d.u(*p.width)
    height = p.height if isinstance(p.height, float) else d.u(*p.height)
    mass = d.u(*p.mass)
    leaf = 1.0 if c.side == "right" else -1.0  # the leaf extends toward +y from a right hinge
    pull = 1.0 if c.direction == "pull" else -1.0
    axis = (0.0, 0.0, leaf * pull)  # (+z) x (+y) = -x: the free edge toward the robot
    radius = width - p.inset
    friction = d.u(*p.friction)
    target = d.u(*(p.target_pull if pull > 0 else p.target_push))
    joint = _joint("revolute", axis, 0.0, 1.4, damping=d.u(*p.damping), friction=friction)
    closer = 0.0
    if d.chance(0.4):  # a door closer: a spring on the hinge, preloaded shut
        budget = max(OPEN_FORCE_BUDGET * radius - friction, 0.0)
        at_target = d.u(0.2, 0.6) * budget
        closer_k, rest = _spring(at_target, target, d.u(0.2, 0.5) * at_target, 0.0)
        joint.update(spring_stiffness=closer_k, spring_rest=rest)
        closer = at_target
    thick = p.thick
    return {
        "opening": joint,
        "panel": _body((thick, width, height), (thick / 2, leaf * width / 2, 0.0), mass),
        "frame": _body(
            (0.05, width + 0.2, height + 0.1),
            (thick + 0.025, leaf * width / 2, 0.0),
            color=(0.4, 0.4, 0.4, 1.0),
        ),
        "mount": (-p.standoff, leaf * radius, 0.0),
        "leaf": leaf,
        "target": target,
        "open_force": (friction + closer) / radius,
        "panel_mass": mass,
    }


@opening_kind("room_door")
def _room_door(c: Combination, d: _Draw) -> dict[str, Any]:
    """A room door (2 m high, 8-25 kg), pulled or pushed open."""
    return _hinged_door(c, d, _ROOM_DOOR)


@opening_kind("cabinet_door")
def _cabinet_door(c: Combination, d: _Draw) -> dict[str, Any]:
    """A cabinet door (0.35-0.5 m wide, 0.5-0.8 m high), pulled open."""
    return _hinged_door(c, d, _CABINET_DOOR)


@opening_kind("sliding_door")
def _sliding_door(c: Combination, d: _Draw) -> dict[str, Any]:
    """A door sliding along y toward ``c.side``; the target is m along its rail."""
    width, height, mass = d.u(0.4, 0.6), d.u(0.5, 1.0), d.u(2.0, 6.0)
    way = 1.0 if c.side == "left" else -1.0
    friction = d.u(1.0, 3.0)
    return {
        "opening": _joint(
            "prismatic", (0.0, way, 0.0), 0.0, 0.35, damping=d.u(3.0, 8.0), friction=friction
        ),
        "panel": _body((0.018, width, height), (0.009, way * (width / 2 - 0.05), 0.0), mass),
        "frame": _body(
            (0.03, width * 2, height + 0.1),
            (0.04, way * width / 2, 0.0),
            color=(0.4, 0.4, 0.4, 1.0),
        ),
        "mount": (-0.03, 0.0, 0.0),
        "leaf": way,
        "target": d.u(0.12, 0.2),
        "open_force": friction,
        "panel_mass": mass,
    }


@opening_kind("drawer")
def _drawer(c: Combination, d: _Draw) -> dict[str, Any]:
    """A drawer pulled out along -x (toward the robot); the target is m."""
    width, height, mass = d.u(0.35, 0.5), d.u(0.12, 0.25), d.u(1.0, 4.0)
    friction = d.u(1.0, 3.0)
    return {
        "opening": _joint(
            "prismatic", (-1.0, 0.0, 0.0), 0.0, 0.35, damping=d.u(3.0, 8.0), friction=friction
        ),
        "panel": _body((0.4, width, height), (0.2, 0.0, -0.03), mass),
        "frame": _body(
            (0.45, width + 0.1, height + 0.1), (0.24, 0.0, -0.03), color=(0.4, 0.4, 0.4, 1.0)
        ),
        "mount": (-0.04, 0.0, 0.0),
        "leaf": 1.0,
        "target": d.u(0.1, 0.18),
        "open_force": friction,
        "panel_mass": mass,
    }


def _flap(d: _Draw, top: bool, mass: tuple[float, float], inset: float) -> dict[str, Any]:
    """A flap hinged about y at its top edge (hanging below; gravity closes it) or its bottom
    edge (standing above), drawn with a panel ``mass`` kg, the grip ``inset`` m from the free
    edge; the target is rad."""
    width, height = d.u(0.4, 0.6), d.u(0.3, 0.45)
    panel_mass = d.u(*mass)
    sign = -1.0 if top else 1.0  # the panel hangs below (top hinge) or stands above
    radius = height - inset
    friction = d.u(0.1, 0.4)
    target = d.u(0.3, 0.45)
    weight = panel_mass * G * height / 2 * math.sin(target) if top else 0.0  # gravity closes
    return {
        "opening": _joint(
            "revolute",
            (0.0, 1.0 if top else -1.0, 0.0),
            0.0,
            1.4,
            damping=d.u(0.2, 0.6),
            friction=friction,
        ),
        "panel": _body((0.018, width, height), (0.009, 0.0, sign * height / 2), panel_mass),
        "frame": _body(
            (0.03, width + 0.1, height + 0.1),
            (0.035, 0.0, sign * height / 2),
            color=(0.4, 0.4, 0.4, 1.0),
        ),
        "mount": (-0.04, d.u(-0.1, 0.1), sign * radius),
        "leaf": 1.0,
        "target": target,
        "open_force": (friction + weight) / radius,
        "panel_mass": panel_mass,
    }


@opening_kind("flap_top")
def _flap_top(c: Combination, d: _Draw) -> dict[str, Any]:
    """A flap hinged at its top edge, lifted open against its weight."""
    return _flap(d, top=True, mass=(0.8, 2.0), inset=0.05)


@opening_kind("flap_bottom")
def _flap_bottom(c: Combination, d: _Draw) -> dict[str, Any]:
    """A flap hinged at its bottom edge, pulled down open."""
    return _flap(d, top=False, mass=(0.8, 1.5), inset=0.08)


@opening_kind("lift")
def _lift(c: Combination, d: _Draw) -> dict[str, Any]:
    """A panel lifted along +z on counterweight springs; the target is m."""
    width, height, mass = d.u(0.4, 0.6), d.u(0.3, 0.5), d.u(0.8, 2.0)
    target = d.u(0.08, 0.15)
    friction = d.u(0.4, 1.0)
    # counterweight springs carry the panel's weight but for 0.8-1.8 N (it closes by gravity)
    # and lose at most what keeps the force at the target within the opening budget
    short = d.u(0.8, 1.8)
    k = d.u(0.3, 1.0) * (OPEN_FORCE_BUDGET - friction - short) / target
    rest = (mass * G - short) / k
    return {
        "opening": _joint(
            "prismatic",
            (0.0, 0.0, 1.0),
            0.0,
            0.35,
            damping=d.u(3.0, 8.0),
            friction=friction,
            spring_stiffness=k,
            spring_rest=rest,
        ),
        "panel": _body((0.018, width, height), (0.009, 0.0, height / 2 - 0.08), mass),
        "frame": _body(
            (0.03, width + 0.1, height + 0.2),
            (0.035, 0.0, height / 2),
            color=(0.4, 0.4, 0.4, 1.0),
        ),
        "mount": (-0.03, d.u(-0.1, 0.1), 0.0),
        "leaf": 1.0,
        "target": target,
        "open_force": friction + short + k * target,
        "panel_mass": mass,
    }


# --- handle motions: build(c, leaf, d) -> the parts of _handle (handle_first: build(c, d)) ---


def _turned_lever(leaf: float, d: _Draw, turn: float) -> dict[str, Any]:
    """A lever about the approach axis, pointing from its pivot back toward the hinge, its grip
    turned down (``turn`` +1) or up (-1); threshold rad, unlatching force N at the grip."""
    r, mass, theta = d.u(0.09, 0.12), d.u(0.15, 0.35), d.u(0.35, 0.5)
    along = -leaf  # the lever points from the pivot toward the hinge
    axis = (leaf * turn, 0.0, 0.0)  # x x (-y) = -z: the grip down
    force = d.u(*UNLATCH_FORCE)
    com = 0.55 * r
    gravity = turn * mass * G * com * math.cos(theta)
    k, rest = _spring(force * r, theta, d.u(0.3, 0.6) * force * r, gravity)
    return {
        "joint": _joint(
            "revolute",
            axis,
            0.0,
            theta + d.u(0.1, 0.2),
            damping=0.02,
            friction=0.02,
            spring_stiffness=k,
            spring_rest=rest,
        ),
        "body": _body((0.02, r + 0.03, 0.02), (0.0, along * com, 0.0), mass, (0.8, 0.8, 0.85, 1.0)),
        "grip": (0.0, along * r, 0.0),
        "threshold": theta,
        "unlatch": force,
        "play": 0.003,
        "relatch": 0.02,
        "handle_mass": mass,
    }


@handle_motion("lever_down")
def _lever_down(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """A lever turned down about the approach axis (its weight helps)."""
    return _turned_lever(leaf, d, turn=1.0)


@handle_motion("lever_up")
def _lever_up(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """A lever turned up about the approach axis (against its weight)."""
    return _turned_lever(leaf, d, turn=-1.0)


def _tilted_lever(d: _Draw, up: float) -> dict[str, Any]:
    """A lever sticking out toward the robot, about a horizontal axis across the face (y), its
    grip lifted (``up`` +1) or pressed down (-1); threshold rad, unlatching force N."""
    r, mass, theta = d.u(0.07, 0.10), d.u(0.1, 0.2), d.u(0.25, 0.35)
    axis = (0.0, up, 0.0)  # y x (-x) = +z: the grip up
    force = d.u(*UNLATCH_FORCE)
    com = 0.5 * r
    gravity = -up * mass * G * com * math.cos(theta)
    k, rest = _spring(force * r, theta, d.u(0.3, 0.6) * force * r, gravity)
    return {
        "joint": _joint(
            "revolute",
            axis,
            0.0,
            theta + d.u(0.08, 0.15),
            damping=0.02,
            friction=0.02,
            spring_stiffness=k,
            spring_rest=rest,
        ),
        "body": _body((r + 0.01, 0.025, 0.015), (-com, 0.0, 0.0), mass, (0.8, 0.8, 0.85, 1.0)),
        "grip": (-r, 0.0, 0.0),
        "threshold": theta,
        "unlatch": force,
        "play": 0.003,
        "relatch": 0.02,
        "handle_mass": mass,
    }


@handle_motion("lever_lift")
def _lever_lift(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """A lever lifted about a horizontal axis across the face (against its weight)."""
    return _tilted_lever(d, up=1.0)


@handle_motion("lever_press")
def _lever_press(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """A lever pressed down about a horizontal axis across the face (its weight helps)."""
    return _tilted_lever(d, up=-1.0)


def _twist(c: Combination, d: _Draw, clockwise: bool) -> dict[str, Any]:
    """A round knob on the approach axis, twisted clockwise as the robot sees it (about the
    approach axis, away from the robot) or counter-clockwise: only a torque (threshold rad,
    unlatching torque N m)."""
    depth, mass, theta = d.u(0.025, 0.035), d.u(0.05, 0.12), d.u(0.35, 0.55)
    torque = d.u(*UNLATCH_TORQUE)
    k, rest = _spring(torque, theta, d.u(0.25, 0.45) * torque, 0.0)
    # clockwise as the robot sees it: about the approach axis (away from the robot)
    approach = FRONT[0] if c.approach == "front" else ABOVE[0]
    axis = approach if clockwise else tuple(-a for a in approach)
    return {
        "joint": _joint(
            "revolute",
            axis,
            0.0,
            theta + d.u(0.2, 0.4),
            # the spindle 4 cm in front of a room door's leaf (its mount 7 cm)
            origin=(0.03 if c.kind == "room_door" else 0.0, 0.0, 0.0),
            damping=0.02,
            friction=0.02,
            spring_stiffness=k,
            spring_rest=rest,
        ),
        "body": _body((depth, 0.05, 0.05), (-depth / 2, 0.0, 0.0), mass, (0.3, 0.3, 0.35, 1.0)),
        "grip": (-depth, 0.0, 0.0),
        "threshold": theta,
        "unlatch": torque,
        "play": 0.002,
        "relatch": 0.02,
        "handle_mass": mass,
        "torques": True,
    }


@handle_motion("twist_cw")
def _twist_cw(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """A round knob twisted clockwise (a torque: ``learn_torques``)."""
    return _twist(c, d, clockwise=True)


@handle_motion("twist_ccw")
def _twist_ccw(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """A round knob twisted counter-clockwise (a torque: ``learn_torques``)."""
    return _twist(c, d, clockwise=False)


def _slider(
    d: _Draw,
    axis: tuple[float, float, float],
    weight: float,
    travel: tuple[float, float] = (0.008, 0.012),
    size: tuple[float, float, float] = (0.03, 0.03, 0.03),
) -> dict[str, Any]:
    """A prismatic latch slid along ``axis`` (mechanism frame) over ``travel`` m; ``weight`` is
    the part of the latch's weight along its motion (+1 helps, -1 against, 0 across); threshold
    m, unlatching force N."""
    mass = d.u(0.03, 0.08)
    stroke = d.u(*travel)
    gravity = weight * mass * G
    force = d.u(*UNLATCH_FORCE)
    k, rest = _spring(force, stroke, d.u(0.35, 0.6) * force, gravity)
    return {
        "joint": _joint(
            "prismatic",
            axis,
            0.0,
            stroke + d.u(0.004, 0.006),
            damping=1.0,
            friction=0.3,
            spring_stiffness=k,
            spring_rest=rest,
        ),
        "body": _body(size, (0.0, 0.0, 0.0), mass, (0.8, 0.8, 0.85, 1.0)),
        "grip": (0.0, 0.0, 0.0),
        "threshold": stroke,
        "unlatch": force,
        "play": 0.002,
        "relatch": 0.01,
        "handle_mass": mass,
    }


@handle_motion("knob_up")
def _knob_up(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """A latch knob pushed up (+z, against its weight)."""
    return _slider(d, (0.0, 0.0, 1.0), weight=-1.0)


@handle_motion("knob_down")
def _knob_down(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """A latch knob pushed down (-z, its weight helps)."""
    return _slider(d, (0.0, 0.0, -1.0), weight=1.0)


@handle_motion("bolt_left")
def _bolt_left(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """A bolt slid left (+y, as the robot sees it)."""
    return _slider(d, (0.0, 1.0, 0.0), weight=0.0)


@handle_motion("bolt_right")
def _bolt_right(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """A bolt slid right (-y)."""
    return _slider(d, (0.0, -1.0, 0.0), weight=0.0)


@handle_motion("button")
def _button(c: Combination, leaf: float, d: _Draw) -> dict[str, Any]:
    """A button pressed in (+x, into the face), or down (-z, its weight helps) from above."""
    axis, weight = ((0.0, 0.0, -1.0), 1.0) if c.approach == "above" else ((1.0, 0.0, 0.0), 0.0)
    return _slider(d, axis, weight, travel=(0.006, 0.009), size=(0.02, 0.03, 0.03))


@handle_motion("drawer_lift", order="handle_first")
def _drawer_lift(c: Combination, d: _Draw) -> dict[str, Any]:
    """A drawer lifted on its runners over a detent (``handle_first``): the lift joint carries
    the drawer; a spring holds most of their weight, so lifting needs a few newtons."""
    width, height, mass = d.u(0.35, 0.5), d.u(0.12, 0.25), d.u(1.0, 3.0)
    carriage = d.u(0.2, 0.4)
    travel = d.u(0.008, 0.012)
    force, seated = d.u(*UNLATCH_FORCE), d.u(1.5, 3.0)  # net N to lift at travel, N down at 0
    k = (force - seated) / travel
    rest = ((mass + carriage) * G - seated) / k
    friction = d.u(1.0, 3.0)
    return {
        "handle": _joint(
            "prismatic",
            (0.0, 0.0, 1.0),
            0.0,
            0.02,
            damping=5.0,
            friction=0.5,
            spring_stiffness=k,
            spring_rest=rest,
        ),
        "handle_body": _body(
            (0.42, width + 0.04, 0.01), (0.21, 0.0, -height / 2), carriage, (0.55, 0.55, 0.55, 1.0)
        ),
        "opening": _joint(
            "prismatic", (-1.0, 0.0, 0.0), 0.0, 0.35, damping=d.u(3.0, 8.0), friction=friction
        ),
        "panel": _body((0.4, width, height), (0.2, 0.0, -0.03), mass),
        "frame": _body(
            (0.45, width + 0.1, height + 0.1), (0.24, 0.0, -0.03), color=(0.4, 0.4, 0.4, 1.0)
        ),
        "grip": (-0.04, 0.0, 0.0),
        "threshold": travel,
        "unlatch": force,
        "play": 0.002,
        "relatch": 0.01,
        "target": d.u(0.1, 0.18),
        "open_force": friction,
        "panel_mass": mass,
        "handle_mass": carriage,
    }


def _yaw(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array(
        [[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]]
    )


def combination(kind: str, d: _Draw) -> Combination:
    """A point of the combination space for an opening ``kind``."""
    handle = d.choice(KINDS[kind])
    side = (
        d.choice(("left", "right"))
        if kind in ("room_door", "cabinet_door", "sliding_door")
        else "-"
    )
    direction = (
        d.choice(("pull", "push")) if kind == "room_door" and handle.startswith("lever") else "pull"
    )
    approach = "above" if kind == "drawer" and handle == "button" and d.chance(0.5) else "front"
    return Combination(kind, handle, side, direction, approach)


def _parts(c: Combination, d: _Draw) -> tuple[dict[str, Any], str, bool, np.ndarray]:
    """The mechanism of ``c`` drawn with ``d``: its parts (joints, bodies, latch, grip, target
    and the design figures), its ``order``, whether it learns torques and the grip in the
    mechanism frame (m)."""
    motion = _handle_motion(c.handle)
    if motion.order == "handle_first":
        parts = motion.build(c, d)
        return parts, motion.order, False, np.asarray(parts["grip"])  # both joints at the origin
    o = _opening(c.kind, c, d)
    hnd = _handle(c, o["leaf"], d)
    mount = np.asarray(o["mount"], dtype=float)
    hjoint = dict(hnd["joint"])
    hjoint["origin"] = list(mount + np.asarray(hjoint.get("origin", (0.0, 0.0, 0.0))))
    spec = {
        "opening": o["opening"],
        "panel": o["panel"],
        "frame": o["frame"],
        "handle": hjoint,
        "handle_body": hnd["body"],
        **{k: hnd[k] for k in ("threshold", "unlatch", "play", "relatch", "handle_mass", "grip")},
        "target": o["target"],
        "open_force": o["open_force"],
        "panel_mass": o["panel_mass"],
    }
    learn_torques = bool(hnd.get("torques", False))
    grip_in_mech = np.asarray(hjoint["origin"]) + np.asarray(hnd["grip"])
    return spec, motion.order, learn_torques, grip_in_mech


def sample_mechanism(index: int, kind: str, rng: np.random.Generator) -> Sample:
    """The mechanism of opening ``kind`` drawn with ``rng``: its combination, task and design."""
    d = _Draw(rng)
    c = combination(kind, d)
    spec, order, learn_torques, grip_in_mech = _parts(c, d)
    approach, tool_x = FRONT if c.approach == "front" else ABOVE
    yaw = d.u(-30.0, 30.0)
    if c.approach == "above":
        grip_world = np.array([d.u(0.70, 0.78), d.u(-0.08, 0.08), d.u(0.22, 0.30)])
    elif c.direction == "push":
        grip_world = np.array([d.u(0.60, 0.68), d.u(-0.12, 0.12), d.u(0.33, 0.50)])
    else:
        grip_world = np.array([d.u(0.70, 0.80), d.u(-0.12, 0.12), d.u(0.33, 0.50)])
    position = grip_world - _yaw(yaw) @ grip_in_mech
    name = f"gen{index:04d}_{kind}_{c.handle}"
    data = {
        "name": name,
        "description": c.describe(),
        "position": [round(float(v), 4) for v in position],
        "yaw_deg": round(yaw, 2),
        "order": order,
        "learn_torques": learn_torques,
        "opening": spec["opening"],
        "handle": spec["handle"],
        "panel": spec["panel"],
        "handle_body": spec["handle_body"],
        "frame": spec["frame"],
        "latch": {
            "threshold": spec["threshold"],
            "play": spec["play"],
            "relatch_below": spec["relatch"],
        },
        "grasp": {
            "grip": [float(v) for v in spec["grip"]],
            "approach": list(approach),
            "tool_x": list(tool_x),
        },
        "target": spec["target"],
    }
    task = from_mapping(TaskSpec, _rounded(data), source=name)
    design = {
        "unlatch": float(spec["unlatch"]),
        "open_force": float(spec["open_force"]),
        "panel_mass": float(spec["panel_mass"]),
        "handle_mass": float(spec["handle_mass"]),
        "grip_height": float(grip_world[2]),
    }
    return Sample(index, c, task, design)


def _rounded(x: Any) -> Any:
    """Floats to 6 significant digits (the task file a human reads), recursively."""
    if isinstance(x, float):
        return float(f"{x:.6g}")
    if isinstance(x, dict):
        return {k: _rounded(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_rounded(v) for v in x]
    return x


def samples(seed: int, kinds: Sequence[str] | None = None) -> Iterator[Sample]:
    """The endless, deterministic stream of samples of ``seed``: opening kinds in turn (so that
    every kind is drawn as often), each sample from its own generator (``seed``, index), so the
    i-th sample does not depend on what was kept before it."""
    kinds = list(kinds or KINDS)
    unknown = [k for k in kinds if k not in KINDS]
    if unknown:
        raise ValueError(f"unknown kinds {unknown}; the space has {sorted(KINDS)}")
    index = 0
    while True:
        rng = np.random.default_rng([seed, index])
        yield sample_mechanism(index, kinds[index % len(kinds)], rng)
        index += 1


@dataclass
class Generated:
    """What :func:`generate` kept and rejected."""

    accepted: list[tuple[Sample, Any]]  # (sample, its MechanismReport)
    rejected: list[tuple[Sample, Any]]


def generate(
    count: int,
    check: Callable[[TaskSpec, RobotSpec | None], Any],
    seed: int = 0,
    kinds: Sequence[str] | None = None,
    robot: RobotSpec | None = None,
    max_samples: int | None = None,
    on_sample: Any = None,
) -> Generated:
    """``count`` mechanisms of ``seed`` that pass ``check(task, robot)`` (a backend's mechanism
    checks, e.g. :func:`torchdoor.backends.pybullet.feasibility.check_mechanism` stopping at the
    first failure; its report has ``passed``) for ``robot`` (default: the LWR4);
    ``max_samples`` (default ``10 * count``) bounds the tries. ``on_sample(sample, report)`` is
    called after each check (progress)."""
    out = Generated([], [])
    limit = max_samples if max_samples is not None else 10 * count
    for sample in samples(seed, kinds):
        if len(out.accepted) >= count or sample.index >= limit:
            break
        report = check(sample.task, robot)
        (out.accepted if report.passed else out.rejected).append((sample, report))
        if on_sample is not None:
            on_sample(sample, report)
    return out


def task_yaml(sample: Sample) -> str:
    """The task file of a sample: a header naming its combination, then the schema's keys."""
    import yaml

    c = sample.combination
    head = (
        f"# {c.describe()}\n# Generated by torchdoor.apps.generate: sample {sample.index}, kind "
        f"{c.kind}, handle {c.handle}, side {c.side}, {c.direction}, approach {c.approach}.\n"
    )
    data = to_dict(sample.task)
    return head + yaml.safe_dump(data, sort_keys=False)


def with_name(task: TaskSpec, name: str) -> TaskSpec:
    return dataclasses.replace(task, name=name)


__all__ = [
    "HANDLES",
    "HANDLE_MOTIONS",
    "KINDS",
    "OPENING_KINDS",
    "Combination",
    "Generated",
    "HandleMotion",
    "Sample",
    "generate",
    "handle_motion",
    "opening_kind",
    "sample_mechanism",
    "samples",
    "task_yaml",
]
