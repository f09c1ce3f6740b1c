"""Malformed task, robot and learner configs: every one stops with a ConfigError that says what
to fix.

Each case writes a perturbed copy of ``configs/tasks/door.yaml``, ``configs/robots/lwr4.yaml`` or
``configs/learn.yaml`` to a file, loads it the way the CLI does, and checks that the message
names the file, the dotted key and what is allowed. A property-based part (hypothesis)
replaces random leaves with wrong-typed values or adds unknown keys (always ConfigError, never
another exception) and draws valid in-range values (always loads). Also: an unreachable handle
(GraspError from ``World``) and the CLI's exit code 2 with a one-line message.
"""

from __future__ import annotations

import copy
import dataclasses
import string
import typing
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from torchdoor.apps.learn import main
from torchdoor.config import ConfigError
from torchdoor.paths import ROBOTS_DIR, TASKS_DIR
from torchdoor.robots import RobotSpec, load_robot
from torchdoor.tasks.schema import TaskSpec, load_task
from torchdoor.training.settings import DEFAULT_CONFIG, Config, load_config

DOOR = yaml.safe_load((TASKS_DIR / "door.yaml").read_text())
LEARN = yaml.safe_load(Path(DEFAULT_CONFIG).read_text())
LWR4 = yaml.safe_load((ROBOTS_DIR / "lwr4.yaml").read_text())
BASES = {"task": DOOR, "learn": LEARN, "robot": LWR4}
CLASSES = {"task": TaskSpec, "learn": Config, "robot": RobotSpec}
_MISSING = object()


# --------------------------------------------------------------------------- helpers


def _set(data: dict[str, Any], dotted: str, value: Any = _MISSING) -> None:
    """Set (or delete, with no value) ``a.b.c`` in a nested mapping; ``a.b[2]`` sets an item."""
    *parents, last = dotted.split(".")
    node: Any = data
    for part in parents:
        node = node.setdefault(part, {})
    if last.endswith("]"):
        name, idx = last[:-1].split("[")
        node[name][int(idx)] = value
    elif value is _MISSING:
        del node[last]
    else:
        node[last] = value


def _write(tmp: Path, data: Any, name: str = "case.yaml") -> Path:
    path = tmp / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _load(kind: str, path: Path) -> Any:
    return {"task": load_task, "learn": load_config, "robot": load_robot}[kind](path)


def _check_message(exc: ConfigError, path: Path, key: str, allowed: str) -> None:
    msg = str(exc)
    assert str(path) in msg, msg
    assert key in msg, msg
    assert allowed in msg, msg


# --------------------------------------------------------------------------- malformed cases

# (id, file kind, mutation, dotted key the message must name, what it must say is allowed)
Case = tuple[str, str, Callable[[dict[str, Any]], None], str, str]


def _mut(dotted: str, value: Any = _MISSING) -> Callable[[dict[str, Any]], None]:
    return lambda d: _set(d, dotted, value)


def _both(*muts: Callable[[dict[str, Any]], None]) -> Callable[[dict[str, Any]], None]:
    def apply(d: dict[str, Any]) -> None:
        for m in muts:
            m(d)

    return apply


CASES: list[Case] = [
    # ---- task: unknown keys, with did-you-mean
    (
        "task-unknown-top",
        "task",
        _mut("postion", [0.8, 0, 0.4]),
        "postion",
        "did you mean 'position'",
    ),
    (
        "task-unknown-nested",
        "task",
        _mut("opening.lowr", 0.0),
        "opening.lowr",
        "did you mean 'lower'",
    ),
    ("task-unknown-latch", "task", _mut("latch.treshold", 0.4), "latch.treshold", "'threshold'"),
    ("task-unknown-in-optional", "task", _mut("frame.sise", [1, 1, 1]), "frame.sise", "'size'"),
    ("task-unknown-no-hint", "task", _mut("zzzz", 1), "zzzz", "allowed: description, frame"),
    # ---- task: wrong types
    ("task-str-for-number", "task", _mut("panel.mass", "heavy"), "panel.mass", "expected a number"),
    ("task-bool-for-number", "task", _mut("panel.mass", True), "panel.mass", "expected a number"),
    ("task-list-too-short", "task", _mut("opening.axis", [0, 1]), "opening.axis", "list of 3"),
    ("task-list-too-long", "task", _mut("position", [1, 2, 3, 4]), "position", "list of 3 values"),
    ("task-scalar-for-list", "task", _mut("opening.axis", "z"), "opening.axis", "expected a list"),
    ("task-str-in-list", "task", _mut("position[2]", "high"), "position[2]", "expected a number"),
    ("task-number-for-bool", "task", _mut("learn_torques", 1), "learn_torques", "true or false"),
    ("task-bad-literal", "task", _mut("opening.type", "hinge"), "opening.type", "'prismatic'"),
    ("task-bad-order", "task", _mut("order", "sideways"), "order", "'handle_first'"),
    ("task-scalar-section", "task", _mut("panel", "big"), "panel", "expected a mapping"),
    ("task-number-for-str", "task", _mut("name", 3), "name", "expected a string"),
    ("task-nan", "task", _mut("yaw_deg", float("nan")), "yaw_deg", "finite number"),
    ("task-inf-in-list", "task", _mut("grasp.grip[0]", float("inf")), "grasp.grip[0]", "finite"),
    # ---- task: out of range
    ("task-negative-mass", "task", _mut("panel.mass", -1.0), "panel.mass", "must be > 0 kg"),
    ("task-zero-size", "task", _mut("handle_body.size[1]", 0.0), "handle_body.size", "> 0 m"),
    ("task-zero-size-optional", "task", _mut("frame.size[0]", 0.0), "frame.size", "> 0 m"),
    ("task-lower-ge-upper", "task", _mut("opening.lower", 1.5), "opening.lower", "below upper"),
    ("task-limits-without-0", "task", _mut("handle.lower", 0.1), "handle.lower", "contain 0"),
    ("task-zero-axis", "task", _mut("opening.axis", [0, 0, 0]), "opening.axis", "non-zero"),
    ("task-negative-damping", "task", _mut("opening.damping", -1), "opening.damping", ">= 0"),
    ("task-negative-friction", "task", _mut("handle.friction", -0.1), "handle.friction", ">= 0"),
    (
        "task-negative-spring",
        "task",
        _mut("handle.spring_stiffness", -1),
        "spring_stiffness",
        ">= 0",
    ),
    (
        "task-revolute-over-2pi",
        "task",
        _both(_mut("opening.lower", -3.2), _mut("opening.upper", 3.2)),
        "opening.upper",
        "at most 2*pi",
    ),
    (
        "task-threshold-above-upper",
        "task",
        _mut("latch.threshold", 0.7),
        "latch.threshold",
        "below handle.upper",
    ),
    ("task-threshold-zero", "task", _mut("latch.threshold", 0.0), "latch.threshold", "must be > 0"),
    ("task-negative-play", "task", _mut("latch.play", -0.01), "latch.play", ">= 0"),
    (
        "task-relatch-le-play",
        "task",
        _mut("latch.play", 0.05),
        "latch.relatch_below",
        "exceed play",
    ),
    (
        "task-relatch-ge-target",
        "task",
        _mut("latch.relatch_below", 0.35),
        "latch.relatch_below",
        "below target",
    ),
    (
        "task-target-above-upper",
        "task",
        _mut("target", 2.0),
        "target",
        "must not exceed opening.upper",
    ),
    ("task-target-negative", "task", _mut("target", -0.1), "target", "must be > 0"),
    (
        "task-rest-pose-is-the-robots",
        "task",
        _mut("grasp.rest_pose", [0.0] * 7),
        "grasp.rest_pose",
        "the rest pose is the robot's",
    ),
    (
        "task-tool-x-parallel",
        "task",
        _mut("grasp.tool_x", [2.0, 0, 0]),
        "grasp.tool_x",
        "not be parallel",
    ),
    ("task-zero-approach", "task", _mut("grasp.approach", [0, 0, 0]), "grasp.approach", "non-zero"),
    ("task-color-range", "task", _mut("panel.color", [2.0, 0, 0, 1]), "panel.color", "[0, 1]"),
    ("task-name-slash", "task", _mut("name", "a/b"), "name", "without /"),
    ("task-name-empty", "task", _mut("name", " "), "name", "non-empty"),
    # ---- task: missing required keys
    ("task-missing-top", "task", _mut("opening"), "opening", "missing required key(s): opening"),
    (
        "task-missing-nested",
        "task",
        _mut("opening.upper"),
        "opening",
        "missing required key(s): opening.upper",
    ),
    ("task-missing-target", "task", _mut("target"), "target", "missing required key(s): target"),
    # ---- learner: unknown keys
    ("learn-unknown-top", "learn", _mut("lerner", {}), "lerner", "did you mean 'learner'"),
    (
        "learn-unknown-nested",
        "learn",
        _mut("learner.sigmaa", 3),
        "learner.sigmaa",
        "did you mean 'sigma2'",
    ),
    ("learn-unknown-controller", "learn", _mut("controller.kpp", 3), "controller.kpp", "'kp'"),
    # ---- learner: wrong types
    (
        "learn-str-for-number",
        "learn",
        _mut("learner.sigma2", "fifty"),
        "learner.sigma2",
        "a number",
    ),
    (
        "learn-bool-for-int",
        "learn",
        _mut("learner.rollouts", True),
        "learner.rollouts",
        "an integer",
    ),
    (
        "learn-float-for-int",
        "learn",
        _mut("policy.n_kernels", 2.5),
        "policy.n_kernels",
        "an integer",
    ),
    (
        "learn-number-for-bool",
        "learn",
        _mut("controller.torques", 1),
        "controller.torques",
        "true or false",
    ),
    (
        "learn-str-for-bool",
        "learn",
        _mut("policy.phase_alignment", "yes"),
        "phase_alignment",
        "true or false",
    ),
    (
        "learn-bad-literal",
        "learn",
        _mut("learner.noise", "gaussian"),
        "learner.noise",
        "'weights', 'time'",
    ),
    ("learn-bad-blend", "learn", _mut("policy.blend", "mix"), "policy.blend", "'switch', 'add'"),
    ("learn-negative-ki", "learn", _mut("controller.ki", -1.0), "controller.ki", "must be >= 0"),
    (
        "learn-guard-above-limit",
        "learn",
        _mut("rollout.speed_guard", 1.5),
        "rollout.speed_guard",
        "must be in [0, 1]",
    ),
    (
        "learn-guard-damping-moved",
        "learn",
        _mut("rollout.speed_guard_damping", [1.0, 2.0]),
        "rollout.speed_guard_damping",
        "moved to the robot files",
    ),
    ("learn-scalar-section", "learn", _mut("learner", 5), "learner", "expected a mapping"),
    (
        "learn-shrink-range",
        "learn",
        _mut("learner.refine_shrink", 1.0),
        "learner.refine_shrink",
        "must be in (0, 1)",
    ),
    (
        "learn-shrink-not-elitist",
        "learn",
        lambda d: d["learner"].update(refine="shrink", elitist=False),
        "learner.refine",
        "shrink needs elitist: true",
    ),
    ("learn-refine-kind", "learn", _mut("learner.refine", "grow"), "learner.refine", "shrink"),
    (
        "learn-joint-damping-moved",
        "learn",
        _mut("rollout.joint_damping", [1, 2, 3]),
        "rollout.joint_damping",
        "moved to the robot files",
    ),
    (
        "learn-armature-moved",
        "learn",
        _mut("physics.wrist_armature_everywhere", False),
        "physics.wrist_armature_everywhere",
        "moved to the robot files",
    ),
    # ---- robot files
    ("robot-unknown-key", "robot", _mut("rest_pos", [0] * 7), "rest_pos", "did you mean"),
    ("robot-no-urdf", "robot", _mut("urdf", "nope.urdf"), "urdf", "URDF file not found"),
    ("robot-bad-link", "robot", _mut("tool_link", "hand"), "tool_link", "no link 'hand'"),
    ("robot-rest-6", "robot", _mut("rest_pose", [0.0] * 6), "rest_pose", "needs 7 values"),
    (
        "robot-guard-length",
        "robot",
        _mut("speed_guard_damping", [1.0, 2.0]),
        "speed_guard_damping",
        "needs 7 values",
    ),
    (
        "robot-negative-damping",
        "robot",
        _mut("joint_damping", [2, 2, 1, 1, 0.5, 0.3, -1]),
        "joint_damping",
        "finite and >= 0",
    ),
    (
        "robot-limits-length",
        "robot",
        _mut("limits", {"effort": [1.0, 2.0]}),
        "limits.effort",
        "needs 7 values",
    ),
    ("robot-hold-unknown", "robot", _mut("hold_joints", ["finger"]), "hold_joints", "no joint"),
    (
        "robot-base-not-ancestor",
        "robot",
        lambda d: d.update(base_link="lwr4_tool", tool_link="lwr4_link_7"),
        "tool_link",
        "does not descend from",
    ),
    (
        "robot-flip-two",
        "robot",
        _mut("ik_seeds", {"flip_joints": [4, 5]}),
        "ik_seeds.flip_joints",
        "3 joint indices",
    ),
    (
        "robot-seed-index",
        "robot",
        _mut("ik_seeds", {"yaw_joint": 9}),
        "ik_seeds.yaw_joint",
        "in 0..6",
    ),
    ("robot-missing-urdf", "robot", _mut("urdf"), "urdf", "missing required key(s): urdf"),
    (
        "learn-str-physics",
        "learn",
        _mut("physics.solver_iterations", "many"),
        "physics.solver_iterations",
        "an integer",
    ),
    ("learn-inf", "learn", _mut("learner.sigma2", float("inf")), "learner.sigma2", "finite"),
    # ---- learner: out of range
    ("learn-sigma2-negative", "learn", _mut("learner.sigma2", -1.0), "learner.sigma2", ">= 0"),
    ("learn-decay-above-1", "learn", _mut("learner.decay", 1.5), "learner.decay", "(0, 1]"),
    ("learn-decay-zero", "learn", _mut("learner.decay", 0.0), "learner.decay", "(0, 1]"),
    ("learn-rollouts-zero", "learn", _mut("learner.rollouts", 0), "learner.rollouts", ">= 1"),
    ("learn-h-zero", "learn", _mut("learner.h", 0.0), "learner.h", "> 0"),
    (
        "learn-sampler-zero",
        "learn",
        _mut("learner.sampler_size", 0),
        "learner.sampler_size",
        ">= 1",
    ),
    ("learn-greedy-zero", "learn", _mut("learner.greedy_every", 0), "learner.greedy_every", ">= 1"),
    (
        "learn-outer-not-multiple",
        "learn",
        _mut("rollout.outer_dt", 0.003),
        "rollout.outer_dt",
        "multiple of dt",
    ),
    (
        "learn-learn-not-multiple",
        "learn",
        _mut("rollout.learn_dt", 0.07),
        "rollout.learn_dt",
        "multiple of outer_dt",
    ),
    ("learn-dt-zero", "learn", _mut("rollout.dt", 0.0), "rollout.dt", "> 0"),
    (
        "learn-episode-negative",
        "learn",
        _mut("rollout.episode_length", -1.0),
        "rollout.episode_length",
        "> 0",
    ),
    ("learn-n-kernels-1", "learn", _mut("policy.n_kernels", 1), "policy.n_kernels", ">= 2"),
    ("learn-phase-lag", "learn", _mut("policy.max_phase_lag", 0.5), "policy.max_phase_lag", ">= 1"),
    (
        "learn-v-off-above-v-on",
        "learn",
        _mut("controller.v_off", 0.05),
        "controller.v_off",
        "v_off <= v_on",
    ),
    (
        "learn-max-force-zero",
        "learn",
        _mut("controller.max_force", 0.0),
        "controller.max_force",
        "> 0",
    ),
    ("learn-kp-negative", "learn", _mut("controller.kp", -50.0), "controller.kp", "> 0"),
    ("learn-fail-weight-zero", "learn", _mut("costs.fail_weight", 0.0), "costs.fail_weight", "> 0"),
    (
        "learn-speed-weight-negative",
        "learn",
        _mut("costs.speed_weight", -1.0),
        "costs.speed_weight",
        ">= 0",
    ),
]


@pytest.mark.parametrize(
    ("kind", "mutate", "key", "allowed"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_malformed_config_raises_config_error(
    tmp_path: Path, kind: str, mutate: Callable[[dict[str, Any]], None], key: str, allowed: str
) -> None:
    data = copy.deepcopy(BASES[kind])
    mutate(data)
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as info:
        _load(kind, path)
    _check_message(info.value, path, key, allowed)


def test_enough_cases() -> None:
    assert len(CASES) >= 30
    assert len({c[0] for c in CASES}) == len(CASES)


def test_overrides_name_set_and_key(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_config(DEFAULT_CONFIG, ["learner.decay=2"])
    _check_message(info.value, Path(DEFAULT_CONFIG), "learner.decay", "(0, 1]")
    assert "--set" in str(info.value)
    with pytest.raises(ConfigError, match="expected KEY=VALUE"):
        load_config(DEFAULT_CONFIG, ["learner.decay"])
    with pytest.raises(ConfigError, match="learner: is not a section"):
        load_config(_write(tmp_path, {"learner": 3}), ["learner.decay=0.5"])


# --------------------------------------------------------------------------- whole files


@pytest.mark.parametrize("kind", ["task", "learn", "robot"])
def test_missing_file(tmp_path: Path, kind: str) -> None:
    path = tmp_path / "nope.yaml"
    with pytest.raises(ConfigError) as info:
        _load(kind, path)
    _check_message(info.value, path, "", "file not found")


@pytest.mark.parametrize("kind", ["task", "learn", "robot"])
@pytest.mark.parametrize(
    ("text", "allowed"),
    [
        ("opening: [1, 2\n", "not valid YAML"),
        ("a: b: c\n", "not valid YAML"),
        ("\tname: x\n", "not valid YAML"),
        ("- a\n- b\n", "must hold a mapping"),
        ("just a string\n", "must hold a mapping"),
        ("42\n", "must hold a mapping"),
    ],
    ids=["unclosed", "nested-colon", "tab", "list", "string", "number"],
)
def test_invalid_or_non_mapping_file(tmp_path: Path, kind: str, text: str, allowed: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        _load(kind, path)
    _check_message(info.value, path, "", allowed)


def test_empty_task_file_lists_required_keys(tmp_path: Path) -> None:
    path = tmp_path / "empty.yaml"
    path.write_text("")
    with pytest.raises(ConfigError) as info:
        load_task(path)
    for key in ("opening", "handle", "panel", "handle_body", "latch", "grasp", "target"):
        assert key in str(info.value)


def test_builtin_configs_load() -> None:
    """The shipped files pass the (tightened) checks."""
    assert isinstance(load_config(DEFAULT_CONFIG), Config)
    for path in sorted(TASKS_DIR.glob("*.yaml")):
        assert isinstance(load_task(path), TaskSpec)
    for path in sorted(ROBOTS_DIR.glob("*.yaml")):
        assert isinstance(load_robot(path), RobotSpec)


# --------------------------------------------------------------------------- impossible set-up


def _far_task(tmp_path: Path) -> Path:
    data = copy.deepcopy(DOOR)
    data["position"] = [3.0, 0.0, 0.45]  # 3 m away: the LWR4 reaches about 0.9 m
    return _write(tmp_path, data, "far_door.yaml")


def test_unreachable_handle_raises_grasp_error(tmp_path: Path) -> None:
    from torchdoor.backends.pybullet.world import GraspError, World

    task = load_task(_far_task(tmp_path))  # geometrically valid: only the arm cannot reach it
    with pytest.raises(GraspError) as info:
        World(task)
    msg = str(info.value)
    assert "far_door" in msg and "cannot reach the grip point" in msg
    assert "'position'" in msg  # says what to change


def _one_line_error(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ") and "Traceback" not in err
    return lines[0]


def test_cli_unreachable_task_exits_2_in_process(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = _far_task(tmp_path)
    argv = ["--task", str(bad), "--experiments", "1", "--rollouts", "1", "--no-progress"]
    code = main([*argv, "--workers", "0", "--logdir", str(tmp_path / "run")])
    assert code == 2
    line = _one_line_error(capsys.readouterr().err)
    assert "cannot reach the grip point" in line


def test_cli_unreachable_task_exits_2_with_workers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = _far_task(tmp_path)
    argv = ["--task", str(bad), "--experiments", "1", "--rollouts", "1", "--no-progress"]
    code = main([*argv, "--workers", "1", "--logdir", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert code == 2, err
    _one_line_error(err)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--set", "learner.decay=1.5"], "learner.decay"),
        (["--set", "policy.n_kernels=true"], "policy.n_kernels"),
        (["--set", "nonsense"], "expected KEY=VALUE"),
        (["--set", "learner.sigma2=[1"], "value is not valid YAML"),
        (["--experiments", "0"], "--experiments"),
        (["--workers", "-1"], "--workers"),
        (["--robot", "ur5"], "unknown robot 'ur5'"),
    ],
    ids=[
        "range",
        "bool-for-int",
        "no-equals",
        "bad-yaml-value",
        "experiments",
        "workers",
        "robot",
    ],
)
def test_cli_bad_settings_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    assert main(["--workers", "0", "--logdir", str(tmp_path / "r"), *args]) == 2
    assert needle in _one_line_error(capsys.readouterr().err)


def test_cli_malformed_files_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = copy.deepcopy(DOOR)
    data["latch"]["threshold"] = 0.7
    task = _write(tmp_path, data, "t.yaml")
    assert main(["--task", str(task), "--workers", "0", "--logdir", str(tmp_path / "a")]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert str(task) in line and "latch.threshold" in line
    cfg = tmp_path / "learn.yaml"
    cfg.write_text("learner: [1, 2\n")
    assert main(["--config", str(cfg), "--workers", "0", "--logdir", str(tmp_path / "b")]) == 2
    line = _one_line_error(capsys.readouterr().err)
    assert str(cfg) in line and "not valid YAML" in line


# --------------------------------------------------------------------------- documented gaps

# Malformed learner settings that once loaded; each is now checked in its own dataclass.
GAPS = [
    ("learner.ridge=-1", "learner.ridge"),  # a negative ridge makes the residual fit unstable
    ("physics.solver_iterations=0", "physics.solver_iterations"),
    ("physics.grasp_max_force=-5", "physics.grasp_max_force"),
    ("rollout.episode_length=0.04", "rollout.episode_length"),  # T = 0 learning samples
    ("rollout.episode_length=0.25", "rollout.episode_length"),  # not a multiple of learn_dt
    ("rollout.velocity_factor=0", "rollout.velocity_factor"),  # every roll-out faults at once
    ("rollout.max_grasp_error=-1", "rollout.max_grasp_error"),
    ("rollout.joint_limit_margin=-1", "rollout.joint_limit_margin"),
    ("controller.pinv_damping=-1", "controller.pinv_damping"),
    ("controller.gamma_on=-1", "controller.gamma_on"),
    ("policy.time_speed=-1", "policy.time_speed"),
    ("policy.hold_min_travel=-1", "policy.hold_min_travel"),
    ("costs.control_weight=-1", "costs.control_weight"),  # successes could cost more than faults
    ("controller.null_damping=-1", "controller.null_damping"),  # caught, but named null_stiffness
    ("controller.n_off=0", "controller.n_off"),  # caught, but named controller.n_on
    ("controller.limit_space=cartesian", "controller.limit_space"),
]


@pytest.mark.parametrize(("override", "key"), GAPS, ids=[g[0] for g in GAPS])
def test_former_gap(override: str, key: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_config(DEFAULT_CONFIG, [override])
    assert f"{key}:" in str(info.value)


# --------------------------------------------------------------------------- property-based

PROPERTY = settings(
    max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
KEY_CHARS = string.ascii_lowercase + string.digits + "_"


def _leaves(data: Any, prefix: str = "") -> list[str]:
    """Dotted paths of every scalar and list (and list item) in a nested mapping."""
    out: list[str] = []
    for k, v in data.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            out += _leaves(v, key)
        else:
            out.append(key)
            if isinstance(v, list):
                out += [f"{key}[{i}]" for i in range(len(v))]
    return out


def _sections(data: Any, prefix: str = "") -> list[str]:
    out = [prefix]
    for k, v in data.items():
        if isinstance(v, dict):
            out += _sections(v, f"{prefix}.{k}" if prefix else k)
    return out


def _field_type(cls: Any, dotted: str) -> Any:
    """The declared type of ``a.b[i]`` in dataclass ``cls`` (Optional unwrapped)."""
    tp: Any = cls
    for part in dotted.split("."):
        name, _, idx = part.partition("[")
        tp = typing.get_type_hints(tp)[name]
        if typing.get_origin(tp) in (typing.Union, type(int | None)):
            tp = next(a for a in typing.get_args(tp) if a is not type(None))
        if idx:
            args = typing.get_args(tp)
            tp = args[0] if args[-1] is Ellipsis else args[int(idx[:-1])]
    return tp


def _fields_at(cls: Any, dotted: str) -> set[str]:
    tp = _field_type(cls, dotted) if dotted else cls
    return {f.name for f in dataclasses.fields(tp)}


TEXT = st.text(max_size=12)
FINITE = st.floats(allow_nan=False, allow_infinity=False, width=32)
NON_NUMBER = st.one_of(
    TEXT, st.booleans(), st.none(), st.lists(FINITE, max_size=3), st.just({"a": 1})
)


def _wrong_value(tp: Any) -> st.SearchStrategy[Any]:
    """Values of the wrong type (or shape) for a field declared as ``tp``."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is float:
        return st.one_of(NON_NUMBER, st.sampled_from([float("nan"), float("inf"), -float("inf")]))
    if tp is int:
        return st.one_of(NON_NUMBER, FINITE)
    if tp is bool:
        return st.one_of(
            st.integers(), FINITE, TEXT, st.none(), st.lists(st.booleans(), max_size=2)
        )
    if tp is str:
        return st.one_of(
            st.integers(), FINITE, st.booleans(), st.none(), st.lists(TEXT, max_size=2)
        )
    if origin is typing.Literal:
        return st.one_of(TEXT.filter(lambda s: s not in args), st.integers(), st.none())
    if origin is tuple:
        scalar = st.one_of(FINITE, TEXT, st.booleans(), st.none(), st.just({"a": 1}))
        if args[-1] is Ellipsis:
            return st.one_of(scalar, st.lists(FINITE, max_size=9).map(lambda v: [*v, "x"]))
        n = len(args)
        wrong_len = (
            st.integers(0, 6)
            .filter(lambda k: k != n)
            .flatmap(lambda k: st.lists(FINITE, min_size=k, max_size=k))
        )
        return st.one_of(scalar, wrong_len, st.just([*([0.0] * (n - 1)), "x"]))
    raise AssertionError(f"no wrong-value strategy for {tp!r}")


@st.composite
def _perturbed(draw: st.DrawFn, kind: str) -> tuple[dict[str, Any], str]:
    base, cls = BASES[kind], CLASSES[kind]
    data = copy.deepcopy(base)
    if draw(st.booleans()):
        leaf = draw(st.sampled_from(_leaves(base)))
        _set(data, leaf, draw(_wrong_value(_field_type(cls, leaf))))
        return data, leaf
    section = draw(st.sampled_from(_sections(base)))
    allowed = _fields_at(cls, section)
    name = draw(st.text(KEY_CHARS, min_size=1, max_size=10).filter(lambda s: s not in allowed))
    key = f"{section}.{name}" if section else name
    _set(data, key, draw(st.one_of(FINITE, TEXT, st.booleans(), st.none())))
    return data, key


@pytest.fixture(scope="module")
def prop_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("cfgprop")


@pytest.mark.parametrize("kind", ["task", "learn", "robot"])
@PROPERTY
@given(data=st.data())
def test_property_wrong_type_or_unknown_key_is_config_error(
    prop_dir: Path, kind: str, data: st.DataObject
) -> None:
    cfg, key = data.draw(_perturbed(kind))
    path = _write(prop_dir, cfg, f"prop_{kind}.yaml")
    with pytest.raises(ConfigError) as info:  # any other exception type fails the test
        _load(kind, path)
    msg = str(info.value)
    assert str(path) in msg
    assert key.split("[")[0] in msg or key.rsplit(".", 1)[0] in msg, (key, msg)


def _between(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, exclude_min=True, exclude_max=True)


@st.composite
def _valid_task(draw: st.DrawFn) -> dict[str, Any]:
    d = copy.deepcopy(DOOR)
    upper = draw(_between(0.2, 6.0))
    d["opening"]["upper"] = upper
    d["opening"]["lower"] = -draw(st.floats(0.0, 0.2))
    d["opening"]["damping"] = draw(st.floats(0.0, 10.0))
    d["opening"]["friction"] = draw(st.floats(0.0, 10.0))
    d["opening"]["axis"] = draw(st.lists(_between(0.1, 1.0), min_size=3, max_size=3))
    h_upper = draw(_between(0.05, 1.5))
    d["handle"]["upper"] = h_upper
    d["handle"]["spring_stiffness"] = draw(st.floats(0.0, 5.0))
    d["handle"]["spring_rest"] = draw(st.floats(-1.0, 1.0))
    d["latch"]["threshold"] = draw(_between(0.0, h_upper))
    play = draw(st.floats(0.0, 0.01))
    relatch = draw(_between(play, play + 0.05))
    d["latch"]["play"], d["latch"]["relatch_below"] = play, relatch
    d["target"] = draw(st.floats(relatch + 1e-3, upper))
    for body in ("panel", "handle_body", "frame"):
        d[body]["size"] = draw(st.lists(_between(0.0, 3.0), min_size=3, max_size=3))
        d[body]["mass"] = draw(_between(0.0, 100.0))
        d[body]["color"] = draw(st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4))
    d["position"] = draw(st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3))
    d["yaw_deg"] = draw(st.floats(-360.0, 360.0))
    d["order"] = draw(st.sampled_from(["opening_first", "handle_first"]))
    d["opening"]["type"] = draw(st.sampled_from(["revolute", "prismatic"]))
    d["learn_torques"] = draw(st.booleans())
    return d


@st.composite
def _valid_learn(draw: st.DrawFn) -> dict[str, Any]:
    d = copy.deepcopy(LEARN)
    lr = d["learner"]
    lr["rollouts"] = draw(st.integers(1, 100))
    lr["sigma2"] = draw(st.floats(0.0, 500.0))
    lr["decay"] = draw(st.floats(0.01, 1.0))
    lr["h"] = draw(_between(0.0, 100.0))
    lr["sampler_size"] = draw(st.integers(1, 50))
    lr["greedy_every"] = draw(st.integers(1, 10))
    lr["noise"] = draw(st.sampled_from(["weights", "time"]))
    lr["update"] = draw(st.sampled_from(["per_step", "episodic"]))
    c = d["controller"]
    c["v_on"] = draw(_between(0.0, 0.5))
    c["v_off"] = draw(st.floats(0.0, c["v_on"]))
    c["max_force"] = draw(_between(0.0, 200.0))
    c["n_on"], c["n_off"] = draw(st.integers(1, 10)), draw(st.integers(1, 10))
    c["torques"] = draw(st.booleans())
    d["policy"]["n_kernels"] = draw(st.integers(2, 40))
    d["policy"]["max_phase_lag"] = draw(st.one_of(st.just(0.0), st.floats(1.0, 10.0)))
    r = d["rollout"]
    r["dt"] = draw(st.sampled_from([0.001, 0.002]))  # longer: the 2.0 wrist guard chatters
    r["outer_dt"] = r["dt"] * draw(st.integers(1, 50))
    r["learn_dt"] = r["outer_dt"] * draw(st.integers(1, 4))
    r["episode_length"] = r["learn_dt"] * draw(st.integers(1, 100))
    d["costs"]["fail_weight"] = draw(_between(0.0, 100.0))
    d["costs"]["speed_weight"] = draw(st.floats(0.0, 100.0))
    return d


@PROPERTY
@given(data=_valid_task())
def test_property_valid_random_task_loads(prop_dir: Path, data: dict[str, Any]) -> None:
    task = load_task(_write(prop_dir, data, "valid_task.yaml"))
    assert task.target == pytest.approx(data["target"])
    assert task.latch.threshold < task.handle.upper


@PROPERTY
@given(data=_valid_learn())
def test_property_valid_random_learn_config_loads(prop_dir: Path, data: dict[str, Any]) -> None:
    cfg = load_config(_write(prop_dir, data, "valid_learn.yaml"))
    assert cfg.learner.rollouts == data["learner"]["rollouts"]
    assert cfg.controller.v_off <= cfg.controller.v_on


def _wrist_inertia(spec: RobotSpec) -> float:
    """What the arm's last joint turns (kg m^2, with its armature), as PyBullet loads it."""
    import pybullet as pb

    from torchdoor.backends.pybullet.arm import Robot

    client = pb.connect(pb.DIRECT)
    try:
        return Robot(client, spec).wrist_inertia
    finally:
        pb.disconnect(client)


def test_a_guard_on_the_bare_flange_is_refused() -> None:
    """The LWR4's last joint's speed guard (2.0 N m s/rad) needs the wrist armature: without it
    (the URDF's bare 0.11 kg flange, 8.8e-5 kg m^2) the guard is refused, naming the key;
    unguarded it loads."""
    bare = dataclasses.replace(load_robot(), armature=None)
    inertia = _wrist_inertia(bare)
    assert inertia == pytest.approx(8.81e-5, rel=1e-3)  # flange 8.8e-5 + tool frame 1e-7
    with pytest.raises(ConfigError, match=r"lwr4: speed_guard_damping: .*chatters"):
        bare.check_timing(0.002, inertia)
    unguarded = dataclasses.replace(bare, speed_guard_damping=(10, 10, 5, 5, 2.5, 1.5, 0.0))
    unguarded.check_timing(0.002, inertia)


@pytest.mark.parametrize(
    ("dt", "guard", "ok"),
    [(0.002, 2.0, True), (0.0025, 1.5, True), (0.0025, 2.0, False), (0.005, 1.0, False)],
)
def test_the_last_joints_damping_bound_follows_dt(dt: float, guard: float, ok: bool) -> None:
    """The speed guard of the armature-loaded last joint is a switched explicit damping: it
    settles only while guard + D (0.5 N m s/rad in torque tasks) stays below
    I / dt = (8.81e-5 + 0.005) / dt: 2.54 at 2 ms (the shipped 2.0 + 0.5 passes), 2.04 at 2.5 ms
    (1.5 + 0.5, the measured candidate, passes; 2.0 + 0.5 chattered and is refused), 1.02 at
    5 ms. The refusal names the robot file's key and the bound; the bare flange's bound
    follows ``dt`` too (0.044 at 2 ms: 0.09 is refused at every dt here)."""
    lwr4 = load_robot()
    inertia = _wrist_inertia(lwr4)
    assert inertia == pytest.approx(0.0050881, rel=1e-4)
    spec = dataclasses.replace(lwr4, speed_guard_damping=(10, 10, 5, 5, 2.5, 1.5, guard))
    if ok:
        spec.check_timing(dt, inertia)
    else:
        with pytest.raises(ConfigError, match=r"speed_guard_damping: .*chatters.*I / dt = "):
            spec.check_timing(dt, inertia)
    bare = dataclasses.replace(
        lwr4, armature=None, speed_guard_damping=(10, 10, 5, 5, 2.5, 1.5, 0.09)
    )
    with pytest.raises(ConfigError, match=r"I / dt = "):
        bare.check_timing(dt, 8.81e-5)


def test_the_cli_refuses_a_chattering_guard_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = copy.deepcopy(LWR4)
    data["speed_guard_damping"] = [10, 10, 5, 5, 2.5, 1.5, 2.0]
    robot = _write(tmp_path, data, "fast_lwr4.yaml")
    argv = ["--robot", str(robot), "--set", "rollout.dt=0.0025", "--workers", "0"]
    assert main([*argv, "--logdir", str(tmp_path / "r"), "--no-progress"]) == 2
    assert "speed_guard_damping" in _one_line_error(capsys.readouterr().err)
    assert not (tmp_path / "r" / "summary.json").exists()


@pytest.mark.parametrize("field", ["joint_damping", "torque_joint_damping", "speed_guard_damping"])
def test_a_robot_built_in_code_refuses_infinite_damping(field: str) -> None:
    """The YAML loader refuses ``.inf`` for any number; a ``RobotSpec`` built in code must
    too, for its damping tuples: an infinite damping turns the inner loop's torques into NaN
    (``inf * 0``) on the first step."""
    from torchdoor.config import FieldError

    values = list(getattr(load_robot(), field))
    values[2] = float("inf")
    with pytest.raises(FieldError, match=f"{field}: must be finite and >= 0"):
        dataclasses.replace(load_robot(), **{field: tuple(values)})


def test_a_run_of_the_release_before_robot_files_still_loads() -> None:
    """A run folder's config.yaml of the release before robot files holds the LWR4's damping,
    guard and armature among the learner's settings: they are dropped (they are the LWR4's
    robot file now), and another value is refused with where it went."""
    from torchdoor.config import to_dict
    from torchdoor.training.settings import config_from_mapping

    data = to_dict(Config())
    data["rollout"].update(
        joint_damping=[2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.04],
        torque_joint_damping=[2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.5],
        speed_guard_damping=[10, 10, 5, 5, 2.5, 1.5, 2.0],
    )
    data["physics"].update(wrist_armature=0.005, wrist_armature_everywhere=True)
    assert config_from_mapping(copy.deepcopy(data), "old/config.yaml") == Config()
    data["rollout"]["joint_damping"][0] = 3.0
    with pytest.raises(ConfigError, match=r"rollout.joint_damping: moved to the robot files"):
        config_from_mapping(data, "old/config.yaml")
