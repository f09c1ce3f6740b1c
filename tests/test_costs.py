"""The costs of (13) against hand-computed values, and the env's scalar path against the learner's
batched one (one formula, :class:`torchdoor.costs.CostConfig`, serves both)."""

from __future__ import annotations

import pytest
import torch

from torchdoor.costs import CostConfig, rollout_costs

CFG = CostConfig(speed_weight=10.0, fail_weight=10.0, control_weight=0.001)
V_D, DT, T_EP, MAX_W = 0.2, 0.1, 6.0, 50.0


def test_rollout_costs_closed_form() -> None:
    speed = torch.tensor([[0.0, 0.2, 0.5], [0.1, 0.1, 0.1], [0.3, 0.0, 0.0]], dtype=torch.float64)
    wrench = torch.zeros(3, 3, 6, dtype=torch.float64)
    wrench[0, 0, 0] = 30.0  # 900 N^2
    wrench[1, :, 1] = 100.0  # 10^4 N^2, capped at 50^2
    step, terminal = rollout_costs(
        speed,
        wrench,
        success=torch.tensor([True, False, False]),
        time_to_open=torch.tensor([2.5, 6.0, 6.0], dtype=torch.float64),
        final_opening=torch.tensor([0.45, 0.09, 0.2], dtype=torch.float64),
        fault=torch.tensor([0, 0, 1]),
        target=0.45,
        v_d=V_D,
        learn_dt=DT,
        episode_length=T_EP,
        cfg=CFG,
        max_wrench=MAX_W,
    )
    # w_v |v_d - v| + R |u|^2 / 2, times learn_dt
    assert step[0].tolist() == pytest.approx([(2.0 + 0.45) * DT, 0.0, 3.0 * DT])
    assert step[1].tolist() == pytest.approx([(1.0 + 1.25) * DT] * 3)
    worst = (10.0 * V_D + 0.0005 * MAX_W**2) * DT  # a fault: a tool standing still, full wrench
    assert step[2].tolist() == pytest.approx([worst] * 3)
    c_fail = T_EP * (1.0 + 10.0 * V_D + 0.0005 * MAX_W**2)
    assert CFG.failure_offset(T_EP, V_D, MAX_W) == pytest.approx(c_fail)
    assert terminal.tolist() == pytest.approx([2.5, c_fail + 10.0 * 0.8, c_fail + 10.0])


@pytest.mark.parametrize("speed, wrench_sq", [(0.0, 0.0), (0.13, 412.5), (0.7, 2500.0)])
def test_the_scalar_costs_equal_the_batched_ones(speed: float, wrench_sq: float) -> None:
    """The gymnasium env evaluates the formulas on Python floats, the learner on tensors: the
    same values (float64)."""
    t = torch.tensor([speed], dtype=torch.float64)
    w = torch.tensor([wrench_sq], dtype=torch.float64)
    assert CFG.step_rate(speed, wrench_sq, V_D) == CFG.step_rate(t, w, V_D).item()
    progress = min(speed, 1.0)
    assert CFG.failure_cost(progress, 60.0) == CFG.failure_cost(t.clamp(max=1.0), 60.0).item()
    assert CFG.worst_rate(V_D, MAX_W) == CFG.step_rate(0.0, MAX_W**2, V_D)
