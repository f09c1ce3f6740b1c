"""The mechanism generator (``torchdoor.tasks.combinations``, ``python -m
torchdoor.apps.generate``): every kind of the space can be drawn, a seed gives the same files,
generated files load and pass the mechanism checks, and a sample that fails a check is rejected
with that check's name."""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from torchdoor.apps.generate import INDEX_FIELDS, first_failure, main
from torchdoor.backends.pybullet.feasibility import CHECKS, check_mechanism
from torchdoor.tasks import combinations as generator
from torchdoor.tasks.combinations import (
    HANDLE_MOTIONS,
    HANDLES,
    KINDS,
    OPENING_KINDS,
    Combination,
    sample_mechanism,
    samples,
)
from torchdoor.tasks.schema import TaskSpec, load_task


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_every_kind_can_be_drawn_with_every_handle(kind: str) -> None:
    """Each opening kind gives valid task files, with each handle it allows, both sides and
    (room doors) both ways; the description names the combination."""
    seen: set[tuple[str, str, str]] = set()
    for index in range(60):
        s = sample_mechanism(index, kind, np.random.default_rng([7, index]))
        assert isinstance(s.task, TaskSpec) and s.combination.kind == kind
        assert s.task.learn_torques == s.combination.handle.startswith("twist")
        assert s.task.description == s.combination.describe()
        assert kind.replace("_", " ") in s.task.description
        seen.add((s.combination.handle, s.combination.side, s.combination.direction))
    assert {h for h, _, _ in seen} == set(KINDS[kind])
    if kind in ("room_door", "cabinet_door", "sliding_door"):
        assert {side for _, side, _ in seen} == {"left", "right"}
    if kind == "room_door":
        assert {d for _, _, d in seen} == {"pull", "push"}


def test_the_space_covers_the_issues_combinations() -> None:
    assert set(KINDS) == {"room_door", "cabinet_door", "sliding_door", "drawer", "flap_top",
                          "flap_bottom", "lift"}  # fmt: skip
    assert set(HANDLES) >= {"lever_down", "lever_up", "lever_lift", "lever_press", "knob_up",
                            "knob_down", "bolt_left", "bolt_right", "button", "drawer_lift",
                            "twist_cw", "twist_ccw"}  # fmt: skip
    drawn = [s for s, _ in zip(samples(0, ["drawer"]), range(40), strict=False)]
    assert any(s.combination.approach == "above" for s in drawn)
    yaws = [s.task.yaw_deg for s, _ in zip(samples(0), range(70), strict=False)]
    assert max(yaws) > 20 and min(yaws) < -20 and max(map(abs, yaws)) <= 30


@pytest.mark.slow
def test_a_seed_gives_the_same_files_and_they_load_and_pass(tmp_path: Path) -> None:
    args = ["--count", "3", "--seed", "2", "--kinds", "drawer", "flap_top"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    files = sorted(p.name for p in (tmp_path / "a").glob("*.yaml"))
    assert len(files) == 3 and files == sorted(p.name for p in (tmp_path / "b").glob("*.yaml"))
    for name in files:
        assert (tmp_path / "a" / name).read_text() == (tmp_path / "b" / name).read_text()
        task = load_task(tmp_path / "a" / name)
        assert task.name == Path(name).stem and task.description.startswith("Generated")
        assert check_mechanism(task).passed
    rows = list(csv.DictReader((tmp_path / "a" / "index.csv").open()))
    assert [r["file"] for r in rows] == files and list(rows[0]) == INDEX_FIELDS
    assert {r["kind"] for r in rows} <= {"drawer", "flap_top"}
    assert all(float(r["grasp_sigma"]) > 0 for r in rows)


def test_a_sample_that_fails_a_check_is_rejected_with_its_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A drawn mechanism out of reach (moved 3 m away) and one whose latch frees at rest are
    rejected, each with the check that failed; rejected.csv names it; the good one is kept."""
    real = generator.sample_mechanism

    def spoiled(index: int, kind: str, rng: np.random.Generator) -> generator.Sample:
        s = real(index, kind, rng)
        if index == 0:
            s.task = dataclasses.replace(s.task, position=(3.0, 0.0, 0.4))
        elif index == 1:
            latch = dataclasses.replace(s.task.latch, threshold=1e-4, relatch_below=0.05)
            s.task = dataclasses.replace(s.task, latch=latch)
        return s

    monkeypatch.setattr(generator, "sample_mechanism", spoiled)
    got = generator.generate(1, first_failure, seed=4, kinds=["sliding_door"])
    assert len(got.accepted) == 1 and got.accepted[0][0].index == 2
    checks = [r.failures[0].check for _, r in got.rejected]
    assert checks[0] == "reach" and checks[1] in CHECKS and checks[1] != "reach"
    assert main(["--count", "1", "--seed", "4", "--kinds", "sliding_door", "--out",
                 str(tmp_path)]) == 0  # fmt: skip
    rejected = list(csv.DictReader((tmp_path / "rejected.csv").open()))
    assert [r["check"] for r in rejected] == checks and rejected[0]["why"]


def test_unknown_kinds_and_bad_counts_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown kinds"):
        next(samples(0, ["garage_door"]))
    assert main(["--count", "0", "--out", str(tmp_path)]) == 2
    assert (
        Combination("drawer", "button", approach="above")
        .describe()
        .endswith("grasped from above; opened.")
    )


def test_every_kind_and_handle_has_a_builder_and_every_builder_a_name() -> None:
    """The registries of opening kinds and handle motions are the space's KINDS and HANDLES:
    neither names a builder the other lacks; only the drawer's lift carries its opening."""
    assert set(OPENING_KINDS) == set(KINDS)
    assert set(HANDLE_MOTIONS) == set(HANDLES)
    handle_first = {h for h, m in HANDLE_MOTIONS.items() if m.order == "handle_first"}
    assert handle_first == {"drawer_lift"}
    assert {m.order for m in HANDLE_MOTIONS.values()} == {"opening_first", "handle_first"}


def test_unknown_openings_and_handles_are_refused_naming_the_known_ones() -> None:
    d = generator._Draw(np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"unknown opening kind 'garage_door'.*room_door"):
        generator._opening("garage_door", Combination("garage_door", "button"), d)
    with pytest.raises(ValueError, match=r"unknown handle motion 'crank'.*lever_down"):
        generator._handle(Combination("room_door", "crank"), 1.0, d)
    with pytest.raises(ValueError, match="drawer_lift carries the opening"):
        generator._handle(Combination("drawer", "drawer_lift"), 1.0, d)
    with pytest.raises(ValueError, match="registered twice"):
        generator.opening_kind("drawer")(lambda c, d: {})
    with pytest.raises(ValueError, match="registered twice"):
        generator.handle_motion("button")(lambda c, leaf, d: {})
