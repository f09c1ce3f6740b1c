"""The arm's own process: a franky client with the 1 kHz torque callback, and its handle.

The callback runs in a process of its own (:func:`arm_main`), whose main thread only waits for
commands on a pipe: no outer step, logging or learner in that process holds the interpreter
when libfranka's control thread calls back, so a tick never waits for them. The learner's
process talks to it through :class:`FrankaArm`: laws and states through the shared block
(:mod:`torchdoor.backends.franka.shared`), commands (start a torque motion, poll it, recover
from a reflex, stop) through the pipe. Time is the robot's: ``robot_time`` sums libfranka's
tick periods.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import time
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

import numpy as np

from torchdoor.backends.franka.callback import FrictionCompensation, SafetyLimits, TorqueLoop
from torchdoor.backends.franka.shared import SharedBlock
from torchdoor.interface import FAULT_NONE


class ArmError(RuntimeError):
    """The arm cannot be reached, its process died, a reset failed (``ResetError``) or its
    twin did not serve (``TwinError``); the message says which and why."""


@dataclass(frozen=True)
class ArmSettings:
    """How the client drives the arm.

    Attributes:
        host: the robot's (or the twin's) address.
        realtime: demand a real-time kernel (libfranka's ``RealtimeConfig.Enforce``); off for a
            twin on an ordinary kernel.
        max_delta_tau: the torque rate limit per 1 ms tick (N m), libfranka's 1000 N m/s.
        collision_torque: libfranka's joint torque reflex thresholds (n,) N m.
        collision_force: its Cartesian force/torque reflex thresholds (6,) N, N m.
        friction_coulomb: the joints' Coulomb friction the callback compensates (n,) N m
            (:class:`~torchdoor.backends.franka.callback.FrictionCompensation`: along the
            motion, and at rest along the commanded torque). The default is the FR3's as MuJoCo
            Menagerie identified it (franky-sim's model): a real FR3's joints need about 1 N m
            to turn, more than the learner's exploration pushes at first.
        friction_viscous: its viscous friction compensated (n,) N m s/rad.
        friction_epsilon: the speed (rad/s) over which the compensation turns with the motion.
        friction: whether the callback compensates friction at all.
    """

    host: str
    realtime: bool = False
    max_delta_tau: float = 1.0
    collision_torque: tuple[float, ...] = (40.0, 40.0, 36.0, 36.0, 32.0, 28.0, 24.0)
    collision_force: tuple[float, ...] = (60.0, 60.0, 60.0, 25.0, 25.0, 25.0)
    friction_coulomb: tuple[float, ...] = (1.137, 1.137, 1.137, 1.137, 0.763, 0.44, 0.248)
    friction_viscous: tuple[float, ...] = (0.21, 0.21, 0.21, 0.21, 0.21, 0.21, 0.21)
    friction_epsilon: float = 0.03
    friction: bool = True


def _stop_motion(robot: object, franky: object, block: SharedBlock) -> None:
    """End a torque motion: hold (damping) first, then libfranka's torque stop, then wait for
    the control thread (so the callback never touches a closed block)."""
    block.hold[0] = 1.0
    with contextlib.suppress(Exception):
        if robot.is_in_control:  # type: ignore[attr-defined]
            robot.move(franky.TorqueStopMotion())  # type: ignore[attr-defined]
    with contextlib.suppress(Exception):
        robot.join_motion(timeout=2.0)  # type: ignore[attr-defined]


def arm_main(
    conn: Connection, settings: ArmSettings, n: int, block_name: str, limits: SafetyLimits
) -> None:
    """The arm's process: connect, set the reflex thresholds, then serve commands. Whatever
    ends it — the learner closing the pipe or dying, a command to close — stops the motion
    before the block is released; Ctrl-C is the learner's to handle (the learner ends it)."""
    import os
    import signal

    import franky

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the learner's Ctrl-C: it stops this process
    block = SharedBlock(n, block_name)
    # ahead of the learner's process for the cores (libfranka's own control thread runs
    # SCHED_FIFO where the kernel is real-time)
    with contextlib.suppress(OSError, AttributeError):
        os.setpriority(os.PRIO_PROCESS, 0, -10)
    try:
        rt = franky.RealtimeConfig.Enforce if settings.realtime else franky.RealtimeConfig.Ignore
        robot = franky.Robot(settings.host, realtime_config=rt)
        robot.recover_from_errors()
        robot.set_collision_behavior(
            list(settings.collision_torque), list(settings.collision_force)
        )
        conn.send(("ready", np.asarray(robot.state.q, dtype=float)))
    except Exception as exc:
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        block.close()
        return
    friction = None
    if settings.friction:
        friction = FrictionCompensation(
            np.asarray(settings.friction_coulomb, dtype=float),
            np.asarray(settings.friction_viscous, dtype=float),
            settings.friction_epsilon,
        )
    try:
        while True:
            try:
                cmd = conn.recv()[0]
            except (EOFError, OSError):  # the learner has gone
                return
            try:
                if cmd == "start":
                    motion = franky.SimpleTorqueMotion(max_delta_tau=settings.max_delta_tau)
                    motion.register_callback(TorqueLoop(block, limits, motion, friction))
                    robot.move(motion, asynchronous=True, cutoff_frequency=1000.0)
                    conn.send(("ok", None))
                elif cmd == "recover":
                    conn.send(("ok", bool(robot.recover_from_errors())))
                elif cmd == "stop":
                    _stop_motion(robot, franky, block)
                    conn.send(("ok", None))
                elif cmd == "close":
                    _stop_motion(robot, franky, block)
                    conn.send(("ok", None))
                    return
                else:
                    conn.send(("error", f"unknown command {cmd!r}"))
            except Exception as exc:  # a reflex, a lost connection: the caller decides
                conn.send(("reflex", f"{type(exc).__name__}: {exc}"))
    finally:
        _stop_motion(robot, franky, block)
        block.close()


class FrankaArm:
    """The learner's handle on the arm's process.

    Args:
        settings: address and reflexes. n: joints. limits: the callback's safety limits.
    """

    def __init__(self, settings: ArmSettings, n: int, limits: SafetyLimits) -> None:
        self.settings, self.n = settings, n
        self.block = SharedBlock(n)
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self.proc = ctx.Process(
            target=arm_main,
            args=(child, settings, n, self.block.name, limits),
            daemon=True,
            name=f"torchdoor-franka-{settings.host}",
        )
        self.proc.start()
        child.close()
        self._broken = False
        try:
            kind, value = self._receive(60.0, "connecting")
        except ArmError:
            self.close()
            raise
        if kind != "ready":
            self.close()
            raise ArmError(f"cannot reach the arm at {settings.host}: {value}")
        self.q_at_connect: np.ndarray = value

    def _receive(self, timeout: float, doing: str) -> tuple[str, Any]:
        if not self._conn.poll(timeout):
            self._broken = True  # a late reply would answer the next command: no more
            alive = self.proc.is_alive()
            raise ArmError(
                f"the arm's process {'did not answer' if alive else 'died'} while "
                f"{doing} ({self.settings.host})"
            )
        try:
            return self._conn.recv()
        except (EOFError, OSError):
            raise ArmError(f"the arm's process died while {doing} ({self.settings.host})") from None

    def command(self, cmd: str, timeout: float = 10.0) -> tuple[str, Any]:
        """Send ``cmd`` (start, recover, stop, close); its ``(kind, value)``: ``ok``, or
        ``reflex`` with libfranka's message."""
        if self._broken:
            raise ArmError(f"the arm's process stopped answering ({self.settings.host})")
        if not self.proc.is_alive():
            raise ArmError(f"the arm's process has died ({self.settings.host})")
        try:
            self._conn.send((cmd,))
        except (BrokenPipeError, OSError):
            raise ArmError(f"the arm's process has died ({self.settings.host})") from None
        return self._receive(timeout, cmd)

    # ------------------------------------------------------------------ law and state
    def write_law(
        self,
        bias: np.ndarray,
        gain: np.ndarray,
        guard: tuple[np.ndarray, np.ndarray] | None,
        deadline: float = np.inf,
    ) -> None:
        """Hand the callback a law, valid until the robot time ``deadline`` (s)."""
        self.block.write_law(bias, gain, guard, deadline)

    def state(self) -> dict[str, np.ndarray]:
        return self.block.read_state()

    def robot_time(self) -> float:
        return float(self.block.robot_time[0])

    def wait_until(self, robot_time: float, timeout: float) -> bool:
        """Wait until the robot's clock reaches ``robot_time`` (s), a fault is raised, or
        ``timeout`` s of wall time pass (False: the ticks stopped)."""
        b = self.block
        deadline = time.monotonic() + timeout
        while b.robot_time[0] < robot_time and b.fault[0] == FAULT_NONE:
            if time.monotonic() > deadline:
                return False
            left = robot_time - b.robot_time[0]  # sleep most of it, then poll finely
            time.sleep(max(0.0002, 0.5 * left))
        return True

    def ticking(self, within: float = 0.5) -> bool:
        """Whether the callback is being called (the tick count moves within ``within`` s)."""
        t0, start = self.block.ticks[0], time.monotonic()
        while time.monotonic() - start < within:
            if self.block.ticks[0] != t0:
                return True
            time.sleep(0.001)
        return False

    def fault(self) -> tuple[int, int]:
        return int(self.block.fault[0]), int(self.block.fault_joint[0])

    def clear_fault(self) -> None:
        self.block.fault_joint[0] = -1
        self.block.fault[0] = FAULT_NONE

    def set_workspace(self, low: np.ndarray, high: np.ndarray) -> None:
        """The box (3,) m, base frame, the EE point must stay in from the next tick on."""
        self.block.ws_low[:], self.block.ws_high[:] = low, high

    def set_relaxed(self, on: bool) -> None:
        """Joint-limit and workspace tests off (a reset bringing a breaching arm back inside)."""
        self.block.relaxed[0] = 1.0 if on else 0.0

    def set_hold(self, on: bool) -> None:
        self.block.hold[0] = 1.0 if on else 0.0

    def close(self) -> None:
        """Stop the motion and the arm's process (it holds the arm first), release the block."""
        self.set_hold(True)
        if self.proc.is_alive():
            with contextlib.suppress(ArmError):
                self.command("close", timeout=10.0)
            self.proc.join(timeout=5.0)
            if self.proc.is_alive():
                self.proc.terminate()
                self.proc.join(timeout=5.0)
        self.block.close()


__all__ = ["ArmError", "ArmSettings", "FrankaArm", "arm_main"]
