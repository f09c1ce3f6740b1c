"""A synthetic :class:`RolloutResult` for learner tests that need no simulator."""

from __future__ import annotations

import torch

from torchdoor.interface import RolloutResult


def synthetic_result(success: torch.Tensor, T: int, wrench: torch.Tensor | None = None):
    """E roll-outs (E = len(success)) of T samples: steady 0.01 m per sample of distance, the
    canonical phase, no fault; a success opened 0.3 at 2 s, a failure stayed at 0 for 6 s."""
    E = success.shape[0]
    z = torch.zeros(E, T)
    return RolloutResult(
        wrench=torch.zeros(E, T, 6) if wrench is None else wrench,
        policy_wrench=torch.zeros(E, T, 6),
        speed=z,
        ang_speed=z,
        distance=torch.cumsum(torch.full((E, T), 0.01), -1),
        phase=torch.linspace(1, 0.05, T).expand(E, T).contiguous(),
        phase_mean=torch.linspace(1, 0.05, T).expand(E, T).contiguous(),
        controller=z,
        opening=z,
        handle=z,
        latched=torch.ones(E, T, dtype=torch.bool),
        tool_pos=torch.zeros(E, T, 3),
        length=torch.full((E,), T),
        success=success,
        time_to_open=torch.where(success, 2.0, 6.0),
        max_opening=torch.where(success, 0.3, 0.0),
        final_opening=torch.where(success, 0.3, 0.0),
        fault=torch.zeros(E, dtype=torch.long),
        max_grasp_error=torch.zeros(E),
        grip_wrench=torch.zeros(E, T, 6) if wrench is None else wrench.clone(),
        max_mechanism_opening=torch.where(success, 0.3, 0.0),
    )
