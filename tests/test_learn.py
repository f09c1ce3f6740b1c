"""End-to-end: the learner opens the door; the CLI writes what it promises; resume is exact."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
import yaml

from torchdoor.apps.learn import main
from torchdoor.apps.run import run
from torchdoor.tasks.schema import load_task
from torchdoor.training.settings import load_config


def _quick_config(rollouts: int):
    return load_config(overrides=[f"learner.rollouts={rollouts}"])


@pytest.mark.slow
def test_learns_the_door(tmp_path: Path) -> None:
    """A small budget (4 experiments x 8 roll-outs) learns the latched door."""
    res = run(
        load_task("door"), _quick_config(8), 4, 2, 0, tmp_path, progress=False, tensorboard=False
    )
    s = res.summary
    print("door, 4 x 8:", s["rollouts_to_learn"], s["success_rate"])
    assert s["success_rate"] >= 0.75
    assert s["mean_rollouts_to_learn"] <= 6
    # learned = the greedy policy (no controller, no noise) opens it at the end
    assert sum(s["final_greedy_success"]) >= 3


@pytest.mark.slow
def test_learns_a_mechanism_it_was_not_tuned_on(tmp_path: Path) -> None:
    """A variant of the suite (a cabinet door latched by a bolt slid sideways, not a lifted
    lever): no setting was chosen on it, and the shipped learn.yaml opens it."""
    from torchdoor.paths import TASKS_DIR

    task = load_task(TASKS_DIR / "variants" / "cabinet_door_bolt.yaml")
    res = run(task, _quick_config(10), 4, 2, 0, tmp_path, progress=False, tensorboard=False)
    s = res.summary
    print("cabinet_door_bolt, 4 x 10:", s["rollouts_to_learn"], s["outcomes"])
    assert s["success_rate"] >= 0.75
    assert sum(s["final_greedy_success"]) >= 3


@pytest.mark.slow
def test_learns_to_turn_a_knob(tmp_path: Path) -> None:
    """A task that learns torques (the room door's round knob must be twisted before the door
    is pulled): the shipped learn.yaml learns it, with no exploration roll-out faulted."""
    res = run(
        load_task("knob_door"),
        _quick_config(8),
        4,
        2,
        0,
        tmp_path,
        progress=False,
        tensorboard=False,
    )
    s = res.summary
    print("knob_door, 4 x 8:", s["rollouts_to_learn"], s["outcomes"])
    assert s["success_rate"] >= 0.75
    assert sum(s["final_greedy_success"]) >= 3
    assert s["exploration_faults"] == 0


@pytest.mark.slow
def test_cli_writes_summary_policy_and_events(tmp_path: Path) -> None:
    out = tmp_path / "run"
    code = main(
        [
            "--experiments",
            "2",
            "--rollouts",
            "2",
            "--workers",
            "0",
            "--seed",
            "3",
            "--logdir",
            str(out),
            "--no-progress",
        ]
    )
    assert code == 0
    s = json.loads((out / "summary.json").read_text())
    for key in (
        "task",
        "experiments",
        "rollouts",
        "seed",
        "success_rate",
        "rollouts_to_learn",
        "mean_rollouts_to_learn",
        "wall_time_s",
    ):
        assert key in s
    assert s["task"] == "door" and s["experiments"] == 2 and s["rollouts"] == 2 and s["seed"] == 3
    assert len(s["rollouts_to_learn"]) == 2
    policy = torch.load(out / "policy.pt", weights_only=True)
    assert policy["weights"].shape == (2, 3, 10)
    assert policy["task"]["name"] == "door"
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(out))
    acc.Reload()
    tags = acc.Tags()["scalars"]
    for tag in (
        "explore/terminal_cost",
        "explore/sigma2",
        "greedy/success_rate",
        "explore/terminal_cost_p90",
    ):
        assert tag in tags
    assert len(acc.Scalars("explore/terminal_cost")) == 2
    # the learning curves open the Scalars tab (its groups sort by name); effort comes last
    groups = sorted({t.split("/")[0] for t in tags if "/" in t})
    assert groups[:2] == ["explore", "greedy"] and groups[-1] == "policy_effort", groups
    # the HParams summaries sit in the run's own events (no nested run for them); the only
    # nested runs are the experiments', one per experiment (TensorBoard colours lines by run)
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["e00", "e01"]
    per_run = {}
    for name in ("e00", "e01"):
        sub = EventAccumulator(str(out / name))
        sub.Reload()
        per_run[name] = sub
        assert set(sub.Tags()["scalars"]) == {
            f"per_experiment/{s}"
            for s in ("terminal_cost", "opening", "time_to_open", "greedy_terminal_cost")
        }
        assert len(sub.Scalars("per_experiment/terminal_cost")) == 2
    assert not any(t.startswith("per_experiment/") for t in tags)  # not in the run's own
    assert set(acc.PluginTagToContent("hparams")) >= {"_hparams_/experiment"}
    # Custom Scalars: a 10-90 % band of the terminal cost, one chart per per-experiment signal
    from tensorboard.plugins.custom_scalar import layout_pb2

    (config,) = acc.Tensors("custom_scalars__config__")
    layout = layout_pb2.Layout.FromString(config.tensor_proto.string_val[0])
    charts = {c.title: c for cat in layout.category for c in cat.chart}
    band = charts["terminal cost over experiments (median, 10-90 %)"].margin.series[0]
    assert {band.value, band.lower, band.upper} <= set(tags)
    import re

    pattern = charts["terminal_cost"].multiline.tag[0]  # matched in both experiments' runs
    assert all(
        sum(bool(re.search(pattern, t)) for t in sub.Tags()["scalars"]) == 1
        for sub in per_run.values()
    )
    images = acc.Tags()["images"]
    assert {"Fig. 2 terminal cost", "Fig. 4 learned force profiles"} <= set(images)
    (fig2,) = acc.Images("Fig. 2 terminal cost")
    assert fig2.width >= 800
    # HParams: the headline settings and those that differ from learn.yaml, each its own type
    from tensorboard.plugins.hparams import plugin_data_pb2

    start = acc.PluginTagToContent("hparams")["_hparams_/session_start_info"]
    info = plugin_data_pb2.HParamsPluginData.FromString(start).session_start_info
    assert info.hparams["robot"].string_value == "lwr4"
    assert info.hparams["learner.sigma2"].number_value == 50.0
    assert len(info.hparams) <= 12
    # the run's identity first in the experiment's columns (the tab ticks the first ones)
    (exp,) = [v for k, v in acc.PluginTagToContent("hparams").items() if k.endswith("experiment")]
    columns = plugin_data_pb2.HParamsPluginData.FromString(exp).experiment.hparam_infos
    assert [c.name for c in columns][:3] == ["task", "robot", "seed"]
    assert (out / "fig2_terminal_cost.png").stat().st_size > 0
    assert (out / "fig4_force_profiles.png").stat().st_size > 0
    # replay without a display writes a GIF of the greedy roll-out
    from PIL import Image

    from torchdoor.apps.replay import main as replay_main

    gif = tmp_path / "replay.gif"
    assert replay_main([str(out), "--experiment", "1", "--gif", str(gif), "--fps", "5"]) == 0
    with Image.open(gif) as im:
        assert im.n_frames >= 2


def test_cli_bad_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--task", "no_such_task", "--logdir", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert "unknown task 'no_such_task'" in err and "door" in err
    assert main(["--set", "learner.sigmaa=3", "--logdir", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "learner.sigmaa" in err and "did you mean 'sigma2'" in err
    assert main(["--set", "controller.v_d=-1", "--logdir", str(tmp_path / "c")]) == 2
    assert "controller.v_d" in capsys.readouterr().err


def _assert_same_run(a_dir: Path, b_dir: Path) -> None:
    """Two run folders hold the same summary (but the wall time) and the same weights."""
    a = json.loads((a_dir / "summary.json").read_text())
    b = json.loads((b_dir / "summary.json").read_text())
    a.pop("wall_time_s")
    b.pop("wall_time_s")
    assert a == b
    wa = torch.load(a_dir / "policy.pt", weights_only=True)["weights"]
    wb = torch.load(b_dir / "policy.pt", weights_only=True)["weights"]
    assert torch.equal(wa, wb)


@pytest.mark.slow
def test_resume_gives_the_same_summary(tmp_path: Path) -> None:
    """2 roll-outs, then resumed to 3, equals 3 roll-outs straight (same seed)."""
    common = ["--experiments", "2", "--workers", "0", "--seed", "1", "--no-progress"]
    assert main([*common, "--rollouts", "3", "--logdir", str(tmp_path / "straight")]) == 0
    assert main([*common, "--rollouts", "2", "--logdir", str(tmp_path / "resumed")]) == 0
    assert (
        main(
            [
                "--resume",
                str(tmp_path / "resumed"),
                "--rollouts",
                "3",
                "--workers",
                "0",
                "--no-progress",
            ]
        )
        == 0
    )
    _assert_same_run(tmp_path / "straight", tmp_path / "resumed")


@pytest.mark.slow
@pytest.mark.parametrize("interrupt_at", [3, 4], ids=["exploring", "evaluating"])
def test_interrupted_anywhere_then_resumed_is_exact(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, interrupt_at: int
) -> None:
    """Ctrl-C in the middle of a learning cycle (during its exploration roll-out, or during its
    greedy evaluation after the update), then ``--resume``: the same summary and weights as
    the run that was never interrupted. The checkpoint must hold a cycle boundary, never the
    half-updated learner of the cycle that was cut."""
    from interrupting import interrupt_simulator_at

    common = ["--experiments", "2", "--workers", "0", "--seed", "1", "--no-progress"]
    assert main([*common, "--rollouts", "3", "--logdir", str(tmp_path / "straight")]) == 0
    interrupt_simulator_at(monkeypatch, interrupt_at)
    assert main([*common, "--rollouts", "3", "--logdir", str(tmp_path / "cut")]) == 130
    monkeypatch.undo()
    assert main(["--resume", str(tmp_path / "cut"), "--workers", "0", "--no-progress"]) == 0
    _assert_same_run(tmp_path / "straight", tmp_path / "cut")


def test_learn_yaml_states_the_defaults() -> None:
    """configs/learn.yaml and the dataclass defaults describe the same learner."""
    from torchdoor.config import to_dict
    from torchdoor.training.settings import Config

    assert to_dict(load_config()) == to_dict(Config())


def test_prior_shrink_pulls_an_unsuccessful_policy_toward_zero() -> None:
    """Until a stored roll-out succeeds, each update scales the PI² result by 1 - prior_shrink."""
    from rollout_results import synthetic_result

    from torchdoor.training.algorithm import Learner

    cfg = load_config(overrides=["learner.prior_shrink=0.5"])
    off = load_config(overrides=["learner.prior_shrink=0"])
    E, T = 2, cfg.rollout.n_learn
    g = torch.Generator().manual_seed(0)
    result = synthetic_result(
        torch.tensor([False, True]), T, wrench=torch.randn(E, T, 6, generator=g)
    )
    shrunk, plain = Learner(cfg, 0.3, E), Learner(off, 0.3, E)
    for L in (shrunk, plain):
        L.learn_from(result, L.plan())
    assert torch.allclose(shrunk.weights[0], 0.5 * plain.weights[0])  # failed: pulled back
    assert torch.allclose(shrunk.weights[1], plain.weights[1])  # succeeded: untouched


def test_prior_shrink_torque_pulls_the_torque_dimensions_on_their_own() -> None:
    """With torques learned (D = 6), forces are scaled by 1 - prior_shrink and torques by
    1 - prior_shrink_torque while nothing succeeded; a success leaves both untouched."""
    from rollout_results import synthetic_result

    from torchdoor.training.algorithm import Learner

    cfg = load_config(overrides=["learner.prior_shrink=0.2", "learner.prior_shrink_torque=0.6"])
    off = load_config(overrides=["learner.prior_shrink=0", "learner.prior_shrink_torque=0"])
    E, T = 2, cfg.rollout.n_learn
    g = torch.Generator().manual_seed(1)
    result = synthetic_result(
        torch.tensor([False, True]), T, wrench=torch.randn(E, T, 6, generator=g)
    )
    shrunk, plain = Learner(cfg, 0.3, E, n_dims=6), Learner(off, 0.3, E, n_dims=6)
    for L in (shrunk, plain):
        L.learn_from(result, L.plan())
    assert plain.weights[0].abs().min() > 0
    assert torch.allclose(shrunk.weights[0, :3], 0.8 * plain.weights[0, :3])
    assert torch.allclose(shrunk.weights[0, 3:], 0.4 * plain.weights[0, 3:])
    assert torch.allclose(shrunk.weights[1], plain.weights[1])


@pytest.mark.parametrize("where", ["/etc/passwd/run", "/proc/torchdoor-run", "FILE"])
def test_unwritable_logdir_exits_2_naming_it(
    where: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A run folder that cannot be created or written: exit 2, one line that names it."""
    if where == "FILE":
        (tmp_path / "taken").write_text("a file, not a folder")
        where = str(tmp_path / "taken")
    code = main(["--experiments", "1", "--rollouts", "1", "--workers", "0", "--logdir", where])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and where in err and "cannot write" in err


@pytest.mark.slow
def test_a_runs_config_yaml_repeats_the_run(tmp_path: Path) -> None:
    """``--config RUN/config.yaml`` repeats the run: its settings, task, experiments, seed and
    workers, and the same results."""
    out = tmp_path / "run"
    args = ["--task", "drawer", "--experiments", "2", "--rollouts", "1", "--seed", "5"]
    args += ["--workers", "0", "--no-progress"]
    assert main([*args, "--set", "learner.sigma2=33", "--logdir", str(out)]) == 0
    again = load_config(out / "config.yaml")
    assert again == load_config(overrides=["learner.sigma2=33", "learner.rollouts=1"])
    rerun = tmp_path / "b"
    assert (
        main(["--config", str(out / "config.yaml"), "--logdir", str(rerun), "--no-progress"]) == 0
    )
    first, second = (json.loads((d / "summary.json").read_text()) for d in (out, rerun))
    for key in ("task", "experiments", "seed", "workers", "terminal_cost", "rollouts_to_learn"):
        assert first[key] == second[key], key
    # a folder that holds a run is never written over: --resume it or choose another
    assert main([*args, "--logdir", str(out)]) == 2


def test_print_config_shows_every_setting_with_its_meaning(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from torchdoor.config import to_dict
    from torchdoor.training.settings import Config

    assert main(["--print-config", "--set", "learner.sigma2=30"]) == 0
    out = capsys.readouterr().out
    for section, values in to_dict(Config()).items():
        assert f"{section}:" in out
        for key in values:
            line = next(x for x in out.splitlines() if x.strip().startswith(f"{key}:"))
            note = line.split("#", 1)[1].strip() if "#" in line else ""
            default = f"(default {yaml.safe_dump(values[key]).splitlines()[0]})"
            assert note.endswith(default), line  # its default, stated
            assert note.removesuffix(default).strip(), line  # and its meaning
    assert "sigma2: 30.0" in out
    assert main(["--print-config", "--set", "learner.sigmaa=1"]) == 2


def test_hparams_keep_their_types(tmp_path: Path) -> None:
    """A bool is shown as true/false (torch's add_hparams files it as 1.0000), a list as its
    text, numbers and strings as themselves; a setting that differs from learn.yaml is listed,
    one that does not is left out unless it is a headline setting."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    from tensorboard.plugins.hparams import plugin_data_pb2
    from torch.utils.tensorboard import SummaryWriter

    from torchdoor.apps import monitor
    from torchdoor.apps.run import hparams_of

    config = load_config(
        overrides=["learner.elitist=false", "learner.refine=pi2", "policy.n_kernels=12"]
    )
    chosen = hparams_of(config)
    assert chosen["learner.elitist"] is False and chosen["policy.n_kernels"] == 12
    assert "learner.sigma2" in chosen and "learner.h" not in chosen
    writer = SummaryWriter(str(tmp_path))
    monitor.log_hparams(writer, {**chosen, "damping": (2.0, 1.0)}, {"hparam/x": 1.0}, 1)
    writer.close()
    acc = EventAccumulator(str(tmp_path))
    acc.Reload()
    start = acc.PluginTagToContent("hparams")["_hparams_/session_start_info"]
    values = plugin_data_pb2.HParamsPluginData.FromString(start).session_start_info.hparams
    assert values["learner.elitist"].WhichOneof("kind") == "bool_value"
    assert values["learner.elitist"].bool_value is False
    assert values["policy.n_kernels"].number_value == 12
    assert values["damping"].string_value == "[2.0, 1.0]"


def test_a_run_without_figures_writes_the_same_results_and_no_figure(tmp_path: Path) -> None:
    """``run(figures=False)`` (what benchmarks/protocol.py asks: it discards the folder) gives
    the same summary and policy, and draws neither Fig. 2 nor Fig. 4."""
    task, cfg = load_task("drawer"), _quick_config(2)
    kw = {"progress": False, "tensorboard": False, "backend": "mujoco"}
    drawn = run(task, cfg, 2, 0, 0, tmp_path / "drawn", **kw)
    bare = run(task, cfg, 2, 0, 0, tmp_path / "bare", figures=False, **kw)
    assert sorted(p.name for p in (tmp_path / "drawn").glob("*.png")) == [
        "fig2_terminal_cost.png", "fig4_force_profiles.png"]  # fmt: skip
    assert list((tmp_path / "bare").glob("*.png")) == []
    for key in ("rollouts_to_learn", "final_greedy_success", "success_rate"):
        assert bare.summary[key] == drawn.summary[key]
    a = torch.load(tmp_path / "drawn" / "policy.pt", weights_only=True)
    b = torch.load(tmp_path / "bare" / "policy.pt", weights_only=True)
    assert torch.equal(a["weights"], b["weights"])
