"""Gentle openings: the refinement of a working policy (``learner.refine_with_controller``,
``costs.force_weight``, ``learner.refine: shrink``) changes nothing before an experiment's policy
works, so the learning statistics are those without it, bit for bit; it resumes exactly; its
figures are recorded."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import torch

from torchdoor.apps.learn import main
from torchdoor.apps.run import run
from torchdoor.tasks.schema import load_task
from torchdoor.training.settings import load_config

GENTLE = ["learner.refine_with_controller=false", "costs.force_weight=0.005"]


@pytest.mark.slow
def test_refinement_leaves_the_search_bit_identical(tmp_path: Path) -> None:
    task = load_task("door")
    runs = {}
    for name, sets in (("plain", []), ("gentle", GENTLE)):
        cfg = load_config(overrides=["learner.rollouts=6", *sets])
        runs[name] = run(
            task, cfg, 4, 0, 0, tmp_path / name, progress=False, tensorboard=False
        ).summary
    plain, gentle = runs["plain"], runs["gentle"]
    assert gentle["rollouts_to_learn"] == plain["rollouts_to_learn"]
    assert gentle["outcomes"] == plain["outcomes"]
    # every exploration roll-out up to an experiment's first greedy success is the same
    cost_p, cost_g = plain["terminal_cost"], gentle["terminal_cost"]
    refined = False
    for e, learned in enumerate(plain["rollouts_to_learn"]):
        until = len(cost_p) if learned is None else learned
        assert [r[e] for r in cost_p[:until]] == [r[e] for r in cost_g[:until]]
        refined |= learned is not None and learned < len(cost_p)
    assert refined, "no experiment reached its refinement: the test would not see it"
    assert any([r[e] for r in cost_p] != [r[e] for r in cost_g] for e in range(4)), (
        "the refinement changed nothing"
    )
    # the final greedy roll-outs' figures: one value per experiment
    for s in (plain, gentle):
        assert len(s["peak_force"]) == len(s["rms_force"]) == 4
        # the grip's force is the interaction (the arm's inertia and damping too), so it is not
        # capped; the commanded wrench is, at f_max = 40 N
        assert all(0 < f < 1e3 for f in s["peak_force"])
        effort = s["final_greedy_effort"]
        assert set(effort) >= {"peak_force", "force_rate", "against_motion"}
        assert all(0 < f <= 40.0 + 1e-3 for f in effort["commanded_peak_force"])


def _straight_equals_resumed(
    tmp_path: Path, settings: list[str], cut: int, total: int, at_cut: Any = None
) -> None:
    """``total`` roll-outs straight equal ``cut`` roll-outs resumed to ``total`` (summary and
    policy weights), 2 experiments, seed 1, in-process; ``at_cut(checkpoint)`` checks the cut."""
    sets = [x for s in settings for x in ("--set", s)]
    common = ["--experiments", "2", "--workers", "0", "--seed", "1", "--no-progress", *sets]
    assert main([*common, "--rollouts", str(total), "--logdir", str(tmp_path / "straight")]) == 0
    assert main([*common, "--rollouts", str(cut), "--logdir", str(tmp_path / "cut")]) == 0
    if at_cut is not None:
        at_cut(torch.load(tmp_path / "cut" / "checkpoint.pt", weights_only=False)["learner"])
    resume = ["--resume", str(tmp_path / "cut"), "--rollouts", str(total), "--workers", "0"]
    assert main([*resume, "--no-progress"]) == 0
    a = json.loads((tmp_path / "straight" / "summary.json").read_text())
    b = json.loads((tmp_path / "cut" / "summary.json").read_text())
    a.pop("wall_time_s")
    b.pop("wall_time_s")
    assert a == b
    wa = torch.load(tmp_path / "straight" / "policy.pt", weights_only=True)["weights"]
    wb = torch.load(tmp_path / "cut" / "policy.pt", weights_only=True)["weights"]
    assert torch.equal(wa, wb)


@pytest.mark.slow
def test_a_gentle_run_resumes_exactly(tmp_path: Path) -> None:
    """The sampler's stored force costs and the repricing at an experiment's first success
    survive a checkpoint: 2 roll-outs then resumed to 4 equals 4 straight."""
    _straight_equals_resumed(tmp_path, GENTLE, 2, 4)


SHRINK = ["learner.refine=shrink", "learner.refine_max_time=4.0"]


def test_a_plan_in_the_default_layout_keeps_its_values_and_takes_the_strides() -> None:
    """A plan assembled another way is copied into the default path's memory layout: batched
    CPU products round differently for differently strided operands, so every other
    experiment's roll-outs would move in the last bits."""
    from torchdoor.training.algorithm import Learner, _in_layout_of

    cfg = load_config(overrides=SHRINK)
    lr = Learner(cfg, 1.0, 3, 3, seed=0)
    template = lr.plan(greedy=True)
    transposed = torch.randn(3, 10, 3).transpose(1, 2)  # (E, D, M) strided as (E, M, D)
    template = template.__class__(**{**template.__dict__, "weights": transposed})
    other = lr.plan(greedy=True)
    other.weights.normal_()
    out = _in_layout_of(template, other)
    assert out.weights.stride() == transposed.stride() != other.weights.stride()
    assert torch.equal(out.weights, other.weights) and out is not other


@pytest.mark.slow
def test_shrinking_leaves_the_search_and_lowers_the_force(tmp_path: Path) -> None:
    """``refine: shrink`` (the default) against ``pi2``: roll-outs to learn and outcomes the
    same, bit for bit; an experiment whose final opening is gentler keeps an accepted smaller
    copy of its first working profile, opening within ``refine_max_time``. (That shrinking
    lowers the force over experiments is a statistical claim, measured where there are enough
    of them: the release table's peak forces, docs/results.md; on four experiments its median
    moved with the packages' rounding.)"""
    task = load_task("door")
    runs = {}
    for name, sets in (("plain", ["learner.refine=pi2"]), ("shrink", SHRINK)):
        # the draws it was designed on (one stream): with per-experiment streams, seed 0's
        # experiments that end gentler are ones whose first working profile was kept, which
        # may take longer than refine_max_time (only an accepted shrink must open in time)
        cfg = load_config(overrides=["learner.rollouts=8", "learner.streams=shared", *sets])
        runs[name] = run(task, cfg, 4, 0, 0, tmp_path / name, progress=False, tensorboard=False)
    plain, shrink = runs["plain"].summary, runs["shrink"].summary
    assert shrink["rollouts_to_learn"] == plain["rollouts_to_learn"]
    assert shrink["outcomes"] == plain["outcomes"]
    assert shrink["greedy_success_rate"] == plain["greedy_success_rate"]
    lr = runs["shrink"].learner
    shrunk = [e for e in range(4) if float(lr.refine_scale[e]) != 0.85]
    assert shrunk, "no experiment tried a shrunk profile: the test would not see it"
    peak_p, peak_s = plain["peak_force"], shrink["peak_force"]
    times = shrink["final_greedy_effort"]["time_to_open"]
    lower = [e for e in range(4) if peak_s[e] < 0.9 * peak_p[e]]
    assert lower, f"no final opening is gentler: {peak_p} -> {peak_s}"
    for e in lower:  # a shrunk profile was accepted: it opened in time
        assert times[e] <= 4.0 + 1e-6


@pytest.mark.slow
def test_a_shrinking_run_resumes_exactly(tmp_path: Path) -> None:
    """The factor of each experiment's next shrunk candidate survives a checkpoint."""

    def moved(ckpt: dict[str, Any]) -> None:
        assert (ckpt["refine_scale"] != 0.85).any(), "no factor moved before the cut"

    _straight_equals_resumed(tmp_path, SHRINK, 3, 6, at_cut=moved)
