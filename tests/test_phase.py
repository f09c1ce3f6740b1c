"""Tests for torchdoor.phase: distance-based phase alignment (eq. 22) and padding."""

from __future__ import annotations

import math

import pytest
import torch

from torchdoor.phase import auxiliary_phase, inverse_costs, pad_after, phase_at_distance
from torchdoor.rbf import canonical_phase

DT = torch.float64
T, ALPHA, STEP = 41, 3.0, 0.01


def _interp_ref(x: float, xs: list[float], ys: list[float]) -> float:
    """Plain-Python clamped linear interpolation, first index on flat stretches."""
    if x <= xs[0]:
        return ys[0]
    if x > xs[-1]:
        return ys[-1]
    i = next(k for k, v in enumerate(xs) if v >= x)
    return ys[i - 1] + (x - xs[i - 1]) / (xs[i] - xs[i - 1]) * (ys[i] - ys[i - 1])


def _stored_rollout(speed: float) -> tuple[torch.Tensor, torch.Tensor]:
    """(nu, s) of a roll-out at constant speed, each of shape (T,)."""
    nu = speed * STEP * torch.arange(1, T + 1, dtype=DT)  # nu(k) = sum_{i<=k} |v| dt
    return nu, canonical_phase(T, ALPHA, dtype=DT)


def test_same_speed_replay_returns_own_phase():
    nu, s = _stored_rollout(0.1)
    nu_tab, s_tab = nu.view(1, 1, T), s.view(1, 1, T)
    got = phase_at_distance(nu.view(1, T), nu_tab, s_tab)  # (E=1, L=1, Q=T)
    torch.testing.assert_close(got[0, 0], s)
    # one query per experiment, (E,) -> (E, L), all steps replayed one by one
    for k in (0, 7, T - 1):
        torch.testing.assert_close(phase_at_distance(nu[k : k + 1], nu_tab, s_tab)[0, 0], s[k])


def test_double_speed_reaches_phase_in_half_the_time():
    nu_old, s_old = _stored_rollout(0.1)
    nu_new, _ = _stored_rollout(0.2)  # nu_new(k) = nu_old(2k + 1)
    got = phase_at_distance(nu_new.view(1, T), nu_old.view(1, 1, T), s_old.view(1, 1, T))[0, 0]
    half = (T - 1) // 2
    torch.testing.assert_close(got[:half], s_old[1 : 2 * half : 2])
    # a given phase s_old(2k+1) is reached at step k instead of 2k+1
    k = 9
    assert math.isclose(got[k].item(), s_old[2 * k + 1].item(), rel_tol=1e-12)
    # beyond the stored distance: clamped to the final phase
    torch.testing.assert_close(got[half + 1 :], s_old[-1].expand(T - half - 1))


def test_interpolation_clamping_and_flat_stretches():
    nu_tab = torch.tensor(
        [[[0.1, 0.2, 0.2, 0.2, 0.5, 0.5, 0.9], [0.0, 0.3, 0.6, 0.9, 1.2, 1.5, 1.8]]], dtype=DT
    )
    s_tab = torch.tensor(
        [[[1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4], [1.0, 0.8, 0.7, 0.6, 0.3, 0.2, 0.1]]], dtype=DT
    )
    q = torch.tensor([[-1.0, 0.0, 0.1, 0.15, 0.2, 0.35, 0.5, 0.7, 0.9, 1.0, 5.0]], dtype=DT)
    got = phase_at_distance(q, nu_tab, s_tab)
    assert got.shape == (1, 2, q.shape[1])
    for j in range(2):
        ref = [_interp_ref(x, nu_tab[0, j].tolist(), s_tab[0, j].tolist()) for x in q[0].tolist()]
        torch.testing.assert_close(got[0, j], torch.tensor(ref, dtype=DT))
    # spot checks: below the table -> first phase, flat stretch -> first index, above -> last
    assert got[0, 0, 0] == 1.0 and got[0, 0, 4] == 0.9 and got[0, 0, 6] == 0.6
    assert math.isclose(got[0, 0, 5].item(), 0.7 - 0.1 * 0.5, rel_tol=1e-12)
    assert got[0, 0, -1] == 0.4 and got[0, 1, -1] == 0.1


def test_phase_at_distance_batched_and_differentiable():
    E, L, Q = 3, 4, 5
    g = torch.Generator().manual_seed(0)
    nu_tab = torch.rand(E, L, T, generator=g, dtype=DT).cumsum(-1)
    s_tab = torch.rand(E, L, T, generator=g, dtype=DT)
    q = torch.rand(E, Q, generator=g, dtype=DT) * nu_tab[..., -1].amin() * 0.9 + 0.5
    got = phase_at_distance(q, nu_tab, s_tab)
    for e in range(E):
        for j in range(L):
            for i in range(Q):
                ref = _interp_ref(q[e, i].item(), nu_tab[e, j].tolist(), s_tab[e, j].tolist())
                assert math.isclose(got[e, j, i].item(), ref, rel_tol=1e-12)
    qg = q.clone().requires_grad_(True)
    sg = s_tab.clone().requires_grad_(True)
    assert torch.autograd.gradcheck(lambda a, b: phase_at_distance(a, nu_tab, b), (qg, sg))
    with pytest.raises(ValueError):
        phase_at_distance(q[:2], nu_tab, s_tab)
    with pytest.raises(ValueError):
        phase_at_distance(q, nu_tab, s_tab[..., :3])


def test_auxiliary_phase_eq22():
    s = torch.tensor([[0.8, 0.4], [0.8, 0.4]], dtype=DT)
    c = torch.tensor([[1.0, 3.0], [2.0, 2.0]], dtype=DT)
    valid = torch.ones(2, 2, dtype=torch.bool)
    sa = auxiliary_phase(s, c, valid)
    closed = (0.8 / 1.0 + 0.4 / 3.0) / (1 / 1.0 + 1 / 3.0)
    assert math.isclose(sa[0].item(), closed, rel_tol=1e-12)
    assert sa[0] > 0.6  # favours the cheaper roll-out (phase 0.8)
    assert math.isclose(sa[1].item(), 0.6, rel_tol=1e-12)  # equal costs: plain mean
    # invalid entries are ignored; fallback where nothing is valid; (E, L, Q) form
    s3 = torch.rand(3, 4, 6, generator=torch.Generator().manual_seed(1), dtype=DT)
    c3 = torch.rand(3, 4, generator=torch.Generator().manual_seed(2), dtype=DT) + 0.1
    v3 = torch.tensor([[True, False, True, False], [False] * 4, [True] * 4])
    c3[~v3] = -1.0  # garbage in empty slots is allowed
    fb = torch.full((3, 6), 0.123, dtype=DT)
    out = auxiliary_phase(s3, c3, v3, fallback=fb)
    w0 = 1 / c3[0, [0, 2]]
    torch.testing.assert_close(out[0], (w0[:, None] * s3[0, [0, 2]]).sum(0) / w0.sum())
    torch.testing.assert_close(out[1], fb[1])
    torch.testing.assert_close(out[2], (s3[2] / c3[2, :, None]).sum(0) / (1 / c3[2]).sum())
    with pytest.raises(ValueError, match="> 0"):
        auxiliary_phase(s, torch.tensor([[1.0, 0.0], [1.0, 1.0]], dtype=DT), valid)
    with pytest.raises(ValueError, match="fallback"):
        auxiliary_phase(s3, c3, v3)
    with pytest.raises(ValueError):
        auxiliary_phase(s3, c3, v3, fallback=fb[:, :2])


def test_auxiliary_phase_with_precomputed_inverse_costs_is_the_same_to_the_bit():
    """The agent computes ``1 / c`` once per roll-out (:func:`inverse_costs`) and asks for a
    phase every outer step with a subset of the valid entries: the same bits as without."""
    g = torch.Generator().manual_seed(3)
    s = torch.rand(5, 10, generator=g)
    c = torch.rand(5, 10, generator=g) + 0.05
    valid = torch.rand(5, 10, generator=g) > 0.3
    c[~valid] = -1.0
    inv = inverse_costs(c, valid)
    fb = torch.full((5,), 0.5)
    for _ in range(5):
        subset = valid & (torch.rand(5, 10, generator=g) > 0.4)
        plain = auxiliary_phase(s, c, subset, fallback=fb)
        fast = auxiliary_phase(s, c, subset, fallback=fb, inverse_cost=inv)
        assert torch.equal(plain, fast)
    with pytest.raises(ValueError, match="> 0"):
        inverse_costs(torch.tensor([[1.0, 0.0]]), torch.tensor([[True, True]]))


def test_pad_after():
    x = torch.arange(2 * 6 * 2, dtype=DT).view(2, 6, 2)
    lengths = torch.tensor([3, 6])
    y = pad_after(x, lengths)
    torch.testing.assert_close(y[0, :3], x[0, :3])
    torch.testing.assert_close(y[0, 3:], x[0, 2].expand(3, 2))
    torch.testing.assert_close(y[1], x[1])  # lengths == T unchanged
    y2 = pad_after(x[..., 0], torch.tensor([1, 4]))
    torch.testing.assert_close(y2[0], x[0, 0, 0].expand(6))
    torch.testing.assert_close(y2[1], torch.cat((x[1, :4, 0], x[1, 3, 0].expand(2))))
    with pytest.raises(ValueError):
        pad_after(x, torch.tensor([0, 6]))
    with pytest.raises(ValueError):
        pad_after(x, torch.tensor([3.0, 6.0]))
    with pytest.raises(ValueError):
        pad_after(x, torch.tensor([7, 6]))
