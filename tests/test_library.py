"""The policy library (:mod:`torchdoor.training.library`, ``python -m torchdoor.library``):
the grasp frame, the order of tries, learning that starts from it, and its command line."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
import torch

from torchdoor.apps.learn import main as learn
from torchdoor.apps.library import main as library_cli
from torchdoor.tasks.schema import grasp_frame, load_task
from torchdoor.training.algorithm import Learner
from torchdoor.training.library import (
    Library,
    LibraryEntry,
    _facility_order,
    prior_weights,
    rank,
    to_base_frame,
    to_grasp_frame,
)
from torchdoor.training.settings import Config, LearnerConfig, library_setting


def _entry(
    name: str, weights: torch.Tensor, gravity=(1.0, 0.0, 0.0), task: str = "t"
) -> LibraryEntry:
    return LibraryEntry(name=name, task="t", robot="lwr4", backend="pybullet", seed=0,
                        experiment=0, gravity=list(gravity), n_kernels=weights.shape[-1],
                        episode_length=6.0, rollouts_to_learn=[1], source="-",
                        weights=weights)  # fmt: skip


def test_grasp_frame_is_a_rotation_with_the_approach_as_z() -> None:
    for name in ("door", "drawer", "flap", "knob_door"):
        task = load_task(name)
        R = grasp_frame(task)
        assert pytest.approx(torch.eye(3).numpy(), abs=1e-12) == R.T @ R
        assert abs(float(torch.det(torch.as_tensor(R))) - 1.0) < 1e-12


def test_the_grasp_frame_turns_with_the_mechanism() -> None:
    """Closed form: a mechanism turned by 90 deg about the base z has its grasp frame turned by
    90 deg, so a profile stored in the grasp frame comes back turned with it (x -> y)."""
    door = load_task("door")
    turned = dataclasses.replace(door, yaw_deg=door.yaw_deg + 90.0)
    w = torch.randn(6, 10, generator=torch.Generator().manual_seed(0))
    g = to_grasp_frame(w, door)
    back = to_base_frame(g, turned, 6)
    yaw = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    assert torch.allclose(back[:3], yaw @ w[:3], atol=1e-5)
    assert torch.allclose(back[3:], yaw @ w[3:], atol=1e-5)  # torques turn alike
    assert torch.allclose(to_base_frame(g, door, 6), w, atol=1e-5)  # and back, same task
    # a force-only task takes an entry's forces alone; a torque task pads a force-only entry
    assert torch.allclose(to_base_frame(g, door, 3), w[:3], atol=1e-5)
    padded = to_base_frame(g[:3], door, 6)
    assert torch.equal(padded[3:], torch.zeros(3, 10))


def test_facility_order_takes_the_typical_profile_first() -> None:
    a = torch.tensor([1.0, 0.0, 0.0])
    x = torch.stack([torch.tensor([0.0, 1.0, 0.0]), a, a + 0.05, a - torch.tensor([0, 0.05, 0])])
    order = _facility_order(x)
    assert order[0] in (1, 2, 3)  # one of the three alike
    assert 0 in order[:2]  # then the odd one out: it adds the most coverage


def test_rank_puts_the_closest_grasp_first() -> None:
    door = load_task("door")  # gravity along the tool's x at this grasp
    w = torch.ones(3, 10)
    lib = Library([_entry("far", w, gravity=(0.0, 1.0, 0.0)), _entry("near", -w)])
    assert [lib.entries[i].name for i in rank(lib, door)] == ["near", "far"]


def test_the_learner_plays_entries_while_nothing_opened() -> None:
    cfg = Config(learner=LearnerConfig(library="x", library_tries=2, library_pick="first",
                                       library_noise=False))  # fmt: skip
    prior = torch.randn(3, 3, 10, generator=torch.Generator().manual_seed(1))
    learner = Learner(cfg, 0.3, 4, seed=0, prior=prior)
    plan = learner.plan()
    assert torch.allclose(plan.weights + plan.weight_noise, prior[0].expand(4, 3, 10))
    assert torch.equal(plan.time_noise, torch.zeros_like(plan.time_noise))
    # greedy plans are never replaced; without a prior nothing changes
    assert torch.equal(learner.plan(greedy=True).weight_noise, torch.zeros(4, 3, 10))
    plain = Learner(Config(), 0.3, 4, seed=0)
    assert not torch.allclose(plain.plan().weight_noise, prior[0] - plain.weights)
    learner.rollout_index = 2  # past library_tries: exploration noise as without a library
    explore = learner.plan()
    assert not torch.allclose(explore.weights + explore.weight_noise, prior[2].expand(4, 3, 10))


def test_a_library_try_explores_about_its_entry() -> None:
    """``library_noise`` (the default): a try plays its entry plus the exploration noise the
    roll-out draws without a library (the same stream, the same draw), time noise included;
    an experiment that has opened its mechanism explores about its own weights again."""
    from rollout_results import synthetic_result

    cfg = Config(learner=LearnerConfig(library="x", library_tries=2, library_pick="first"))
    assert cfg.learner.library_noise and cfg.learner.library_failed == "keep"
    prior = torch.randn(3, 3, 10, generator=torch.Generator().manual_seed(1))
    learner = Learner(cfg, 0.3, 4, seed=0, prior=prior)
    plain = Learner(Config(), 0.3, 4, seed=0)
    plan, ref = learner.plan(), plain.plan()
    assert torch.allclose(plan.weights + plan.weight_noise, prior[0] + ref.weight_noise)
    assert torch.equal(plan.time_noise, ref.time_noise)
    assert not torch.equal(ref.weight_noise, torch.zeros_like(ref.weight_noise))
    opened = torch.tensor([True, False, False, False])
    learner.learn_from(synthetic_result(opened, learner.T), plan)  # kept: all four stored
    assert learner.sampler.valid.any(-1).all()
    learner.plan()
    assert learner._library_pick.tolist() == [-1, 1, 1, 1]  # the opened one: no entry


def test_library_setting_makes_folders_absolute(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert library_setting("none") == "none" and library_setting("default:iiwa") == "default:iiwa"
    assert library_setting("lib") == str(tmp_path / "lib")


def test_a_library_of_the_task_itself_opens_it_in_one_rollout(tmp_path: Path) -> None:
    """End to end: a run of the door, its library, and a new run of the door that starts from
    it: every experiment learned after its first roll-out, the entry named as its source; a
    kernel count that differs is refused."""
    src = tmp_path / "door"
    common = ["--workers", "0", "--no-progress", "--seed", "1"]
    assert learn(["--experiments", "2", "--rollouts", "4", "--logdir", str(src), *common]) == 0
    lib = tmp_path / "lib"
    assert library_cli(["add", str(tmp_path), "--out", str(lib), "--workers", "0"]) == 0
    index = json.loads((lib / "library.json").read_text())
    assert [e["name"] for e in index["entries"]] == ["door-lwr4-s1"]
    assert list(index["entries"][0]["opens"]) == ["door"]  # tried on its own mechanism: opens it
    out = tmp_path / "again"
    args = ["--experiments", "3", "--rollouts", "2", "--logdir", str(out), "--library", str(lib)]
    assert learn([*args, *common]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["rollouts_to_learn"] == [1, 1, 1]
    assert s["library_entry"] == ["door-lwr4-s1"] * 3
    assert s["library"]["tried"] == ["door-lwr4-s1"]
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(out))
    acc.Reload()
    assert "library/text_summary" in acc.Tags()["tensors"]
    # a library for another policy size is refused, naming the entry
    loaded = Library.load(lib)
    with pytest.raises(Exception, match="kernels"):
        prior_weights(loaded, load_task("door"), 3, 12)
    # the leave-one-out builder: nothing left once the door is excluded
    assert library_cli(["add", str(src), "--out", str(tmp_path / "none"),
                        "--exclude-task", "door", "--workers", "0"]) == 0  # fmt: skip
    assert len(Library.load(tmp_path / "none")) == 0


def test_bad_library_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    nowhere = str(tmp_path / "nowhere")
    code = learn(["--experiments", "1", "--rollouts", "1", "--workers", "0", "--no-progress",
                  "--logdir", str(tmp_path / "r"), "--library", nowhere])  # fmt: skip
    assert code == 2
    assert "not a torchdoor policy library" in capsys.readouterr().err
    assert library_cli(["add", str(tmp_path / "nothing"), "--out", str(tmp_path / "l")]) == 2
    assert "no such run folder" in capsys.readouterr().err


def test_rank_covers_the_library_mechanisms_greedily() -> None:
    """Where the entries were tried on the library's own mechanisms: the one that opened most
    first, then the one that opens most of what is left; mechanisms not in this library (its
    left-out task) do not count."""
    door = load_task("door")
    w = torch.ones(3, 10)
    a, b, c, d = (_entry(n, w * (i + 1)) for i, n in enumerate("abcd"))
    for e, task, opens in ((a, "x", ["x", "y"]), (b, "y", ["x", "y"]), (c, "z", ["z"]),
                           (d, "w", ["gone", "gone2", "gone3"])):  # fmt: skip
        e.task, e.opens = task, {m: 3.0 for m in opens}
    b.opens = {"x": 2.0, "y": 2.5}  # as general as a, and quicker
    lib = Library([c, a, b, d])
    names = [lib.entries[i].name for i in rank(lib, door, "cover")]
    assert names[0] in ("a", "b") and names[1] == "c"  # x and y covered, then the rest: z
    general = [lib.entries[i].name for i in rank(lib, door, "general")]
    assert general[:3] == ["b", "a", "c"]  # the most general first, whatever they overlap


def test_a_failed_library_try_is_discarded() -> None:
    """``library_failed: discard``: an experiment whose library try did not open the mechanism
    is left as if it had not been tried (nothing stored, weights unchanged); one whose try
    opened it keeps the roll-out; ``keep`` stores both."""
    from rollout_results import synthetic_result

    prior = torch.full((1, 3, 10), 5.0)
    for failed, stored in (("discard", [False, True]), ("keep", [True, True])):
        cfg = Config(learner=LearnerConfig(library="x", library_tries=1, library_failed=failed))
        learner = Learner(cfg, 0.3, 2, seed=0, prior=prior)
        plan = learner.plan()
        r = synthetic_result(torch.tensor([False, True]), learner.T)
        learner.learn_from(r, plan)
        assert learner.sampler.valid.any(-1).tolist() == stored
        assert learner.library_source.tolist() == [-1, 0]
        if failed == "discard":
            assert torch.equal(learner.weights[0], torch.zeros(3, 10))


def test_sampled_picks_differ_per_experiment_and_never_repeat() -> None:
    """``library_pick: sample``: each experiment draws its own entry (by score), never one it
    tried, and the draws do not touch its noise stream."""
    from rollout_results import synthetic_result

    cfg = Config(learner=LearnerConfig(library="x", library_tries=3, library_pick="sample",
                                       library_noise=False))  # fmt: skip
    prior = torch.randn(4, 3, 10, generator=torch.Generator().manual_seed(2))
    learner = Learner(cfg, 0.3, 6, seed=0, prior=prior)
    learner.prior_scores = torch.tensor([9.0, 9.0, 9.0, 0.0])
    plain = Learner(cfg, 0.3, 6, seed=0)
    picks = []
    for _ in range(3):
        plan = learner.plan()
        picks.append(learner._library_pick.clone())
        played = plan.weights + plan.weight_noise
        assert torch.allclose(played, prior[picks[-1]], atol=1e-6)
        learner.learn_from(synthetic_result(torch.zeros(6, dtype=torch.bool), learner.T), plan)
    table = torch.stack(picks, 1)  # (E, tries)
    assert all(len(set(row.tolist())) == 3 for row in table)  # no entry twice
    assert len({tuple(row.tolist()) for row in table}) > 1  # experiments draw their own
    # the picks come from generators of their own: the noise streams moved as without a library
    for _ in range(3):
        plain.plan()
    assert all(torch.equal(a.get_state(), b.get_state())
               for a, b in zip(learner.generators, plain.generators, strict=True))  # fmt: skip
