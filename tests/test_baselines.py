"""Tiny-budget smoke runs of every baseline (seconds each) and the table helpers."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from baselines_methods import (
    SeedResult,
    format_table,
    median_iqr,
    quantile,
    run_cmaes,
    run_learner,
    run_sb3,
    summarize,
)

from torchdoor.interface import RolloutConfig
from torchdoor.stats import learned_after
from torchdoor.training.settings import Config

SHORT = Config(rollout=RolloutConfig(episode_length=1.0))  # 1 s roll-outs: 20 outer steps


def test_learned_after_and_quantiles() -> None:
    assert learned_after([(1, False), (2, True), (3, True)]) == 2
    assert learned_after([(1, True), (2, False)]) is None
    assert learned_after([]) is None
    assert quantile([1, 2, 3], 0.5) == 2
    assert math.isinf(quantile([1, math.inf, math.inf], 0.5))
    med, text = median_iqr([1, None, 3], budget=20)
    assert med == 3 and text == "3 [2, >20]"


def test_summarize_and_table() -> None:
    rs = [
        SeedResult("torchdoor", "door", s, 20, True, 1, 2, 1.0, evaluations=[(2, True)])
        for s in range(3)
    ]
    rs += [SeedResult("cmaes", "door", s, 196, False, 30, None, 2.0, eval_every=14) for s in (0, 1)]
    rows = summarize(rs)
    assert rows[0]["ratio"] == "1.00x"
    assert rows[1]["ratio"] == ">98.0x" and rows[1]["success_rate"] == 0
    table = format_table(rows)
    assert table.count("\n") == 3 and "| door | cmaes |" in table


@pytest.mark.parametrize("method", ["torchdoor", "pi2_no_controller", "controller_only"])
def test_learner_baselines_smoke(method: str) -> None:
    r = run_learner("door", seed=0, budget=2, method=method, config=SHORT)
    assert r.method == method and r.budget == 2 and len(r.evaluations) == 2
    if method == "controller_only":
        # zero weights, no noise: nothing pushes, so the controller never engages
        assert r.first_success is None and r.learned is None


def test_cmaes_smoke() -> None:
    pytest.importorskip("cma")
    r = run_cmaes("door", seed=0, budget=8, popsize=4, config=SHORT)
    assert r.budget == 8 and r.eval_every == 4 and len(r.evaluations) == 2
    assert r.learned is None or r.learned in (4, 8)


@pytest.mark.parametrize("algo", ["sac", "ppo"])
def test_sb3_smoke(algo: str) -> None:
    pytest.importorskip("gymnasium")
    pytest.importorskip("stable_baselines3")
    kwargs = {"learning_starts": 10} if algo == "sac" else {"n_steps": 40, "batch_size": 20}
    r = run_sb3(algo, "door", seed=0, budget=3, eval_every=2, config=SHORT, model_kwargs=kwargs)
    assert r.method == algo and [e[0] for e in r.evaluations] == [2, 3]
    assert "3 episodes" in r.notes
