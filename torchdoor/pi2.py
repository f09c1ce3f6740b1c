"""PI² policy improvement with an importance sampler (paper Sec. III, eq. 14).

Everything is batched over ``E`` independent learning experiments (e.g. several seeds or
several doors learned in parallel). Shapes:

* ``E`` experiments, ``L`` roll-outs kept in the importance sampler,
* ``D`` policy dimensions (e.g. 6: force + torque), ``M`` RBF kernels per dimension,
* ``T`` time steps per (padded) roll-out.

The update implemented here is the *reward-weighted averaging* form of PI² used with an
importance sampler (Stulp & Sigaud, "Path integral policy improvement with covariance
matrix adaptation"; the paper's ref. [9]): the new parameters are a probability-weighted
average of the **absolute** parameter vectors of the ``L`` best roll-outs seen so far,
rather than the mean plus a weighted average of the exploration noise of the current batch
(Theodorou et al. 2010). The two coincide when every roll-out is sampled around the same
mean. The per-time-step variant keeps Theodorou's temporal averaging with weights
``a(k) = T - k`` and the basis activations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import torch
from torch import Tensor

__all__ = [
    "PI2",
    "ImportanceSampler",
    "NoiseSchedule",
    "cost_to_go",
    "episodic_update",
    "episodic_weights",
    "pi2_timestep_weights",
    "pi2_update",
]


def _exp_weights(cost: Tensor, valid: Tensor, h: float, dim: int, min_range: float = 0.0) -> Tensor:
    """``softmax(-h (S - min S) / max(max S - min S, min_range))`` over ``dim`` (``valid`` only).

    ``min_range`` (cost units, default 0 = the scale-free form) is the smallest cost difference
    treated as decisive: where all roll-outs lie within it, the weights stay close to uniform
    instead of turning noise-sized differences into a winner-takes-all choice.
    """
    if not h > 0:
        raise ValueError(f"h must be > 0, got {h}")
    v = valid
    zero = torch.zeros((), dtype=cost.dtype, device=cost.device)
    inf = torch.full((), float("inf"), dtype=cost.dtype, device=cost.device)
    c = torch.where(v, cost, zero)  # invalid entries may hold garbage (NaN/inf)
    cmin = torch.where(v, c, inf).amin(dim=dim, keepdim=True)
    cmax = torch.where(v, c, -inf).amax(dim=dim, keepdim=True)
    rng = (cmax - cmin).clamp_min(min_range)
    ok = torch.isfinite(rng) & (rng > 0)
    rng_safe = torch.where(ok, rng, torch.ones_like(rng))
    cmin_safe = torch.where(torch.isfinite(cmin), cmin, zero)
    norm = torch.where(ok, (c - cmin_safe) / rng_safe, torch.zeros_like(c))
    logits = torch.where(v, -h * norm, -inf)
    p = torch.softmax(logits, dim=dim)
    any_valid = v.any(dim=dim, keepdim=True)
    return torch.where(any_valid & v, p, torch.zeros_like(p))


def pi2_timestep_weights(
    cost_to_go: Tensor, valid: Tensor, h: float = 10.0, min_range: float = 0.0
) -> Tensor:
    """Per-time-step roll-out probabilities of PI².

    ``P_j(k) = exp(-h S~_j(k)) / sum_l exp(-h S~_l(k))`` with
    ``S~ = (S - min_l S) / (max_l S - min_l S)`` over the valid roll-outs at each step.

    Parameters
    ----------
    cost_to_go : Tensor, shape (E, L, T)
        Cost-to-go ``S_j(k)`` of each stored roll-out (see :func:`cost_to_go`).
    valid : Tensor of bool, shape (E, L)
        Which buffer slots hold a roll-out.
    h : float
        Eliteness parameter (> 0), dimensionless.

    Returns
    -------
    Tensor, shape (E, L, T)
        Sums to 1 over ``L`` for every ``(e, k)`` with at least one valid roll-out (all
        zeros otherwise); 0 for invalid roll-outs; equal weights where all valid
        costs-to-go tie. Invariant to shifting and positive scaling of the costs.
    """
    if cost_to_go.ndim != 3:
        raise ValueError(f"cost_to_go must have shape (E, L, T), got {tuple(cost_to_go.shape)}")
    if valid.shape != cost_to_go.shape[:2] or valid.dtype != torch.bool:
        raise ValueError(
            f"valid must be a bool tensor of shape (E, L)={tuple(cost_to_go.shape[:2])}, "
            f"got {valid.dtype} {tuple(valid.shape)}"
        )
    return _exp_weights(cost_to_go, valid.unsqueeze(-1), h, dim=1, min_range=min_range)


def episodic_weights(
    cost: Tensor, valid: Tensor, h: float = 10.0, min_range: float = 0.0
) -> Tensor:
    """Episodic (PI^BB) roll-out probabilities ``w ∝ exp(-h (J - min J) / (max J - min J))``.

    Parameters
    ----------
    cost : Tensor, shape (E, L)
        Total cost ``J`` of each stored roll-out.
    valid : Tensor of bool, shape (E, L)
    h : float
        Eliteness parameter (> 0).

    Returns
    -------
    Tensor, shape (E, L)
        Sums to 1 over ``L`` for experiments with a valid roll-out (zeros otherwise).
    """
    if cost.ndim != 2:
        raise ValueError(f"cost must have shape (E, L), got {tuple(cost.shape)}")
    if valid.shape != cost.shape or valid.dtype != torch.bool:
        raise ValueError(
            f"valid must be a bool tensor of shape {tuple(cost.shape)}, "
            f"got {valid.dtype} {tuple(valid.shape)}"
        )
    return _exp_weights(cost, valid, h, dim=1, min_range=min_range)


def cost_to_go(step_costs: Tensor, terminal: Tensor) -> Tensor:
    """Cost-to-go ``S(k) = terminal + sum_{i >= k} step_costs[i]``.

    Parameters
    ----------
    step_costs : Tensor, shape (..., T)
        Intermediate costs per step (already multiplied by ``dt`` if they are rates).
    terminal : Tensor, shape (...)
        Terminal cost.

    Returns
    -------
    Tensor, shape (..., T)
    """
    if step_costs.ndim < 1:
        raise ValueError("step_costs must have at least one (time) dimension")
    if terminal.shape != step_costs.shape[:-1]:
        raise ValueError(
            f"terminal must have shape {tuple(step_costs.shape[:-1])}, got {tuple(terminal.shape)}"
        )
    rev = torch.flip(torch.cumsum(torch.flip(step_costs, dims=(-1,)), dim=-1), dims=(-1,))
    return rev + terminal.unsqueeze(-1)


def pi2_update(weights: Tensor, P: Tensor, features: Tensor, time_weighting: bool = True) -> Tensor:
    """Per-time-step PI² parameter update (reward-weighted averaging form).

    ``w_i = sum_k a(k) psi_i(k) sum_j P_j(k) w_{j,i} / sum_k a(k) psi_i(k)``,
    ``a(k) = T - k`` (``k = 0..T-1``) if ``time_weighting`` else 1 (Theodorou et al. 2010,
    Stulp's implementation). ``w_{j,i}`` are the absolute weights of stored roll-out ``j``.

    Parameters
    ----------
    weights : Tensor, shape (E, L, D, M)
        Policy weights of the stored roll-outs (invalid slots must carry ``P = 0``).
    P : Tensor, shape (E, L, T)
        Probabilities from :func:`pi2_timestep_weights`.
    features : Tensor, shape (T, M)
        Basis activations ``psi_i(k)`` along the (nominal) phase grid, non-negative.
    time_weighting : bool

    Returns
    -------
    Tensor, shape (E, D, M)
        New weights. Experiments without a valid roll-out (``P = 0``) get zeros.
    """
    if weights.ndim != 4:
        raise ValueError(f"weights must have shape (E, L, D, M), got {tuple(weights.shape)}")
    E, L, _, M = weights.shape
    if P.ndim != 3 or P.shape[:2] != (E, L):
        raise ValueError(f"P must have shape (E, L, T)=({E}, {L}, T), got {tuple(P.shape)}")
    T = P.shape[2]
    if features.shape != (T, M):
        raise ValueError(f"features must have shape (T, M)=({T}, {M}), got {tuple(features.shape)}")
    if time_weighting:
        a = torch.arange(T, 0, -1, dtype=P.dtype, device=P.device)
    else:
        a = torch.ones(T, dtype=P.dtype, device=P.device)
    aw = a.unsqueeze(-1) * features.to(P.dtype)  # (T, M)
    den = aw.sum(0)  # (M,)
    if bool((den <= 0).any()):
        raise ValueError("every basis function must be active somewhere on the grid")
    G = torch.einsum("elt,tm->elm", P, aw) / den  # (E, L, M): per-kernel roll-out weights
    return torch.einsum("elm,eldm->edm", G.to(weights.dtype), weights)


def episodic_update(weights: Tensor, w: Tensor) -> Tensor:
    """Episodic update ``sum_j w_j W_j``.

    Parameters
    ----------
    weights : Tensor, shape (E, L, D, M)
    w : Tensor, shape (E, L)
        Probabilities from :func:`episodic_weights`.

    Returns
    -------
    Tensor, shape (E, D, M)
    """
    if weights.ndim != 4:
        raise ValueError(f"weights must have shape (E, L, D, M), got {tuple(weights.shape)}")
    if w.shape != weights.shape[:2]:
        raise ValueError(f"w must have shape {tuple(weights.shape[:2])}, got {tuple(w.shape)}")
    return torch.einsum("el,eldm->edm", w.to(weights.dtype), weights)


class ImportanceSampler:
    """Fixed-capacity buffer of the ``L`` best roll-outs of each of ``E`` experiments.

    All storage is preallocated; insertion is vectorised over experiments.

    Parameters
    ----------
    n_experiments, capacity, n_dims, n_kernels, n_steps : int
        ``E``, ``L``, ``D``, ``M``, ``T``.
    extras : dict[str, tuple[int, ...]] or None
        Additional per-roll-out tensors, by name and per-roll-out shape, e.g.
        ``{"distance": (T,), "phase": (T,)}`` for phase alignment; stored as
        ``extras[name]`` of shape ``(E, L, *shape)``.
    dtype, device
        Of the floating buffers.

    Attributes
    ----------
    weights : (E, L, D, M)      policy weights of each kept roll-out
    step_costs : (E, L, T)      intermediate costs
    terminal_cost : (E, L)
    total_cost : (E, L)         ``terminal_cost + step_costs.sum(-1)``
    valid : (E, L) bool         slot occupied
    stamp : (E, L) long         index of the roll-out (per experiment, from 0) held in a slot
    n_seen : (E,) long          roll-outs offered so far (``mask``-ed ones not counted)
    extras : dict[str, Tensor]

    Notes
    -----
    A new roll-out is kept if the buffer is not full or its total cost is strictly below
    the worst kept one, which it then replaces; among equally bad kept roll-outs the most
    recent is evicted. The buffer therefore always holds the ``L`` smallest costs, ties
    broken in favour of the earlier roll-out. Roll-outs with a non-finite total cost are
    rejected. Free slots are filled lowest index first.
    """

    def __init__(
        self,
        n_experiments: int,
        capacity: int,
        n_dims: int,
        n_kernels: int,
        n_steps: int,
        extras: dict[str, tuple[int, ...]] | None = None,
        dtype: torch.dtype = torch.float32,
        device: torch.device | str = "cpu",
    ) -> None:
        for name, val in (
            ("n_experiments", n_experiments),
            ("capacity", capacity),
            ("n_dims", n_dims),
            ("n_kernels", n_kernels),
            ("n_steps", n_steps),
        ):
            if int(val) < 1:
                raise ValueError(f"{name} must be >= 1, got {val}")
        E, L = int(n_experiments), int(capacity)
        self.n_experiments, self.capacity = E, L
        self.n_dims, self.n_kernels, self.n_steps = int(n_dims), int(n_kernels), int(n_steps)
        kw = {"dtype": dtype, "device": device}
        self.weights = torch.zeros(E, L, self.n_dims, self.n_kernels, **kw)
        self.step_costs = torch.zeros(E, L, self.n_steps, **kw)
        self.terminal_cost = torch.zeros(E, L, **kw)
        self.total_cost = torch.full((E, L), float("inf"), **kw)
        self.valid = torch.zeros(E, L, dtype=torch.bool, device=device)
        self.stamp = torch.full((E, L), -1, dtype=torch.long, device=device)
        self.n_seen = torch.zeros(E, dtype=torch.long, device=device)
        self.extra_shapes = {k: tuple(int(d) for d in v) for k, v in (extras or {}).items()}
        self.extras = {k: torch.zeros(E, L, *shp, **kw) for k, shp in self.extra_shapes.items()}

    @property
    def dtype(self) -> torch.dtype:
        return self.weights.dtype

    @property
    def device(self) -> torch.device:
        return self.weights.device

    def add(
        self,
        weights: Tensor,
        step_costs: Tensor,
        terminal_cost: Tensor,
        extras: dict[str, Tensor] | None = None,
        mask: Tensor | None = None,
    ) -> Tensor:
        """Offer one new roll-out per experiment.

        Parameters
        ----------
        weights : Tensor, shape (E, D, M)
        step_costs : Tensor, shape (E, T)
        terminal_cost : Tensor, shape (E,)
        extras : dict[str, Tensor (E, *shape)] or None
            Must provide every extra declared at construction (and no other).
        mask : Tensor of bool, shape (E,), or None
            Experiments that actually offer a roll-out (default: all).

        Returns
        -------
        Tensor of bool, shape (E,)
            Which experiments kept the new roll-out.
        """
        E, L = self.n_experiments, self.capacity
        exp_w = (E, self.n_dims, self.n_kernels)
        if weights.shape != exp_w:
            raise ValueError(f"weights must have shape {exp_w}, got {tuple(weights.shape)}")
        if step_costs.shape != (E, self.n_steps):
            raise ValueError(
                f"step_costs must have shape {(E, self.n_steps)}, got {tuple(step_costs.shape)}"
            )
        if terminal_cost.shape != (E,):
            raise ValueError(
                f"terminal_cost must have shape ({E},), got {tuple(terminal_cost.shape)}"
            )
        extras = extras or {}
        if set(extras) != set(self.extra_shapes):
            raise ValueError(
                f"extras must have exactly the keys {sorted(self.extra_shapes)}, "
                f"got {sorted(extras)}"
            )
        for k, shp in self.extra_shapes.items():
            if extras[k].shape != (E, *shp):
                raise ValueError(
                    f"extras[{k!r}] must have shape {(E, *shp)}, got {tuple(extras[k].shape)}"
                )
        if mask is None:
            mask = torch.ones(E, dtype=torch.bool, device=self.device)
        elif mask.shape != (E,) or mask.dtype != torch.bool:
            raise ValueError(f"mask must be a bool tensor of shape ({E},)")
        mask = mask.to(self.device)

        step_costs = step_costs.to(self.dtype)
        terminal_cost = terminal_cost.to(self.dtype)
        total = terminal_cost + step_costs.sum(-1)  # (E,)

        full = self.valid.all(-1)
        slots = torch.arange(L, device=self.device)
        # first free slot (lowest index)
        free_slot = torch.where(self.valid, L, slots).amin(-1).clamp_max(L - 1)
        # worst kept roll-out; among ties the most recent one
        neg_inf = torch.full((), float("-inf"), dtype=self.dtype, device=self.device)
        kept_cost = torch.where(self.valid, self.total_cost, neg_inf)
        worst_cost = kept_cost.amax(-1)
        is_worst = self.valid & (kept_cost == worst_cost.unsqueeze(-1))
        worst_slot = torch.where(is_worst, self.stamp, -1).argmax(-1)
        slot = torch.where(full, worst_slot, free_slot)
        accept = mask & torch.isfinite(total) & (~full | (total < worst_cost))

        rows = torch.nonzero(accept, as_tuple=True)[0]
        cols = slot[rows]
        self.weights[rows, cols] = weights[rows].to(self.dtype)
        self.step_costs[rows, cols] = step_costs[rows]
        self.terminal_cost[rows, cols] = terminal_cost[rows]
        self.total_cost[rows, cols] = total[rows]
        self.valid[rows, cols] = True
        self.stamp[rows, cols] = self.n_seen[rows]
        for k, buf in self.extras.items():
            buf[rows, cols] = extras[k][rows].to(self.dtype)
        self.n_seen += mask.long()
        return accept

    def best(self) -> Tensor:
        """Slot of the cheapest kept roll-out per experiment, shape (E,) long (-1 if empty).

        Ties go to the earliest roll-out.
        """
        inf = torch.full((), float("inf"), dtype=self.dtype, device=self.device)
        cost = torch.where(self.valid, self.total_cost, inf)
        cmin = cost.amin(-1, keepdim=True)
        big = torch.iinfo(torch.long).max
        cand = self.valid & (cost == cmin)
        idx = torch.where(cand, self.stamp, big).argmin(-1)
        return torch.where(self.valid.any(-1), idx, -1)

    def best_weights(self) -> Tensor:
        """Weights of the cheapest kept roll-out, shape (E, D, M) (zeros if empty)."""
        b = self.best()
        w = self.weights[torch.arange(self.n_experiments, device=self.device), b.clamp_min(0)]
        return torch.where((b >= 0).view(-1, 1, 1), w, torch.zeros_like(w))

    def _tensors(self) -> dict[str, Tensor]:
        d = {
            "weights": self.weights,
            "step_costs": self.step_costs,
            "terminal_cost": self.terminal_cost,
            "total_cost": self.total_cost,
            "valid": self.valid,
            "stamp": self.stamp,
            "n_seen": self.n_seen,
        }
        d.update({f"extras.{k}": v for k, v in self.extras.items()})
        return d

    def state_dict(self) -> dict[str, Tensor]:
        """Copies of all buffers (keys ``weights``, ..., ``extras.<name>``)."""
        return {k: v.detach().clone() for k, v in self._tensors().items()}

    def load_state_dict(self, state: dict[str, Tensor]) -> None:
        """Restore buffers saved by :meth:`state_dict` (shapes must match)."""
        own = self._tensors()
        if set(state) != set(own):
            raise ValueError(f"state keys {sorted(state)} do not match {sorted(own)}")
        for k, buf in own.items():
            if state[k].shape != buf.shape:
                raise ValueError(
                    f"state[{k!r}] has shape {tuple(state[k].shape)}, expected {tuple(buf.shape)}"
                )
            buf.copy_(state[k].to(device=buf.device, dtype=buf.dtype))


@dataclass(frozen=True)
class NoiseSchedule:
    """Exploration variance decaying geometrically with the roll-out index (paper Sec. III-B).

    ``sigma^2(l) = sigma2_0 * decay^l``.

    Parameters
    ----------
    sigma2_0 : float
        Initial variance (> 0), in the squared unit of the weights (e.g. N^2).
    decay : float
        Factor ``alpha`` in ``(0, 1]``.
    """

    sigma2_0: float = 50.0
    decay: float = 0.97

    def __post_init__(self) -> None:
        if not self.sigma2_0 > 0:
            raise ValueError(f"sigma2_0 must be > 0, got {self.sigma2_0}")
        if not 0 < self.decay <= 1:
            raise ValueError(f"decay must be in (0, 1], got {self.decay}")

    def variance(self, rollout_index: int | Tensor) -> float | Tensor:
        """``sigma2_0 * decay ** l``; a Tensor index gives a Tensor of its shape (float)."""
        if isinstance(rollout_index, Tensor):
            idx = rollout_index if rollout_index.is_floating_point() else rollout_index.double()
            return self.sigma2_0 * torch.pow(torch.as_tensor(self.decay, dtype=idx.dtype), idx)
        return self.sigma2_0 * self.decay ** int(rollout_index)

    def std(self, rollout_index: int | Tensor) -> float | Tensor:
        """Standard deviation ``sqrt(variance(l))``."""
        var = self.variance(rollout_index)
        if isinstance(var, Tensor):
            return var.sqrt()
        return var**0.5


@dataclass
class PI2:
    """PI² update from an :class:`ImportanceSampler`.

    Parameters
    ----------
    h : float
        Eliteness parameter.
    mode : {"per_step", "episodic"}
        ``"per_step"``: time-step-wise probabilities from the cost-to-go and the temporal
        projection of :func:`pi2_update`; ``"episodic"``: PI^BB weights from the total cost.
    time_weighting : bool
        Use ``a(k) = T - k`` in the per-step projection.
    min_range : float
        Smallest cost spread treated as decisive (see :func:`_exp_weights`); 0 = scale-free.
    """

    h: float = 10.0
    mode: Literal["per_step", "episodic"] = "per_step"
    time_weighting: bool = True
    min_range: float = 0.0

    def update(
        self,
        sampler: ImportanceSampler,
        features: Tensor,
        mode: Literal["per_step", "episodic"] | None = None,
        h: float | None = None,
    ) -> Tensor:
        """New weights (E, D, M) from the roll-outs in ``sampler``.

        ``features`` (T, M) are the basis activations on the nominal phase grid (only used
        in per-step mode). Experiments with an empty sampler get zeros.
        """
        mode = self.mode if mode is None else mode
        h = self.h if h is None else h
        if mode == "per_step":
            S = cost_to_go(sampler.step_costs, sampler.terminal_cost)
            P = pi2_timestep_weights(S, sampler.valid, h, self.min_range)
            return pi2_update(sampler.weights, P, features, self.time_weighting)
        if mode == "episodic":
            w = episodic_weights(sampler.total_cost, sampler.valid, h, self.min_range)
            return episodic_update(sampler.weights, w)
        raise ValueError(f"mode must be 'per_step' or 'episodic', got {mode!r}")
