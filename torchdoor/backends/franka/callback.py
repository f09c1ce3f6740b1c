"""The 1 kHz torque callback of a Franka and the client-side safety it enforces.

:class:`TorqueLoop` is what libfranka calls at every 1 ms tick (through franky's
``SimpleTorqueMotion``): it evaluates the affine inner-loop law the outer step last handed over
(:class:`~torchdoor.backends.franka.shared.SharedBlock`; the law of
:func:`torchdoor.rollout.outer_step.inner_loop_law` with the speed guard, gravity excluded: the
robot adds its own compensation), checks the tick's state against :class:`SafetyLimits` and the
block's workspace box, and publishes the torque. It never waits: a law being written is skipped
for the one it had. A breach raises a fault (``FAULT_*``) in the block and turns the loop into
a *hold* — pure joint damping, the arm brought to rest under gravity compensation — until the
outer process clears it (a reset). libfranka's own reflexes (its collision thresholds) stay
the second line, never the first: franky-sim simulates none.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from torchdoor.backends.franka.shared import RING, SharedBlock
from torchdoor.interface import (
    FAULT_CALLBACK,
    FAULT_JOINT_LIMIT,
    FAULT_LATE,
    FAULT_NONE,
    FAULT_NONFINITE,
    FAULT_VELOCITY,
    FAULT_WORKSPACE,
    FAULT_WRENCH,
)


@dataclass(frozen=True)
class SafetyLimits:
    """What the callback enforces at every tick, below the data sheet (numpy (n,) unless
    stated).

    Attributes:
        lower, upper: joint positions allowed (rad): the arm's limits less a margin.
        velocity: joint speeds allowed (rad/s).
        torque: commanded torques (N m, gravity excluded): every command is clipped to them.
        max_force: N, max_moment: N m: the largest external wrench libfranka may estimate at
            the tool (``O_F_ext_hat_K``; franky-sim estimates none).
        hold_damping: the joint damping of a hold (N m s/rad).
        budget: s: a callback that runs longer counts as late; ``late_ticks`` late ticks in a
            row raise ``FAULT_LATE`` (a real arm aborts when a 1 ms tick is missed).
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray
    max_force: float
    max_moment: float
    hold_damping: np.ndarray
    budget: float = 0.0009
    late_ticks: int = 5


def breach(
    limits: SafetyLimits,
    q: np.ndarray,
    dq: np.ndarray,
    ee: np.ndarray,
    f_ext: np.ndarray,
    box: tuple[np.ndarray, np.ndarray],
    relaxed: bool = False,
) -> tuple[int, int]:
    """The first limit a tick's state breaks, as ``(FAULT_*, joint or -1)``: a non-finite
    state, joint position, joint speed, workspace, external wrench (``(FAULT_NONE, -1)`` if
    none). ``q``, ``dq`` (n,) rad, rad/s; ``ee`` (3,) m, base frame; ``f_ext`` (6,) N, N m;
    ``box``: the workspace's ``(low, high)`` (3,) m each; ``relaxed``: no joint-limit or
    workspace test (a reset bringing a breaching arm back inside)."""
    finite = np.isfinite(q).all() and np.isfinite(dq).all()
    if not (finite and np.isfinite(ee).all() and np.isfinite(f_ext).all()):
        return FAULT_NONFINITE, -1
    out = (q < limits.lower) | (q > limits.upper)
    if out.any() and not relaxed:
        return FAULT_JOINT_LIMIT, int(np.argmax(out))
    fast = np.abs(dq) > limits.velocity
    if fast.any():
        return FAULT_VELOCITY, int(np.argmax(fast))
    if ((ee < box[0]) | (ee > box[1])).any() and not relaxed:
        return FAULT_WORKSPACE, -1
    f2, m2 = float(f_ext[:3] @ f_ext[:3]), float(f_ext[3:] @ f_ext[3:])
    if f2 > limits.max_force**2 or m2 > limits.max_moment**2:
        return FAULT_WRENCH, -1
    return FAULT_NONE, -1


@dataclass(frozen=True)
class FrictionCompensation:
    """The joints' friction the callback compensates (numpy (n,) unless stated).

    ``tau_f = coulomb (a + (1 - |a|) tanh(tau / torque_epsilon)) + viscous qdot`` with
    ``a = tanh(qdot / velocity_epsilon)``: while a joint turns, its Coulomb friction along the
    motion; at rest, along the torque the law commands, so a push breaks the static friction a
    frictionless simulator does not have (a velocity-only compensation gives nothing at rest,
    where a push below ~1 N m per joint is held). Never during a hold. It
    adds to the law's push near rest (up to ``coulomb / torque_epsilon`` times a small torque)
    and partly offsets the arm's damping (the viscous term): it is for an arm whose joints do
    not compensate their own friction — franky-sim's FR3; a real FR3's joint torque control
    does (``FrankaOptions.friction``).

    Attributes:
        coulomb: N m. viscous: N m s/rad. velocity_epsilon: rad/s. torque_epsilon: N m.
    """

    coulomb: np.ndarray
    viscous: np.ndarray
    velocity_epsilon: float = 0.03
    torque_epsilon: float = 0.3

    def __call__(self, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        a = np.tanh(dq / self.velocity_epsilon)
        at_rest = 1.0 - np.abs(a)
        return self.coulomb * (a + at_rest * np.tanh(tau / self.torque_epsilon)) + self.viscous * dq


class TorqueLoop:
    """The callback ``loop(state, dt, rel_t, abs_t, sent)`` of one torque motion.

    A tick costs a few tens of µs of Python (``benchmarks/franka_callback.py``): one pass of
    combined tests on the state (:func:`breach` is called only where one fails, to name it),
    one affine product, the guard, the clip.

    Args:
        block: the shared block (the law in, the state, faults and timings out).
        limits: the client-side :class:`SafetyLimits`.
        motion: the franky motion whose ``set_torque`` publishes the torque.
        friction: the joints' :class:`FrictionCompensation`, or None.
    """

    def __init__(
        self,
        block: SharedBlock,
        limits: SafetyLimits,
        motion: Any,
        friction: FrictionCompensation | None = None,
    ) -> None:
        self.block, self.limits, self.motion, self.friction = block, limits, motion, friction
        n = block.n
        self.n = n
        self.bias = np.zeros(n)
        self.gain = np.zeros((n, 2 * n))
        self.gain[np.arange(n), n + np.arange(n)] = -limits.hold_damping  # until a law arrives
        self.onset = np.full(n, np.inf)
        self.guard_damping = np.zeros(n)
        self.seen = float(block.law_seq[0])  # a law left in the block is not adopted
        self.deadline = np.inf
        self.x = np.zeros(2 * n)
        self.last_wall = 0.0
        self.late_run = 0
        # the block's views, held (an attribute lookup per tick is cheaper than a dict's)
        (
            self.law_seq,
            self.b_bias,
            self.b_gain,
            self.b_onset,
            self.b_damping,
            self.guard_on,
            self.b_deadline,
            self.state_seq,
            self.ticks,
            self.robot_time,
            self.q,
            self.dq,
            self.tau,
            self.ee,
            self.f_ext,
            self.fault,
            self.fault_joint,
            self.hold,
            self.relaxed,
            self.ws_low,
            self.ws_high,
            self.durations,
            self.ring_pos,
            self.gap_max,
            self.gaps_over,
            self.late,
        ) = (
            getattr(block, k)
            for k in (
                "law_seq",
                "bias",
                "gain",
                "onset",
                "guard_damping",
                "guard_on",
                "deadline",
                "state_seq",
                "ticks",
                "robot_time",
                "q",
                "dq",
                "tau",
                "ee",
                "f_ext",
                "fault",
                "fault_joint",
                "hold",
                "relaxed",
                "ws_low",
                "ws_high",
                "durations",
                "ring_pos",
                "gap_max",
                "gaps_over",
                "late",
            )
        )
        # the joint tests in one comparison: |x - centre| > half-width over [q; dq]
        self.centre = np.concatenate([(limits.lower + limits.upper) / 2, np.zeros(n)])
        self.half = np.concatenate([(limits.upper - limits.lower) / 2, limits.velocity])
        self.wrench2 = np.array([limits.max_force**2, limits.max_moment**2])

    def _refresh_law(self) -> None:
        """Copy the law if a new complete one is there (never waits: a law being written is
        picked up at a later tick)."""
        s1 = self.law_seq[0]
        if s1 == self.seen or s1 % 2 == 1:
            return
        bias, gain = self.b_bias.copy(), self.b_gain.copy()
        onset = self.b_onset.copy() if self.guard_on[0] == 1.0 else np.full(self.n, np.inf)
        damping = self.b_damping.copy()
        deadline = float(self.b_deadline[0])
        if self.law_seq[0] != s1:
            return
        self.bias, self.gain, self.onset, self.guard_damping = bias, gain, onset, damping
        self.deadline, self.seen = deadline, s1

    def torque(
        self, q: np.ndarray, dq: np.ndarray, ee: np.ndarray, f_ext: np.ndarray
    ) -> np.ndarray:
        """The torque (n,) N m of one tick (gravity excluded), faults raised in the block. A
        hold — a fault, the outer process's request, or a law past its deadline — is pure
        joint damping."""
        n, x = self.n, self.x
        self._refresh_law()
        x[:n], x[n:] = q, dq
        hold = (
            self.hold[0] == 1.0 or self.fault[0] != FAULT_NONE or self.robot_time[0] > self.deadline
        )
        if not hold:
            relaxed = self.relaxed[0] == 1.0
            f2 = f_ext * f_ext
            wrench2 = np.array([f2[:3].sum(), f2[3:].sum()])
            ok = (np.abs(x - self.centre) <= self.half).all()  # NaN compares False
            ok = ok and (ee >= self.ws_low).all() and (ee <= self.ws_high).all()
            if relaxed or not (ok and (wrench2 <= self.wrench2).all()):
                code, joint = breach(self.limits, q, dq, ee, f_ext, (self.ws_low, self.ws_high),
                                     relaxed)  # fmt: skip
                if code != FAULT_NONE:
                    self.fault_joint[0], self.fault[0], hold = joint, code, True
        if not hold:
            tau = self.bias + self.gain @ x
            excess = np.abs(dq) - self.onset
            if excess.max() > 0:
                tau -= self.guard_damping * np.sign(dq) * np.maximum(excess, 0.0)
            if self.friction is not None:
                tau = tau + self.friction(dq, tau)
            if not np.isfinite(tau).all():
                self.fault_joint[0], self.fault[0], hold = -1, FAULT_NONFINITE, True
        if hold:
            return self.hold_torque(dq)
        return np.clip(tau, -self.limits.torque, self.limits.torque)

    def hold_torque(self, dq: np.ndarray) -> np.ndarray:
        """The hold: joint damping on the speeds (a non-finite speed counts as 0), clipped."""
        speed = np.nan_to_num(dq, nan=0.0, posinf=0.0, neginf=0.0)
        return np.clip(-self.limits.hold_damping * speed, -self.limits.torque, self.limits.torque)

    def __call__(self, state: Any, dt: Any, rel_t: Any, abs_t: Any, sent: Any) -> None:
        t0 = time.perf_counter()
        try:
            q = np.asarray(state.q, dtype=float)
            dq = np.asarray(state.dq, dtype=float)
            ee = np.asarray(state.O_T_EE.translation, dtype=float)
            f_ext = np.asarray(state.O_F_ext_hat_K, dtype=float)
            step = dt.to_sec()
            tau = self.torque(q, dq, ee, f_ext)
            self.motion.set_torque(tau)
            # the state last, everything computed: the lock is odd for a few copies only
            self.state_seq[0] += 1
            self.ticks[0] += 1
            self.robot_time[0] += step
            self.q[:], self.dq[:], self.tau[:], self.ee[:], self.f_ext[:] = q, dq, tau, ee, f_ext
            self.state_seq[0] += 1
        except Exception:  # franky swallows a callback's exception: hold instead
            if self.state_seq[0] % 2 == 1:
                self.state_seq[0] += 1
            self.fault_joint[0], self.fault[0] = -1, FAULT_CALLBACK
            with contextlib.suppress(Exception):
                self.motion.set_torque(self.hold_torque(self.dq.copy()))
        spent = time.perf_counter() - t0
        pos = int(self.ring_pos[0])
        self.durations[pos % RING] = spent * 1e6
        self.ring_pos[0] = pos + 1
        if self.last_wall:
            gap = t0 - self.last_wall
            if gap > self.gap_max[0]:
                self.gap_max[0] = gap
            if gap > 0.002:
                self.gaps_over[0] += 1
        self.last_wall = t0
        if spent > self.limits.budget:
            self.late[0] += 1
            self.late_run += 1
            if self.late_run >= self.limits.late_ticks and self.fault[0] == FAULT_NONE:
                self.fault_joint[0], self.fault[0] = -1, FAULT_LATE
        else:
            self.late_run = 0


__all__ = ["FrictionCompensation", "SafetyLimits", "TorqueLoop", "breach"]
