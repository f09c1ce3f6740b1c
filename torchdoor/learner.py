"""Algorithm 1 for E independent experiments at once: the learning half (lines 15–20).

:class:`Learner` holds the batched state of every experiment — RBF weights (E, D, M), the
importance sampler, the random-number generator — and runs learning cycles: build a
:class:`~torchdoor.agent.RolloutPlan` with fresh exploration noise, let a simulator run it, cost
the result, encode the applied wrenches as RBF weights (19), keep the best roll-outs, update the
weights with PI² (14), decay the noise, and (on schedule) run a greedy roll-out.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Protocol

import torch
from torch import Tensor

from torchdoor.agent import PolicyConfig
from torchdoor.config import ConfigError, apply_overrides, from_mapping, load_yaml, require
from torchdoor.controller import ControllerConfig
from torchdoor.costs import (
    CostConfig,
    opening_force_costs,
    refining_failure_offset,
    rollout_costs,
)
from torchdoor.effort import wrench_figures
from torchdoor.interface import (
    FAULT_NONE,
    PhysicsSettings,
    RolloutConfig,
    RolloutPlan,
    RolloutResult,
)
from torchdoor.paths import CONFIGS_DIR
from torchdoor.pi2 import PI2, ImportanceSampler, NoiseSchedule, episodic_weights
from torchdoor.stats import learned_after


@dataclass(frozen=True)
class LearnerConfig:
    """PI² and exploration settings (paper Sec. III-B and IV).

    Attributes:
        rollouts: learning cycles per experiment (paper: 20).
        sigma2: initial exploration variance (N^2; the paper's "sigma^2 = 50 (N)").
        sigma2_torque: exploration variance of the torque dimensions ((N m)^2), for tasks
            that learn torques: a torque is not a force, and 50 (N m)^2 would spin the wrist.
            The torque noise follows the same schedule (``decay``, ``grow``) as the force noise.
        decay: alpha, the variance factor per roll-out (paper: 0.97).
        decay_from: when an experiment's noise starts to decay: ``start`` (the paper: from the
            first roll-out) or ``found`` (from the first roll-out after one of its roll-outs
            opened the mechanism: an experiment that has found nothing keeps exploring at the
            initial variance instead of searching ever more narrowly).
        grow: while an experiment has not yet stored a roll-out that opened the mechanism, its
            variance is multiplied by ``grow`` per roll-out (``sigma2 * grow**l``, at most
            ``sigma2 * grow_max``): a search that finds nothing widens instead of dead-ending
            where its noise no longer starts the unlatching motion. From the first success on
            the variance restarts (``restart``) and decays as ``decay_from`` says. 1 = off.
        grow_max: cap of the growth, as a multiple of ``sigma2``. Both act with
            ``decay_from: found``.
        restart: the variance an experiment's decay starts from at its first success:
            ``sigma2`` or ``widened`` (the grown variance of the roll-out that succeeded: the
            width that found the opening keeps finding it while the policy learns it, instead
            of dropping up to ``grow_max``-fold the moment it first worked).
        noise: ``weights`` (one Gaussian draw per kernel and roll-out: smooth in time) or
            ``time`` (a fresh draw each learning sample, as in Algorithm 1 lines 10–11).
        h: PI² eliteness (dimensionless): exp(-h (S - min S) / (max S - min S)).
        update: ``per_step`` (PI² with cost-to-go) or ``episodic`` (PI^BB on total cost).
        time_weighting: PI²'s (T - k) weighting of the per-step updates.
        encode: how a roll-out's applied wrench becomes RBF weights (19). ``time``: fit it on
            the canonical time phase, as the paper does. ``aligned``: the exploration weights
            (policy + noise) plus a ridge fit of what the controller added, on the auxiliary
            phase at which each wrench was applied; kernels the roll-out never reached keep
            the exploration weights instead of being re-timed.
        ridge: regulariser of the ``aligned`` residual fit (toward no change). It shrinks
            what the controller added most where few samples carry it: a 0.9 s controller push
            of an unlatching, on a successful roll-out's phase, is replayed at 67 % of its
            force with 1.0 and at 82 % with 0.3 (``tests/test_encode.py``) — at 1.0 greedy
            replays stopped short of unlatching where exploration had opened the mechanism.
        prior_shrink: while no stored roll-out of an experiment has succeeded, its updated
            force weights (all weights of a force-only task) are scaled by
            ``1 - prior_shrink`` (a pull back toward the initial zero profile), so a policy
            that found nothing does not random-walk into pushing against stops. 0 = off.
            Before the first success PI² learns from failures alone, and the policy they shape
            is a worse place to search from than zero: on the door, roll-out 0 (zero policy)
            succeeds in 54 % of experiments, later roll-outs before any success in 36 % at
            0.15 and 47 % at 0.5. At 0.5 the search stays near zero but keeps half of what the
            controller pushed along the mechanism's play, the pull a knob door needs once its
            knob is turned (knob door seed 0, experiment 7: never opened at 0.7 and 0.9,
            learned at roll-out 14 at 0.5). README *departures*.
        prior_shrink_torque: the same pull for the torque dimensions of tasks that learn
            torques (chosen when the forces' pull was 0.15, and kept apart from it): a torque
            against a knob's stop twists the compliant wrist a little, the moving test counts
            that rotation and (11) adds to it, so an experiment that has found nothing drifts
            into twisting the wrong way while its noise no longer starts the twist (drawer
            knob seed 7, experiment 0, traced: -0.54 N m about the knob axis after 20
            roll-outs, the knob never past 0.06 rad). At 0.5 the torque search stays centred
            near no torque: knob tasks seeds 0-4, 196/200 -> 200/200 learned.
        phase_weights: how the stored roll-outs are weighted in the auxiliary phase (22):
            ``cost`` — by ``1 / c_t``, the paper; ``pi2`` — by their PI² (episodic)
            probabilities ``exp(-h (J - min J) / (max J - min J))``, the same eliteness that
            makes the policy: the phase then follows the roll-outs the policy is made of, where
            ``1 / c_t`` lets many similar failures outweigh the one success.
        sampler_size: L, roll-outs kept by the importance sampler.
        greedy_every: greedy evaluation after every n-th roll-out (paper: 5; 1 = every one).
        elitist: keep the policy that works. Once an experiment's greedy roll-out has
            succeeded, that policy (its weights and the phase tables it was evaluated with) is
            its incumbent: an updated policy replaces it only if its own greedy roll-out
            succeeds too; otherwise the update is undone (the roll-outs stay in the sampler)
            and the incumbent's recorded greedy roll-out stands as the evaluation (a roll-out
            is a pure function of its plan: re-running it, which cost one more roll-out of
            every world, gave the same result). ``False`` = the paper's plain PI², where an
            update can lose a policy that worked.
        greedy_elite: where an experiment has no working policy yet, its greedy roll-out
            failed and a stored exploration roll-out succeeded, the cheapest such roll-out
            (its encoded wrench, with the sampler's phase tables) is replayed greedily as a
            second candidate; if it succeeds it becomes the policy (and, with ``elitist``, the
            incumbent). PI²'s probability-weighted average of successful and failed roll-outs
            can blend them into a wrench that opens nothing while a single roll-out does.
            One more greedy roll-out of the batch, only in cycles where that happens.
            ``False`` = greedy evaluates the PI² policy alone.
        elite_clock: the elite is replayed on its own clock: its phase follows, in time, the
            phase its exploring roll-out had (one table; :class:`RolloutPlan` ``clock``)
            instead of being read off the sampler's tables at the replay's travelled distance.
            That roll-out's distance grew with the controller's motion, which a greedy replay
            has not, so (22) ran its encoded pushes at other times than the ones that opened
            the mechanism. Only where the elite replay runs (``greedy_elite``); an adopted
            elite keeps its clock as the policy. ``False`` = the replay at its own distance
            (the release before).
        refine_with_controller: once an experiment has a policy that works (its greedy
            roll-out succeeded), its exploration still runs with the controller. ``False``:
            it explores with the policy and its noise alone (:class:`RolloutPlan`
            ``policy_only``), plain PI² around the working policy: the controller's pushes
            toward ``v_d`` are no longer encoded into it, so the profile does not keep growing
            after it works, and the costs (``costs.force_weight``) decide how hard it pushes.
            Experiments still searching are untouched.
        refine_accept: with ``elitist``, what replaces a working policy: ``works`` — any
            updated policy whose greedy roll-out succeeds; ``cheaper`` — one whose greedy
            roll-out succeeds at no higher cost (the costs with ``costs.force_weight``), so a
            refinement never trades a gentle opening for a faster, harder one.
        refine: how an experiment's greedy candidate is made once it has a policy that works
            (``elitist``): ``pi2`` — the PI² update, as before it worked; ``shrink`` — its
            working policy with the whole wrench profile scaled by ``refine_shrink`` (the
            incumbent's phase tables kept): accepted where its greedy roll-out opens the
            mechanism too (within ``refine_max_time``); the next factor is the square of one
            that worked (at least 0.5) and the square root of one that did not (twice or half
            the step in log scale). The force a learned profile applies is
            mostly pushed against the mechanism's joints and stops, not along its motion
            (cabinet door, seed 0, traced: 26-32 N of a 31-40 N grip peak across the motion),
            so a smaller copy of the same profile opens the same way with less of it. Where
            the policy worked first is untouched: success and roll-outs to learn are those of
            ``pi2`` (the candidate is built in the default path's memory layout, see
            :func:`_in_layout_of`, so the other experiments' roll-outs stay bit-identical).
        refine_shrink: the first scale factor of ``refine: shrink``, in (0, 1).
        refine_max_time: s; a shrunk candidate is accepted only where it opened within this
            time (0: within the episode). Without it the search shrinks a profile until it
            barely opens before the episode ends (door, cabinet door, knob door, seed 0: 5.2-5.4
            s of 6 s against 1.9-2.4 s before refining), an opening that any disturbance
            undoes.
    """

    rollouts: int = 20
    sigma2: float = 50.0
    sigma2_torque: float = 0.09
    decay: float = 0.97
    decay_from: Literal["start", "found"] = "found"
    grow: float = 1.15
    grow_max: float = 4.0
    restart: Literal["sigma2", "widened"] = "widened"
    noise: Literal["weights", "time"] = "weights"
    h: float = 10.0
    update: Literal["per_step", "episodic"] = "per_step"
    time_weighting: bool = True
    encode: Literal["time", "aligned"] = "aligned"
    ridge: float = 0.3
    prior_shrink: float = 0.5
    prior_shrink_torque: float = 0.5
    phase_weights: Literal["cost", "pi2"] = "cost"
    sampler_size: int = 10
    greedy_every: int = 1
    elitist: bool = True
    greedy_elite: bool = True
    elite_clock: bool = True
    refine_with_controller: bool = True
    refine_accept: Literal["works", "cheaper"] = "works"
    refine: Literal["pi2", "shrink"] = "shrink"
    refine_shrink: float = 0.85
    refine_max_time: float = 4.0

    def __post_init__(self) -> None:
        require(self.rollouts >= 1, "rollouts", "must be >= 1")
        require(self.sigma2 >= 0, "sigma2", "must be >= 0")
        require(self.sigma2_torque >= 0, "sigma2_torque", "must be >= 0")
        require(0 < self.decay <= 1, "decay", "must be in (0, 1]")
        require(self.grow >= 1, "grow", "must be >= 1")
        require(self.grow_max >= 1, "grow_max", "must be >= 1")
        require(self.h > 0, "h", "must be > 0")
        require(self.ridge >= 0, "ridge", "must be >= 0")
        require(0 <= self.prior_shrink < 1, "prior_shrink", "must be in [0, 1)")
        require(0 <= self.prior_shrink_torque < 1, "prior_shrink_torque", "must be in [0, 1)")
        require(self.sampler_size >= 1, "sampler_size", "must be >= 1")
        require(self.greedy_every >= 1, "greedy_every", "must be >= 1")
        require(0 < self.refine_shrink < 1, "refine_shrink", "must be in (0, 1)")
        require(self.refine_max_time >= 0, "refine_max_time", "must be >= 0 (s)")
        require(
            self.refine == "pi2" or self.elitist,
            "refine",
            "shrink needs elitist: true (with elitist: false, set refine: pi2 too)",
        )


@dataclass(frozen=True)
class Config:
    """The complete configuration of a learning run (``configs/learn.yaml``)."""

    learner: LearnerConfig = field(default_factory=LearnerConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    costs: CostConfig = field(default_factory=CostConfig)
    physics: PhysicsSettings = field(default_factory=PhysicsSettings)


class Simulator(Protocol):
    """Runs one roll-out per row of a plan (E rows, or fewer for a replay of some experiments)
    and returns the results in the plan's order."""

    def run(self, plan: RolloutPlan) -> RolloutResult: ...


@dataclass
class CycleRecord:
    """What one learning cycle produced (tensors over experiments, shape (E,))."""

    index: int
    sigma2: float
    terminal_cost: Tensor
    total_cost: Tensor
    success: Tensor
    opening: Tensor
    time_to_open: Tensor
    fault: Tensor
    controller_fraction: Tensor
    greedy: dict[str, Tensor] | None = None
    effort: dict[str, Tensor] | None = None
    """The exploration roll-out's wrench figures (:func:`torchdoor.effort.wrench_figures`,
    (E,) each); the greedy roll-out's are in ``greedy`` under the same names."""


class Learner:
    """E independent experiments of Algorithm 1, batched.

    Args:
        config: run configuration.
        target: the task's success opening phi_d (rad or m).
        n_experiments: E.
        n_dims: D, 3 (forces) or 6 (forces and torques).
        seed: seed of the learner's generator (all exploration noise comes from it).
    """

    def __init__(
        self, config: Config, target: float, n_experiments: int, n_dims: int = 3, seed: int = 0
    ) -> None:
        self.cfg = config
        self.target = target
        self.E = n_experiments
        self.D = n_dims
        self.M = config.policy.n_kernels
        self.T = config.rollout.n_learn
        self.basis = config.policy.basis()
        rc = config.rollout
        # learning sample k covers [k, k+1) * learn_dt; the fit uses the interval centres and the
        # phase tables the interval ends (where the distance was recorded).
        t_mid = (torch.arange(self.T) + 0.5) * rc.learn_dt
        t_end = (torch.arange(self.T) + 1.0) * rc.learn_dt
        a = config.policy.alpha_s
        self.s_fit = torch.exp(-a * t_mid / rc.episode_length)
        self.s_end = torch.exp(-a * t_end / rc.episode_length)
        self.features = self.basis.features(self.s_fit)  # (T, M)
        self.weights = torch.zeros(self.E, self.D, self.M)
        self.sampler = ImportanceSampler(
            self.E,
            config.learner.sampler_size,
            self.D,
            self.M,
            self.T,
            extras={
                "distance": (self.T,),
                "phase": (self.T,),
                # the force cost each stored opening pays once its experiment refines
                **({"force_cost": (self.T,)} if config.costs.force_weight > 0 else {}),
            },
        )
        self.noise = NoiseSchedule(max(config.learner.sigma2, 1e-12), config.learner.decay)
        self.pi2 = PI2(
            config.learner.h,
            config.learner.update,
            config.learner.time_weighting,
        )
        self.generator = torch.Generator().manual_seed(seed)
        self.rollout_index = 0
        # the incumbent greedy policy of each experiment (``LearnerConfig.elitist``)
        self.incumbent = self._greedy_plan()
        self.has_incumbent = torch.zeros(self.E, dtype=torch.bool)
        # the incumbent's greedy roll-out, recorded when it was accepted (None until then)
        self.incumbent_result: RolloutResult | None = None
        # roll-out index at which each experiment first stored a success (-1: not yet)
        self.found_at = torch.full((self.E,), -1, dtype=torch.long)
        # the factor of each experiment's next ``refine: shrink`` candidate
        self.refine_scale = torch.full((self.E,), config.learner.refine_shrink)
        self.history: list[CycleRecord] = []

    # ------------------------------------------------------------------ planning
    def sigma2(self, index: int | None = None) -> float:
        """Exploration variance of the next roll-out (N^2), averaged over the experiments."""
        return float(self.experiment_sigma2(index).mean())

    def experiment_sigma2(self, index: int | None = None) -> Tensor:
        """Exploration variance of each experiment's next roll-out (E,) N^2."""
        if self.cfg.learner.sigma2 == 0:
            return torch.zeros(self.E)
        i = self.rollout_index if index is None else index
        if self.cfg.learner.decay_from == "start":
            return torch.full((self.E,), float(self.noise.variance(i)))
        since = torch.where(self.found_at >= 0, i - self.found_at, 0).clamp_min(0)
        decayed = self.noise.variance(since).float()
        lc = self.cfg.learner
        if lc.grow == 1:
            return decayed
        if lc.restart == "widened":  # the width of the roll-out that first succeeded
            at = (self.found_at - 1).clamp_min(0).double()
            decayed = decayed * (lc.grow**at).clamp_max(lc.grow_max).float()
        widened = lc.sigma2 * min(lc.grow**i, lc.grow_max)
        return torch.where(self.found_at >= 0, decayed, torch.full_like(decayed, widened))

    def plan(self, greedy: bool = False) -> RolloutPlan:
        """The next roll-out's plan: current weights, fresh noise (unless greedy), phase tables."""
        E, D, M, T = self.E, self.D, self.M, self.T
        if self.cfg.learner.decay_from == "start":  # one variance for all: a scalar (as before)
            std: float | Tensor = math.sqrt(self.sigma2())
        else:
            std = self.experiment_sigma2().sqrt().view(E, 1, 1)
        wn = torch.zeros(E, D, M)
        tn = torch.zeros(E, D, T)
        if not greedy and self.cfg.learner.sigma2 > 0:
            if self.cfg.learner.noise == "weights":
                wn = std * torch.randn(E, D, M, generator=self.generator)
            else:
                tn = std * torch.randn(E, D, T, generator=self.generator)
            if D > 3:  # torques: their own scale, the same schedule
                ratio = math.sqrt(self.cfg.learner.sigma2_torque / self.cfg.learner.sigma2)
                wn[:, 3:] *= ratio
                tn[:, 3:] *= ratio
        alone = None
        if not greedy and not self.cfg.learner.refine_with_controller:
            alone = self.has_incumbent.clone()  # a policy that works refines on its own
        return dataclasses.replace(
            self._greedy_plan(), time_noise=tn, weight_noise=wn, greedy=greedy, policy_only=alone
        )

    def _greedy_plan(self) -> RolloutPlan:
        """The current weights with the sampler's phase tables, no noise (a fresh copy)."""
        E, D, M, T = self.E, self.D, self.M, self.T
        s = self.sampler
        return RolloutPlan(
            weights=self.weights.clone(),
            time_noise=torch.zeros(E, D, T),
            weight_noise=torch.zeros(E, D, M),
            nu_table=s.extras["distance"].clone(),
            s_table=s.extras["phase"].clone(),
            terminal_cost=self._phase_costs(),
            valid=s.valid.clone(),
            greedy=True,
        )

    def _phase_costs(self) -> Tensor:
        """The ``c_t`` (E, L) of eq. (22) for the plan: weights ``1 / c_t`` (1 where invalid)."""
        s = self.sampler
        if self.cfg.learner.phase_weights == "cost":
            return torch.where(s.valid, s.terminal_cost, torch.ones_like(s.terminal_cost))
        p = episodic_weights(s.total_cost, s.valid, self.cfg.learner.h)  # (E, L), max exp(0)
        p_max = p.amax(-1, keepdim=True).clamp_min(1e-30)
        return torch.where(s.valid, p_max / p.clamp_min(1e-30), torch.ones_like(p))

    def policy_plan(self) -> RolloutPlan:
        """The greedy plan of the policy each experiment would hand out now.

        Its incumbent (weights and the phase tables it succeeded with) where it has one
        (``elitist``), else the current weights with the current phase tables.
        """
        current = self._greedy_plan()
        if not self.cfg.learner.elitist:
            return current
        return _select_plan(self.has_incumbent, self.incumbent, current)

    # ------------------------------------------------------------------ costs
    def costs(self, r: RolloutResult) -> tuple[Tensor, Tensor]:
        """Step costs (E, T) and terminal costs (E,) of a result: (13) and the terminal cost,
        plus, for experiments that refine a working policy (``has_incumbent``), the force cost
        of an opening and the refining offset of a failure (``costs.force_weight``)."""
        step, terminal = self._base_costs(r)
        if self.cfg.costs.force_weight > 0:
            refining = self.has_incumbent
            step = step + torch.where(refining.unsqueeze(-1), self.force_costs(r), 0.0)
            failed = ~(r.success & (r.fault == FAULT_NONE))
            terminal = terminal + torch.where(refining & failed, self._refining_offset(), 0.0)
        return step, terminal

    def _wrench_cap(self) -> float:
        """|[F_max; M_max]| of the controller's caps (N, N m): what the costs scale by."""
        cc = self.cfg.controller
        return math.hypot(cc.max_force, cc.max_torque)

    def _refining_offset(self) -> float:
        return refining_failure_offset(
            self.cfg.costs, self.cfg.rollout.episode_length, self._wrench_cap()
        )

    def force_costs(self, r: RolloutResult) -> Tensor:
        """The force cost (E, T) of each opening of a result
        (:func:`torchdoor.costs.opening_force_costs`)."""
        return opening_force_costs(
            r.grip_wrench,
            r.success & (r.fault == FAULT_NONE),
            r.length,
            self.cfg.rollout.learn_dt,
            self.cfg.costs,
            self._wrench_cap(),
        )

    def failure_offset(self) -> float:
        """C_fail (:meth:`CostConfig.failure_offset`): every failure costs more."""
        return self.cfg.costs.failure_offset(
            self.cfg.rollout.episode_length,
            self.cfg.controller.v_d,
            self._wrench_cap(),
        )

    def _reprice(self, rows: Tensor) -> None:
        """Experiments ``rows`` (E,) bool start refining: their stored openings now pay their
        force cost and their stored failures the refining offset, so that the sampler's old and
        new entries are costed alike."""
        s = self.sampler
        fresh = rows.view(-1, 1) & s.valid  # (E, L)
        step = s.step_costs + s.extras["force_cost"]
        s.step_costs.copy_(torch.where(fresh.unsqueeze(-1), step, s.step_costs))
        failed = s.terminal_cost >= self.failure_offset()
        terminal = s.terminal_cost + torch.where(failed, self._refining_offset(), 0.0)
        s.terminal_cost.copy_(torch.where(fresh, terminal, s.terminal_cost))
        total = s.terminal_cost + s.step_costs.sum(-1)
        s.total_cost.copy_(torch.where(fresh, total, s.total_cost))

    def _base_costs(self, r: RolloutResult) -> tuple[Tensor, Tensor]:
        rc = self.cfg.rollout
        return rollout_costs(
            r.speed,
            r.policy_wrench,
            r.success,
            r.time_to_open,
            r.final_opening,
            r.fault,
            self.target,
            self.cfg.controller.v_d,
            rc.learn_dt,
            rc.episode_length,
            self.cfg.costs,
            self._wrench_cap(),
        )

    def effort(self, r: RolloutResult) -> dict[str, Tensor]:
        """The wrench figures of a result (:mod:`torchdoor.effort`), (E,) each: of the wrench
        that reached the mechanism (``grip_wrench``), and the peak of the commanded one."""
        dt = self.cfg.rollout.learn_dt
        out = wrench_figures(r.grip_wrench, r.tool_pos, r.length, dt)
        out["commanded_peak_force"] = wrench_figures(r.wrench, r.tool_pos, r.length, dt)[
            "peak_force"
        ]
        return out

    def encode(self, r: RolloutResult, plan: RolloutPlan) -> Tensor:
        """RBF weights (E, D, M) of the wrench applied in an exploration roll-out (19)."""
        y = r.wrench[:, :, : self.D].transpose(1, 2)  # (E, D, T)
        if self.cfg.learner.encode == "time":
            return self.basis.fit(self.s_fit, y, ridge=1e-6)
        w_explore = plan.weights + plan.weight_noise
        s = r.phase_mean  # (E, T)
        policy = self.basis.evaluate(w_explore, s)  # (E, D, T)
        return w_explore + self.basis.fit(s, y - policy, ridge=self.cfg.learner.ridge)

    def _phase_table(self, r: RolloutResult) -> Tensor:
        """Phase of a roll-out at the end of each learning interval, for (22)."""
        if self.cfg.learner.encode == "time":
            return self.s_end.expand(self.E, self.T)
        return r.phase

    # ------------------------------------------------------------------ learning
    def _stored_successes(self) -> Tensor:
        """Which sampler entries (E, L) hold a roll-out that opened the mechanism: a terminal
        cost below the failure offset of :meth:`CostConfig.failure_offset`."""
        return self.sampler.valid & (self.sampler.terminal_cost < self.failure_offset())

    def _elite_fallback(
        self, sim: Simulator, candidate: RolloutPlan, g: RolloutResult
    ) -> tuple[RolloutPlan, RolloutResult]:
        """``greedy_elite``: replay the cheapest successful stored roll-out where the greedy
        candidate failed and no incumbent exists; adopt it where it succeeds. Returns the
        candidate plan and greedy result of each experiment after the fallback."""
        ok = g.success & (g.fault == FAULT_NONE)
        success = self._stored_successes()
        need = ~ok & success.any(-1) & ~self.has_incumbent
        if not bool(need.any()):
            return candidate, g
        s = self.sampler
        cost = torch.where(success, s.total_cost, torch.full_like(s.total_cost, float("inf")))
        j = cost.argmin(-1)
        best = s.weights[torch.arange(self.E), j]  # (E, D, M)
        elite = dataclasses.replace(
            candidate, weights=torch.where(need.view(-1, 1, 1), best, candidate.weights)
        )
        if self.cfg.learner.elite_clock:
            elite = _on_own_clock(elite, need, s.extras["phase"][torch.arange(self.E), j], self.cfg)
        # only the experiments that need it are replayed: a roll-out is a pure function of its
        # plan, so every other row would repeat ``g`` exactly
        rows = torch.nonzero(need).flatten()
        ge = _scatter_result(g, rows, sim.run(elite.select(rows)))
        won = need & ge.success & (ge.fault == FAULT_NONE)
        self.weights = torch.where(won.view(-1, 1, 1), elite.weights, self.weights)
        return _select_plan(won, elite, candidate), _select_result(won, ge, g)

    def learn_from(self, r: RolloutResult, plan: RolloutPlan) -> CycleRecord:
        """Lines 15–20 of Algorithm 1 for an exploration result; advances the roll-out index."""
        step, terminal = self.costs(r)
        w_applied = self.encode(r, plan)
        ok = torch.isfinite(w_applied).all(-1).all(-1) & torch.isfinite(step).all(-1)
        self.sampler.add(
            torch.nan_to_num(w_applied),
            torch.nan_to_num(step, nan=1e6),
            torch.where(ok, terminal, torch.full_like(terminal, float("inf"))),
            extras={
                "distance": r.distance,
                "phase": self._phase_table(r),
                **({"force_cost": self.force_costs(r)} if self.cfg.costs.force_weight > 0 else {}),
            },
        )
        new = self.pi2.update(self.sampler, self.features)
        found = self._stored_successes().any(-1)
        self.found_at = torch.where(
            (self.found_at < 0) & found, self.rollout_index + 1, self.found_at
        )
        lc = self.cfg.learner
        if lc.prior_shrink > 0 or (self.D > 3 and lc.prior_shrink_torque > 0):
            shrink = [lc.prior_shrink] * 3 + [lc.prior_shrink_torque] * (self.D - 3)
            pull = torch.tensor([1.0 - x for x in shrink]).view(-1, 1)  # (D, 1)
            keep = torch.where(found.view(-1, 1, 1), 1.0, pull)  # (E, D, 1)
            new = new * keep
        has = self.sampler.valid.any(-1)
        self.weights = torch.where(has.view(-1, 1, 1), new, self.weights)
        rec = CycleRecord(
            index=self.rollout_index,
            sigma2=self.sigma2(),
            terminal_cost=terminal,
            total_cost=terminal + step.sum(-1),
            success=r.success.clone(),
            opening=r.final_opening.clone(),
            time_to_open=r.time_to_open.clone(),
            fault=r.fault.clone(),
            controller_fraction=r.controller.mean(-1),
            effort=self.effort(r),
        )
        self.rollout_index += 1
        self.history.append(rec)
        return rec

    def cycle(self, sim: Simulator) -> CycleRecord:
        """One full learning cycle: exploration roll-out, update, greedy roll-out on schedule."""
        plan = self.plan(greedy=False)
        explore = sim.run(plan)
        rec = self.learn_from(explore, plan)
        if self.rollout_index % self.cfg.learner.greedy_every == 0:
            candidate = self.plan(greedy=True)
            shrinking = torch.zeros(self.E, dtype=torch.bool)
            if self.cfg.learner.refine == "shrink" and bool(self.has_incumbent.any()):
                shrinking = self.has_incumbent.clone()
                candidate = _in_layout_of(
                    candidate, _select_plan(shrinking, self._shrunk_incumbent(), candidate)
                )
            g = sim.run(candidate)
            if self.cfg.learner.greedy_elite:
                candidate, g = self._elite_fallback(sim, candidate, g)
            if self.cfg.learner.elitist:
                slow = shrinking & (g.time_to_open > self._refine_time_limit())
                failed = shrinking & (~(g.success & (g.fault == FAULT_NONE)) | slow)
                g = self._accept_or_keep(sim, candidate, g, refuse=slow)
                # a factor too small for the opening: the next try goes half as far; one that
                # worked: the next goes twice as far (in log scale, down to 1/2 a try)
                f = self.refine_scale
                ahead = torch.where(shrinking, (f * f).clamp_min(0.5), f)
                self.refine_scale = torch.where(failed, f.sqrt(), ahead)
            step, terminal = self.costs(g)
            rec.greedy = {
                "success": g.success & (g.fault == FAULT_NONE),
                "terminal_cost": terminal,
                "total_cost": terminal + step.sum(-1),
                "opening": g.final_opening,
                "time_to_open": g.time_to_open,
                "fault": g.fault,
                **self.effort(g),
            }
        return rec

    def learn(
        self,
        sim: Simulator,
        rollouts: int | None = None,
        on_cycle: Sequence[Callable[[CycleRecord], Any]] = (),
    ) -> list[CycleRecord]:
        """The training loop: cycles until ``rollouts`` (default ``learner.rollouts``) roll-outs
        are done, calling every ``on_cycle`` hook (logging, checkpointing, progress, ...) after
        each complete cycle, in order. Returns the records of the cycles run here. An exception
        (Ctrl-C, a dead simulator) leaves the learner at the last complete cycle's hooks."""
        total = self.cfg.learner.rollouts if rollouts is None else rollouts
        done = []
        while self.rollout_index < total:
            rec = self.cycle(sim)
            for hook in on_cycle:
                hook(rec)
            done.append(rec)
        return done

    def _shrunk_incumbent(self) -> RolloutPlan:
        """The incumbent with its wrench profile scaled by ``refine_scale`` (``refine:
        shrink``): the same phase tables and clock, weights ``(E, D, M)`` times the factor."""
        scaled = self.incumbent.weights * self.refine_scale.view(-1, 1, 1)
        return dataclasses.replace(self.incumbent, weights=scaled)

    def _refine_time_limit(self) -> float:
        """s: the latest opening a shrunk candidate may make (``refine_max_time``)."""
        limit = self.cfg.learner.refine_max_time
        return limit if limit > 0 else float("inf")

    def _accept_or_keep(
        self,
        sim: Simulator,
        candidate: RolloutPlan,
        g: RolloutResult,
        refuse: Tensor | None = None,
    ) -> RolloutResult:
        """Elitist acceptance: a candidate whose greedy roll-out succeeded becomes the incumbent;
        where it failed and an incumbent exists, the update is undone and the incumbent's
        recorded greedy roll-out stands in for it. Returns the greedy result of the policy each
        experiment keeps. ``refuse`` (E,) bool: candidates not accepted whatever they did
        (where an incumbent exists: a shrunk one that opened too late)."""
        if self.incumbent_result is None and bool(self.has_incumbent.any()):
            # resumed from a checkpoint that did not record it: the roll-out is deterministic
            self.incumbent_result = sim.run(self.incumbent)
        ok = g.success & (g.fault == FAULT_NONE)
        if refuse is not None:
            ok = ok & ~(refuse & self.has_incumbent)
        if self.cfg.learner.refine_accept == "cheaper" and self.incumbent_result is not None:
            # refining: a policy that works is replaced only by one that costs no more
            step_c, term_c = self.costs(g)
            step_i, term_i = self.costs(self.incumbent_result)
            cheaper = term_c + step_c.sum(-1) <= term_i + step_i.sum(-1)
            ok = ok & (~self.has_incumbent | cheaper)
        reject = self.has_incumbent & ~ok
        self.incumbent = _select_plan(ok, candidate, self.incumbent)
        kept = g if self.incumbent_result is None else self.incumbent_result
        self.incumbent_result = _select_result(ok, g, kept)
        starts = ok & ~self.has_incumbent
        self.has_incumbent = self.has_incumbent | ok
        if self.cfg.costs.force_weight > 0 and bool(starts.any()):
            self._reprice(starts)
        if not bool(reject.any()):
            return g
        self.weights = torch.where(reject.view(-1, 1, 1), self.incumbent.weights, self.weights)
        return _select_result(reject, self.incumbent_result, g)

    # ------------------------------------------------------------------ results
    def greedy_success_matrix(self) -> tuple[list[int], Tensor]:
        """Indices (1-based roll-out counts) with a greedy evaluation, and successes (R_g, E)."""
        idx = [rec.index + 1 for rec in self.history if rec.greedy is not None]
        if not idx:
            return [], torch.zeros(0, self.E, dtype=torch.bool)
        mat = torch.stack([rec.greedy["success"] for rec in self.history if rec.greedy is not None])
        return idx, mat

    def rollouts_to_learn(self) -> list[int | None]:
        """Per experiment: the roll-out count after which every greedy evaluation succeeded."""
        idx, mat = self.greedy_success_matrix()
        return [learned_after(zip(idx, mat[:, e].tolist(), strict=True)) for e in range(self.E)]

    def state_dict(self) -> dict[str, Any]:
        return {
            "weights": self.weights.clone(),
            "sampler": self.sampler.state_dict(),
            "generator": self.generator.get_state(),
            "rollout_index": self.rollout_index,
            "history": [dataclasses.asdict(h) for h in self.history],
            "incumbent": dataclasses.asdict(self.incumbent),
            "has_incumbent": self.has_incumbent.clone(),
            "incumbent_result": (
                None if self.incumbent_result is None else dataclasses.asdict(self.incumbent_result)
            ),
            "found_at": self.found_at.clone(),
            "refine_scale": self.refine_scale.clone(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.weights = state["weights"].clone()
        self.sampler.load_state_dict(state["sampler"])
        self.generator.set_state(state["generator"])
        self.rollout_index = int(state["rollout_index"])
        self.history = [CycleRecord(**h) for h in state["history"]]
        if "incumbent" in state:
            self.incumbent = RolloutPlan(**state["incumbent"])
            self.has_incumbent = state["has_incumbent"].clone()
            self.found_at = state["found_at"].clone()
            if "refine_scale" in state:  # (a release before ``refine`` starts afresh)
                self.refine_scale = state["refine_scale"].clone()
            kept = state.get("incumbent_result")
            if kept is not None and set(kept) != set(RolloutResult.__dataclass_fields__):
                kept = None  # an older release's record: re-run (a roll-out is deterministic)
            self.incumbent_result = None if kept is None else RolloutResult(**kept)


def _select_plan(mask: Tensor, a: RolloutPlan, b: RolloutPlan) -> RolloutPlan:
    """Per world: plan ``a`` where ``mask`` (K,) is true, else ``b`` (greedy, no noise)."""

    def pick(x: Tensor, y: Tensor) -> Tensor:
        return torch.where(mask.view(-1, *([1] * (x.ndim - 1))), x, y)

    tensors = {f: pick(getattr(a, f), getattr(b, f)) for f in RolloutPlan.TENSOR_FIELDS}
    clock = None
    if a.clock is not None or b.clock is not None:
        none = torch.zeros(mask.shape[0], dtype=torch.bool)
        clock = torch.where(
            mask,
            none if a.clock is None else a.clock,
            none if b.clock is None else b.clock,
        )
    return RolloutPlan(**tensors, greedy=True, clock=clock)


def _in_layout_of(template: RolloutPlan, plan: RolloutPlan) -> RolloutPlan:
    """``plan``'s values in the memory layout (strides) of ``template``'s tensors.

    CPU batched matrix products round differently for differently strided operands, so a
    world's roll-out depends on the layout of the whole batch's weights, not only on its own
    row: a plan assembled in another way than the default path's would shift every other
    experiment's roll-outs in the last bits.
    """
    out = {}
    for f in RolloutPlan.TENSOR_FIELDS:
        x = getattr(template, f).clone()  # clone keeps the strides of a dense tensor
        out[f] = x.copy_(getattr(plan, f))
    return dataclasses.replace(plan, **out)


def _on_own_clock(plan: RolloutPlan, rows: Tensor, phase: Tensor, config: Config) -> RolloutPlan:
    """``plan`` with the worlds ``rows`` (K,) bool replayed on their elite's own clock.

    ``phase`` (K, T) is the phase each elite roll-out had at the end of each learning interval.
    Those worlds get one valid table, that phase against the distance time alone credits
    (``time_speed * t``), and ``clock`` set, so their phase follows the elite's in time
    whatever the replay's tool does (:meth:`Agent.phase`).
    """
    T = phase.shape[-1]
    t_end = (torch.arange(T) + 1.0) * config.rollout.learn_dt
    nu = torch.zeros_like(plan.nu_table)
    nu[:, 0] = config.policy.time_speed * t_end
    s_table = torch.zeros_like(plan.s_table)
    s_table[:, 0] = phase
    first = torch.zeros_like(plan.valid)
    first[:, 0] = True
    r2, r3 = rows.view(-1, 1), rows.view(-1, 1, 1)
    return dataclasses.replace(
        plan,
        nu_table=torch.where(r3, nu, plan.nu_table),
        s_table=torch.where(r3, s_table, plan.s_table),
        valid=torch.where(r2, first, plan.valid),
        terminal_cost=torch.where(r2, torch.ones_like(plan.terminal_cost), plan.terminal_cost),
        clock=rows.clone() if plan.clock is None else plan.clock | rows,
    )


def _scatter_result(base: RolloutResult, rows: Tensor, part: RolloutResult) -> RolloutResult:
    """``base`` (E worlds) with its ``rows`` (n,) replaced by ``part`` (n worlds)."""
    out = {}
    for f in RolloutResult.__dataclass_fields__:
        x = getattr(base, f).clone()
        x[rows] = getattr(part, f)
        out[f] = x
    return RolloutResult(**out)


def _select_result(mask: Tensor, a: RolloutResult, b: RolloutResult) -> RolloutResult:
    """Per world: result ``a`` where ``mask`` (K,) is true, else ``b``."""
    return RolloutResult(
        **{
            f: torch.where(
                mask.view(-1, *([1] * (getattr(a, f).ndim - 1))), getattr(a, f), getattr(b, f)
            )
            for f in RolloutResult.__dataclass_fields__
        }
    )


DEFAULT_CONFIG = CONFIGS_DIR / "learn.yaml"
"""The shipped learner settings, one set for every task (``configs/learn.yaml``)."""


def is_run_file(data: Any) -> bool:
    """Whether a YAML mapping is a run folder's ``config.yaml`` (the run's task, experiments,
    seed and workers beside its full ``config``) rather than a settings file."""
    return isinstance(data, dict) and isinstance(data.get("config"), dict) and "seed" in data


MOVED_TO_ROBOT = {
    ("rollout", "joint_damping"): ("joint_damping", (2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.04)),
    ("rollout", "torque_joint_damping"): ("torque_joint_damping", (2, 2, 1, 1, 0.5, 0.3, 0.5)),
    ("rollout", "speed_guard_damping"): ("speed_guard_damping", (10, 10, 5, 5, 2.5, 1.5, 2.0)),
    ("physics", "wrist_armature"): ("armature", 0.005),
    ("physics", "wrist_armature_everywhere"): ("armature", True),
}
"""Settings that were the LWR4's inside the learner's file before robot files, with the value
the LWR4's robot file now holds: a run folder of that release resumes where it holds these."""


def config_from_mapping(data: dict[str, Any], source: str | Path) -> Config:
    """:class:`Config` from a parsed mapping; a settings key that moved to the robot files is
    dropped where it holds the LWR4's value (a run of an earlier release) and refused with
    where it went otherwise."""
    for (section, key), (robot_key, lwr4) in MOVED_TO_ROBOT.items():
        part = data.get(section)
        if not isinstance(part, dict) or key not in part:
            continue
        value = part[key]
        value = tuple(value) if isinstance(value, list) else value
        if value != lwr4:
            raise ConfigError(
                f"moved to the robot files: set '{robot_key}' in a robot YAML "
                "(configs/robots/*.yaml, docs/robot_schema.md) and pass it with --robot",
                source=source,
                key=f"{section}.{key}",
            )
        del part[key]
    return from_mapping(Config, data, source=source)


def load_config(
    path: str | Path | None = DEFAULT_CONFIG, overrides: list[str] | None = None
) -> Config:
    """Learner configuration from a YAML file plus ``key=value`` overrides.

    The file is a settings file like ``configs/learn.yaml``, or a run folder's ``config.yaml``
    (its ``config`` section is the full configuration the run used), so a run can be repeated
    with ``--config RUN/config.yaml``.
    """
    data: dict[str, Any] = load_yaml(path) if path is not None else {}
    if is_run_file(data):
        data = data["config"]
    source = str(path) if path is not None else "<defaults>"
    if overrides:
        apply_overrides(data, overrides)
        source += " + --set"
    return config_from_mapping(data, source)
