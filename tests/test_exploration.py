"""The exploration variance schedule: widening while nothing was found, decay after (issue 9)."""

from __future__ import annotations

import math

import pytest
import torch

from torchdoor.config import ConfigError
from torchdoor.learner import Learner, load_config


def _learner(*overrides: str, E: int = 3) -> Learner:
    return Learner(load_config(overrides=list(overrides)), target=0.3, n_experiments=E, seed=0)


def test_variance_widens_until_found_then_restarts_and_decays() -> None:
    lr = _learner(
        "learner.sigma2=50", "learner.grow=1.15", "learner.grow_max=4", "learner.decay=0.97"
    )
    lr.found_at = torch.tensor([-1, 3, -1])  # experiment 1 stored its first success at roll-out 3
    for i in range(25):
        lr.rollout_index = i
        got = lr.experiment_sigma2()
        widened = 50 * min(1.15**i, 4.0)
        decayed = 50 * 0.97 ** max(i - 3, 0)
        assert got[0].item() == pytest.approx(widened, rel=1e-6)
        assert got[2].item() == pytest.approx(widened, rel=1e-6)
        assert got[1].item() == pytest.approx(decayed, rel=1e-6)
    assert lr.experiment_sigma2()[0].item() == pytest.approx(200.0)  # capped at 4 sigma2


def test_growth_off_is_the_previous_schedule() -> None:
    lr = _learner("learner.grow=1.0")
    lr.found_at = torch.tensor([-1, 2, -1])
    lr.rollout_index = 10
    assert torch.allclose(
        lr.experiment_sigma2(), torch.tensor([50.0, 50 * 0.97**8, 50.0]), rtol=1e-6
    )


def test_plan_noise_has_the_experiments_own_scale() -> None:
    """The drawn weight noise of each experiment has the standard deviation of its variance."""
    lr = _learner("learner.grow=1.15", "policy.n_kernels=400", E=2)
    lr.found_at = torch.tensor([-1, 0])
    lr.rollout_index = 9  # experiment 0: 50 * 1.15**9 = 175.9; experiment 1: 50 * 0.97**9
    noise = lr.plan().weight_noise  # (E, D, M)
    std = noise.flatten(1).std(dim=1)
    assert std[0].item() == pytest.approx(math.sqrt(50 * 1.15**9), rel=0.06)
    assert std[1].item() == pytest.approx(math.sqrt(50 * 0.97**9), rel=0.06)


@pytest.mark.parametrize("key", ["learner.grow=0.9", "learner.grow_max=0.5"])
def test_growth_settings_are_validated(key: str) -> None:
    with pytest.raises(ConfigError, match=key.split("=")[0].split(".")[1]):
        load_config(overrides=[key])
