"""Algorithm 1 for E independent experiments at once: the learning half (lines 15–20).

:class:`Learner` holds the batched state of every experiment — RBF weights (E, D, M), the importance
sampler, the random-number generator — and runs learning cycles: build a
:class:`~torchdoor.rollout.agent.RolloutPlan` with fresh exploration noise, let a simulator run it,
cost the result, encode the applied wrenches as RBF weights (19), keep the best roll-outs, update
the weights with PI² (14), decay the noise, and (on schedule) run a greedy roll-out.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import torch
from torch import Tensor

from torchdoor.costs import (
    opening_force_costs,
    refining_failure_offset,
    rollout_costs,
)
from torchdoor.effort import wrench_figures
from torchdoor.interface import (
    FAULT_NONE,
    RolloutPlan,
    RolloutResult,
)
from torchdoor.pi2 import PI2, ImportanceSampler, NoiseSchedule, episodic_weights
from torchdoor.stats import learned_after
from torchdoor.training.settings import Config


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
    mechanism_opening: Tensor | None = None
    """The mechanism's own largest opening in the exploration roll-out (E,) (its joint, NaN
    where unknown; the greedy roll-out's is ``greedy["mechanism_opening"]``): what the arm-only
    progress (``rollout.progress: arm``) is measured against."""


def experiment_seed(seed: int, experiment: int, stream: int = 0) -> int:
    """The seed of experiment ``experiment``'s own noise stream in a run of ``seed``
    (``learner.streams: per_experiment``): numpy's SeedSequence of the pair, so streams of
    neighbouring seeds and experiments are unrelated. ``stream`` > 0: another stream of the
    same experiment (1: its library picks), unrelated to its noise."""
    import numpy as np

    key = [seed, experiment] if stream == 0 else [seed, experiment, stream]
    return int(np.random.SeedSequence(key).generate_state(1, dtype=np.uint64)[0])


class Learner:
    """E independent experiments of Algorithm 1, batched.

    Args:
        config: run configuration.
        target: the task's success opening phi_d (rad or m).
        n_experiments: E.
        n_dims: D, 3 (forces) or 6 (forces and torques).
        seed: seed of the learner's generator (all exploration noise comes from it).
        prior: library entries (L, D, M), base frame, N (and N m), in the order they are tried
            (:func:`torchdoor.training.library.prior_weights`): exploration roll-out
            k < ``library_tries`` of an experiment that has opened nothing plays entry k
            instead of a noisy sample.
            ``None``: the paper's method, from zero.
    """

    def __init__(
        self,
        config: Config,
        target: float,
        n_experiments: int,
        n_dims: int = 3,
        seed: int = 0,
        prior: Tensor | None = None,
    ) -> None:
        self.cfg = config
        # library entries (L, D, M) base frame, in the order they are tried (torchdoor.library)
        self.prior = prior
        self.prior_names: list[str] = []  # the entries' names, set by whoever loaded them
        # (L,) how many of the library's own mechanisms each entry opened (``library_pick``)
        self.prior_scores: Tensor | None = None
        self.seed = seed
        self.library_tried = torch.zeros(
            n_experiments, 0 if prior is None else len(prior), dtype=torch.bool
        )
        self.library_generators: list[torch.Generator] = []
        self._library_pick = torch.full((n_experiments,), -1, dtype=torch.long)
        # per experiment: the entry whose roll-out first opened the mechanism (-1: none)
        self.library_source = torch.full((n_experiments,), -1, dtype=torch.long)
        self._library_rows: Tensor | None = None  # rows of the current plan playing an entry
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
        # ``streams: per_experiment``: one generator per experiment, seeded by (seed, e)
        self.generators = (
            [torch.Generator().manual_seed(experiment_seed(seed, e)) for e in range(self.E)]
            if config.learner.streams == "per_experiment"
            else []
        )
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
            shape = (D, M) if self.cfg.learner.noise == "weights" else (D, T)
            if self.generators:  # each experiment its own stream
                draw = torch.stack([torch.randn(*shape, generator=g) for g in self.generators])
            else:
                draw = torch.randn(E, *shape, generator=self.generator)
            if self.cfg.learner.noise == "weights":
                wn = std * draw
            else:
                tn = std * draw
            if D > 3:  # torques: their own scale, the same schedule
                ratio = math.sqrt(self.cfg.learner.sigma2_torque / self.cfg.learner.sigma2)
                wn[:, 3:] *= ratio
                tn[:, 3:] *= ratio
        self._library_rows = None
        if not greedy and self._library_entry() is not None:
            # an experiment that has opened nothing plays a library entry: its noise is the
            # offset from its weights to the entry, so the sample is the entry itself
            # (``library_noise``: the entry plus the exploration noise drawn for this roll-out)
            rows = self.found_at < 0
            picks = self._library_picks()
            entry = self.prior[picks]  # type: ignore[index]  # (E, D, M)
            self._library_pick = torch.where(rows, picks, -1)
            if self.cfg.learner.library_noise:
                wn = torch.where(rows.view(-1, 1, 1), entry - self.weights + wn, wn)
            else:
                wn = torch.where(rows.view(-1, 1, 1), entry - self.weights, wn)
                tn = torch.where(rows.view(-1, 1, 1), torch.zeros_like(tn), tn)
            self._library_rows = rows
        alone = None
        if not greedy and not self.cfg.learner.refine_with_controller:
            alone = self.has_incumbent.clone()  # a policy that works refines on its own
        return dataclasses.replace(
            self._greedy_plan(), time_noise=tn, weight_noise=wn, greedy=greedy, policy_only=alone
        )

    def _library_entry(self) -> int | None:
        """The index of the next exploration roll-out among the library tries, or None."""
        if self.prior is None:
            return None
        k = self.rollout_index
        return k if k < min(self.cfg.learner.library_tries, len(self.prior)) else None

    def _library_picks(self) -> Tensor:
        """The entry (E,) each experiment plays in this library try: the k-th in rank order
        (``library_pick: first``), or drawn from the entries it has not tried, with
        probabilities proportional to ``prior_scores + 1`` (``sample``), each experiment
        from a generator of its own (seeded by (seed, e), apart from its noise stream)."""
        k = self._library_entry()
        assert k is not None and self.prior is not None
        if self.cfg.learner.library_pick == "first":
            return torch.full((self.E,), k, dtype=torch.long)
        L = len(self.prior)
        scores = self.prior_scores if self.prior_scores is not None else torch.zeros(L)
        p = (scores.double() + 1.0).expand(self.E, L).clone()
        p[self.library_tried] = 0.0
        picks = [int(torch.multinomial(p[e], 1, generator=g)) for e, g in
                 enumerate(self._library_generators())]  # fmt: skip
        return torch.tensor(picks, dtype=torch.long)

    def _library_generators(self) -> list[torch.Generator]:
        if not self.library_generators:
            self.library_generators = [
                torch.Generator().manual_seed(experiment_seed(self.seed, e, stream=1))
                for e in range(self.E)
            ]
        return self.library_generators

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
        offer = None  # every experiment offers its roll-out, but failed library tries (discard)
        if self._library_rows is not None and self.cfg.learner.library_failed == "discard":
            opened = r.success & (r.fault == FAULT_NONE)
            offer = ~(self._library_rows & ~opened)
        self.sampler.add(
            torch.nan_to_num(w_applied),
            torch.nan_to_num(step, nan=1e6),
            torch.where(ok, terminal, torch.full_like(terminal, float("inf"))),
            extras={
                "distance": r.distance,
                "phase": self._phase_table(r),
                **({"force_cost": self.force_costs(r)} if self.cfg.costs.force_weight > 0 else {}),
            },
            mask=offer,
        )
        new = self.pi2.update(self.sampler, self.features)
        found = self._stored_successes().any(-1)
        if self._library_rows is not None:  # first opened by a library entry's roll-out
            now = self._library_rows & (self.found_at < 0) & found
            self.library_source = torch.where(now, self._library_pick, self.library_source)
            played = self._library_pick >= 0
            self.library_tried[played, self._library_pick[played]] = True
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
            mechanism_opening=r.max_mechanism_opening.clone(),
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
                "mechanism_opening": g.max_mechanism_opening,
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
        """The learner's state as plain containers of tensors (``torch.save`` it at once: the
        history's tensors are shared, not copied, so that a checkpoint per cycle costs no
        copy of a history that grows every cycle)."""
        return {
            "weights": self.weights.clone(),
            "sampler": self.sampler.state_dict(),
            "generator": self.generator.get_state(),
            "generators": [g.get_state() for g in self.generators],
            "rollout_index": self.rollout_index,
            "history": [_fields(h) for h in self.history],
            "incumbent": _fields(self.incumbent),
            "has_incumbent": self.has_incumbent.clone(),
            "incumbent_result": (
                None if self.incumbent_result is None else _fields(self.incumbent_result)
            ),
            "found_at": self.found_at.clone(),
            "refine_scale": self.refine_scale.clone(),
            "library_source": self.library_source.clone(),
            "library_tried": self.library_tried.clone(),
            "library_generators": [g.get_state() for g in self.library_generators],
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.weights = state["weights"].clone()
        self.sampler.load_state_dict(state["sampler"])
        self.generator.set_state(state["generator"])
        for g, s in zip(self.generators, state.get("generators", []), strict=False):
            g.set_state(s)
        self.rollout_index = int(state["rollout_index"])
        self.history = [CycleRecord(**h) for h in state["history"]]
        if "incumbent" in state:
            self.incumbent = RolloutPlan(**state["incumbent"])
            self.has_incumbent = state["has_incumbent"].clone()
            self.found_at = state["found_at"].clone()
            if "refine_scale" in state:  # (a release before ``refine`` starts afresh)
                self.refine_scale = state["refine_scale"].clone()
            if "library_source" in state:
                self.library_source = state["library_source"].clone()
            if "library_tried" in state:
                self.library_tried = state["library_tried"].clone()
                saved = state.get("library_generators", [])
                if saved:
                    for g, st in zip(self._library_generators(), saved, strict=True):
                        g.set_state(st)
            kept = state.get("incumbent_result")
            if kept is not None and set(kept) != set(RolloutResult.__dataclass_fields__):
                kept = None  # an older release's record: re-run (a roll-out is deterministic)
            self.incumbent_result = None if kept is None else RolloutResult(**kept)


def _fields(record: Any) -> dict[str, Any]:
    """A dataclass of tensors (and dicts of them) as a dict of its fields, the tensors shared
    (``dataclasses.asdict`` would deep-copy every one)."""
    return {f.name: getattr(record, f.name) for f in dataclasses.fields(record)}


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
