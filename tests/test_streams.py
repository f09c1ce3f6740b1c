"""``learner.streams: per_experiment``: experiment e of seed s is the same experiment whatever
runs beside it (its own noise generator, seeded by (s, e)); ``shared`` keeps one generator."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from torchdoor.apps.learn import main


def _run(folder: Path, experiments: int, streams: str) -> tuple[dict, list]:
    code = main(["--experiments", str(experiments), "--rollouts", "2", "--workers", "0",
                 "--seed", "4", "--logdir", str(folder), "--no-progress",
                 "--set", f"learner.streams={streams}"])  # fmt: skip
    assert code == 0
    policy = torch.load(folder / "policy.pt", weights_only=True)
    history = torch.load(folder / "checkpoint.pt", weights_only=True)["learner"]["history"]
    return policy, history


@pytest.mark.slow
def test_an_experiment_is_the_same_alone_and_among_others(tmp_path: Path) -> None:
    alone, h1 = _run(tmp_path / "alone", 1, "per_experiment")
    among, h4 = _run(tmp_path / "among", 8, "per_experiment")  # the main job's 8
    assert torch.equal(alone["weights"][0], among["weights"][0])
    assert [h["terminal_cost"][0].item() for h in h1] == [h["terminal_cost"][0].item() for h in h4]
    assert alone["rollouts_to_learn"][0] == among["rollouts_to_learn"][0]
    # the other experiments draw their own noise: not a copy of experiment 0's
    assert not torch.equal(among["weights"][0], among["weights"][1])


def test_each_experiment_has_its_own_stream() -> None:
    from torchdoor.training.algorithm import Learner, experiment_seed
    from torchdoor.training.settings import Config, LearnerConfig

    cfg = Config(learner=LearnerConfig(streams="per_experiment"))
    three, one = Learner(cfg, 0.3, 3, seed=7).plan(), Learner(cfg, 0.3, 1, seed=7).plan()
    assert torch.equal(three.weight_noise[0], one.weight_noise[0])
    assert not torch.equal(three.weight_noise[0], three.weight_noise[1])
    assert len({experiment_seed(s, e) for s in range(5) for e in range(20)}) == 100
    # one shared stream: experiment 0's draws depend on how many experiments draw beside it
    shared = Config(learner=LearnerConfig(streams="shared"))
    a, b = Learner(shared, 0.3, 3, seed=7).plan(), Learner(shared, 0.3, 1, seed=7).plan()
    assert not torch.equal(a.weight_noise[0], b.weight_noise[0])
