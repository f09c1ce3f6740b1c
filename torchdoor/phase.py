"""Distance-based phase alignment and padding of roll-outs (paper Sec. III-B, eq. 22).

Roll-outs are compared at the same *place*, not the same time: each stored roll-out ``j``
keeps its travelled distance ``nu_j(k)`` and phase ``s_j(k)``; during a new roll-out the
phase is read off every stored table at the current distance and the estimates are
averaged with weights ``1 / c_{t,j}`` (eq. 22).

Shapes: ``B``/``E`` experiments, ``L`` stored roll-outs, ``T`` time steps, ``Q`` queries.
"""

from __future__ import annotations

import torch
from torch import Tensor

__all__ = ["auxiliary_phase", "inverse_costs", "pad_after", "phase_at_distance"]


def phase_at_distance(nu: Tensor, nu_table: Tensor, s_table: Tensor) -> Tensor:
    """Phase of every stored roll-out at the given distance(s), ``s_j(nu)``.

    Linear interpolation of the nondecreasing table ``nu_table -> s_table``, clamped at
    both ends (below ``nu_table[..., 0]`` -> ``s_table[..., 0]``, beyond
    ``nu_table[..., -1]`` -> ``s_table[..., -1]``). On flat stretches (repeated distances,
    robot at rest) the first index where the table reaches ``nu`` is used
    (``searchsorted(side="left")``), so the result is deterministic. Differentiable w.r.t.
    ``nu`` and ``s_table``.

    Parameters
    ----------
    nu : Tensor, shape (E,) or (E, Q)
        Query distance(s) in metres (one or ``Q`` per experiment).
    nu_table : Tensor, shape (E, L, T)
        Distance of each stored roll-out, nondecreasing along ``T``.
    s_table : Tensor, shape (E, L, T)
        Phase of each stored roll-out at the same steps.

    Returns
    -------
    Tensor, shape (E, L) or (E, L, Q)
    """
    if nu_table.ndim != 3:
        raise ValueError(f"nu_table must have shape (E, L, T), got {tuple(nu_table.shape)}")
    if s_table.shape != nu_table.shape:
        raise ValueError(
            f"s_table must have shape {tuple(nu_table.shape)}, got {tuple(s_table.shape)}"
        )
    E, L, T = nu_table.shape
    if nu.ndim not in (1, 2) or nu.shape[0] != E:
        raise ValueError(f"nu must have shape (E,) or (E, Q) with E={E}, got {tuple(nu.shape)}")
    squeeze = nu.ndim == 1
    q = nu.unsqueeze(-1) if squeeze else nu  # (E, Q)
    q = q.to(nu_table.dtype).unsqueeze(1).expand(E, L, q.shape[-1]).contiguous()  # (E, L, Q)
    tab = nu_table.contiguous()
    idx = torch.searchsorted(tab, q, side="left")  # first i with tab[i] >= q
    hi = idx.clamp(1, T - 1) if T > 1 else idx.clamp(0, 0)
    lo = (hi - 1).clamp_min(0)
    nu_lo, nu_hi = tab.gather(-1, lo), tab.gather(-1, hi)
    s_lo, s_hi = s_table.gather(-1, lo), s_table.gather(-1, hi)
    den = nu_hi - nu_lo
    pos = den > 0
    frac = torch.where(pos, (q - nu_lo) / torch.where(pos, den, torch.ones_like(den)), 1.0)
    frac = frac.clamp(0.0, 1.0)
    s = s_lo + frac * (s_hi - s_lo)
    s = torch.where(idx == 0, s_table[..., :1].expand_as(s), s)
    s = torch.where(idx >= T, s_table[..., -1:].expand_as(s), s)
    return s.squeeze(-1) if squeeze else s


def auxiliary_phase(
    s_j: Tensor,
    terminal_cost: Tensor,
    valid: Tensor,
    fallback: Tensor | None = None,
    inverse_cost: Tensor | None = None,
) -> Tensor:
    """Auxiliary phase of eq. (22): phase estimates averaged with weights ``1 / c_{t,j}``.

    ``s_a = sum_j s_j / c_{t,j} / sum_j 1 / c_{t,j}`` over the valid stored roll-outs.

    Parameters
    ----------
    s_j : Tensor, shape (E, L) or (E, L, Q)
        Phase estimates from :func:`phase_at_distance`.
    terminal_cost : Tensor, shape (E, L)
        Terminal costs ``c_t`` of the stored roll-outs; must be > 0 where valid.
    valid : Tensor of bool, shape (E, L)
    fallback : Tensor, shape (E,) or (E, Q), or None
        Returned for experiments without any valid roll-out (e.g. the nominal time-based
        phase). If None, such experiments raise ValueError.
    inverse_cost : Tensor, shape (E, L), or None
        ``1 / c_t`` at (at least) every valid entry, computed once by a caller that asks
        for many phases of the same stored roll-outs with ``valid`` a subset of theirs
        (:func:`inverse_costs`, which checks the costs): the same result, fewer operations.

    Returns
    -------
    Tensor, shape (E,) or (E, Q)
    """
    if s_j.ndim not in (2, 3):
        raise ValueError(f"s_j must have shape (E, L) or (E, L, Q), got {tuple(s_j.shape)}")
    EL = tuple(s_j.shape[:2])
    if terminal_cost.shape != EL:
        raise ValueError(f"terminal_cost must have shape {EL}, got {tuple(terminal_cost.shape)}")
    if valid.shape != EL or valid.dtype != torch.bool:
        raise ValueError(f"valid must be a bool tensor of shape {EL}")
    out_shape = (EL[0], *s_j.shape[2:])
    if fallback is not None and fallback.shape != out_shape:
        raise ValueError(f"fallback must have shape {out_shape}, got {tuple(fallback.shape)}")
    any_valid = valid.any(-1)
    if fallback is None and not bool(any_valid.all()):
        raise ValueError("some experiment has no valid roll-out and no fallback was given")
    if inverse_cost is None:
        inverse_cost = inverse_costs(terminal_cost.to(s_j.dtype), valid)
    inverse_cost = inverse_cost.to(s_j.dtype)
    inv = torch.where(valid, inverse_cost, torch.zeros_like(inverse_cost))
    if s_j.ndim == 3:
        inv = inv.unsqueeze(-1)
        any_valid = any_valid.unsqueeze(-1)
    s_masked = torch.where(inv > 0, s_j, torch.zeros_like(s_j))
    num = (inv * s_masked).sum(1)
    den = inv.sum(1)
    sa = num / torch.where(den > 0, den, torch.ones_like(den))
    if fallback is None:
        return sa
    return torch.where(any_valid, sa, fallback.to(sa.dtype))


def inverse_costs(terminal_cost: Tensor, valid: Tensor) -> Tensor:
    """The weights ``1 / c_{t,j}`` (E, L) of eq. (22) at the ``valid`` (E, L) entries (1
    elsewhere); raises ValueError where a valid entry's terminal cost is not > 0."""
    c = terminal_cost
    if bool((valid & ~(c > 0)).any()):
        raise ValueError("terminal costs of valid roll-outs must be > 0 for eq. (22)")
    return 1.0 / torch.where(valid, c, torch.ones_like(c))


def pad_after(signal: Tensor, lengths: Tensor) -> Tensor:
    """Hold the last valid value of prematurely finished roll-outs until the end.

    Parameters
    ----------
    signal : Tensor, shape (B, T, ...)
        Time along dim 1.
    lengths : Tensor of int, shape (B,)
        Number of valid steps, ``1 <= lengths <= T``.

    Returns
    -------
    Tensor, shape (B, T, ...)
        ``out[b, k] = signal[b, min(k, lengths[b] - 1)]``; rows with ``lengths == T`` are
        unchanged.
    """
    if signal.ndim < 2:
        raise ValueError(f"signal must have shape (B, T, ...), got {tuple(signal.shape)}")
    B, T = signal.shape[:2]
    if lengths.shape != (B,) or lengths.is_floating_point() or lengths.dtype == torch.bool:
        raise ValueError(f"lengths must be an integer tensor of shape ({B},)")
    if bool(((lengths < 1) | (lengths > T)).any()):
        raise ValueError(f"lengths must lie in [1, T={T}]")
    k = torch.arange(T, device=signal.device)
    idx = torch.minimum(k.unsqueeze(0), (lengths.to(signal.device) - 1).unsqueeze(1))  # (B, T)
    idx = idx.view(B, T, *([1] * (signal.ndim - 2))).expand_as(signal)
    return signal.gather(1, idx)
