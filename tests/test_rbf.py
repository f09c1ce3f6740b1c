"""Tests for torchdoor.rbf (eqs. 15-21)."""

from __future__ import annotations

import math

import pytest
import torch

from torchdoor.rbf import RBFBasis, canonical_phase

DT = torch.float64


def test_canonical_phase_solves_eq18():
    T, alpha = 60, 3.0
    s = canonical_phase(T, alpha, dtype=DT)
    assert s.shape == (T,) and s.dtype == DT
    assert s[0].item() == 1.0
    assert math.isclose(s[-1].item(), math.exp(-alpha), rel_tol=1e-14)
    assert (s[1:] < s[:-1]).all()
    # tau ds/dt = -alpha s  <=>  log s is linear in t with slope -alpha / tau
    t = torch.linspace(0, 2.5, T, dtype=DT)  # tau = 2.5 s
    torch.testing.assert_close(torch.exp(-alpha * t / 2.5), s)
    ds = torch.diff(torch.log(s)) / torch.diff(t)
    torch.testing.assert_close(ds, torch.full_like(ds, -alpha / 2.5))
    assert canonical_phase(5, 1.0).dtype == torch.get_default_dtype()
    with pytest.raises(ValueError):
        canonical_phase(1, 1.0)
    with pytest.raises(ValueError):
        canonical_phase(10, 0.0)


def test_basis_centres_widths_and_features():
    M, alpha = 8, 2.0
    b = RBFBasis(M, alpha_s=alpha, width_factor=1.5).double()
    assert b.centers.dtype == DT and b.widths.dtype == DT
    torch.testing.assert_close(b.centers, canonical_phase(M, alpha, dtype=DT), rtol=1e-6, atol=0)
    d = b.centers[1:] - b.centers[:-1]
    # buffers are created in the default dtype (float32), hence rtol 1e-6
    torch.testing.assert_close(b.widths[:-1], 1.0 / (1.5 * d) ** 2, rtol=1e-6, atol=0)
    assert b.widths[-1] == b.widths[-2]
    s = torch.rand(4, 7, generator=torch.Generator().manual_seed(0), dtype=DT)
    phi = b.features(s)
    assert phi.shape == (4, 7, M)
    torch.testing.assert_close(phi.sum(-1), torch.ones(4, 7, dtype=DT))
    # reference: eq. (17) then normalise (eq. 21)
    psi = torch.exp(-b.widths * (s.unsqueeze(-1) - b.centers) ** 2)
    torch.testing.assert_close(phi, psi / psi.sum(-1, keepdim=True))
    # each kernel peaks (among the grid) near its own centre
    grid = b.centers
    assert torch.equal(b.features(grid).argmax(-1), torch.arange(M))
    # eq. (15) literally
    bs = RBFBasis(M, alpha_s=alpha, width_factor=1.5, scale_by_phase=True).double()
    torch.testing.assert_close(bs.features(s), phi * s.unsqueeze(-1))
    # float32 module works on float32 input, state dict has the buffers
    assert RBFBasis(M).features(torch.tensor([0.5])).dtype == torch.float32
    assert set(b.state_dict()) == {"centers", "widths"}
    with pytest.raises(ValueError):
        RBFBasis(1)


def _signals(t: torch.Tensor) -> torch.Tensor:
    """(3, T): smooth test signals over normalised time."""
    return torch.stack(
        (
            torch.sin(2 * math.pi * t),
            torch.cos(math.pi * t) * 5.0,
            1.0 - 3.0 * t + 2.0 * t**2 - 4.0 * t**3,
        )
    )


def test_fit_then_evaluate_reproduces_smooth_signals():
    T, M = 60, 15
    b = RBFBasis(M, alpha_s=3.0).double()
    s = canonical_phase(T, 3.0, dtype=DT)
    t = torch.linspace(0, 1, T, dtype=DT)
    y = _signals(t).unsqueeze(0)  # (1, 3, T)
    w = b.fit(s, y)
    assert w.shape == (1, 3, M)
    y_hat = b.evaluate(w, s, grid=True)
    err = (y_hat - y).abs().amax(-1)[0]  # per signal
    rng = (y.amax(-1) - y.amin(-1))[0]
    print(f"RBF fit T={T} M={M}: max abs error per signal {err.tolist()} (ranges {rng.tolist()})")
    # measured (float64): 1.99e-2 (sin, range 2), 7.9e-3 (5 cos, range 10), 3.68e-2 (cubic,
    # range 5), all at the last sample (boundary effect of normalised kernels)
    assert (err < torch.tensor([3e-2, 1.2e-2, 5e-2], dtype=DT)).all()
    # also in float32
    w32 = RBFBasis(M, alpha_s=3.0).fit(s.float(), y.float())
    assert w32.dtype == torch.float32
    err32 = (RBFBasis(M, alpha_s=3.0).evaluate(w32, s.float(), grid=True) - y.float()).abs().max()
    assert err32 < 5e-2


def test_fit_recovers_signal_in_span():
    T, M = 40, 10
    b = RBFBasis(M, alpha_s=2.0).double()
    s = canonical_phase(T, 2.0, dtype=DT)
    w_true = torch.randn(2, 4, M, generator=torch.Generator().manual_seed(1), dtype=DT)
    y = b.evaluate(w_true, s, grid=True)
    w = b.fit(s, y, ridge=0.0)
    torch.testing.assert_close(b.evaluate(w, s, grid=True), y, atol=1e-8, rtol=0)


def test_batched_equals_looped():
    B, D, T, M = 3, 4, 30, 7
    g = torch.Generator().manual_seed(2)
    b = RBFBasis(M, alpha_s=3.0).double()
    # different phase grid per experiment (e.g. different durations)
    s = torch.stack([canonical_phase(T, a, dtype=DT) for a in (2.0, 3.0, 4.0)])
    y = torch.randn(B, D, T, generator=g, dtype=DT).cumsum(-1)
    w = b.fit(s, y)
    yb = b.evaluate(w, s)
    for i in range(B):
        for d in range(D):
            phi = b.features(s[i])  # (T, M)
            A = phi.T @ phi + 1e-8 * torch.eye(M, dtype=DT)
            wi = torch.linalg.solve(A, phi.T @ y[i, d])
            torch.testing.assert_close(w[i, d], wi)
            torch.testing.assert_close(yb[i, d], phi @ wi)
    # per-experiment scalar phase (B,) -> (B, D)
    sk = s[:, 5]
    torch.testing.assert_close(b.evaluate(w, sk), yb[:, :, 5])
    torch.testing.assert_close(b.evaluate(w, sk, grid=False), yb[:, :, 5])
    # shared grid whose length differs from B is inferred as a grid
    grid = canonical_phase(T, 3.0, dtype=DT)
    assert b.evaluate(w, grid).shape == (B, D, T)
    torch.testing.assert_close(b.evaluate(w, grid)[1], yb[1])
    # grid=True forces the grid interpretation when T == B
    g3 = grid[:B]
    assert b.evaluate(w, g3, grid=True).shape == (B, D, B)
    assert b.evaluate(w, g3).shape == (B, D)
    assert b(w, s).shape == (B, D, T)


def test_gradcheck_fit_and_evaluate():
    B, D, T, M = 2, 2, 12, 4
    g = torch.Generator().manual_seed(3)
    b = RBFBasis(M, alpha_s=2.0, width_factor=1.2).double()
    s = canonical_phase(T, 2.0, dtype=DT).requires_grad_(True)
    y = torch.randn(B, D, T, generator=g, dtype=DT).requires_grad_(True)
    assert torch.autograd.gradcheck(lambda s_, y_: b.fit(s_, y_, ridge=1e-6), (s, y))
    w = torch.randn(B, D, M, generator=g, dtype=DT).requires_grad_(True)
    sb = torch.rand(B, T, generator=g, dtype=DT).requires_grad_(True)
    assert torch.autograd.gradcheck(b.evaluate, (w, sb))
    sk = torch.rand(B, generator=g, dtype=DT).requires_grad_(True)
    assert torch.autograd.gradcheck(b.evaluate, (w, sk))
    bs = RBFBasis(M, alpha_s=2.0, scale_by_phase=True).double()
    assert torch.autograd.gradcheck(bs.evaluate, (w, sb))


def test_shape_errors():
    b = RBFBasis(5).double()
    s = canonical_phase(20, 3.0, dtype=DT)
    y = torch.zeros(2, 3, 20, dtype=DT)
    with pytest.raises(ValueError, match="y must"):
        b.fit(s, y[0])
    with pytest.raises(ValueError, match="samples"):
        b.fit(s[:10], y)
    with pytest.raises(ValueError):
        b.fit(s.expand(3, 20), y)
    with pytest.raises(ValueError):
        b.fit(s, y, ridge=-1.0)
    w = torch.zeros(2, 3, 5, dtype=DT)
    with pytest.raises(ValueError, match="w must"):
        b.evaluate(torch.zeros(2, 3, 4, dtype=DT), s)
    with pytest.raises(ValueError):
        b.evaluate(w, torch.zeros(3, dtype=DT), grid=False)
    with pytest.raises(ValueError):
        b.evaluate(w, torch.zeros(3, 20, dtype=DT))
    with pytest.raises(ValueError):
        b.evaluate(w, torch.zeros(2, 2, 2, dtype=DT))
