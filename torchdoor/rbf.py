"""Phase-driven radial-basis-function policy representation (paper Sec. III-A, eqs. 15-21).

A force/torque component is encoded as a normalised weighted sum of ``M`` Gaussian kernels
of a phase variable ``s`` that decays from 1 to ``exp(-alpha_s)`` along a roll-out
(canonical system, eq. 18):

``f(s) = sum_i w_i psi_i(s) / sum_j psi_j(s)``  (eq. 21 rows; optionally ``* s``, eq. 15),
``psi_i(s) = exp(-h_i (s - c_i)^2)``  (eq. 17).

Shapes: ``B`` experiments (batch), ``D`` signal dimensions (e.g. 6 for force + torque),
``M`` kernels, ``T`` time samples. The phase is dimensionless; the weights carry the unit of
the encoded signal (N or N m).
"""

from __future__ import annotations

import torch
from torch import Tensor

__all__ = ["RBFBasis", "canonical_phase"]


def canonical_phase(
    n_samples: int,
    alpha_s: float,
    dtype: torch.dtype | None = None,
    device: torch.device | str | None = None,
) -> Tensor:
    """Phase of the canonical system (eq. 18) on a normalised time grid.

    ``s(k) = exp(-alpha_s * k / (T - 1))`` for ``k = 0 .. T-1``: the solution of
    ``tau * ds/dt = -alpha_s * s`` with ``s(0) = 1`` sampled at ``t = k * tau / (T - 1)``.

    Parameters
    ----------
    n_samples : int
        ``T >= 2``.
    alpha_s : float
        Decay factor (> 0); ``s(T-1) = exp(-alpha_s)``.
    dtype, device
        Of the result (torch defaults if ``None``).

    Returns
    -------
    Tensor, shape (T,)
        Strictly decreasing phase, ``s[0] = 1``.
    """
    if n_samples < 2:
        raise ValueError(f"n_samples must be >= 2, got {n_samples}")
    if not alpha_s > 0:
        raise ValueError(f"alpha_s must be > 0, got {alpha_s}")
    k = torch.arange(n_samples, dtype=dtype, device=device)
    if not k.is_floating_point():
        k = k.to(torch.get_default_dtype())
    return torch.exp(-alpha_s * k / (n_samples - 1))


class RBFBasis(torch.nn.Module):
    """Normalised Gaussian basis over the phase variable (eqs. 15-17, 19-21).

    Parameters
    ----------
    n_kernels : int
        ``M >= 2``.
    alpha_s : float
        Decay factor of the canonical system. The centres are evenly spaced in *time*
        along the phase trajectory: ``c_i = exp(-alpha_s * i / (M - 1))``.
    width_factor : float
        Widths ``h_i = 1 / (width_factor * (c_{i+1} - c_i))^2`` (the last copies the
        previous one); larger values give wider, more overlapping kernels.
    scale_by_phase : bool
        If True the features are multiplied by ``s`` as in eqs. (15)/(16) literally, so the
        encoded signal fades out with the phase. The paper's fit (eq. 21) omits this factor;
        the two statements are inconsistent, so the default (False) follows eq. (21), which
        makes ``fit`` and ``evaluate`` exact inverses on the span of the basis.

    Attributes
    ----------
    centers : Tensor, shape (M,)  (buffer)
    widths : Tensor, shape (M,)  (buffer)
    """

    centers: Tensor
    widths: Tensor

    def __init__(
        self,
        n_kernels: int,
        alpha_s: float = 3.0,
        width_factor: float = 1.0,
        scale_by_phase: bool = False,
    ) -> None:
        super().__init__()
        if n_kernels < 2:
            raise ValueError(f"n_kernels must be >= 2, got {n_kernels}")
        if not alpha_s > 0:
            raise ValueError(f"alpha_s must be > 0, got {alpha_s}")
        if not width_factor > 0:
            raise ValueError(f"width_factor must be > 0, got {width_factor}")
        self.n_kernels = int(n_kernels)
        self.alpha_s = float(alpha_s)
        self.width_factor = float(width_factor)
        self.scale_by_phase = bool(scale_by_phase)
        i = torch.arange(n_kernels, dtype=torch.float64)
        c = torch.exp(-alpha_s * i / (n_kernels - 1))
        d = c[1:] - c[:-1]
        h = 1.0 / (width_factor * d) ** 2
        h = torch.cat((h, h[-1:]))
        dtype = torch.get_default_dtype()
        self.register_buffer("centers", c.to(dtype))
        self.register_buffer("widths", h.to(dtype))

    def extra_repr(self) -> str:
        return (
            f"n_kernels={self.n_kernels}, alpha_s={self.alpha_s}, "
            f"width_factor={self.width_factor}, scale_by_phase={self.scale_by_phase}"
        )

    def features(self, s: Tensor) -> Tensor:
        """Normalised kernel activations, rows of eq. (21).

        Parameters
        ----------
        s : Tensor, shape (...)
            Phase values (dimensionless, nominally in ``[exp(-alpha_s), 1]``).

        Returns
        -------
        Tensor, shape (..., M)
            ``psi_i(s) / sum_j psi_j(s)`` (sums to 1 over ``M``), times ``s`` if
            ``scale_by_phase``. Computed as a softmax of ``-h (s - c)^2``, so it stays
            finite far from all centres. dtype/device are those of ``s`` (the buffers are
            cast; call ``.double()`` on the module for full float64 centres).
        """
        if not isinstance(s, Tensor):
            raise TypeError("s must be a Tensor")
        if not s.is_floating_point():
            s = s.to(self.centers.dtype)
        c = self.centers.to(device=s.device, dtype=s.dtype)
        h = self.widths.to(device=s.device, dtype=s.dtype)
        logits = -h * (s.unsqueeze(-1) - c) ** 2
        phi = torch.softmax(logits, dim=-1)
        if self.scale_by_phase:
            phi = phi * s.unsqueeze(-1)
        return phi

    def fit(self, s: Tensor, y: Tensor, ridge: float = 1e-8) -> Tensor:
        """Least-squares weights of eq. (19), ``B w = u``, batched over experiments and dims.

        Solves the ridge-regularised normal equations ``(B^T B + ridge I) w = B^T u`` (LU
        solve, differentiable w.r.t. ``s`` and ``y``).

        Parameters
        ----------
        s : Tensor, shape (T,) or (B, T)
            Phase at each sample (shared by all experiments if 1-D).
        y : Tensor, shape (B, D, T)
            Signals to encode (e.g. forces in N).
        ridge : float
            Absolute Tikhonov regulariser (>= 0) added to ``B^T B``.

        Returns
        -------
        Tensor, shape (B, D, M)
            Weights, in the unit of ``y``.
        """
        if y.ndim != 3:
            raise ValueError(f"y must have shape (B, D, T), got {tuple(y.shape)}")
        B, _, T = y.shape
        if s.ndim == 1:
            if s.shape[0] != T:
                raise ValueError(f"s has {s.shape[0]} samples but y has T={T}")
        elif s.ndim == 2:
            if s.shape != (B, T):
                raise ValueError(
                    f"s must have shape (T,)=({T},) or (B, T)=({B}, {T}), got {tuple(s.shape)}"
                )
        else:
            raise ValueError(f"s must have shape (T,) or (B, T), got {tuple(s.shape)}")
        if ridge < 0:
            raise ValueError(f"ridge must be >= 0, got {ridge}")
        phi = self.features(s).to(y.dtype)  # (T, M) or (B, T, M)
        if phi.ndim == 2:
            phi = phi.expand(B, T, self.n_kernels)
        phit = phi.transpose(-1, -2)  # (B, M, T)
        A = phit @ phi  # (B, M, M)
        eye = torch.eye(self.n_kernels, dtype=A.dtype, device=A.device)
        A = A + ridge * eye
        rhs = phit @ y.transpose(-1, -2)  # (B, M, D)
        w = torch.linalg.solve(A, rhs)  # (B, M, D)
        return w.transpose(-1, -2)

    def evaluate(self, w: Tensor, s: Tensor, grid: bool | None = None) -> Tensor:
        """Evaluate the encoded signals, eqs. (15)/(16).

        Parameters
        ----------
        w : Tensor, shape (B, D, M)
            Weights.
        s : Tensor, shape (B,), (T,) or (B, T)
            Phase. ``(B,)``: one phase per experiment (e.g. the current control step);
            ``(T,)``: a grid shared by all experiments; ``(B, T)``: a grid per experiment.
        grid : bool or None
            How to read a 1-D ``s``. ``None`` (default): as ``(B,)`` if its length equals
            ``B``, else as a shared grid ``(T,)``. ``True``: always a shared grid.
            ``False``: always per-experiment (length must be ``B``). Pass it explicitly when
            ``T`` may equal ``B``.

        Returns
        -------
        Tensor
            ``(B, D)`` for a per-experiment phase, ``(B, D, T)`` for a grid.
        """
        if w.ndim != 3 or w.shape[-1] != self.n_kernels:
            raise ValueError(f"w must have shape (B, D, M={self.n_kernels}), got {tuple(w.shape)}")
        B = w.shape[0]
        phi = self.features(s).to(w.dtype)
        if s.ndim == 1:
            per_exp = (s.shape[0] == B) if grid is None else not grid
            if per_exp:
                if s.shape[0] != B:
                    raise ValueError(
                        f"per-experiment s must have shape (B,)=({B},), got {tuple(s.shape)}"
                    )
                return torch.einsum("bm,bdm->bd", phi, w)
            return torch.einsum("tm,bdm->bdt", phi, w)
        if s.ndim == 2:
            if s.shape[0] != B:
                raise ValueError(f"s must have shape (B, T) with B={B}, got {tuple(s.shape)}")
            return torch.einsum("btm,bdm->bdt", phi, w)
        raise ValueError(f"s must have shape (B,), (T,) or (B, T), got {tuple(s.shape)}")

    def forward(self, w: Tensor, s: Tensor) -> Tensor:
        """Alias of :meth:`evaluate`."""
        return self.evaluate(w, s)
