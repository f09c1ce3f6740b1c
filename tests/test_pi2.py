"""Tests for torchdoor.pi2: weights, updates, importance sampler, toy via-point task."""

from __future__ import annotations

import math

import pytest
import torch

from torchdoor.pi2 import (
    PI2,
    ImportanceSampler,
    NoiseSchedule,
    cost_to_go,
    episodic_update,
    episodic_weights,
    pi2_timestep_weights,
    pi2_update,
)
from torchdoor.rbf import RBFBasis, canonical_phase

DT = torch.float64


def _gen(seed: int) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


# ----------------------------------------------------------------------------- weights


def test_timestep_weights_sum_to_one_and_mask():
    E, L, T = 3, 6, 9
    S = torch.rand(E, L, T, generator=_gen(0), dtype=DT) * 100
    valid = torch.rand(E, L, generator=_gen(1)) > 0.3
    valid[:, 0] = True
    S[~valid] = float("nan")  # garbage in empty slots must not leak
    P = pi2_timestep_weights(S, valid, h=10.0)
    assert P.shape == (E, L, T)
    assert torch.isfinite(P).all()
    torch.testing.assert_close(P.sum(1), torch.ones(E, T, dtype=DT))
    assert (P[~valid] == 0).all()
    assert (P[valid.unsqueeze(-1).expand_as(P)] > 0).all()
    # the cheapest valid roll-out gets the largest probability at every step
    Sv = torch.where(valid.unsqueeze(-1), S, torch.inf)
    assert torch.equal(P.argmax(1), Sv.argmin(1))


def test_timestep_weights_invariances_and_closed_form():
    E, L, T = 2, 5, 7
    S = torch.rand(E, L, T, generator=_gen(2), dtype=DT)
    valid = torch.ones(E, L, dtype=torch.bool)
    P = pi2_timestep_weights(S, valid, h=7.0)
    torch.testing.assert_close(pi2_timestep_weights(S * 13.0 + 4.0, valid, h=7.0), P)
    # reference formula, written out with an explicit loop over (e, k)
    for e in range(E):
        for k in range(T):
            c = S[e, :, k]
            x = torch.exp(-7.0 * (c - c.min()) / (c.max() - c.min()))
            torch.testing.assert_close(P[e, :, k], x / x.sum())
    # two roll-outs: [1, e^-h] / (1 + e^-h)
    two = torch.tensor([[[1.0], [3.0]]], dtype=DT)
    P2 = pi2_timestep_weights(two, torch.ones(1, 2, dtype=torch.bool), h=10.0)
    z = 1 + math.exp(-10)
    torch.testing.assert_close(P2[0, :, 0], torch.tensor([1 / z, math.exp(-10) / z], dtype=DT))
    # ties -> equal weights over valid entries; empty experiment -> zeros
    tie = torch.ones(2, 4, 3, dtype=DT)
    v = torch.tensor([[True, True, False, True], [False] * 4])
    Pt = pi2_timestep_weights(tie, v)
    torch.testing.assert_close(Pt[0, v[0]], torch.full((3, 3), 1 / 3, dtype=DT))
    assert (Pt[1] == 0).all() and (Pt[0, 2] == 0).all()


def test_episodic_weights():
    J = torch.tensor([[5.0, 1.0, 3.0, 100.0], [2.0, 2.0, 2.0, 2.0]], dtype=DT)
    valid = torch.tensor([[True, True, True, False], [True, True, False, False]])
    w = episodic_weights(J, valid, h=10.0)
    # dmpbbo: exp(-h (J - min) / (max - min)) normalised, over valid entries only
    ref = torch.exp(-10.0 * (J[0, :3] - 1.0) / 4.0)
    torch.testing.assert_close(w[0, :3], ref / ref.sum())
    assert w[0, 3] == 0
    torch.testing.assert_close(w[1], torch.tensor([0.5, 0.5, 0, 0], dtype=DT))
    torch.testing.assert_close(episodic_weights(J * 0.1 - 9, valid, h=10.0), w)
    with pytest.raises(ValueError):
        episodic_weights(J, valid[:, :3])
    with pytest.raises(ValueError):
        episodic_weights(J, valid, h=0.0)
    with pytest.raises(ValueError):
        pi2_timestep_weights(J, valid)


def test_cost_to_go():
    c = torch.rand(3, 4, 10, generator=_gen(3), dtype=DT)
    term = torch.rand(3, 4, generator=_gen(4), dtype=DT)
    S = cost_to_go(c, term)
    for k in range(10):
        torch.testing.assert_close(S[..., k], term + c[..., k:].sum(-1))
    with pytest.raises(ValueError):
        cost_to_go(c, term[:, :2])


# ----------------------------------------------------------------------------- updates


def test_pi2_update_matches_loop_reference():
    E, L, D, M, T = 2, 4, 3, 5, 8
    g = _gen(5)
    W = torch.randn(E, L, D, M, generator=g, dtype=DT)
    P = torch.softmax(torch.randn(E, L, T, generator=g, dtype=DT), dim=1)
    psi = torch.rand(T, M, generator=g, dtype=DT) + 0.1
    for tw in (True, False):
        out = pi2_update(W, P, psi, time_weighting=tw)
        ref = torch.zeros(E, D, M, dtype=DT)
        for e in range(E):
            for d in range(D):
                for i in range(M):
                    num = den = 0.0
                    for k in range(T):
                        a = (T - k) if tw else 1.0
                        num += a * psi[k, i] * sum(P[e, j, k] * W[e, j, d, i] for j in range(L))
                        den += a * psi[k, i]
                    ref[e, d, i] = num / den
        torch.testing.assert_close(out, ref)
    # time-independent probabilities reduce to the episodic update
    p = torch.softmax(torch.randn(E, L, generator=g, dtype=DT), dim=1)
    torch.testing.assert_close(
        pi2_update(W, p.unsqueeze(-1).expand(E, L, T), psi), episodic_update(W, p)
    )
    # gradients flow to the weights and probabilities
    Wg, Pg = W.clone().requires_grad_(True), P.clone().requires_grad_(True)
    assert torch.autograd.gradcheck(lambda a, b: pi2_update(a, b, psi), (Wg, Pg))
    with pytest.raises(ValueError):
        pi2_update(W, P, psi[:, :3])
    with pytest.raises(ValueError):
        pi2_update(W, P[:, :2], psi)
    with pytest.raises(ValueError):
        episodic_update(W, p[:, :2])


# ----------------------------------------------------------------------------- sampler


def test_sampler_keeps_exactly_the_best_L():
    E, L, D, M, T, N = 4, 5, 2, 3, 6, 40
    g = _gen(6)
    s = ImportanceSampler(E, L, D, M, T, extras={"tag": (T,), "id": ()}, dtype=DT)
    history: list[list[tuple[float, int]]] = [[] for _ in range(E)]
    for n in range(N):
        # integer costs -> many ties, exercising the tie-breaking rule
        step = torch.randint(0, 4, (E, T), generator=g).to(DT)
        term = torch.randint(0, 4, (E,), generator=g).to(DT)
        mask = torch.rand(E, generator=g) > 0.2
        W = torch.randn(E, D, M, generator=g, dtype=DT)
        ident = torch.full((E,), float(n), dtype=DT)
        s.add(W, step, term, extras={"tag": step * 10, "id": ident}, mask=mask)
        total = term + step.sum(-1)
        for e in range(E):
            if mask[e]:
                history[e].append((total[e].item(), n))
    for e in range(E):
        # reference: the L smallest costs, earlier roll-out wins ties
        ref = sorted(history[e])[:L]
        kept = s.valid[e]
        costs = s.total_cost[e][kept].tolist()
        ids = s.extras["id"][e][kept].long().tolist()
        assert sorted(zip(costs, ids, strict=True)) == ref
        # all per-roll-out fields stay aligned
        torch.testing.assert_close(s.extras["tag"][e][kept], s.step_costs[e][kept] * 10)
        torch.testing.assert_close(
            s.total_cost[e][kept], s.terminal_cost[e][kept] + s.step_costs[e][kept].sum(-1)
        )
        b = s.best()[e]
        assert (s.total_cost[e, b].item(), int(s.extras["id"][e, b].item())) == ref[0]
    assert int(s.n_seen.sum()) == sum(len(h) for h in history)


def test_sampler_fill_order_rejects_nonfinite_and_state_dict():
    s = ImportanceSampler(2, 3, 1, 2, 4)
    assert torch.equal(s.best(), torch.tensor([-1, -1]))
    W = torch.ones(2, 1, 2)
    acc = s.add(W, torch.zeros(2, 4), torch.tensor([5.0, float("nan")]))
    assert acc.tolist() == [True, False]
    assert s.valid.tolist() == [[True, False, False], [False, False, False]]
    s.add(2 * W, torch.zeros(2, 4), torch.tensor([4.0, 1.0]))
    s.add(3 * W, torch.zeros(2, 4), torch.tensor([6.0, 2.0]))
    acc = s.add(4 * W, torch.zeros(2, 4), torch.tensor([7.0, 0.5]))  # full for e=0: rejected
    assert acc.tolist() == [False, True]
    assert s.total_cost[0].tolist() == [5.0, 4.0, 6.0]
    assert s.best().tolist() == [1, 2]
    torch.testing.assert_close(s.best_weights(), torch.stack((2 * W[0], 4 * W[1])))
    state = s.state_dict()
    s2 = ImportanceSampler(2, 3, 1, 2, 4)
    s2.load_state_dict(state)
    for k, v in s2.state_dict().items():
        assert torch.equal(v, state[k])
    state["weights"] += 1  # a copy, not a view
    assert not torch.equal(s.weights, state["weights"])
    with pytest.raises(ValueError):
        s2.load_state_dict({"weights": state["weights"]})
    with pytest.raises(ValueError):
        s.add(W[:1], torch.zeros(2, 4), torch.zeros(2))
    with pytest.raises(ValueError):
        s.add(W, torch.zeros(2, 5), torch.zeros(2))
    with pytest.raises(ValueError):
        s.add(W, torch.zeros(2, 4), torch.zeros(2), extras={"x": torch.zeros(2)})
    with pytest.raises(ValueError):
        s.add(W, torch.zeros(2, 4), torch.zeros(2), mask=torch.ones(2))


def test_noise_schedule():
    n = NoiseSchedule()
    assert (n.sigma2_0, n.decay) == (50.0, 0.97)
    assert math.isclose(n.variance(10), 50.0 * 0.97**10)
    assert math.isclose(n.std(3), math.sqrt(50.0 * 0.97**3))
    v = n.variance(torch.arange(4))
    torch.testing.assert_close(v, 50.0 * 0.97 ** torch.arange(4, dtype=DT))
    torch.testing.assert_close(n.std(torch.arange(4)), v.sqrt())
    with pytest.raises(ValueError):
        NoiseSchedule(decay=1.5)
    with pytest.raises(ValueError):
        NoiseSchedule(sigma2_0=0.0)


# ----------------------------------------------------------------------------- toy task

T_TOY, M_TOY, L_TOY, ALPHA = 50, 10, 10, 3.0
ACC_WEIGHT = 1e-5
TOL = 0.5  # cost; the initial policy (w = 0) costs 1000, the optimum ~0


class _ViaPoint:
    """1-D RBF trajectory over normalised time t in [0, 1]; must pass y(0.5) = 1.

    terminal cost = 1e3 (y(0.5) - 1)^2, step cost = 1e-5 * yddot(k)^2 * dt.
    """

    def __init__(self) -> None:
        self.basis = RBFBasis(M_TOY, alpha_s=ALPHA).double()
        self.phi = self.basis.features(canonical_phase(T_TOY, ALPHA, dtype=DT))  # (T, M)
        s_via = torch.tensor(math.exp(-ALPHA * 0.5), dtype=DT)  # the canonical phase at t = tau / 2
        self.phi_via = self.basis.features(s_via)  # (M,)
        self.dt = 1.0 / (T_TOY - 1)

    def costs(self, w: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        y = torch.einsum("tm,edm->et", self.phi, w)
        acc = torch.zeros_like(y)
        acc[:, 1:-1] = (y[:, 2:] - 2 * y[:, 1:-1] + y[:, :-2]) / self.dt**2
        y_via = torch.einsum("m,edm->e", self.phi_via, w)
        return ACC_WEIGHT * acc**2 * self.dt, 1e3 * (y_via - 1.0) ** 2

    def total(self, w: torch.Tensor) -> torch.Tensor:
        step, term = self.costs(w)
        return step.sum(-1) + term

    def optimum(self) -> float:
        # closed form of the quadratic cost
        Dm = torch.zeros(T_TOY, T_TOY, dtype=DT)
        k = torch.arange(1, T_TOY - 1)
        Dm[k, k - 1], Dm[k, k], Dm[k, k + 1] = 1.0, -2.0, 1.0
        Dm = Dm / self.dt**2
        A = ACC_WEIGHT * self.dt * self.phi.T @ Dm.T @ Dm @ self.phi
        A = A + 1e3 * torch.outer(self.phi_via, self.phi_via)
        w = torch.linalg.lstsq(A, 1e3 * self.phi_via).solution
        return self.total(w.view(1, 1, M_TOY)).item()


def _learn(
    method: str, mode: str, K: int, budget: int = 100, E: int = 8, seed: int = 0
) -> torch.Tensor:
    """Cost of the current policy after every update, shape (budget // K, E)."""
    task = _ViaPoint()
    g = _gen(seed)
    noise = NoiseSchedule(sigma2_0=1.0, decay=0.97)
    sampler = ImportanceSampler(E, L_TOY, 1, M_TOY, T_TOY, dtype=DT)
    pi2 = PI2(h=10.0, mode=mode)  # type: ignore[arg-type]
    w = torch.zeros(E, 1, M_TOY, dtype=DT)
    w_best, j_best = w.clone(), torch.full((E,), math.inf, dtype=DT)
    hist, rollout = [], 0
    for _ in range(budget // K):
        for _ in range(K):
            centre = w if method == "pi2" else w_best
            wk = centre + torch.randn(E, 1, M_TOY, generator=g, dtype=DT) * noise.std(rollout)
            step, term = task.costs(wk)
            sampler.add(wk, step, term)
            j = step.sum(-1) + term
            better = j < j_best
            w_best = torch.where(better.view(E, 1, 1), wk, w_best)
            j_best = torch.where(better, j, j_best)
            rollout += 1
        if method == "pi2":
            w = pi2.update(sampler, task.phi)
            hist.append(task.total(w))
        else:
            hist.append(j_best.clone())
    return torch.stack(hist)


def _rollouts_to_tol(curve: torch.Tensor, K: int) -> int | None:
    hit = (curve <= TOL).nonzero()
    return None if len(hit) == 0 else int(hit[0, 0] + 1) * K


def test_toy_optimum_is_zero():
    assert _ViaPoint().optimum() < 1e-12  # y = 1 (all weights 1, partition of unity)


@pytest.mark.parametrize(
    ("mode", "K", "max_rollouts"),
    [("per_step", 5, 40), ("episodic", 5, 40), ("per_step", 1, 40)],
)
def test_toy_via_point_pi2_beats_random_search(mode: str, K: int, max_rollouts: int):
    pi2 = _learn("pi2", mode, K)
    rs = _learn("rs", mode, K)
    pi2_med, rs_med = pi2.median(1).values, rs.median(1).values  # median over 8 seeds
    n_pi2, n_rs = _rollouts_to_tol(pi2_med, K), _rollouts_to_tol(rs_med, K)
    print(
        f"\n{mode} K={K}: median cost after 100 roll-outs PI2 {pi2_med[-1]:.3f} "
        f"vs random search {rs_med[-1]:.3f}; roll-outs to cost <= {TOL}: PI2 {n_pi2}, "
        f"random search {n_rs}; initial cost 1000"
    )
    # measured: per_step K=5: 0.224 vs 0.643, 25 vs never; episodic K=5: 0.237 vs 0.643,
    # 25 vs never; per_step K=1: 0.418 vs 0.643, 28 vs never
    assert n_pi2 is not None and n_pi2 <= max_rollouts
    assert pi2_med[-1] < TOL
    assert pi2_med[-1] < rs_med[-1]
    assert n_rs is None or n_rs > n_pi2
    assert pi2[-1].mean() < rs[-1].mean()


def test_min_range_keeps_noise_sized_spreads_near_uniform() -> None:
    """With ``min_range`` larger than the cost spread the weights stay near uniform; a spread
    larger than it is weighted exactly as the scale-free form."""
    valid = torch.ones(1, 4, dtype=torch.bool)
    small = torch.tensor([[10.0, 10.1, 10.2, 10.3]])
    free = episodic_weights(small, valid, h=10.0)
    damped = episodic_weights(small, valid, h=10.0, min_range=3.0)
    assert free[0, 0] > 0.9  # scale-free: the noise-sized winner takes it all
    assert float(damped.max() - damped.min()) < 0.75 * float(free.max() - free.min())
    assert torch.allclose(damped.sum(-1), torch.ones(1))
    wide = torch.tensor([[0.0, 5.0, 10.0, 20.0]])
    assert torch.allclose(
        episodic_weights(wide, valid, h=10.0, min_range=3.0), episodic_weights(wide, valid, h=10.0)
    )
