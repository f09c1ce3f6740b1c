"""The acting half of Algorithm 1 (lines 3–11) for K worlds at once: controller or learned policy.

At each outer-loop step the :class:`Agent` advances the travelled distance nu, computes the
auxiliary phase (22) from the importance sampler's phase functions, and returns the tool wrench:

* exploring and the tool is moving: the controller's wrench (6)/(11) along the filtered
  directions;
* otherwise: the learned profile (15)/(16) at the auxiliary phase plus exploration noise;
* greedy: the learned profile only (no controller, no noise).

Everything is a torch tensor with a leading world dimension K; nothing here touches PyBullet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import torch
from torch import Tensor

from torchdoor.config import require
from torchdoor.controller import clip_norm
from torchdoor.interface import RolloutPlan  # re-exported: the agent runs one
from torchdoor.phase import auxiliary_phase, inverse_costs, phase_at_distance
from torchdoor.rbf import RBFBasis


@dataclass(frozen=True)
class PolicyConfig:
    """Policy representation and phase alignment.

    Attributes:
        n_kernels: Gaussian kernels per force/torque dimension (M).
        alpha_s: decay of the canonical system (18) over one episode: s(T) = exp(-alpha_s).
        width_factor: kernel width relative to the spacing of the centres.
        scale_by_phase: multiply the profile by s as (15) literally does (the fit (21) does not).
        gamma: weight of angular distance in nu (22), m/rad.
        time_speed: distance credited per second whatever the motion (m/s), so that nu always
            grows: stretches without motion align by time, and motion (~v_d) still dominates.
        max_phase_lag: lower bound on the auxiliary phase's rate: it advances at least at
            ``1 / max_phase_lag`` of the canonical rate (18) from wherever it is
            (dimensionless, >= 1; 0 disables).
        max_phase_lead: upper bound on the auxiliary phase's rate, as a multiple of the
            canonical rate (18) (dimensionless, >= 1; 0 disables).
        phase_alignment: use the distance-based auxiliary phase (22); ``False`` uses time.
        blend: how the controller's wrench combines with the learned one while moving:
            ``switch`` replaces it (Algorithm 1 as printed), ``add`` superposes it on the learned
            profile, so that each roll-out's encoded wrench is the policy plus the controller's
            correction and greedy roll-outs inherit what the controller added.
        hold: what the controller's push leaves behind when a motion stops: ``none``,
            ``last`` (its last push) or ``accumulate`` (the sum over the motions so far).
        hold_min_travel: driven travel (m) a motion needs before it leaves its push behind.
        hold_face: what of a stopped motion's push is held, relative to the mechanism's face
            (the grasp's initial approach axis, fixed in the base frame): ``whole`` (all of
            it), ``across`` (only its part across the face: the component along the axis is
            dropped) or ``no_push_in`` (all but a push into the face: a pull away from it
            stays). Which way along the face normal the mechanism opens is left to
            exploration.
        explore_with_controller: the controller drives detected motions during exploration
            (the paper); ``False`` explores with noise alone.
        yield_to_motion: while the controller drives a detected motion, the policy's wrench
            (learned profile plus noise) loses its component against that motion (along
            ``-d`` of (5), and of (10) for learned torques); along and across it stays. So
            exploration varies a motion but never stalls one that the controller has found,
            and the encoded roll-out carries no push against it. Exploration only; a greedy
            roll-out has no controller and is unaffected.
    """

    n_kernels: int = 10
    alpha_s: float = 3.0
    width_factor: float = 1.0
    scale_by_phase: bool = False
    gamma: float = 0.1
    time_speed: float = 0.01
    max_phase_lag: float = 1.25
    max_phase_lead: float = 2.0
    phase_alignment: bool = True
    blend: Literal["switch", "add"] = "add"
    hold: Literal["none", "last", "accumulate"] = "accumulate"
    hold_min_travel: float = 0.01
    hold_face: Literal["whole", "across", "no_push_in"] = "no_push_in"
    explore_with_controller: bool = True
    yield_to_motion: bool = True

    def __post_init__(self) -> None:
        require(self.n_kernels >= 2, "n_kernels", "must be >= 2")
        require(self.alpha_s > 0, "alpha_s", "must be > 0")
        require(self.width_factor > 0, "width_factor", "must be > 0")
        require(self.gamma >= 0, "gamma", "must be >= 0")
        require(self.time_speed >= 0, "time_speed", "must be >= 0 m/s")
        require(self.hold_min_travel >= 0, "hold_min_travel", "must be >= 0 m")
        require(
            self.max_phase_lead == 0 or self.max_phase_lead >= 1,
            "max_phase_lead",
            "must be 0 (off) or >= 1",
        )
        require(
            self.max_phase_lag == 0 or self.max_phase_lag >= 1,
            "max_phase_lag",
            "must be 0 (off) or >= 1",
        )

    def basis(self) -> RBFBasis:
        return RBFBasis(self.n_kernels, self.alpha_s, self.width_factor, self.scale_by_phase)


def across(wrench: Tensor, normal: Tensor, keep_pull: bool = False) -> Tensor:
    """``wrench`` (K, 6) with its force's component along the unit ``normal`` (K, 3) removed;
    with ``keep_pull`` only a positive one (a push along ``normal``, into the face)."""
    f = wrench[:, :3]
    along = (f * normal).sum(-1, keepdim=True)
    if keep_pull:
        along = along.clamp_min(0.0)
    f = f - along * normal
    return torch.cat([f, wrench[:, 3:]], dim=-1)


class Agent:
    """Algorithm 1, lines 3–11, for the K worlds of one :class:`RolloutPlan`.

    Args:
        plan: weights, noise and phase tables.
        policy: policy configuration.
        episode_length: T of the canonical system (s).
        learn_dt: period of the learning signals (s); indexes ``plan.time_noise``.
        max_force, max_torque: norm caps of the commanded wrench (N, N m).
        face_normal: (K, 3) unit approach axis of each world's grasp, base frame (for
            ``policy.hold_face``); ``None`` holds pushes whole.
    """

    def __init__(
        self,
        plan: RolloutPlan,
        policy: PolicyConfig,
        episode_length: float,
        learn_dt: float,
        max_force: float,
        max_torque: float,
        face_normal: Tensor | None = None,
    ) -> None:
        self.plan = plan
        self.cfg = policy
        self.basis = policy.basis()
        self.T = episode_length
        self.learn_dt = learn_dt
        self.max_force = max_force
        self.max_torque = max_torque
        K, D, _ = plan.weights.shape
        self.D = D
        self.nu = torch.zeros(K)
        self.s_prev: Tensor | None = None
        self.held = torch.zeros(K, 6)
        self.last_ctrl = torch.zeros(K, 6)
        self.travel = torch.zeros(K)
        self.prev_travel = torch.zeros(K)
        self.prev_moving = torch.zeros(K, dtype=torch.bool)
        self.any_valid = bool(plan.valid.any())
        if self.any_valid and policy.phase_alignment:  # what (22) reuses every outer step
            self._inverse_cost = inverse_costs(plan.terminal_cost, plan.valid)
            self._reach = plan.nu_table[..., -1]  # (K, L): how far each stored roll-out went
        w = plan.weights if plan.greedy else plan.weights + plan.weight_noise
        self.w = w
        self.face_normal = face_normal if policy.hold_face != "whole" else None

    def time_phase(self, t: float) -> float:
        """Canonical phase (18) at time t: exp(-alpha_s t / T)."""
        return math.exp(-self.cfg.alpha_s * t / self.T)

    def phase(self, t: float, speed: Tensor, ang_speed: Tensor, dt: float) -> Tensor:
        """Advance nu by one outer step of length ``dt`` and return the auxiliary phase (K,).

        Eq. (22) averages, with weights 1/c_t, the phases s_j(nu) at which the stored roll-outs
        were at the current distance. A stored roll-out only informs distances it reached: one
        that travelled less than nu is left out (clamping it to its final phase would throw the
        new roll-out to the end of its profile as soon as it moves a little further). Where no
        stored roll-out reached nu, the canonical time phase is used. The phase never moves
        backward and, with ``max_phase_lag``, never advances slower than the canonical rate
        divided by ``max_phase_lag``. Worlds of ``plan.clock`` credit time only.
        """
        motion = speed + self.cfg.gamma * ang_speed
        if self.plan.clock is not None:
            motion = torch.where(self.plan.clock, torch.zeros_like(motion), motion)
        self.nu = self.nu + (motion + self.cfg.time_speed) * dt
        K = self.nu.shape[0]
        s_time = torch.full((K,), self.time_phase(t))
        if self.cfg.phase_alignment and self.any_valid:
            p = self.plan
            s_j = phase_at_distance(self.nu, p.nu_table, p.s_table)
            covered = p.valid & (self._reach >= self.nu.unsqueeze(-1))
            s_a = auxiliary_phase(
                s_j, p.terminal_cost, covered, fallback=s_time, inverse_cost=self._inverse_cost
            )
        else:
            s_a = s_time
        if self.s_prev is not None:
            s_a = torch.minimum(s_a, self.s_prev)
            rate = self.cfg.alpha_s * dt / self.T  # canonical decrement of log s per step
            if self.cfg.max_phase_lag > 0:
                s_a = torch.minimum(s_a, self.s_prev * math.exp(-rate / self.cfg.max_phase_lag))
            if self.cfg.max_phase_lead > 0:
                s_a = torch.maximum(s_a, self.s_prev * math.exp(-rate * self.cfg.max_phase_lead))
        self.s_prev = s_a
        return s_a

    def _capped(self, wrench: Tensor) -> Tensor:
        """``wrench`` (K, 6) with force and torque norms capped at max_force / max_torque."""
        return torch.cat(
            [clip_norm(wrench[:, :3], self.max_force), clip_norm(wrench[:, 3:], self.max_torque)],
            dim=-1,
        )

    def _yield(self, wrench: Tensor, obs: dict[str, Tensor], moving: Tensor) -> Tensor:
        """``wrench`` (K, 6) without its component against the motion where ``moving`` (K, 1):
        the force against the translation where ``obs["translating"]``, the torque against the
        rotation where ``moving``."""
        parts = [(slice(0, 3), obs["direction"], obs.get("translating", moving[:, 0])[:, None])]
        if self.D == 6:
            parts.append((slice(3, 6), obs["ang_direction"], moving))
        out = wrench.clone()
        for sl, d, gate in parts:
            along = (wrench[:, sl] * d).sum(-1, keepdim=True)  # d is unit (or zero)
            against = gate & (along < 0)
            out[:, sl] = wrench[:, sl] - torch.where(against, along, torch.zeros_like(along)) * d
        return out

    def act(self, t: float, obs: dict[str, Tensor], dt: float) -> tuple[Tensor, Tensor, Tensor]:
        """Wrench (K, 6) for this outer step, the phase used (K,), and the controller flag (K,).

        The policy's own share of the wrench (learned profile plus noise, without what the
        controller adds or holds) is left in ``self.policy_wrench`` (K, 6).

        Args:
            t: time since the start of the roll-out (s).
            obs: the :meth:`torchdoor.controller.OuterLoop.observe` output.
            dt: outer-loop period (s).
        """
        s_a = self.phase(t, obs["speed"], obs["ang_speed"], dt)
        learned = self.basis.evaluate(self.w, s_a, grid=False)  # (K, D)
        if not self.plan.greedy:
            k = min(int(t / self.learn_dt), self.plan.time_noise.shape[-1] - 1)
            learned = learned + self.plan.time_noise[:, :, k]
        K = learned.shape[0]
        wrench = torch.zeros(K, 6)
        wrench[:, : self.D] = learned
        if self.plan.greedy or not self.cfg.explore_with_controller:  # the policy alone
            self.policy_wrench = self._capped(wrench)
            return self.policy_wrench, s_a, torch.zeros(K, dtype=torch.bool)
        alone = None if self.plan.policy_only is None else self._capped(wrench)
        use_ctrl = obs["moving"]
        moving = use_ctrl.unsqueeze(-1)
        if self.cfg.yield_to_motion:
            wrench = self._yield(wrench, obs, moving)
        self.policy_wrench = self._capped(wrench)
        ctrl = obs["wrench"]
        # a motion only leaves its push behind if it really went somewhere
        self.travel = torch.where(
            use_ctrl, self.travel + obs["speed"] * dt, torch.zeros_like(self.travel)
        )
        went = self.prev_travel >= self.cfg.hold_min_travel
        self.prev_travel = self.travel
        stopped = (self.prev_moving & ~use_ctrl & went).unsqueeze(-1)
        left = self.last_ctrl
        if self.face_normal is not None:
            left = across(left, self.face_normal, self.cfg.hold_face == "no_push_in")
        if self.cfg.hold == "last":
            self.held = torch.where(stopped, left, self.held)
        elif self.cfg.hold == "accumulate":
            self.held = torch.where(stopped, clip_norm(self.held + left, self.max_force), self.held)
        # what a stopped motion leaves behind is the proportional push (6), not the
        # integral term's catch-up (which grows while the motion slows against a stop)
        self.last_ctrl = torch.where(moving, ctrl - obs["integral"], self.last_ctrl)
        self.prev_moving = use_ctrl
        if self.cfg.hold == "accumulate":
            ctrl = ctrl + self.held
        if self.cfg.blend == "add":
            wrench = wrench + torch.where(moving, ctrl, self.held)
        else:
            wrench = torch.where(moving, ctrl, wrench + self.held)
        out = self._capped(wrench)
        if alone is not None:  # worlds that explore with the policy and its noise alone
            po = self.plan.policy_only
            assert po is not None
            out = torch.where(po.unsqueeze(-1), alone, out)
            self.policy_wrench = torch.where(po.unsqueeze(-1), alone, self.policy_wrench)
            use_ctrl = use_ctrl & ~po
        return out, s_a, use_ctrl
