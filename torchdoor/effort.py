"""How hard and how smoothly a roll-out pushed: figures of the wrench the arm applied at the grip.

The paper's future work asks for openings that "minimize applied forces and assure smoother
policies"; these are the figures that measure it, batched over K roll-outs from a wrench a
roll-out records at the learning rate — the learner takes ``RolloutResult.grip_wrench``, what
reached the mechanism through the grasp (the mean [F; M] over each learning interval of ``dt``
seconds, base frame), not the commanded ``wrench``, part of which the arm's own joint damping
absorbs. Samples at and past a roll-out's ``length`` are padding and never count.

Per roll-out, shape (K,):

* ``peak_force`` — the largest |F| of a learning sample, N (a 0.1 s mean at the default rate,
  so a shorter spike counts at its mean over the interval);
* ``rms_force`` — sqrt(mean |F|^2) over the roll-out's samples, N;
* ``peak_torque``, ``rms_torque`` — the same for the torque M, N m;
* ``against_motion`` — the mean over the roll-out's samples of the force component that opposes
  the tool's motion, max(0, -F . v / |v|), N: force spent braking a motion (zero where the tool
  moves slower than ``v_min``, and at the first sample, which has no velocity);
* ``force_rate`` — smoothness: sqrt(mean |F_k - F_{k-1}|^2) / dt over consecutive samples of
  the roll-out, N/s (0 for a roll-out of one sample). Lower is smoother.

Everything is differentiable in ``wrench`` (``peak_*`` through their arg-max), device-agnostic
and dtype-preserving.
"""

from __future__ import annotations

import torch
from torch import Tensor

FIGURES = (
    "peak_force",
    "rms_force",
    "peak_torque",
    "rms_torque",
    "against_motion",
    "force_rate",
)
"""The names :func:`wrench_figures` returns, in report order (``UNITS`` also names the
learner's ``commanded_peak_force``: :func:`wrench_figures`' peak of the commanded wrench)."""

UNITS = {
    "peak_force": "N",
    "rms_force": "N",
    "peak_torque": "N m",
    "rms_torque": "N m",
    "against_motion": "N",
    "force_rate": "N/s",
    "commanded_peak_force": "N",
}


def _masked_mean(x: Tensor, mask: Tensor) -> Tensor:
    """Mean of ``x`` (K, T) over the samples where ``mask`` (K, T) holds; 0 where none does."""
    n = mask.sum(-1).clamp_min(1)
    return torch.where(mask, x, torch.zeros_like(x)).sum(-1) / n


def wrench_figures(
    wrench: Tensor, tool_pos: Tensor, length: Tensor, dt: float, v_min: float = 1e-3
) -> dict[str, Tensor]:
    """The figures of :data:`FIGURES` for K roll-outs.

    Args:
        wrench: (K, T, 6) applied [F; M] per learning sample, N and N m, base frame.
        tool_pos: (K, T, 3) tool position at the end of each sample, m, base frame.
        length: (K,) long, the samples each roll-out recorded (the rest is padding).
        dt: seconds per sample (``rollout.learn_dt``).
        v_min: tool speed (m/s) below which a sample has no direction of motion.

    Returns:
        name -> (K,) tensor, units as in :data:`UNITS`.
    """
    K, T, _ = wrench.shape
    steps = torch.arange(T, device=wrench.device)
    valid = steps.view(1, T) < length.view(K, 1).to(wrench.device)  # (K, T)
    force, torque = wrench[..., :3], wrench[..., 3:6]
    f2 = force.pow(2).sum(-1)
    m2 = torque.pow(2).sum(-1)
    zero = torch.zeros((), dtype=wrench.dtype, device=wrench.device)
    # the norm's gradient at 0 is undefined; the peak of an all-zero roll-out is 0 either way
    f_norm = torch.where(f2 > 0, f2.clamp_min(1e-30).sqrt(), zero)
    m_norm = torch.where(m2 > 0, m2.clamp_min(1e-30).sqrt(), zero)
    peak_force = torch.where(valid, f_norm, zero).amax(-1)
    peak_torque = torch.where(valid, m_norm, zero).amax(-1)
    rms_force = _masked_mean(f2, valid).clamp_min(0).sqrt()
    rms_torque = _masked_mean(m2, valid).clamp_min(0).sqrt()

    # velocity over each sample from consecutive positions; the first sample has none
    vel = torch.zeros_like(tool_pos)
    vel[:, 1:] = (tool_pos[:, 1:] - tool_pos[:, :-1]) / dt
    speed = vel.norm(dim=-1)
    moving = valid & (speed > v_min)
    direction = vel / torch.where(moving, speed, torch.ones_like(speed)).unsqueeze(-1)
    opposing = (-(force * direction.to(force.dtype)).sum(-1)).clamp_min(0)
    against = torch.where(moving, opposing, zero).sum(-1) / valid.sum(-1).clamp_min(1)

    pair = valid[:, 1:] & valid[:, :-1]  # consecutive samples of the roll-out
    d2 = (force[:, 1:] - force[:, :-1]).pow(2).sum(-1)
    rate = _masked_mean(d2, pair).clamp_min(0).sqrt() / dt
    return {
        "peak_force": peak_force,
        "rms_force": rms_force,
        "peak_torque": peak_torque,
        "rms_torque": rms_torque,
        "against_motion": against,
        "force_rate": rate,
    }


__all__ = ["FIGURES", "UNITS", "wrench_figures"]
