"""The costs of (13) against hand-computed values, and the env's scalar path against the learner's
batched one (one formula, :class:`torchdoor.costs.CostConfig`, serves both)."""

from __future__ import annotations

import pytest
import torch

from torchdoor.costs import (
    CostConfig,
    opening_force_costs,
    refining_failure_offset,
    rollout_costs,
)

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


def test_the_force_cost_prices_openings_only_and_failures_pay_the_most() -> None:
    """1/2 R_F |F|^2 per second of an opening's recorded samples (not its padding, not a
    torque), nothing for a failure, whose refining offset is the most any opening can pay; C_fail
    itself does not depend on R_F (an experiment still searching is costed as before)."""
    cfg = CostConfig(speed_weight=10.0, fail_weight=10.0, control_weight=0.001, force_weight=0.01)
    applied = torch.zeros(2, 4, 6, dtype=torch.float64)
    applied[:, :, 0], applied[:, :, 1] = 30.0, 40.0  # 50 N: 2500 N^2
    applied[:, :, 4] = 3.0  # a torque is not a force
    force = opening_force_costs(
        applied, torch.tensor([True, False]), torch.tensor([3, 4]), DT, cfg, MAX_W
    )
    priced = 0.5 * 0.01 * 2500.0 * DT
    assert force[0].tolist() == pytest.approx([priced, priced, priced, 0.0])
    assert force[1].tolist() == [0.0] * 4
    assert cfg.failure_offset(T_EP, V_D, MAX_W) == CFG.failure_offset(T_EP, V_D, MAX_W)
    offset = refining_failure_offset(cfg, T_EP, MAX_W)
    assert offset == pytest.approx(0.5 * 0.01 * MAX_W**2 * T_EP)
    # the costliest opening imaginable: the largest force throughout the episode
    full = torch.full((1, int(T_EP / DT), 6), 0.0, dtype=torch.float64)
    full[..., 0] = 100.0  # capped at MAX_W
    worst = opening_force_costs(full, torch.tensor([True]), torch.tensor([60]), DT, cfg, MAX_W)
    assert float(worst.sum()) == pytest.approx(offset)
