"""Robot files: an arm is a YAML file of ``configs/robots`` (or any path), not code.

A robot file names the arm's URDF and the links between which torchdoor controls it, overrides
what the URDF gets wrong (placeholder limits, limits wider than the data sheet's), holds the
joints that are not part of the arm (a gripper's fingers), and carries everything that is a
property of the arm rather than of the learner: its rest pose, the inner loop's joint damping,
the speed guard's damping, motor armature. :func:`load_robot` turns it into a frozen
:class:`RobotSpec`; unknown keys, wrong types and values that do not fit the URDF raise a
:class:`~torchdoor.config.ConfigError` naming the file and the key. ``docs/robot_schema.md``
describes every key.

The URDF as PyBullet and pytorch-kinematics read it is :func:`robot_urdf`: the file itself, or,
where the robot file holds joints, adds a tool offset or the URDF carries joint damping or
friction of its own (the inner loop (1) is the only damping), a rewritten copy in a shared cache
folder. Everything here is plain Python and torch (no PyBullet), so the learner's side can read
an arm's limits and kinematics without a simulator.

Frames: every position is in the arm's base frame (the URDF frame of ``base_link``), metres;
angles radians; joint vectors in the order of :attr:`RobotSpec.joint_names`, base to tool.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from torchdoor.config import ConfigError, from_mapping, load_yaml, require
from torchdoor.paths import ROBOTS_DIR, URDF_DIR

if TYPE_CHECKING:  # pragma: no cover
    import torch

    from torchdoor.kinematics import ArmKinematics

Vec3 = tuple[float, float, float]
PYBULLET_DATA = "pybullet_data:"
"""Prefix of a URDF shipped with PyBullet: ``pybullet_data:kuka_iiwa/model.urdf``."""
TOOL_LINK = "torchdoor_tool"
"""Name of the link :func:`robot_urdf` adds at ``tool_offset`` from the robot file's tool link."""
DEFAULT_ROBOT = "lwr4"


@dataclass(frozen=True)
class LimitOverrides:
    """Joint limits that replace the URDF's (one value per arm joint; omitted: the URDF's).

    Attributes:
        lower: lower position limits (rad).
        upper: upper position limits (rad).
        velocity: speed limits (rad/s).
        effort: torque limits (N m).
    """

    lower: tuple[float, ...] | None = None
    upper: tuple[float, ...] | None = None
    velocity: tuple[float, ...] | None = None
    effort: tuple[float, ...] | None = None


@dataclass(frozen=True)
class IKSeedSpec:
    """How the grasp search spreads its IK seeds over the arm's redundancy (``sim/grasp.py``).

    Attributes:
        yaw_joint: index of the joint that turns the whole arm about the vertical (base yaw).
        roll_joint: index of the joint that rolls the upper arm (the elbow's swivel).
        flip_joints: three indices (a, b, c) of a spherical wrist: the other branch of its
            solution is ``q_a + pi, -q_b, q_c + pi``; empty for a wrist without that symmetry.
        random: seeds drawn over the joint ranges, tried only where no structured seed reaches
            the grasp pose (an arm whose configurations they do not span).
    """

    yaw_joint: int = 0
    roll_joint: int = 2
    flip_joints: tuple[int, ...] = (4, 5, 6)
    random: int = 30

    def __post_init__(self) -> None:
        require(len(self.flip_joints) in (0, 3), "flip_joints", "needs 3 joint indices or none")
        require(self.random >= 0, "random", "must be >= 0")


@dataclass(frozen=True)
class RobotSpec:
    """An arm: its URDF, the links torchdoor controls it between, and its inner-loop settings.

    Attributes:
        name: short name (a file of ``configs/robots`` is named by its stem).
        urdf: the arm's URDF: ``pybullet_data:<path>`` (shipped with PyBullet), a name in
            torchdoor's ``urdf/`` folder, or a path (relative paths are read from the robot
            file's folder).
        base_link: the link whose frame is the robot base frame (fixed to the world origin).
        tool_link: the link whose frame is the tool frame (its z axis is the approach axis).
        description: one line for tables and docs.
        tool_offset: the tool point in ``tool_link``'s frame (m); non-zero adds a fixed link
            ``torchdoor_tool`` there, which becomes the tool frame.
        base_position: where the arm's base sits in the frame task files are written in (m;
            the LWR4's base frame, x toward the mechanism, z up): a mechanism at a task's
            ``position`` p is placed at p - base_position in this arm's base frame. An arm
            mounted lower or farther back reaches the same task files.
        hold_joints: movable joints that are not part of the arm (a gripper's fingers): held at
            0 (closed), as fixed joints.
        limits: limits that replace the URDF's (:class:`LimitOverrides`).
        rest_pose: preferred configuration (rad, one value per joint): the grasp's IK seed.
        joint_damping: inner-loop damping D of (1) per joint (N m s/rad), force-only tasks.
        torque_joint_damping: D per joint in tasks that learn torques: a tool torque M turns
            the damped wrist at about M / D, and the torque cap follows from it.
        speed_guard_damping: the speed guard's damping per joint (N m s/rad on the speed above
            ``rollout.speed_guard`` of the joint's limit).
        armature: reflected motor inertia added about each joint's axis (kg m^2); a URDF
            link without its motor can be damped explicitly only below 2 I / dt.
        inertia: ``file`` (the URDF's inertia tensors) or ``collision`` (PyBullet computes
            each link's from its mass and collision shape: for a URDF whose tensors are
            placeholders).
        ik_seeds: how the grasp search spreads its seeds (:class:`IKSeedSpec`).
    """

    name: str
    urdf: str
    base_link: str
    tool_link: str
    rest_pose: tuple[float, ...]
    joint_damping: tuple[float, ...]
    torque_joint_damping: tuple[float, ...]
    speed_guard_damping: tuple[float, ...]
    description: str = ""
    tool_offset: Vec3 = (0.0, 0.0, 0.0)
    base_position: Vec3 = (0.0, 0.0, 0.0)
    hold_joints: tuple[str, ...] = ()
    limits: LimitOverrides = field(default_factory=LimitOverrides)
    armature: tuple[float, ...] | None = None
    inertia: Literal["file", "collision"] = "file"
    ik_seeds: IKSeedSpec = field(default_factory=IKSeedSpec)

    def __post_init__(self) -> None:
        require(bool(self.name.strip()), "name", "must be non-empty")
        for key in ("joint_damping", "torque_joint_damping", "speed_guard_damping", "armature"):
            values = getattr(self, key) or ()
            require(all(0 <= v < math.inf for v in values), key, "must be finite and >= 0")

    def __getstate__(self) -> dict[str, Any]:  # the parsed URDF stays behind (a cache)
        return {k: v for k, v in self.__dict__.items() if k != "_model"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    # ------------------------------------------------------------------ the URDF
    def urdf_file(self) -> Path:
        """The arm's URDF file as the robot file names it (not rewritten)."""
        if self.urdf.startswith(PYBULLET_DATA):
            import pybullet_data  # a data-only package: no PyBullet import

            path = Path(pybullet_data.getDataPath()) / self.urdf[len(PYBULLET_DATA) :]
        else:
            path = Path(self.urdf)
            if not path.is_absolute():
                path = URDF_DIR / path
        if not path.is_file():
            raise ConfigError(f"URDF file not found: {path}", source=self.name, key="urdf")
        return path

    @cached_property
    def _model(self) -> _Urdf:
        return _Urdf(self.urdf_file().read_text(), self)

    @property
    def joint_names(self) -> list[str]:
        """The arm's movable joints from ``base_link`` to ``tool_link``, base first."""
        return list(self._model.chain)

    @property
    def n_joints(self) -> int:
        return len(self._model.chain)

    @property
    def tool_frame(self) -> str:
        """The link whose frame is the tool frame in :func:`robot_urdf`'s URDF."""
        return TOOL_LINK if any(self.tool_offset) else self.tool_link

    def joint_limits(self) -> dict[str, list[float]]:
        """``lower``, ``upper`` (rad), ``velocity`` (rad/s), ``effort`` (N m) per joint: the
        URDF's, replaced where :attr:`limits` says."""
        out = self._model.limits()
        for key in out:
            given = getattr(self.limits, key)
            if given is not None:
                out[key] = [float(v) for v in given]
        return out

    def damping_for(self, learn_torques: bool) -> tuple[float, ...]:
        """Inner-loop damping D (n,) N m s/rad of a task that does / does not learn torques."""
        return self.torque_joint_damping if learn_torques else self.joint_damping

    def check_timing(self, dt: float, wrist_inertia: float) -> None:
        """Refuse a speed guard that chatters at the inner-loop step ``dt`` (s).

        The guard is a switched explicit damping: on the last joint, whose inertia
        ``wrist_inertia`` (kg m^2, with its armature: the simulator measures it) is the same in
        every pose, it settles only while guard + D stays below ``I / dt``; above ``2 I / dt``
        explicit damping is unstable. Raises :class:`ConfigError` naming the key.
        """
        guard = self.speed_guard_damping[-1]
        d_max = guard + max(self.joint_damping[-1], self.torque_joint_damping[-1])
        bound = wrist_inertia / dt
        if guard > 0 and not d_max < bound:
            raise ConfigError(
                f"{d_max:.3g} N m s/rad on the last joint (its speed guard + D) chatters at "
                f"rollout.dt = {dt} s: the guard settles only below I / dt = {bound:.3g} "
                f"(I = {wrist_inertia:.3g} kg m^2 with its armature); "
                "lower its last value, add armature, or set it to 0 (unguarded)",
                source=self.name,
                key="speed_guard_damping",
            )

    def kinematics(
        self, dtype: torch.dtype | None = None, device: str | torch.device = "cpu"
    ) -> ArmKinematics:
        """Batched FK and Jacobian of this arm at its tool point (pytorch-kinematics)."""
        import torch

        from torchdoor.kinematics import ArmKinematics

        limits = self.joint_limits()
        return ArmKinematics(
            robot_urdf(self),
            end_link=self.tool_frame,
            root_link=self.base_link,
            dtype=torch.float32 if dtype is None else dtype,
            device=device,
            limits=(limits["lower"], limits["upper"], limits["velocity"], limits["effort"]),
        )


class _Urdf:
    """The parts of a URDF torchdoor reads: its joint tree, the arm's chain, limits, inertias."""

    def __init__(self, text: str, spec: RobotSpec) -> None:
        try:
            self.root = ET.fromstring(text)
        except ET.ParseError as exc:
            raise ConfigError(
                f"the URDF is not valid XML: {exc}", source=spec.name, key="urdf"
            ) from None
        self.spec = spec
        self.joints = {j.get("name"): j for j in self.root.iter("joint")}
        self.links = {lk.get("name"): lk for lk in self.root.iter("link")}
        self.child_of = {j.find("child").get("link"): j for j in self.joints.values()}
        for key in ("base_link", "tool_link"):
            if getattr(spec, key) not in self.links:
                raise ConfigError(
                    f"no link {getattr(spec, key)!r} in {spec.urdf}; links: "
                    + ", ".join(sorted(self.links)),
                    source=spec.name,
                    key=key,
                )
        for name in spec.hold_joints:
            if name not in self.joints:
                raise ConfigError(f"no joint {name!r} in {spec.urdf}", source=spec.name,
                                  key="hold_joints")  # fmt: skip
        chain, link = [], spec.tool_link
        while link != spec.base_link:
            joint = self.child_of.get(link)
            if joint is None:
                raise ConfigError(
                    f"link {spec.tool_link!r} does not descend from {spec.base_link!r}",
                    source=spec.name,
                    key="tool_link",
                )
            if joint.get("type") not in ("fixed", "floating", "planar"):
                chain.append(joint.get("name"))
            link = joint.find("parent").get("link")
        self.chain = chain[::-1]
        if not self.chain:
            raise ConfigError(
                f"no movable joint between {spec.base_link!r} and {spec.tool_link!r}",
                source=spec.name,
                key="tool_link",
            )
        free = [
            n for n, j in self.joints.items()
            if j.get("type") not in ("fixed",) and n not in self.chain and n not in spec.hold_joints
        ]  # fmt: skip
        if free:
            raise ConfigError(
                f"the URDF's joints {free} are movable but not part of the arm between "
                f"{spec.base_link!r} and {spec.tool_link!r}: list them in hold_joints",
                source=spec.name,
                key="hold_joints",
            )
        n = len(self.chain)
        for key in ("rest_pose", "joint_damping", "torque_joint_damping", "speed_guard_damping",
                    "armature"):  # fmt: skip
            values = getattr(spec, key)
            if values is not None and len(values) != n:
                raise ConfigError(f"needs {n} values (one per joint {self.chain}), got "
                                  f"{len(values)}", source=spec.name, key=key)  # fmt: skip
        for key in ("lower", "upper", "velocity", "effort"):
            values = getattr(spec.limits, key)
            if values is not None and len(values) != n:
                raise ConfigError(f"needs {n} values, got {len(values)}", source=spec.name,
                                  key=f"limits.{key}")  # fmt: skip
        ik = spec.ik_seeds
        for key, idx in (("yaw_joint", (ik.yaw_joint,)), ("roll_joint", (ik.roll_joint,)),
                         ("flip_joints", ik.flip_joints)):  # fmt: skip
            if any(not 0 <= i < n for i in idx):
                raise ConfigError(f"joint indices must be in 0..{n - 1}", source=spec.name,
                                  key=f"ik_seeds.{key}")  # fmt: skip

    def limits(self) -> dict[str, list[float]]:
        out: dict[str, list[float]] = {"lower": [], "upper": [], "velocity": [], "effort": []}
        for name in self.chain:
            limit = self.joints[name].find("limit")
            if limit is None:
                raise ConfigError(f"joint {name!r} has no <limit> in the URDF",
                                  source=self.spec.name, key="limits")  # fmt: skip
            out["lower"].append(float(limit.get("lower", "0")))
            out["upper"].append(float(limit.get("upper", "0")))
            out["velocity"].append(float(limit.get("velocity", "inf")))
            out["effort"].append(float(limit.get("effort", "inf")))
        return out


def _rewritten(spec: RobotSpec) -> str | None:
    """The URDF text with the robot file's changes, or ``None`` where it needs none."""
    path = spec.urdf_file()
    root = ET.fromstring(path.read_text())
    changed = False
    chain = set(spec.joint_names)
    for joint in root.iter("joint"):
        name = joint.get("name")
        if name in spec.hold_joints:
            joint.set("type", "fixed")
            changed = True
        dyn = joint.find("dynamics")
        if name in chain and dyn is not None:
            for key in ("damping", "friction"):
                if float(dyn.get(key, "0")) != 0.0:
                    dyn.set(key, "0")
                    changed = True
    if any(spec.tool_offset):
        link = ET.SubElement(root, "link", name=TOOL_LINK)
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "mass", value="0.001")
        ET.SubElement(inertial, "inertia", ixx="1e-7", ixy="0", ixz="0", iyy="1e-7", iyz="0",
                      izz="1e-7")  # fmt: skip
        joint = ET.SubElement(root, "joint", name=f"{TOOL_LINK}_joint", type="fixed")
        ET.SubElement(joint, "parent", link=spec.tool_link)
        ET.SubElement(joint, "child", link=TOOL_LINK)
        ET.SubElement(joint, "origin", xyz=" ".join(f"{v:.9g}" for v in spec.tool_offset),
                      rpy="0 0 0")  # fmt: skip
        changed = True
    if not changed:
        return None
    for mesh in root.iter("mesh"):  # the copy lives elsewhere: meshes by absolute path
        name = mesh.get("filename", "")
        # PyBullet reads package://X as X beside the URDF
        local = name.removeprefix("package://")
        if local and "://" not in local and not os.path.isabs(local):
            found = (path.parent / local).resolve()
            if found.is_file():
                mesh.set("filename", str(found))
    return ET.tostring(root, encoding="unicode")


def robot_urdf(spec: RobotSpec) -> Path:
    """The URDF file PyBullet and pytorch-kinematics load for ``spec``: the robot file's URDF
    itself, or its rewritten copy (held joints fixed, the arm's own joint damping and friction
    zeroed, the tool link added) in a shared cache folder, named by a hash of its text."""
    text = _rewritten(spec)
    if text is None:
        return spec.urdf_file()
    folder = Path(tempfile.gettempdir()) / "torchdoor-urdf"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"robot-{spec.name}-{hashlib.sha1(text.encode()).hexdigest()[:12]}.urdf"
    if not path.is_file() or path.read_text() != text:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)  # atomic: concurrent workers never read a half-written file
    return path


def robot_path(name_or_path: str | Path) -> Path:
    """Resolve a built-in robot name (a file of ``configs/robots``) or a path to a YAML file."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    candidate = ROBOTS_DIR / f"{name_or_path}.yaml"
    if not candidate.is_file():
        raise ConfigError(
            f"unknown robot '{name_or_path}'; built-in robots: {', '.join(builtin_robots())}, "
            "or give a path to a robot YAML file",
            source=candidate,
        )
    return candidate


def builtin_robots() -> list[str]:
    """Names of the robot files shipped in ``configs/robots``, the default first."""
    names = sorted(f.stem for f in ROBOTS_DIR.glob("*.yaml"))
    return sorted(names, key=lambda n: (n != DEFAULT_ROBOT, n))


def robot_from_mapping(data: dict[str, Any], source: str | Path = "<robot>") -> RobotSpec:
    """A :class:`RobotSpec` from a parsed mapping, checked against its URDF."""
    try:
        spec = from_mapping(RobotSpec, data, source=source)
        spec._model  # noqa: B018 - parse the URDF and check the file against it, now
    except ConfigError as exc:
        if exc.source == str(source):
            raise
        raise ConfigError(exc.detail, source=source, key=exc.key) from None
    return spec


def load_robot(name_or_path: str | Path | None = None) -> RobotSpec:
    """Load and check a robot file (default: the LWR4). Raises :class:`ConfigError`.

    A relative ``urdf`` path is read from the robot file's folder (where such a file exists),
    else from torchdoor's ``urdf/`` folder.
    """
    path = robot_path(DEFAULT_ROBOT if name_or_path is None else name_or_path)
    data = load_yaml(path)
    data.setdefault("name", path.stem)
    urdf = data.get("urdf")
    if isinstance(urdf, str) and not urdf.startswith(PYBULLET_DATA):
        local = path.parent / urdf
        if not Path(urdf).is_absolute() and local.is_file():
            data["urdf"] = str(local.resolve())
    return robot_from_mapping(data, source=path)


__all__ = [
    "DEFAULT_ROBOT",
    "PYBULLET_DATA",
    "IKSeedSpec",
    "LimitOverrides",
    "RobotSpec",
    "builtin_robots",
    "load_robot",
    "robot_from_mapping",
    "robot_path",
    "robot_urdf",
]
