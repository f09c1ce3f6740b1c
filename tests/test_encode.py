"""Learner.encode (19), ``encode: aligned``: what a roll-out's applied wrench becomes as weights."""

from __future__ import annotations

import dataclasses

import numpy as np
import torch
from rollout_results import synthetic_result

from torchdoor.training.algorithm import Learner
from torchdoor.training.settings import load_config


def _learner(ridge: float) -> Learner:
    cfg = load_config(overrides=[f"learner.ridge={ridge}"])
    return Learner(cfg, target=0.3, n_experiments=2, n_dims=3, seed=0)


def _rollout(learner: Learner) -> tuple[torch.Tensor, torch.Tensor]:
    """A successful roll-out's phase (0.88 -> 0.22 over 1.7 s, then held: the padding after it
    opened) and a zero applied wrench (E, T, 6) that each test fills: a 20 N controller push
    along x during the 0.9 s of the unlatching (samples 2-10), on top of the plan's profile."""
    T = learner.T
    s = torch.cat([torch.linspace(0.88, 0.22, 17), torch.full((T - 17,), 0.22)])
    return s, torch.zeros(2, T, 6)


def test_aligned_encoding_is_the_ridge_fit_of_the_controller_share() -> None:
    """weights = exploration weights + argmin |Phi w - (y - Phi w_explore)|^2 + ridge |w|^2,
    against numpy's least squares on the stacked system [Phi; sqrt(ridge) I]."""
    torch.manual_seed(0)
    for ridge in (1.0, 0.3):
        learner = _learner(ridge)
        s, wrench = _rollout(learner)
        plan = learner.plan(greedy=False)  # random exploration weights, no policy yet
        w_explore = plan.weights + plan.weight_noise
        push = torch.zeros_like(wrench[..., :3])
        push[:, 2:11, 0] = 20.0
        phi = learner.basis.features(s).double()  # (T, M)
        y = learner.basis.evaluate(w_explore, s.expand(2, -1)) + push.transpose(1, 2)
        wrench[..., :3] = y.transpose(1, 2)
        r = synthetic_result(torch.tensor([True, True]), learner.T, wrench)
        r = dataclasses.replace(r, phase_mean=s.expand(2, -1).contiguous())
        got = learner.encode(r, plan).double()
        M = phi.shape[1]
        A = torch.cat([phi, (ridge**0.5) * torch.eye(M, dtype=torch.float64)]).numpy()
        for e in range(2):
            for d in range(3):
                b = np.concatenate([push[e, :, d].double().numpy(), np.zeros(M)])
                ref = np.linalg.lstsq(A, b, rcond=None)[0] + w_explore[e, d].double().numpy()
                np.testing.assert_allclose(got[e, d].numpy(), ref, rtol=1e-4, atol=1e-4)


def test_shipped_ridge_keeps_most_of_a_brief_controller_push() -> None:
    """The shipped ridge reproduces >= 80 % of a 0.9 s controller push of an unlatching on its
    phase (a greedy replay of the encoded roll-out pushes nearly as hard as the roll-out did);
    ridge = 1 keeps 67 % of it (the cabinet door's greedy lever lift stopped at 0.27 of 0.30)."""
    kept = {}
    for ridge in (load_config().learner.ridge, 1.0):
        learner = _learner(ridge)
        s, wrench = _rollout(learner)
        wrench[:, 2:11, 0] = 20.0
        r = synthetic_result(torch.tensor([True, True]), learner.T, wrench)
        r = dataclasses.replace(r, phase_mean=s.expand(2, -1).contiguous())
        plan = learner.plan(greedy=True)  # zero weights, no noise
        w = learner.encode(r, plan)
        replay = learner.basis.evaluate(w, s.expand(2, -1))[:, 0, 2:11]
        kept[ridge] = float(replay.mean() / 20.0)
    shipped = load_config().learner.ridge
    assert kept[shipped] >= 0.8
    assert abs(kept[1.0] - 0.67) < 0.01
