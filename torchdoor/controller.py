"""The compliant outer loop of Sec. II: direction filters, Niemeyer–Slotine force/torque, moving
test and the joint torque (12), batched over B worlds in torch.

Frames: every vector is in the robot's base frame. Units: m, m/s, rad, rad/s, N, N m.

* :func:`update_direction` — spatial direction filters (5) and (10);
* :func:`niemeyer_slotine` — the force law (6) and torque law (11);
* :class:`MovingDetector` — the "is the robot moving" test of Algorithm 1, with hysteresis
  (on above ``v_on`` for ``n_on`` steps, off below ``v_off`` for ``n_off`` steps);
* :func:`joint_torque` — ``tau_c = J^T [F; M] + N^T tau_n`` (12) with the posture torque
  :func:`posture_torque`;
* :class:`OuterLoop` — the state of all of the above for B worlds, updated once per outer step.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor
from torch.linalg import vector_norm  # Tensor.norm's kernel without its Python wrapper

from torchdoor import quaternion as quat
from torchdoor.config import require

LIMIT_SPACES = ("nullspace", "joint")  # where the joint-limit avoidance acts (limit_space)


@dataclass(frozen=True)
class ControllerConfig:
    """Gains of the outer loop (paper Sec. II and IV).

    Attributes:
        kp: translational gain, Kp = kp * I (N per m/s); paper: 50.
        ko: rotational gain, Ko = ko * I (N m per rad/s); paper: 50. At a 20 Hz outer loop the
            torque law (11) is stable only for ko below the wrist's damping D (~1 N m s/rad
            with the wrist armature).
        v_d: desired tool speed (m/s); unstated in the paper.
        omega_d: desired tool angular speed (rad/s); unstated.
        lam: bandwidth of the translational direction filter (5), per metre of motion.
        lam_o: bandwidth of the rotational direction filter (10), per radian of motion.
        max_force: norm cap of any commanded force (N).
        max_torque: norm cap of any commanded torque (N m).
        v_on, v_off: the tool counts as moving once its speed exceeds ``v_on`` for ``n_on``
            consecutive outer steps, and stops once below ``v_off`` for ``n_off`` steps (m/s).
        n_on, n_off: the dwell times of that moving test (outer steps).
        gamma_on: weight of the angular speed (m/rad) in the moving test's speed, where the
            controller applies torques (``torques``). Force-only controllers test the tool
            speed alone.
        null_stiffness: posture stiffness toward the preferred pose (N m/rad).
        null_damping: posture damping (N m s/rad).
        pinv_damping: damping of the pseudo-inverse in the null-space projector.
        torques: let the controller apply torques (11) too (otherwise forces only, as in the
            paper's experiments). Tasks that learn torques (``learn_torques``) switch it on for
            themselves (:func:`torchdoor.rollout.episode.run_rollouts`).
        power_gate: count only motions the robot drives as "moving": the tool must move along
            the force applied in the previous outer step (F·v > 0). A handle springing back
            against the robot's push moves the tool against the force and is not amplified.
        ki: integral gain of the translational speed law (N per m of speed error integrated over
            time; 0 = the paper's proportional law (6); 150 adds 7.5 N/s at 0.05 m/s below
            v_d). While a motion is detected the push along ``d`` grows by ``ki * (v_d -
            speed) * dt`` per outer step (never below 0, at most ``max_force``) and drops to
            zero once the motion stops. Where the controller applies torques (``torques``),
            the term grows only while the tool itself translates (the moving test on ``speed``
            alone).
        limit_gain: joint-limit avoidance (N m at a limit; 0 = off, the paper's (12)): each
            joint within ``limit_margin`` of a fault threshold is pushed back by
            ``limit_gain * rho**2`` (rho = 1 - distance / margin) (:func:`limit_torque`).
        limit_margin: the band (rad) inside a joint's fault thresholds where the avoidance acts.
        limit_space: where the avoidance acts. ``nullspace``: projected by the same ``N^T`` as
            the posture torque, so the tool's wrench is untouched (a 7-joint arm has one
            null-space direction: it cannot hold a joint that the tool's own motion drives to
            its limit). ``joint``: on each joint as it is, so near a limit the tool's wrench
            yields to it (a compliant arm gives way rather than fault).
        force_on_translation: where the controller applies torques (``torques``), its force
            (6) acts only while the tool itself translates (the moving test on ``speed`` alone,
            as for ``ki``); the torque (11) follows the combined test. ``False``: (6) acts
            whenever the combined test says "moving". The policy's force yields to the motion
            (``PolicyConfig.yield_to_motion``) under the same test. Force-only controllers are
            unaffected.
    """

    kp: float = 50.0
    ko: float = 0.5
    v_d: float = 0.2
    omega_d: float = 1.0
    lam: float = 100.0
    lam_o: float = 10.0
    max_force: float = 40.0
    max_torque: float = 5.0
    v_on: float = 0.01
    v_off: float = 0.005
    n_on: int = 2
    n_off: int = 2
    gamma_on: float = 0.1
    null_stiffness: float = 5.0
    null_damping: float = 0.5
    pinv_damping: float = 1e-2
    torques: bool = False
    power_gate: bool = True
    ki: float = 150.0
    force_on_translation: bool = True
    limit_gain: float = 0.0
    limit_margin: float = 0.3
    limit_space: str = "nullspace"

    def __post_init__(self) -> None:
        for name in ("kp", "ko", "v_d", "omega_d", "lam", "lam_o", "max_force", "max_torque"):
            require(getattr(self, name) > 0, name, "must be > 0")
        require(0 <= self.v_off <= self.v_on, "v_off", "must satisfy 0 <= v_off <= v_on")
        require(self.n_on >= 1, "n_on", "must be >= 1")
        require(self.n_off >= 1, "n_off", "must be >= 1")
        require(self.null_stiffness >= 0, "null_stiffness", "must be >= 0")
        require(self.null_damping >= 0, "null_damping", "must be >= 0")
        require(self.pinv_damping >= 0, "pinv_damping", "must be >= 0")
        require(self.gamma_on >= 0, "gamma_on", "must be >= 0")
        require(self.ki >= 0, "ki", "must be >= 0")
        require(self.limit_gain >= 0, "limit_gain", "must be >= 0")
        require(self.limit_margin > 0, "limit_margin", "must be > 0")
        require(self.limit_space in LIMIT_SPACES, "limit_space", f"must be one of {LIMIT_SPACES}")


def update_direction(d: Tensor, delta: Tensor, lam: float) -> Tensor:
    """Spatial direction filter, discrete (5)/(10): ``d + lam (I - d d^T) delta``, renormalised.

    Args:
        d: current unit direction (B, 3); an all-zero row means "no direction yet".
        delta: displacement since the last sample (B, 3): metres (5) or radians (10, ``T omega``).
        lam: filter bandwidth (1/m or 1/rad).

    Returns:
        Updated direction (B, 3), unit norm wherever it or ``delta`` is non-zero. The projector
        ``I - d d^T`` changes only the component of ``d`` orthogonal to itself, so the filter
        turns ``d`` toward the motion without changing its norm to first order; the explicit
        renormalisation removes the second-order drift of the discrete form.
    """
    proj = delta - d * (d * delta).sum(-1, keepdim=True)
    # explicit Euler of (5) overshoots once lam |delta| > 1 and diverges past 2: limit the gain
    # to 1 / |delta| (at most a turn onto the displacement); unchanged for lam |delta| <= 1
    gain = (1.0 / vector_norm(delta, dim=-1, keepdim=True).clamp_min(1e-12)).clamp(max=lam)
    new = d + gain * proj
    norm = vector_norm(new, dim=-1, keepdim=True)
    return torch.where(norm > 1e-12, new / norm.clamp_min(1e-12), d)


def niemeyer_slotine(d: Tensor, speed: Tensor, gain: float, desired: float, cap: float) -> Tensor:
    """Force (6) or torque (11): ``gain * d * (desired - speed)``.

    The speed error is limited to ``[-desired, desired]`` (at most a full brake) and the result
    to norm ``cap``, so a blown-up velocity estimate cannot command a blown-up force.

    Args:
        d: filtered unit direction (B, 3).
        speed: current speed along any direction (B,) m/s or rad/s.
        gain: Kp or Ko (N per m/s, or N m per rad/s).
        desired: v_d or omega_d.
        cap: norm limit (N or N m).

    Returns:
        (B, 3) force (N) or torque (N m), base frame.
    """
    err = (desired - speed).clamp(-desired, desired)
    out = gain * d * err.unsqueeze(-1)
    return clip_norm(out, cap)


def clip_norm(x: Tensor, cap: float) -> Tensor:
    """Scale rows of ``x`` (..., n) whose norm exceeds ``cap`` back to ``cap``."""
    n = vector_norm(x, dim=-1, keepdim=True)
    return x * (cap / n.clamp_min(cap))


class MovingDetector:
    """Hysteretic "is the robot moving" test for B worlds.

    A world switches to moving once ``speed > v_on`` for ``n_on`` consecutive updates, and back
    once ``speed < v_off`` for ``n_off`` consecutive updates. Handle bounce shorter than the dwell
    times does not switch the branch.
    """

    def __init__(
        self, batch: int, cfg: ControllerConfig, device: torch.device | str = "cpu"
    ) -> None:
        self.cfg = cfg
        self.moving = torch.zeros(batch, dtype=torch.bool, device=device)
        self._above = torch.zeros(batch, dtype=torch.long, device=device)
        self._below = torch.zeros(batch, dtype=torch.long, device=device)

    def update(self, speed: Tensor, driven: Tensor | None = None) -> Tensor:
        """Feed one speed sample (B,); returns the moving flags (B,) bool.

        ``driven`` (B,) bool, if given, marks samples where the robot's own force drives the
        motion; undriven samples count as "not moving" whatever their speed.
        """
        fast = speed > self.cfg.v_on
        slow = speed < self.cfg.v_off
        if driven is not None:
            fast = fast & driven
            slow = slow | ~driven
        zero = torch.zeros_like(self._above)
        self._above = torch.where(fast, self._above + 1, zero)
        self._below = torch.where(slow, self._below + 1, zero)
        self.moving = torch.where(
            self.moving, self._below < self.cfg.n_off, self._above >= self.cfg.n_on
        )
        return self.moving


def posture_torque(
    q: Tensor, qd: Tensor, q_pref: Tensor, stiffness: float, damping: float
) -> Tensor:
    """Null-space torque tau_n (B, n) = stiffness (q_pref - q) - damping qd (N m)."""
    return stiffness * (q_pref - q) - damping * qd


def limit_torque(q: Tensor, lower: Tensor, upper: Tensor, margin: float, gain: float) -> Tensor:
    """Joint-limit avoidance torque (B, n) N m: ``-dU/dq`` of the potential
    ``U = gain * margin / 3 * sum(rho_lo**3 + rho_hi**3)``, with ``rho = max(0, 1 - d / margin)``
    and ``d`` the distance (rad) of ``q`` (B, n) to ``lower`` / ``upper`` (n,): zero farther
    than ``margin`` from both, ``gain`` at a limit, continuous with a continuous slope. The
    outer step adds it as it is or projected into the null space (``N^T``, as the posture
    torque of (12)): ``ControllerConfig.limit_space``."""
    rho_lo = (1.0 - (q - lower) / margin).clamp(0.0, None)
    rho_hi = (1.0 - (upper - q) / margin).clamp(0.0, None)
    return gain * (rho_lo.square() - rho_hi.square())


def joint_torque(
    J: Tensor, wrench: Tensor, tau_n: Tensor | None = None, pinv_damping: float = 1e-2
) -> Tensor:
    """Superposed joint torque (12): ``tau_c = J^T [F; M] + N^T tau_n``.

    Args:
        J: geometric Jacobian (B, 6, n), rows [linear; angular], base frame.
        wrench: tool wrench (B, 6) = [force N; torque N m], base frame.
        tau_n: posture torque (B, n) N m, or ``None``.
        pinv_damping: damping of the pseudo-inverse in ``N = I - J^+ J``.

    Returns:
        (B, n) joint torques, N m. With the plain projector, ``(J^+)^T N^T tau_n = 0``: the
        posture torque maps to no tool wrench.
    """
    tau = (J.transpose(-1, -2) @ wrench.unsqueeze(-1)).squeeze(-1)
    if tau_n is not None:
        # imported here: settings import this module for ControllerConfig, and a config error
        # should not wait for pytorch-kinematics
        from torchdoor.kinematics import nullspace_projector

        N = nullspace_projector(J, damping=pinv_damping)
        tau = tau + (N.transpose(-1, -2) @ tau_n.unsqueeze(-1)).squeeze(-1)
    return tau


class OuterLoop:
    """State of the outer loop for B worlds: last pose, filtered directions, moving flags.

    Call :meth:`observe` once per outer step (period ``dt``) with the tool pose; it returns the
    tool speeds and the controller's wrench along the filtered directions.
    """

    def __init__(
        self, batch: int, cfg: ControllerConfig, dt: float, dtype=torch.float32, device="cpu"
    ) -> None:
        self.cfg = cfg
        self.dt = dt
        self.d_p = torch.zeros(batch, 3, dtype=dtype, device=device)
        self.d_o = torch.zeros(batch, 3, dtype=dtype, device=device)
        self.prev_pos: Tensor | None = None
        self.prev_quat: Tensor | None = None
        self.detector = MovingDetector(batch, cfg, device)
        # the integral term follows translation alone: where torques act, a knob turned in
        # place is "moving" with the tool standing still, and (6)'s speed error would wind up
        self.translating = MovingDetector(batch, cfg, device) if cfg.torques else None
        self.integral = torch.zeros(batch, dtype=dtype, device=device)

    def observe(
        self, pos: Tensor, q_wxyz: Tensor, applied: Tensor | None = None
    ) -> dict[str, Tensor]:
        """Update with the tool pose (B, 3) m and (B, 4) wxyz; returns a dict of (B, ...) tensors.

        ``applied`` (B, 6) is the wrench applied during the last outer step (for the power gate).

        Keys: ``lin_vel`` (B,3) m/s and ``ang_vel`` (B,3) rad/s (finite differences over ``dt``,
        (8)), ``speed``, ``ang_speed`` (B,), ``moving`` (B,) bool, ``translating`` (B,) bool
        (the moving test the force follows: ``moving`` itself, or with ``torques`` and
        ``force_on_translation`` the test on the tool's own translation), ``wrench`` (B,6) the
        controller's [F; M] from (6) and (11) (M = 0 unless ``cfg.torques``), ``direction`` and
        ``ang_direction`` (B,3) the filtered unit directions of (5) and (10) (zero before any
        motion), ``integral`` (B,6) the share of ``wrench`` from the integral term (``ki``;
        zero without it).
        """
        if self.prev_pos is None:
            self.prev_pos, self.prev_quat = pos.clone(), q_wxyz.clone()
        delta = pos - self.prev_pos
        lin_vel = delta / self.dt
        ang_vel = quat.angular_velocity(q_wxyz, self.prev_quat, self.dt)
        self.prev_pos, self.prev_quat = pos.clone(), q_wxyz.clone()
        speed = vector_norm(lin_vel, dim=-1)
        ang_speed = vector_norm(ang_vel, dim=-1)
        cfg = self.cfg
        self.d_p = update_direction(self.d_p, delta, cfg.lam)
        self.d_o = update_direction(self.d_o, ang_vel * self.dt, cfg.lam_o)
        driven = None
        if cfg.power_gate and applied is not None:
            power = (applied[:, :3] * lin_vel).sum(-1) + (applied[:, 3:] * ang_vel).sum(-1)
            driven = power > 0
        test_speed = speed + cfg.gamma_on * ang_speed if cfg.torques else speed
        moving = self.detector.update(test_speed, driven)
        force = niemeyer_slotine(self.d_p, speed, cfg.kp, cfg.v_d, cfg.max_force)
        translating = moving
        if self.translating is not None:
            lin_driven = None if driven is None else (applied[:, :3] * lin_vel).sum(-1) > 0
            translating = moving & self.translating.update(speed, lin_driven)
        integral = torch.zeros_like(force)
        if cfg.ki > 0:
            total = clip_norm(force + self._integral_push(speed, translating), cfg.max_force)
            integral = total - force
            force = total
        lin_moving = moving
        if cfg.torques and cfg.force_on_translation:
            lin_moving = translating
            force = torch.where(translating.unsqueeze(-1), force, torch.zeros_like(force))
        if cfg.torques:
            torque = niemeyer_slotine(self.d_o, ang_speed, cfg.ko, cfg.omega_d, cfg.max_torque)
        else:
            torque = torch.zeros_like(force)
        return {
            "lin_vel": lin_vel,
            "ang_vel": ang_vel,
            "speed": speed,
            "ang_speed": ang_speed,
            "moving": moving,
            "translating": lin_moving,
            "wrench": torch.cat([force, torque], dim=-1),
            "direction": self.d_p,
            "ang_direction": self.d_o,
            "integral": torch.cat([integral, torch.zeros_like(integral)], dim=-1),
        }

    def _integral_push(self, speed: Tensor, moving: Tensor) -> Tensor:
        """The integral term's push (B, 3) N along ``d``; updates and resets its state (B,)."""
        cfg = self.cfg
        err = (cfg.v_d - speed).clamp(-cfg.v_d, cfg.v_d)
        grown = (self.integral + cfg.ki * err * self.dt).clamp(0.0, cfg.max_force)
        self.integral = torch.where(moving, grown, torch.zeros_like(grown))
        return self.d_p * self.integral.unsqueeze(-1)
