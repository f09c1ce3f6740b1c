"""One real arm as a :class:`~torchdoor.rollout.protocol.Worlds` of one world.

:class:`FrankaWorlds` hands each outer step's affine law to the arm's 1 kHz callback
(:mod:`torchdoor.backends.franka.arm`) and waits for ``n_steps * dt`` of the robot's own clock;
the state after it is the arm's alone (joints, the tool from the arm's kinematics): the
mechanism's opening is unknown (NaN), so the learner measures progress by the arm
(``rollout.progress: arm``). A fault the callback raised (client-side safety: joint limits,
speed, workspace, wrench, a non-finite torque, a late callback) or a reflex / a lost connection
ends the roll-out as a named fault.

**Resets without a person** (:meth:`FrankaWorlds.reset`): the arm, still holding the handle,
returns along the joint path it recorded during the roll-out, reversed, under a compliant joint
impedance (:func:`track_law`), so it pushes the mechanism shut the way it opened and the handle
back past its latch; it then holds the grasp configuration and checks that it got there (the
mechanism closed): a reset that does not is a :class:`ResetError`, which stops the run with the
roll-outs so far kept (``--resume``).

**The grasp** is a joint configuration: a file (``--grasp FILE``, or ``grasp.json`` in the run
folder, written on the first run), or the configuration the arm holds when the run starts (the
user guides it to the handle in the Franka's own guiding mode and closes the hand), saved to
the run folder for every later roll-out and ``--resume``.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from torchdoor.backends.franka.arm import ArmError, ArmSettings, FrankaArm
from torchdoor.backends.franka.callback import SafetyLimits
from torchdoor.config import ConfigError
from torchdoor.interface import FAULT_NAMES, FAULT_NONE, FAULT_REFLEX
from torchdoor.rollout.protocol import ArmLimits, SimSetup, StepState

log = logging.getLogger(__name__)

GRASP_FILE = "grasp.json"
TIMING_FILE = "franka_timing.json"


class ResetError(ArmError):
    """The arm did not get back to its grasp configuration between roll-outs."""


@dataclass(frozen=True)
class FrankaOptions:
    """Everything about one real arm a run needs besides its setup.

    Attributes:
        host: the robot's (or twin's) address. folder: the run folder (the grasp is saved
            there). grasp: a grasp file to use (JSON: ``robot``, ``q``), else the run folder's,
            else the arm's configuration at the start.
        realtime: demand a real-time kernel (libfranka's ``RealtimeConfig.Enforce``); None:
            on for a robot, off for a twin on a loopback address (127.x.y.z).
        friction: compensate joint friction in the callback (static and Coulomb: a
            frictionless simulator's learner meets a real arm's joints); None: on for a twin
            (franky-sim's FR3 has MuJoCo Menagerie's friction and no compensation of its own),
            off for a robot (a real FR3's joint torque control compensates its friction).
        speed_fraction, torque_fraction: the callback's joint speed and torque limits as
            fractions of the robot file's (data-sheet) limits.
        joint_margin: rad kept from every joint limit.
        workspace: ``(low (3,), high (3,))`` m in the base frame the EE point stays in (None: a
            box 0.6 m around the grasp's EE point, never below the base's plane - 0.05 m).
        max_force, max_moment: the external wrench limit at the tool (N, N m).
        reset_speed: the largest joint speed of a reset (rad/s). reset_settle: s held at the
            grasp after it. reset_tolerance: rad: the largest joint error a reset may leave.
        callback_budget: s a control callback may take before it counts as late (five late
            ticks in a row are a fault; a real arm aborts past 1 ms).
        reset_stiffness: joint stiffness of a reset as a fraction of each joint's torque limit
            per rad (N m/rad); its damping ``reset_damping`` times the stiffness (s).
        reset_lag: rad: the largest joint error the reset's reference may run ahead of the arm
            (a jammed mechanism ends the reset instead of a torque that grows to the clip: at
            the reset's stiffness 0.3 rad is 60 % of each joint's torque limit; at 0.15 the
            twin's wrist, turning the door's handle back, tripped it in most resets).
        grasp_tolerance: rad: the largest joint distance between a grasp file and the arm at
            the start (the arm must be at the handle already).
    """

    host: str
    folder: Path | None = None
    grasp: Path | None = None
    realtime: bool | None = None
    friction: bool | None = None
    speed_fraction: float = 0.8
    torque_fraction: float = 0.8
    joint_margin: float = 0.05
    workspace: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    max_force: float = 60.0
    max_moment: float = 15.0
    reset_speed: float = 0.4
    reset_settle: float = 0.6
    reset_tolerance: float = 0.03
    callback_budget: float = 0.0009
    reset_stiffness: float = 2.0
    reset_damping: float = 0.12
    reset_lag: float = 0.3
    grasp_tolerance: float = 0.1

    @property
    def twin(self) -> bool:
        """Whether the host is a loopback address (franky-sim's twin)."""
        return self.host.startswith("127.")


def load_grasp(path: Path, robot_name: str, n: int) -> np.ndarray:
    """The grasp configuration (n,) rad of a grasp file; a :class:`ConfigError` naming the
    problem where it is not one of this robot's."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise ConfigError(f"is no grasp file ({exc})", source=path) from None
    if not isinstance(data, dict) or "q" not in data:
        raise ConfigError("is no grasp file (no 'q')", source=path)
    if data.get("robot") != robot_name:
        raise ConfigError(
            f"is a grasp of the {data.get('robot')}, not of the {robot_name}", source=path
        )
    q = np.asarray(data["q"], dtype=float)
    if q.shape != (n,) or not np.isfinite(q).all():
        raise ConfigError(f"holds {q.size} joint values, the {robot_name} has {n}", source=path)
    return q


def save_grasp(path: Path, robot_name: str, q: np.ndarray, source: str) -> None:
    Path(path).write_text(
        json.dumps({"robot": robot_name, "q": [float(v) for v in q], "source": source}, indent=2)
        + "\n"
    )


def track_law(
    q_ref: np.ndarray, stiffness: np.ndarray, damping: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The joint impedance toward ``q_ref`` (n,) rad as the affine law ``(bias (1, n),
    gain (1, n, 2n))``: ``tau = K (q_ref - q) - D qdot`` (gravity excluded)."""
    n = len(q_ref)
    gain = np.zeros((1, n, 2 * n))
    gain[0, np.arange(n), np.arange(n)] = -stiffness
    gain[0, np.arange(n), n + np.arange(n)] = -damping
    return (stiffness * q_ref)[None], gain


def safety_limits(setup: SimSetup, limits: ArmLimits, options: FrankaOptions) -> SafetyLimits:
    """The callback's :class:`SafetyLimits` for this arm and run."""
    damping = np.asarray(setup.robot.damping_for(False), dtype=float)
    return SafetyLimits(
        lower=limits.lower + options.joint_margin,
        upper=limits.upper - options.joint_margin,
        velocity=limits.velocity * options.speed_fraction,
        torque=limits.torque * options.torque_fraction,
        max_force=options.max_force,
        max_moment=options.max_moment,
        hold_damping=np.maximum(
            np.asarray(setup.robot.speed_guard_damping, dtype=float), 5.0 * damping
        ),
        budget=options.callback_budget,
    )


def workspace_box(options: FrankaOptions, ee_grasp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The workspace box ``(low, high)`` (3,) m, base frame: the options', else 0.6 m around the
    grasp's EE point ``ee_grasp`` (3,) m, never lower than 5 cm below the base."""
    if options.workspace is not None:
        low, high = (np.asarray(v, dtype=float) for v in options.workspace)
        return low, high
    low, high = ee_grasp - 0.6, ee_grasp + 0.6
    low[2] = max(low[2], -0.05)
    return low, high


class FrankaWorlds:
    """One Franka (or its twin) as one world of ``setup``'s task (:class:`FrankaOptions`)."""

    n_worlds = 1

    def __init__(self, setup: SimSetup, options: FrankaOptions) -> None:
        robot = setup.robot
        self.task, self.robot, self.setup, self.options = setup.task, robot, setup, options
        lim = robot.joint_limits()
        self.limits = ArmLimits(
            *(np.asarray(lim[k], dtype=float) for k in ("lower", "upper", "velocity", "effort"))
        )
        self.n = n = len(self.limits.lower)
        self.dt = setup.rollout.dt
        self.kin = robot.kinematics()
        folder = None if options.folder is None else Path(options.folder)
        grasp_file = options.grasp
        if grasp_file is None and folder is not None and (folder / GRASP_FILE).is_file():
            grasp_file = folder / GRASP_FILE
        q_file = None if grasp_file is None else load_grasp(grasp_file, robot.name, n)
        self.safety = safety_limits(setup, self.limits, options)
        twin = options.twin
        settings = ArmSettings(
            host=options.host,
            realtime=not twin if options.realtime is None else options.realtime,
            friction=twin if options.friction is None else options.friction,
        )
        self.arm = FrankaArm(settings, n, self.safety)
        self._failed = False
        self._path: list[np.ndarray] = []
        self._next = 0.0  # the robot time the running outer step ends at
        fd = np.asarray(robot.damping_for(False), dtype=float)
        self._reset_k = options.reset_stiffness * self.limits.torque
        self._reset_d = np.maximum(options.reset_damping * self._reset_k, 2.0 * fd)
        try:
            q_grasp = q_file if q_file is not None else self.arm.q_at_connect.copy()
            off = np.abs(self.arm.q_at_connect - q_grasp)
            if off.max() > options.grasp_tolerance:
                j = int(off.argmax())
                raise ConfigError(
                    f"holds a grasp {off[j]:.2f} rad from the arm's configuration at joint "
                    f"{j + 1}: guide the arm to the handle first",
                    source=grasp_file,
                )
            if folder is not None and grasp_file != folder / GRASP_FILE:
                source = str(grasp_file) if grasp_file is not None else "the arm at the start"
                save_grasp(folder / GRASP_FILE, robot.name, q_grasp, source)
            self.arm.set_workspace(*workspace_box(options, self._tool(q_grasp)))
            self.q_grasp = q_grasp[None]
            self._start_motion()
        except BaseException:
            self.arm.close()
            raise

    def _tool(self, q: np.ndarray) -> np.ndarray:
        pos, _, _ = self.kin.forward_and_jacobian(torch.as_tensor(q[None], dtype=torch.float32))
        return pos[0].double().numpy()

    def _start_motion(self) -> None:
        kind, value = self.arm.command("start")
        if kind != "ok":
            raise ArmError(f"the arm at {self.options.host} refused the torque motion: {value}")
        if not self.arm.ticking(within=2.0):
            raise ArmError(f"the arm at {self.options.host} runs no control loop (no ticks)")

    def _recover(self) -> None:
        """After a reflex or a stopped loop: libfranka's error recovery, then a new motion."""
        self.arm.command("stop")
        kind, ok = self.arm.command("recover", timeout=30.0)
        if kind != "ok" or not ok:
            raise ArmError(f"the arm at {self.options.host} did not recover from its error")
        self.arm.clear_fault()
        self._start_motion()

    def _run_for(self, duration: float, start: float | None = None) -> bool:
        """Let the current law act until ``duration`` s of robot time after ``start`` (now by
        default); False if the ticks stop."""
        t0 = self.arm.robot_time() if start is None else start
        return self.arm.wait_until(t0 + duration, timeout=max(2.0, 20.0 * duration))

    def _hold_law(self, q_ref: np.ndarray, duration: float) -> None:
        """The reset's impedance toward ``q_ref``, valid for ``duration`` s (and 0.1 s more)."""
        bias, gain = track_law(q_ref, self._reset_k, self._reset_d)
        self.arm.write_law(bias[0], gain[0], None, self.arm.robot_time() + duration + 0.1)

    def _fail(self, message: str) -> ResetError:
        """Hold the arm (no law left pushing) and make the reset's error."""
        self.arm.set_hold(True)
        self.arm.set_relaxed(False)
        self._failed = True
        self._path = []
        return ResetError(message)

    def _track(self, path: list[np.ndarray]) -> None:
        """Follow ``path`` (joint configurations) with the reset's impedance, at most at
        ``reset_speed``, in 10 ms segments of the robot's clock; a reference more than
        ``reset_lag`` ahead of the arm (a jammed mechanism) ends it."""
        seg = 0.01
        v = self.options.reset_speed
        prev = path[0]
        for q_next in path[1:]:
            span = float(np.max(np.abs(q_next - prev)))
            steps = max(1, int(np.ceil(span / (v * seg))))
            for i in range(1, steps + 1):
                q_ref = prev + (q_next - prev) * (i / steps)
                self._hold_law(q_ref, seg)
                if not self._run_for(seg):
                    raise self._fail("the arm stopped answering during the reset")
                code, joint = self.arm.fault()
                if code != FAULT_NONE:
                    where = f" at joint {joint + 1}" if joint >= 0 else ""
                    speed = np.abs(self.arm.state()["dq"]).max()
                    raise self._fail(
                        f"the reset stopped on a fault: {FAULT_NAMES[code]}{where} "
                        f"(fastest joint {speed:.2f} rad/s)"
                    )
                lag = np.abs(q_ref - self.arm.state()["q"])
                if lag.max() > self.options.reset_lag:
                    j = int(lag.argmax())
                    raise self._fail(
                        f"the arm did not follow its path back ({lag[j]:.2f} rad behind at joint "
                        f"{j + 1}): the mechanism is jammed or the grasp caught"
                    )
            prev = q_next

    def _return(self, path: list[np.ndarray]) -> None:
        """From where the arm is along ``path`` to the grasp configuration, the arm's faults
        cleared (after libfranka's recovery where its loop stopped)."""
        if self.arm.fault()[0] != FAULT_NONE or not self.arm.ticking(within=0.2):
            self._recover()
        st = self.arm.state()
        # the new law first (where the arm is), then the hold off: nothing stale acts
        self._hold_law(st["q"], 0.05)
        self.arm.set_relaxed(True)  # a joint-limit or workspace breach is left on the way back
        self.arm.clear_fault()
        self.arm.set_hold(False)
        self._track([st["q"], *path, self.q_grasp[0]])
        self.arm.set_relaxed(False)

    def reset(self) -> tuple[np.ndarray, np.ndarray]:
        """Back to the grasp configuration along the last roll-out's path, reversed; the arm's
        ``(q, qd)`` (1, n) there. Raises :class:`ResetError` where it cannot get there (the
        arm held, the run stops: ``--resume`` goes on)."""
        path = self._path[::-1]
        try:
            self._return(path)
        except ResetError as exc:  # once more, straight back from wherever the arm stopped
            log.warning("reset: %s; trying again straight to the grasp", exc)
            self._failed = False
            self.arm.set_hold(True)
            self._run_for(0.5)
            self._return([])
        self._hold_law(self.q_grasp[0], self.options.reset_settle)
        if not self._run_for(self.options.reset_settle):
            raise self._fail("the arm stopped answering while settling at the grasp")
        st = self.arm.state()
        err = np.abs(st["q"] - self.q_grasp[0])
        if err.max() > self.options.reset_tolerance:
            j = int(err.argmax())
            raise self._fail(
                f"the arm stopped {err[j]:.3f} rad from its grasp configuration at "
                f"joint {j + 1} after returning along its path: the mechanism did "
                "not close (an obstacle, a grasp that slipped?)"
            )
        self._path, self._failed = [], False
        self._next = self.arm.robot_time()
        return st["q"][None].copy(), st["dq"][None].copy()

    def step(
        self,
        rows: np.ndarray,
        bias: np.ndarray,
        gain: np.ndarray,
        n_steps: int,
        guard: tuple[np.ndarray, np.ndarray] | None,
    ) -> StepState:
        period = n_steps * self.dt
        # the outer steps keep their period on the robot's clock (a late step ends sooner);
        # the law expires two periods after its own: a learner that hangs leaves no push
        start = max(self._next, self.arm.robot_time() - period)
        self._next = start + period
        self.arm.write_law(bias[0], gain[0], guard, self._next + 2 * period)
        ticking = self._run_for(period, start)
        st = self.arm.state()
        code, _ = self.arm.fault()
        if not ticking and code == FAULT_NONE:
            code = FAULT_REFLEX
        if code != FAULT_NONE:
            self.arm.set_hold(True)
        self._path.append(st["q"].copy())
        nan = np.full(1, np.nan)
        return StepState(
            q=st["q"][None],
            qd=st["dq"][None],
            tool=self._tool(st["q"])[None],
            grasp_error=np.zeros(1),
            grip_wrench=np.zeros((1, 6)),
            opening=nan,
            handle=nan.copy(),
            latched=np.zeros(1, dtype=bool),
            fault=np.array([code]),
        )

    def first(self, m: int) -> FrankaWorlds:
        if m != 1:
            raise ValueError(f"a real arm is one world, asked for {m}")
        return self

    def timing(self) -> dict[str, float]:
        """The control callback's timing so far (the robot's 1 ms ticks): its duration's
        median, p99 and maximum (µs), the ticks, the late ones (over the budget), the longest
        wall gap between two ticks (ms) and the gaps over 2 ms (a stalled sim or a callback that
        waited: a real arm would have missed a tick)."""
        b = self.arm.block
        d = b.callback_durations()
        if len(d) == 0:
            return {"ticks": 0}
        return {
            "ticks": int(b.ticks[0]),
            "robot_time_s": round(float(b.robot_time[0]), 3),
            "callback_p50_us": round(float(np.percentile(d, 50)), 1),
            "callback_p99_us": round(float(np.percentile(d, 99)), 1),
            "callback_max_us": round(float(d.max()), 1),
            "late_ticks": int(b.late[0]),
            "budget_us": self.safety.budget * 1e6,
            "longest_gap_ms": round(float(b.gap_max[0]) * 1e3, 2),
            "gaps_over_2ms": int(b.gaps_over[0]),
            "kept": len(d),
        }

    def close(self) -> None:
        """Return the arm along the last roll-out's path (the mechanism left shut for whoever
        comes next), stop it; the callback's :meth:`timing` to ``franka_timing.json`` of the
        run folder."""
        if self._path and not self._failed and self.arm.proc.is_alive():
            try:
                self.reset()
            except (ResetError, ArmError, RuntimeError) as exc:
                log.warning("the arm did not return to its grasp at the end: %s", exc)
        if self.options.folder is not None and self.arm.proc.is_alive():
            path = Path(self.options.folder) / TIMING_FILE
            path.write_text(json.dumps(self.timing(), indent=2) + "\n")
        self.arm.close()


__all__ = [
    "GRASP_FILE",
    "TIMING_FILE",
    "FrankaOptions",
    "FrankaWorlds",
    "ResetError",
    "load_grasp",
    "safety_limits",
    "save_grasp",
    "track_law",
]
