"""The mechanism checks, for any backend: is a task a latched mechanism an arm can hold and open?

:func:`check_mechanism` simulates what a latched mechanism must do for the paper's method to
apply (Sec. II and IV) and returns the checks it failed, each with its name, its figure and what
went wrong. ``tests/test_mechanisms.py`` runs it on every shipped task and variant for every
shipped arm, and ``torchdoor.apps.generate`` keeps only the sampled mechanisms it passes, so the
tests and the generator cannot drift apart. The checks, in order (names as in :data:`CHECKS`):

* ``reach`` — the arm grasps the grip point (the backend finds the configuration), the grasp error
  after a reset is below 0.1 mm, every joint is at least 0.3 rad from its limit, the mechanism is
  closed and latched;
* ``holds_pull`` / ``holds_push`` — 30 N along (against) the opening direction for 2 s: the latch
  gives no more than its play (and 2 mm or mrad of the joint limit's softness), the handle stays
  below its threshold, the grasp holds (< 1 mm);
* ``weak_force_keeps_latch`` — 3 N along the handle's motion (0.1 N m about a knob's axis) for
  1 s leaves it latched;
* ``handle_force_opens`` — 8 N along the handle (0.6 N m for a knob) frees the latch and 6 N
  along the opening direction then opens it to the target within 6 s, no joint closer than
  0.05 rad to a limit, the grasp within 1 cm;
* ``controller_opens_free`` — unlatched, a 0.3 s push of 8 N and then the Niemeyer–Slotine
  controller alone (6), with the null-space posture (12), open it to the target within 4 s;
* ``spring_relatches`` — the handle pushed past its threshold (8 N, 0.6 N m for a knob, within
  3 s) and let go, its spring brings it back below 10 % of the threshold within 3 s, against
  the arm it drags along, and the latch engages again;
* ``knob_cannot_be_forced`` (tasks that learn torques) — 8 N in any of six directions leaves a
  knob latched: only a torque turns it;
* ``capped_torque_unlatches`` (tasks that learn torques) — the torque cap of a torque task
  (:func:`torchdoor.rollout.outer_step.safe_torque`) turns the knob past its threshold with
  every joint below its speed limit.

Forces are applied at the grip point as ``tau = J^T F`` (the engine's tool Jacobian) on top
of gravity compensation through :meth:`ProbeWorld.inner_step` at the robot's inner-loop damping;
the opening and handle directions are the grip point's directions of motion under each mechanism
joint, recomputed from the current state. Deterministic (no random numbers).

The checks act on one :class:`ProbeWorld`, which any simulating backend implements on one of
its worlds (PyBullet: :mod:`torchdoor.backends.pybullet.feasibility`, MuJoCo:
:mod:`torchdoor.backends.mujoco.probe`); each backend's ``check_mechanism``
(``torchdoor.backends.get(name).check_mechanism(task, robot)``) runs them there.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import torch

from torchdoor.controller import ControllerConfig, OuterLoop, joint_torque, posture_torque
from torchdoor.robots import RobotSpec
from torchdoor.rollout.outer_step import safe_torque
from torchdoor.tasks.schema import TaskSpec

OUTER_DT = 0.05  # s, paper Sec. IV
GRASP_MARGIN = 0.3  # rad: every joint this far from its limit in the grasp configuration
LIMIT_MARGIN = 0.05  # rad: no joint may come closer to a limit before the target is reached
HOLD_FORCE = 30.0  # N along the opening direction, against a latched mechanism
HANDLE_FORCE = 8.0  # N along the handle's direction: above every task's unlatch force
OPEN_FORCE = 6.0  # N along the opening direction: above every task's opening force
WEAK_HANDLE_FORCE = 3.0  # N: below every task's unlatch force
HANDLE_TORQUE = 0.6  # N m about a knob's axis: above every torque task's unlatch torque
WEAK_HANDLE_TORQUE = 0.1  # N m: below every torque task's unlatch torque
SPRING_TIME = 3.0  # s to free the latch, and then for the spring to bring the handle back
LATCH_TOLERANCE = 2e-3  # rad or m beyond the latch's play that a held latch may give

CHECKS = (
    "reach",
    "holds_pull",
    "holds_push",
    "weak_force_keeps_latch",
    "handle_force_opens",
    "controller_opens_free",
    "spring_relatches",
    "knob_cannot_be_forced",
    "capped_torque_unlatches",
)
TORQUE_CHECKS = ("knob_cannot_be_forced", "capped_torque_unlatches")


class ProbeWorld(Protocol):
    """One simulated world of a task as the checks drive it, joint torque by joint torque.

    Attributes:
        task: the mechanism. robot_spec: the arm's robot file. dt: the inner step (s).
        q_grasp: the grasp configuration (n,) rad. lower, upper: the arm's joint limits (n,)
            rad; velocity_limits: its speed limits (n,) rad/s.
        grasp_quality: the grasp search's margin (``sigma``, ``limit``) where the backend has one,
            else None.
    """

    task: TaskSpec
    robot_spec: RobotSpec
    dt: float
    q_grasp: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity_limits: np.ndarray
    grasp_quality: Any

    def reset(self, latched: bool = True) -> None:
        """The mechanism closed (its latch working, or not at all), the arm at rest in the
        grasp configuration, the grasp closed."""
        ...

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The arm's ``(q, qdot)`` (n,) rad, rad/s now."""
        ...

    def tool_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tool point's linear (3, n) and angular (3, n) Jacobian at ``q`` (the state now),
        world frame."""
        ...

    def inner_step(self, tau: np.ndarray, damping: np.ndarray) -> None:
        """One inner step under the joint torque ``tau`` (n,) N m minus ``damping`` (n,) N m s/rad
        times qdot, gravity compensated and capped as in a roll-out; the latch's rule and the
        springs applied."""
        ...

    def joint_positions(self) -> tuple[float, float]:
        """The opening's and the handle's coordinates (rad or m)."""
        ...

    @property
    def latched(self) -> bool:
        """Whether the latch holds now."""
        ...

    def grasp_error(self) -> float:
        """Tool-to-grip distance (m)."""
        ...

    def joint_axis(self, which: str) -> tuple[np.ndarray, np.ndarray]:
        """World axis (3,) of the mechanism joint ``which`` (``"opening"`` or ``"handle"``)
        and the grip point's lever arm (3,) m from a point on that axis."""
        ...

    def joint_is_revolute(self, which: str) -> bool:
        """Whether joint ``which`` turns (else it slides)."""
        ...

    def close(self) -> None: ...


class UnreachableError(Exception):
    """A backend's probe could not be built because the arm cannot reach the handle (the
    ``reach`` check's failure; the message says why)."""


@dataclass(frozen=True)
class CheckFailure:
    """A check a mechanism failed: its name (:data:`CHECKS`) and what went wrong."""

    check: str
    message: str

    def __str__(self) -> str:
        return f"{self.check}: {self.message}"


@dataclass
class MechanismReport:
    """What :func:`check_mechanism` found.

    Attributes:
        task, robot: the names of the mechanism and the arm.
        failures: the failed checks, in the order of :data:`CHECKS` (empty: every check passed).
        figures: measured figures by name (seconds, rad or m of opening, N, rad of margin).
        checked: the checks that ran.
    """

    task: str
    robot: str
    failures: list[CheckFailure] = field(default_factory=list)
    figures: dict[str, float] = field(default_factory=dict)
    checked: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return not self.failures


# ---------------------------------------------------------------------------- geometry
def joint_direction(w: ProbeWorld, which: str) -> np.ndarray:
    """Unit direction (3,) in which the grip point moves when joint ``which`` increases.

    ``which`` is ``"opening"`` or ``"handle"``. For a revolute joint it is ``a x (grip - o)``,
    ``a`` the world joint axis and ``o`` a point on it; for a prismatic joint it is the axis
    itself.
    """
    axis, arm = w.joint_axis(which)
    d = np.cross(axis, arm) if w.joint_is_revolute(which) else axis
    return d / np.linalg.norm(d)


def handle_is_turned(w: ProbeWorld) -> bool:
    """A knob: a revolute handle whose axis passes through the grip, so that turning it moves
    the grip point not at all and only a tool torque about the axis unlatches it."""
    if w.task.handle.type != "revolute":
        return False
    axis, arm = w.joint_axis("handle")
    return bool(np.linalg.norm(np.cross(axis, arm)) < 1e-3)


def handle_wrench(w: ProbeWorld, force: float, torque: float) -> np.ndarray:
    """The tool wrench (6,) that works the handle: ``force`` N along its direction of motion
    (a lever, knob slid, lift), or ``torque`` N m about its axis for a knob that is turned."""
    wrench = np.zeros(6)
    if handle_is_turned(w):
        axis, _ = w.joint_axis("handle")
        wrench[3:] = torque * axis / np.linalg.norm(axis)
    else:
        wrench[:3] = force * joint_direction(w, "handle")
    return wrench


def joint_margin(w: ProbeWorld) -> float:
    """Smallest distance (rad) of any arm joint to its limit."""
    q, _ = w.state()
    return float(np.minimum(q - w.lower, w.upper - q).min())


# ---------------------------------------------------------------------------- motions
@dataclass
class Run:
    """What a simulated motion did (the checks read it)."""

    max_opening: float = 0.0
    max_handle: float = 0.0
    released: bool = False
    t_target: float | None = None
    min_margin: float = math.inf  # until the target is reached
    max_grasp_error: float = 0.0
    max_speed_fraction: float = 0.0  # fastest joint / its speed limit
    t_stop: float | None = None  # when ``until`` held (s)


def apply_forces(
    w: ProbeWorld,
    force: Callable[[ProbeWorld, float], np.ndarray],
    duration: float,
    stop_at_target: bool,
    damping: np.ndarray,
    until: Callable[[ProbeWorld], bool] | None = None,
) -> Run:
    """Apply the grip force ``force(world, t)`` (3,) N, or the wrench (6,) [N; N m], for
    ``duration`` s through the tool Jacobian, at inner-loop damping ``damping`` (n,); record.
    ``until(world)``, checked every 10 ms, ends it early."""
    run = Run()
    for k in range(round(duration / w.dt)):
        t = k * w.dt
        q, qd = w.state()
        lin, ang = w.tool_jacobian(q)
        f = np.asarray(force(w, t), dtype=float)
        tau = np.asarray(lin).T @ f[:3]
        if f.shape[0] == 6:
            tau = tau + np.asarray(ang).T @ f[3:]
        w.inner_step(tau, damping)
        run.max_speed_fraction = max(
            run.max_speed_fraction, float(np.max(np.abs(qd) / w.velocity_limits))
        )
        opening, handle = w.joint_positions()
        run.max_opening = max(run.max_opening, opening)
        run.max_handle = max(run.max_handle, handle)
        run.released |= not w.latched
        if k % 25 == 0:
            run.max_grasp_error = max(run.max_grasp_error, w.grasp_error())
        if until is not None and k % 5 == 4 and until(w):
            run.t_stop = t + w.dt
            break
        if run.t_target is None:
            run.min_margin = min(run.min_margin, joint_margin(w))
            if opening >= w.task.target:
                run.t_target = t + w.dt
                if stop_at_target:
                    break
    run.max_grasp_error = max(run.max_grasp_error, w.grasp_error())
    return run


def unlatch_and_open(w: ProbeWorld, t: float) -> np.ndarray:
    """Move the handle (without pushing the panel back) until the panel is out of its frame;
    pull along the opening direction from 0.3 s on. A knob is turned by a torque instead."""
    d_o = joint_direction(w, "opening")
    wrench = np.zeros(6)
    if w.joint_positions()[0] < 2 * w.task.latch.relatch_below:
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
    w: ProbeWorld,
    damping: np.ndarray,
    duration: float = 4.0,
    push: float = 8.0,
    t_push: float = 0.3,
) -> Run:
    """The outer loop at 0.05 s: a ``push`` (N) along the opening direction for ``t_push`` s,
    then the Niemeyer–Slotine force (6) alone along the filtered direction of motion (5), plus
    the null-space posture torque toward the grasp pose, composed by (12)."""
    cfg = ControllerConfig()
    kin = w.robot_spec.kinematics(torch.float64)
    outer = OuterLoop(1, cfg, OUTER_DT, dtype=torch.float64)
    q_pref = torch.as_tensor(w.q_grasp, dtype=torch.float64)[None]
    inner = round(OUTER_DT / w.dt)
    run = Run()
    for step in range(round(duration / OUTER_DT)):
        t = step * OUTER_DT
        q, qd = w.state()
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
            w.inner_step(tau, damping)
        opening, handle = w.joint_positions()
        run.max_opening = max(run.max_opening, opening)
        run.max_handle = max(run.max_handle, handle)
        run.max_grasp_error = max(run.max_grasp_error, w.grasp_error())
        run.min_margin = min(run.min_margin, joint_margin(w))
        if opening >= w.task.target:
            run.t_target = t + OUTER_DT
            break
    return run


# ---------------------------------------------------------------------------- the checks
def check_mechanism(
    task: TaskSpec,
    robot: RobotSpec,
    make_world: Callable[[TaskSpec, RobotSpec], ProbeWorld],
    *,
    world: ProbeWorld | None = None,
    only: Sequence[str] | None = None,
    stop_at_first: bool = False,
) -> MechanismReport:
    """Run the mechanism checks (:data:`CHECKS`) on ``task`` held by ``robot``; the knob checks
    only for tasks that learn torques.

    Args:
        task: the mechanism. robot: the arm (ignored when ``world`` is given).
        make_world: a backend's :class:`ProbeWorld` of a task and arm (raising
            :class:`UnreachableError` where the arm cannot grasp it).
        world: a probe of this task to reuse (reset by every check), e.g. one per test module.
        only: the names of the checks to run (default: all that apply).
        stop_at_first: return at the first failed check (what a generator rejecting samples
            needs; its name is the reason).

    Returns:
        A :class:`MechanismReport`: the failed checks with their messages, and the figures.
    """
    robot = world.robot_spec if world is not None else robot
    report = MechanismReport(task.name, robot.name)
    wanted = [c for c in CHECKS if (only is None or c in only)]
    if not task.learn_torques:
        wanted = [c for c in wanted if c not in TORQUE_CHECKS]
    own = world is None
    try:
        if own:
            try:
                world = make_world(task, robot)
            except UnreachableError as exc:
                report.failures.append(CheckFailure("reach", str(exc)))
                report.checked.append("reach")
                return report
        assert world is not None
        damping = np.asarray(robot.damping_for(False), dtype=float)
        if world.grasp_quality is not None:
            report.figures["grasp_sigma"] = world.grasp_quality.sigma
            report.figures["grasp_limit"] = world.grasp_quality.limit
        for name in wanted:
            report.checked.append(name)
            problem = _CHECK_FUNCTIONS[name](world, damping, report.figures)
            if problem:
                report.failures.append(CheckFailure(name, problem))
                if stop_at_first:
                    break
    finally:
        if own and world is not None:
            world.close()
    return report


def _reach(w: ProbeWorld, damping: np.ndarray, fig: dict[str, float]) -> str:
    w.reset()
    err, margin = w.grasp_error(), joint_margin(w)
    fig["grasp_margin"] = margin
    opening, handle = w.joint_positions()
    if err >= 1e-4:
        return f"grasp error {err * 1000:.2f} mm after a reset (>= 0.1 mm)"
    if margin <= GRASP_MARGIN:
        return f"the grasp pose is {margin:.2f} rad from a joint limit (<= {GRASP_MARGIN})"
    if opening != 0.0 or handle != 0.0 or not w.latched:
        return "the mechanism does not start closed and latched"
    return ""


def _holds(sign: float) -> Callable[[ProbeWorld, np.ndarray, dict[str, float]], str]:
    def check(w: ProbeWorld, damping: np.ndarray, fig: dict[str, float]) -> str:
        w.reset()
        run = apply_forces(
            w, lambda w_, t: sign * HOLD_FORCE * joint_direction(w_, "opening"), 2.0, False,
            damping,
        )  # fmt: skip
        fig["latched_opening_pull" if sign > 0 else "latched_opening_push"] = run.max_opening
        if run.released:
            return f"{HOLD_FORCE:.0f} N along the opening freed the latch"
        if run.max_opening > w.task.latch.play + LATCH_TOLERANCE:
            return (f"the latched mechanism opened {run.max_opening:.4f} (play "
                    f"{w.task.latch.play})")  # fmt: skip
        if run.max_handle >= w.task.latch.threshold:
            return f"{HOLD_FORCE:.0f} N along the opening moved the handle past its threshold"
        if run.max_grasp_error >= 1e-3:
            return f"the grasp slipped {run.max_grasp_error * 1000:.1f} mm (>= 1 mm)"
        return ""

    return check


def _weak_force(w: ProbeWorld, damping: np.ndarray, fig: dict[str, float]) -> str:
    w.reset()
    run = apply_forces(
        w, lambda w_, t: handle_wrench(w_, WEAK_HANDLE_FORCE, WEAK_HANDLE_TORQUE), 1.0, False,
        damping,
    )  # fmt: skip
    fig["weak_force_handle"] = run.max_handle
    if run.max_handle >= w.task.latch.threshold or run.released:
        return (f"{WEAK_HANDLE_FORCE} N ({WEAK_HANDLE_TORQUE} N m) moved the handle to "
                f"{run.max_handle:.3f}, past its threshold {w.task.latch.threshold}")  # fmt: skip
    return ""


def _handle_force_opens(w: ProbeWorld, damping: np.ndarray, fig: dict[str, float]) -> str:
    w.reset()
    run = apply_forces(w, unlatch_and_open, 6.0, True, damping)
    fig["forced_time_to_open"] = run.t_target if run.t_target is not None else math.inf
    fig["forced_min_margin"] = run.min_margin
    if run.max_handle < w.task.latch.threshold or not run.released:
        return (f"{HANDLE_FORCE} N ({HANDLE_TORQUE} N m) moved the handle only to "
                f"{run.max_handle:.3f} of its threshold {w.task.latch.threshold}")  # fmt: skip
    if run.t_target is None:
        return f"{OPEN_FORCE} N opened it only to {run.max_opening:.3f} of {w.task.target}"
    if run.min_margin <= LIMIT_MARGIN:
        return f"a joint came {run.min_margin:.3f} rad from its limit while it opened"
    if run.max_grasp_error >= 0.01:
        return f"the grasp slipped {run.max_grasp_error * 1000:.1f} mm (>= 10 mm)"
    return ""


def _controller_opens(w: ProbeWorld, damping: np.ndarray, fig: dict[str, float]) -> str:
    w.reset(latched=False)
    run = controller_only(w, damping)
    fig["controller_time_to_open"] = run.t_target if run.t_target is not None else math.inf
    if run.t_target is None:
        return f"the controller opened it only to {run.max_opening:.3f} of {w.task.target}"
    if run.min_margin <= LIMIT_MARGIN:
        return f"a joint came {run.min_margin:.3f} rad from its limit"
    if run.max_grasp_error >= 0.01:
        return f"the grasp slipped {run.max_grasp_error * 1000:.1f} mm (>= 10 mm)"
    return ""


def _spring_relatches(w: ProbeWorld, damping: np.ndarray, fig: dict[str, float]) -> str:
    w.reset()
    push = apply_forces(
        w, lambda w_, t: handle_wrench(w_, HANDLE_FORCE, HANDLE_TORQUE), SPRING_TIME, False,
        damping, until=lambda w_: not w_.latched,
    )  # fmt: skip
    if not push.released:
        return f"{HANDLE_FORCE} N ({HANDLE_TORQUE} N m) did not free the latch in {SPRING_TIME} s"
    threshold = w.task.latch.threshold
    back = apply_forces(
        w, lambda w_, t: np.zeros(3), SPRING_TIME, False, damping,
        until=lambda w_: w_.latched and w_.joint_positions()[1] < 0.1 * threshold,
    )  # fmt: skip
    opening, handle = w.joint_positions()
    fig["returned_handle"] = handle
    fig["spring_return_time"] = back.t_stop if back.t_stop is not None else math.inf
    if handle >= 0.1 * threshold:
        return (f"let go, the handle returned only to {handle:.3f} in {SPRING_TIME} s "
                f"(threshold {threshold})")  # fmt: skip
    if opening >= w.task.latch.relatch_below or not w.latched:
        return f"the latch did not engage again (opening {opening:.4f})"
    return ""


def _knob_not_forced(w: ProbeWorld, damping: np.ndarray, fig: dict[str, float]) -> str:
    if not handle_is_turned(w):
        return "the handle of a torque task is no knob: its axis misses the grip point"
    for direction in np.vstack([np.eye(3), -np.eye(3)]):
        w.reset()
        run = apply_forces(w, lambda w_, t, d=direction: HANDLE_FORCE * d, 1.0, False, damping)
        if run.max_handle >= w.task.latch.threshold or run.released:
            return f"{HANDLE_FORCE} N along {direction.tolist()} turned the knob past its latch"
    return ""


def _capped_torque(w: ProbeWorld, damping: np.ndarray, fig: dict[str, float]) -> str:
    torque_damping = np.asarray(w.robot_spec.damping_for(True), dtype=float)
    cap = safe_torque(torque_damping, w.velocity_limits)
    fig["torque_cap"] = cap
    if cap <= HANDLE_TORQUE:
        return f"the torque cap {cap:.2f} N m is below the unlatching torque {HANDLE_TORQUE}"
    w.reset()
    run = apply_forces(w, lambda w_, t: handle_wrench(w_, 0.0, cap), 1.0, False, torque_damping)
    fig["capped_torque_speed"] = run.max_speed_fraction
    if w.latched:
        return f"{cap:.2f} N m did not turn the knob past its threshold"
    if run.max_speed_fraction >= 1.0:
        return f"a joint reached {run.max_speed_fraction:.2f} of its speed limit"
    return ""


_CHECK_FUNCTIONS: dict[str, Callable[[ProbeWorld, np.ndarray, dict[str, float]], str]] = {
    "reach": _reach,
    "holds_pull": _holds(1.0),
    "holds_push": _holds(-1.0),
    "weak_force_keeps_latch": _weak_force,
    "handle_force_opens": _handle_force_opens,
    "controller_opens_free": _controller_opens,
    "spring_relatches": _spring_relatches,
    "knob_cannot_be_forced": _knob_not_forced,
    "capped_torque_unlatches": _capped_torque,
}

__all__ = [
    "CHECKS",
    "TORQUE_CHECKS",
    "CheckFailure",
    "MechanismReport",
    "ProbeWorld",
    "Run",
    "UnreachableError",
    "apply_forces",
    "check_mechanism",
    "handle_is_turned",
    "handle_wrench",
    "joint_direction",
]
