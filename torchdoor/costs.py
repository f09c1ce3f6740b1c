"""Costs of a roll-out (paper Sec. III-B), batched over experiments.

Intermediate cost, per learning sample of length ``learn_dt`` (an integral of (13)):

    c_i(k) = (w_v * | v_d - |p_dot(k)| | + 1/2 R |u(k)|^2) * learn_dt

Terminal cost:

    c_t = t_o                                             if the mechanism opened (s)
    c_t = C_fail + w_f * (1 - clamp(phi / phi_d, 0, 1))   otherwise
    c_t = C_fail + w_f                                    if the roll-out ended in a fault

and a faulty roll-out's intermediate costs are those of a tool that never moved.

and, once an experiment has a policy that opens the mechanism on its own (its refinement), each
of its openings also pays for the force it applied at the grip (gentleness), and each
of its failures pays the largest such cost, so that every failure still costs more than every
opening:

    f(k) = 1/2 R_F |F(k)|^2 * learn_dt                     (R_F = ``force_weight``)
    c_t += 1/2 R_F F_max^2 * T                             (a refining experiment's failure)

over the opening's recorded samples (:func:`opening_force_costs`, :func:`refining_failure_offset`).
An experiment still searching is costed exactly as without them.

Here u is the policy's share of the applied wrench (learned profile plus exploration noise,
without what the controller adds: the control cost of (13) on the policy, as in PI², where it
penalises the parameters and not the environment's feedback), R = ``control_weight`` I, and
``C_fail = T + (w_v v_d + R u_max^2 / 2) T``. The paper's ``10 (phi_d - phi)`` puts some
failures below some successes (``DESIGN.md``: a door that never opens cost <= 5.2, a slow
success ~5.8);
``C_fail`` is the largest cost a success can reach (opening at the last instant, having stood
still throughout), so every failure costs more than every success. Normalising by ``phi_d``
makes one set of weights serve angles (rad) and distances (m).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeVar

import torch
from torch import Tensor

from torchdoor.config import require

T = TypeVar("T", float, Tensor)


@dataclass(frozen=True)
class CostConfig:
    """Weights of the costs.

    Attributes:
        speed_weight: w_v of the intermediate cost (paper: 10), per m/s.
        fail_weight: w_f of the failure term (paper: 10), per fraction of the target.
        control_weight: R of the control cost in (13), per N^2 s, on the policy's share of
            the wrench.
        force_weight: R_F of the force cost of an opening in an experiment's refinement, per
            N^2 s (:func:`opening_force_costs`); 0 = off (the paper's costs).
    """

    speed_weight: float = 10.0
    fail_weight: float = 10.0
    control_weight: float = 0.001
    force_weight: float = 0.0

    def __post_init__(self) -> None:
        require(self.speed_weight >= 0, "speed_weight", "must be >= 0")
        require(self.fail_weight > 0, "fail_weight", "must be > 0")
        require(self.control_weight >= 0, "control_weight", "must be >= 0")
        require(self.force_weight >= 0, "force_weight", "must be >= 0")

    def step_rate(self, speed: T, wrench_sq: T, v_d: float) -> T:
        """The intermediate cost per second, ``w_v |v_d - |p_dot|| + R |u|^2 / 2``.

        ``speed`` (m/s) and ``wrench_sq`` (the policy wrench's squared norm, already capped at
        ``max_wrench**2``) are floats or tensors of one shape; the result has it too.
        """
        return self.speed_weight * abs(v_d - speed) + 0.5 * self.control_weight * wrench_sq

    def worst_rate(self, v_d: float, max_wrench: float) -> float:
        """:meth:`step_rate` of a tool standing still under the largest wrench: per second."""
        return self.step_rate(0.0, max_wrench**2, v_d)

    def failure_offset(self, episode_length: float, v_d: float, max_wrench: float) -> float:
        """C_fail: the largest cost any successful roll-out can reach."""
        return episode_length * (1.0 + self.worst_rate(v_d, max_wrench))

    def failure_cost(self, progress: T, c_fail: float) -> T:
        """The terminal cost of a failure that reached ``progress`` (fraction of the target in
        [0, 1], float or tensor): ``C_fail + w_f (1 - progress)``."""
        return c_fail + self.fail_weight * (1.0 - progress)


def rollout_costs(
    speed: Tensor,
    wrench: Tensor,
    success: Tensor,
    time_to_open: Tensor,
    final_opening: Tensor,
    fault: Tensor,
    target: float,
    v_d: float,
    learn_dt: float,
    episode_length: float,
    cfg: CostConfig,
    max_wrench: float,
) -> tuple[Tensor, Tensor]:
    """Intermediate and terminal costs.

    Args:
        speed: tool speed per learning sample (E, T), m/s, padded after the end.
        wrench: the policy's wrench per learning sample (E, T, 6), N and N m.
        success: (E,) bool. time_to_open: (E,) s. final_opening: (E,) rad or m.
        fault: (E,) long, 0 = none.
        target: phi_d (rad or m). v_d: desired speed (m/s). learn_dt, episode_length: s.
        max_wrench: the norm cap of the applied wrench (bounds the control cost).

    Returns:
        ``step_costs`` (E, T) and ``terminal`` (E,), both > 0 where it matters for (22).
    """
    step = cfg.step_rate(speed, wrench.pow(2).sum(-1).clamp(max=max_wrench**2), v_d) * learn_dt
    # a fault voids the roll-out: it is charged as if the tool had stood still throughout, so
    # no faulty roll-out can look cheaper than an honest failure
    worst = cfg.worst_rate(v_d, max_wrench) * learn_dt
    step = torch.where((fault != 0).unsqueeze(-1), torch.full_like(step, worst), step)
    progress = (final_opening / target).clamp(0.0, 1.0)
    c_fail = cfg.failure_offset(episode_length, v_d, max_wrench)
    fail = cfg.failure_cost(progress, c_fail)
    fail = torch.where(fault != 0, torch.full_like(fail, cfg.failure_cost(0.0, c_fail)), fail)
    terminal = torch.where(success, time_to_open.to(fail.dtype), fail)
    return step, terminal


def opening_force_costs(
    applied: Tensor,
    success: Tensor,
    length: Tensor,
    learn_dt: float,
    cfg: CostConfig,
    max_wrench: float,
) -> Tensor:
    """The force cost ``1/2 R_F |F|^2 learn_dt`` per learning sample of each opening.

    Args:
        applied: the wrench per learning sample (E, T, 6) N and N m (the force is its first
            three entries); the learner passes what reached the mechanism through the grasp.
        success: (E,) bool; a failure pays nothing.
        length: (E,) samples each roll-out recorded; the padding after an opening pays nothing.
        learn_dt: s per sample. max_wrench: the cap of |F| (N).

    Returns:
        (E, T) costs, 0 where not an opening's recorded sample.
    """
    f_sq = applied[..., :3].pow(2).sum(-1).clamp(max=max_wrench**2)
    steps = torch.arange(f_sq.shape[-1], device=f_sq.device)
    priced = success.unsqueeze(-1) & (steps < length.unsqueeze(-1))
    return torch.where(priced, 0.5 * cfg.force_weight * f_sq * learn_dt, 0.0)


def refining_failure_offset(cfg: CostConfig, episode_length: float, max_wrench: float) -> float:
    """What a refining experiment's failure pays on top of ``C_fail``: the force cost of the
    largest force held for a whole episode, ``1/2 R_F F_max^2 T``, the most an opening can pay."""
    return 0.5 * cfg.force_weight * max_wrench**2 * episode_length
