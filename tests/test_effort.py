"""The wrench figures (torchdoor.effort) against closed forms, padding, and gradcheck."""

from __future__ import annotations

import math

import pytest
import torch

from torchdoor.effort import FIGURES, UNITS, wrench_figures

DT = 0.1


def _line(T: int, speed: float) -> torch.Tensor:
    """(1, T, 3): a tool moving along +x at ``speed`` m/s."""
    x = torch.arange(T, dtype=torch.float64) * speed * DT
    return torch.stack(
        [x, torch.zeros(T, dtype=torch.float64), torch.zeros(T, dtype=torch.float64)], -1
    )[None]


def test_constant_push_has_its_norm_as_peak_and_rms_and_no_rate() -> None:
    T = 20
    w = torch.zeros(1, T, 6, dtype=torch.float64)
    w[..., 0], w[..., 1], w[..., 5] = 3.0, 4.0, 0.5
    f = wrench_figures(w, _line(T, 0.1), torch.tensor([T]), DT)
    assert set(f) == set(FIGURES) <= set(UNITS)
    assert f["peak_force"].item() == pytest.approx(5.0)
    assert f["rms_force"].item() == pytest.approx(5.0)
    assert f["peak_torque"].item() == pytest.approx(0.5)
    assert f["rms_torque"].item() == pytest.approx(0.5)
    assert f["force_rate"].item() == pytest.approx(0.0)
    assert f["against_motion"].item() == pytest.approx(0.0)  # F . v > 0: along the motion


def test_ramp_rate_and_rms_closed_forms() -> None:
    T = 11
    w = torch.zeros(1, T, 6, dtype=torch.float64)
    w[0, :, 2] = torch.arange(T, dtype=torch.float64)  # 1 N more per sample
    f = wrench_figures(w, _line(T, 0.0), torch.tensor([T]), DT)
    assert f["force_rate"].item() == pytest.approx(1.0 / DT)
    assert f["peak_force"].item() == pytest.approx(T - 1)
    assert f["rms_force"].item() == pytest.approx(math.sqrt(sum(k * k for k in range(T)) / T))


def test_force_against_the_motion_is_the_braking_component() -> None:
    T = 10
    w = torch.zeros(1, T, 6, dtype=torch.float64)
    w[..., 0], w[..., 1] = -2.0, 7.0  # 2 N against +x motion, 7 N across it
    f = wrench_figures(w, _line(T, 0.1), torch.tensor([T]), DT)
    # the first sample has no velocity: 9 of 10 samples brake with 2 N
    assert f["against_motion"].item() == pytest.approx(2.0 * (T - 1) / T)
    # a tool standing still is braked by nothing
    still = wrench_figures(w, _line(T, 0.0), torch.tensor([T]), DT)
    assert still["against_motion"].item() == 0.0


def test_padding_past_length_never_counts_and_batches_are_independent() -> None:
    T = 12
    w = torch.zeros(2, T, 6, dtype=torch.float64)
    w[:, :, 0] = 1.0
    w[0, 5:, 0] = 1000.0  # roll-out 0 ended after 5 samples: its padding is huge
    pos = _line(T, 0.1).expand(2, T, 3).clone()
    f = wrench_figures(w, pos, torch.tensor([5, T]), DT)
    assert f["peak_force"].tolist() == pytest.approx([1.0, 1.0])
    assert f["rms_force"].tolist() == pytest.approx([1.0, 1.0])
    assert f["force_rate"].tolist() == pytest.approx([0.0, 0.0])
    one = wrench_figures(w[1:], pos[1:], torch.tensor([T]), DT)
    for name in FIGURES:
        assert f[name][1].item() == pytest.approx(one[name].item())


def test_a_one_sample_rollout_has_no_rate_and_zero_force_is_zero() -> None:
    w = torch.zeros(1, 4, 6)
    f = wrench_figures(w, torch.zeros(1, 4, 3), torch.tensor([1]), DT)
    assert all(float(v) == 0.0 for v in f.values())


def test_gradcheck() -> None:
    g = torch.Generator().manual_seed(0)
    T = 6
    w = torch.randn(2, T, 6, generator=g, dtype=torch.float64, requires_grad=True)
    pos = torch.cumsum(torch.randn(2, T, 3, generator=g, dtype=torch.float64) * 0.05, 1)
    length = torch.tensor([4, 6])

    def fn(w_: torch.Tensor) -> tuple[torch.Tensor, ...]:
        f = wrench_figures(w_, pos, length, DT)
        return tuple(f[n] for n in FIGURES)

    assert torch.autograd.gradcheck(fn, (w,))
