"""Elitist acceptance (``learner.elitist``): a policy that works is never lost to an update.

A scripted simulator stands in for PyBullet: a greedy roll-out succeeds exactly when the plan's
weights lie in a chosen set, and exploration roll-outs return fixed costs, so every decision of
the learner can be checked by hand.
"""

from __future__ import annotations

import pytest
import torch
from rollout_results import synthetic_result

from torchdoor.interface import RolloutResult
from torchdoor.rollout.agent import RolloutPlan
from torchdoor.training.algorithm import Learner
from torchdoor.training.settings import load_config


def _result(plan: RolloutPlan, success: torch.Tensor, T: int) -> RolloutResult:
    return synthetic_result(success, T)


class ScriptedSim:
    """Greedy succeeds for any weights (``only=None``; for none with ``greedy_default=False``)
    or only for a row of ``only`` (E, D, M) exactly (a plan may hold fewer rows than E: a
    replay of some experiments); exploration never succeeds (see :meth:`explore`)."""

    def __init__(self, T: int, greedy_default: bool = True) -> None:
        self.T = T
        self.greedy_default = greedy_default
        self.only: torch.Tensor | None = None
        self.greedy_plans: list[RolloutPlan] = []

    def explore(self, plan: RolloutPlan) -> torch.Tensor:
        return torch.zeros(plan.n_worlds, dtype=torch.bool)

    def run(self, plan: RolloutPlan) -> RolloutResult:
        if plan.greedy:
            self.greedy_plans.append(plan)
            ok = torch.full((plan.n_worlds,), self.greedy_default)
            if self.only is not None:
                ok = (plan.weights[:, None] == self.only[None]).flatten(2).all(2).any(1)
            return _result(plan, ok, self.T)
        return _result(plan, self.explore(plan), self.T)


def _learner(elitist: bool) -> Learner:
    # the PI² update as a working policy's candidate (refine: pi2): what elitism guards
    elite = f"learner.elitist={str(elitist).lower()}"
    cfg = load_config(overrides=[elite, "learner.sigma2=50", "learner.refine=pi2"])
    return Learner(cfg, 0.3, n_experiments=3, seed=0)


def test_an_update_that_breaks_a_working_policy_is_undone() -> None:
    learner = _learner(elitist=True)
    T = learner.T
    sim = ScriptedSim(T)  # everything succeeds: the first policy is the incumbent
    learner.cycle(sim)
    assert learner.has_incumbent.all()
    kept = learner.weights.clone()
    kept_plan = learner.policy_plan()
    sim.only = kept  # from now on only the incumbent succeeds: every update "breaks" it
    for _ in range(3):
        sim.greedy_plans.clear()
        rec = learner.cycle(sim)
        # the candidate was evaluated and failed where it moved; the incumbent's recorded
        # greedy roll-out stands in for it (no second roll-out)
        assert len(sim.greedy_plans) == 1
        assert not torch.equal(sim.greedy_plans[0].weights, kept)
        assert torch.equal(learner.weights, kept)
        assert rec.greedy["success"].all()
    assert learner.rollouts_to_learn() == [1, 1, 1]
    for field in ("weights", "nu_table", "s_table", "terminal_cost", "valid"):
        assert torch.equal(getattr(learner.policy_plan(), field), getattr(kept_plan, field))


def test_a_working_update_replaces_the_incumbent() -> None:
    learner = _learner(elitist=True)
    sim = ScriptedSim(learner.T)
    learner.cycle(sim)
    first = learner.weights.clone()
    rec = learner.cycle(sim)  # the update works too: it becomes the incumbent, nothing reruns
    assert rec.greedy["success"].all()
    assert not torch.equal(learner.weights, first)
    assert torch.equal(learner.policy_plan().weights, learner.weights)


def test_without_elitism_an_update_can_lose_the_policy() -> None:
    learner = _learner(elitist=False)
    sim = ScriptedSim(learner.T)
    learner.cycle(sim)
    sim.only = learner.weights.clone()
    sim.greedy_plans.clear()
    rec = learner.cycle(sim)
    assert len(sim.greedy_plans) == 1  # no second evaluation
    assert not rec.greedy["success"].any()  # the update moved every policy: all lost
    assert learner.rollouts_to_learn() == [None, None, None]


def test_incumbent_survives_a_checkpoint() -> None:
    a = _learner(elitist=True)
    sim = ScriptedSim(a.T)
    a.cycle(sim)
    b = _learner(elitist=True)
    b.load_state_dict(a.state_dict())
    assert torch.equal(b.has_incumbent, a.has_incumbent)
    assert torch.equal(b.policy_plan().weights, a.policy_plan().weights)


def test_the_recorded_incumbent_result_survives_a_checkpoint() -> None:
    """A resumed learner keeps the incumbent's greedy result; one resumed from a checkpoint
    without it runs the incumbent once, then reuses that result."""
    a = _learner(elitist=True)
    sim = ScriptedSim(a.T)
    a.cycle(sim)
    b = _learner(elitist=True)
    b.load_state_dict(a.state_dict())
    assert a.incumbent_result is not None and b.incumbent_result is not None
    assert torch.equal(b.incumbent_result.success, a.incumbent_result.success)
    old = a.state_dict()
    del old["incumbent_result"]
    c = _learner(elitist=True)
    c.load_state_dict(old)
    sim.only = c.weights.clone()  # only the incumbent succeeds from now on
    for expected in (2, 1):  # the first cycle also re-runs the incumbent, the next one not
        sim.greedy_plans.clear()
        rec = c.cycle(sim)
        assert rec.greedy["success"].all()
        assert len(sim.greedy_plans) == expected


def test_noise_decays_from_each_experiments_first_success() -> None:
    """``decay_from: found``: sigma^2 stays at its initial value until an experiment stores a
    success, then decays by ``decay`` per roll-out from there; ``start`` decays for all alike."""
    cfg = load_config(
        overrides=["learner.decay_from=found", "learner.sigma2=50", "learner.grow=1.0"]
    )
    learner = Learner(cfg, 0.3, n_experiments=2, seed=0)
    sim = ScriptedSim(learner.T)
    for _ in range(3):
        learner.cycle(sim)  # nothing opens: no decay
    assert learner.experiment_sigma2().tolist() == [50.0, 50.0]

    class OneOpens(ScriptedSim):
        def run(self, plan: RolloutPlan) -> RolloutResult:
            out = super().run(plan)
            if not plan.greedy:
                out.success = torch.tensor([True, False])
            return out

    learner.cycle(OneOpens(learner.T))  # roll-out 4: experiment 0 opens it
    assert learner.found_at.tolist() == [4, -1]
    assert learner.experiment_sigma2().tolist() == [50.0, 50.0]  # roll-out 5 explores afresh
    learner.cycle(sim)
    learner.cycle(sim)
    sig = learner.experiment_sigma2()
    assert sig[0].item() == pytest.approx(50.0 * 0.97**2)
    assert sig[1].item() == 50.0
    plain = Learner(load_config(overrides=["learner.decay_from=start"]), 0.3, 2, seed=0)
    plain.rollout_index = 6
    assert plain.experiment_sigma2().tolist() == pytest.approx([50.0 * 0.97**6] * 2)


class EliteSim(ScriptedSim):
    """Exploration succeeds only for experiment 0 and only in the first cycle; greedy succeeds
    only for weights equal to ``only`` (per experiment)."""

    def __init__(self, T: int) -> None:
        super().__init__(T, greedy_default=False)
        self.explorations = 0

    def explore(self, plan: RolloutPlan) -> torch.Tensor:
        self.explorations += 1
        ok = torch.zeros(plan.n_worlds, dtype=torch.bool)
        ok[0] = self.explorations == 1
        return ok


def _stored_success_weights(learner: Learner) -> torch.Tensor:
    s = learner.sampler
    slot = int(torch.nonzero(s.valid[0] & (s.terminal_cost[0] < 100)).flatten()[0])
    return s.weights[0, slot].clone()


@pytest.mark.parametrize("elite", [True, False])
def test_a_successful_exploration_is_replayed_when_the_update_fails(elite: bool) -> None:
    """``greedy_elite``: the PI² candidate fails; the stored successful roll-out, replayed
    greedily, succeeds and becomes the policy (only where nothing works yet)."""
    cfg = load_config(overrides=[f"learner.greedy_elite={str(elite).lower()}"])
    learner = Learner(cfg, 0.3, n_experiments=3, seed=0)
    sim = EliteSim(learner.T)
    learner.cycle(sim)  # exp 0's exploration succeeded; greedy succeeds for nothing yet
    stored = _stored_success_weights(learner)
    assert len(sim.greedy_plans) == (2 if elite else 1)
    if elite:  # the second greedy roll-out replayed the stored success, for experiment 0 only
        assert sim.greedy_plans[1].n_worlds == 1
        assert torch.equal(sim.greedy_plans[1].weights[0], stored)
    assert not learner.has_incumbent.any()
    only = torch.full_like(learner.weights, float("nan"))
    only[0] = stored  # from now on, exactly the stored roll-out's wrench opens it
    sim.only = only
    sim.greedy_plans.clear()
    rec = learner.cycle(sim)
    assert not torch.equal(sim.greedy_plans[0].weights[0], stored)  # PI² moved away from it
    assert bool(rec.greedy["success"][0]) is elite
    assert not rec.greedy["success"][1:].any()
    if elite:
        assert torch.equal(learner.weights[0], stored)
        assert learner.has_incumbent.tolist() == [True, False, False]
        assert torch.equal(learner.policy_plan().weights[0], stored)
    else:
        assert len(sim.greedy_plans) == 1 and not learner.has_incumbent.any()


def test_the_elite_is_replayed_on_its_own_clock() -> None:
    """``elite_clock``: the replay of the stored success carries one table, that roll-out's
    phase against time-only distance, with ``clock`` set; the adopted elite keeps its clock as
    the policy, through a checkpoint."""
    cfg = load_config(overrides=["learner.elite_clock=true"])
    learner = Learner(cfg, 0.3, n_experiments=3, seed=0)
    sim = EliteSim(learner.T)
    learner.cycle(sim)
    replay = sim.greedy_plans[1]  # experiment 0 only
    s = learner.sampler
    slot = int(torch.nonzero(s.valid[0] & (s.terminal_cost[0] < 100)).flatten()[0])
    assert replay.clock is not None and replay.clock.tolist() == [True]
    assert replay.valid[0].tolist() == [True] + [False] * (replay.valid.shape[1] - 1)
    t_end = (torch.arange(learner.T) + 1.0) * cfg.rollout.learn_dt
    torch.testing.assert_close(replay.nu_table[0, 0], cfg.policy.time_speed * t_end)
    torch.testing.assert_close(replay.s_table[0, 0], s.extras["phase"][0, slot])
    assert sim.greedy_plans[0].clock is None  # the PI² candidate reads (22) as before
    only = torch.full_like(learner.weights, float("nan"))
    only[0] = _stored_success_weights(learner)
    sim.only = only
    learner.cycle(sim)
    assert learner.has_incumbent.tolist() == [True, False, False]
    assert learner.policy_plan().clock.tolist() == [True, False, False]
    restored = Learner(cfg, 0.3, n_experiments=3, seed=0)
    restored.load_state_dict(learner.state_dict())
    assert restored.policy_plan().clock.tolist() == [True, False, False]
