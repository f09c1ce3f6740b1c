"""The Gymnasium environments of torchdoor.apps.envs: API checks, a scripted opening, rewards."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from torchdoor.apps.envs import ENV_IDS, DoorEnv, make_env, register_envs  # noqa: E402
from torchdoor.paths import TASKS_DIR  # noqa: E402


@pytest.fixture(scope="module")
def door() -> DoorEnv:
    env = DoorEnv("door", observe_mechanism=True)
    yield env
    env.close()


def _unlatch_then_pull(env: DoorEnv) -> tuple[float, bool, bool, dict, int]:
    """Push the lever down (10 N) for 0.5 s, then pull (20 N) while holding it down (10 N)."""
    env.reset(seed=0)
    ret = 0.0
    for k in range(env.max_steps):
        a = [0.0, 0.0, -10.0] if k < 10 else [-20.0, 0.0, -10.0]
        _, r, term, trunc, info = env.step(np.array(a, dtype=np.float32))
        assert math.isfinite(r)
        ret += r
        if term or trunc:
            return ret, term, trunc, info, k + 1
    raise AssertionError("episode did not end")


def test_registered_ids() -> None:
    assert register_envs() == list(ENV_IDS.values())
    for env_id in ENV_IDS.values():
        assert env_id in gym.registry
        assert gym.registry[env_id].max_episode_steps == 120  # 6 s of 50 ms steps
    from torchdoor.interface import RolloutConfig
    from torchdoor.registration import MAX_EPISODE_STEPS

    rc = RolloutConfig()
    assert round(rc.episode_length / rc.outer_dt) == MAX_EPISODE_STEPS


def test_import_torchdoor_registers_the_ids() -> None:
    """A fresh interpreter: ``import torchdoor`` alone registers every shipped task's id (no
    simulator imported), and a bare id makes an env."""
    import subprocess
    import sys

    code = (
        "import sys, gymnasium as gym, torchdoor\n"
        "ids = sorted(i for i in gym.registry if i.startswith('torchdoor/'))\n"
        "print(len(ids), 'pybullet' in sys.modules, 'torch' in sys.modules)\n"
        "env = gym.make('torchdoor/KnobDoor-v0')\n"
        "print(env.spec.max_episode_steps, env.reset(seed=0)[0].shape)\n"
        "env.close()\n"
    )
    out = (
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
        )
        .stdout.strip()
        .splitlines()
    )
    assert out[-2] == "7 False False"
    assert out[-1] == "120 (27,)"


def test_make_without_importing_torchdoor_first() -> None:
    """A fresh interpreter: ``gym.make("torchdoor.envs:torchdoor/Door-v0")`` imports the
    module itself and gives an env whose time limit is one episode."""
    import subprocess
    import sys

    code = (
        "import gymnasium as gym\n"
        "env = gym.make('torchdoor.envs:torchdoor/Door-v0')\n"
        "print(env.spec.max_episode_steps, env.reset(seed=0)[0].shape)\n"
        "env.close()\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    ).stdout
    assert out.strip().splitlines()[-1] == "120 (27,)"


@pytest.mark.parametrize("name", sorted(ENV_IDS))
def test_check_env_every_task(name: str) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(ENV_IDS[name])
    try:
        with warnings.catch_warnings():
            # the action space is in newtons on purpose ([-max_force, max_force]), not [-1, 1]
            warnings.filterwarnings("ignore", message=".*normalized.*")
            check_env(env.unwrapped, skip_render_check=True)
            sb3_checker.check_env(env.unwrapped, warn=True)
    finally:
        env.close()


def test_spaces_and_observation(door: DoorEnv) -> None:
    assert door.action_space.shape == (3,)
    assert float(door.action_space.high[0]) == pytest.approx(40.0)
    assert door.observation_space.shape == (29,)
    obs, info = door.reset(seed=1)
    assert obs.shape == (29,) and obs.dtype == np.float32
    assert door.observation_space.contains(obs)
    assert np.linalg.norm(obs[17:21]) == pytest.approx(1.0, abs=1e-4)  # wxyz unit quaternion
    assert info["is_success"] is False and info["latched"] is True
    assert obs[-2] == pytest.approx(0.0, abs=1e-6)  # opening


def test_torques_action_space() -> None:
    env = DoorEnv("door", learn_torques=True, episode_length=0.5)
    try:
        assert env.action_space.shape == (6,)
        assert float(env.action_space.high[3]) == pytest.approx(5.0)
        env.reset(seed=0)
        _, r, *_ = env.step(np.zeros(6, dtype=np.float32))
        assert math.isfinite(r)
    finally:
        env.close()


def test_scripted_unlatch_then_pull_opens_the_door(door: DoorEnv) -> None:
    ret, term, trunc, info, steps = _unlatch_then_pull(door)
    assert term and not trunc
    assert info["is_success"] and info["fault"] == 0
    assert info["opening"] >= door.task.target
    assert not info["latched"]
    assert info["time_to_open"] == pytest.approx(steps * door.outer_dt)
    # the return is minus the cost: at least the time to open, and far below a failure's cost
    assert -ret >= info["time_to_open"]
    assert -ret < door.c_fail
    assert info["episode_cost"] == pytest.approx(-ret)
    with pytest.raises(RuntimeError):
        door.step(np.zeros(3, dtype=np.float32))


def test_doing_nothing_truncates_with_the_failure_cost(door: DoorEnv) -> None:
    door.reset(seed=0)
    ret, n = 0.0, 0
    while True:
        _, r, term, trunc, info = door.step(np.zeros(3, dtype=np.float32))
        ret += r
        n += 1
        if term or trunc:
            break
    assert trunc and not term and n == door.max_steps
    assert not info["is_success"]
    # standing still costs w_v v_d per second plus C_fail + w_f at the end
    expected = 10.0 * 0.2 * door.episode_length + door.c_fail + 10.0
    assert -ret == pytest.approx(expected, rel=0.02)


def test_fault_terminates() -> None:
    from torchdoor.training.settings import load_config

    # with every joint's speed limit scaled to 5 %, a hard push down the lever passes one of
    # them within the first step, whatever the wrist (with the armature and a joint-7 guard of
    # the LWR4's robot file it keeps below the real limits)
    cfg = load_config(overrides=["rollout.velocity_factor=0.05"])
    env = DoorEnv("door", episode_length=1.0, config=cfg)
    try:
        env.reset(seed=0)
        _, r, term, trunc, info = env.step(np.array([0.0, 0.0, -40.0], dtype=np.float32))
        assert term and not trunc and info["fault"] != 0 and not info["is_success"]
        assert -r >= env.c_fail + 10.0
    finally:
        env.close()


def test_render_rgb_array() -> None:
    env = DoorEnv("door", render_mode="rgb_array", episode_length=0.5, render_size=(64, 48))
    try:
        env.reset(seed=0)
        frame = env.render()
        assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
        assert frame.std() > 0
    finally:
        env.close()
    assert DoorEnv("door", episode_length=0.5).render() is None


def test_make_env_from_yaml_and_reset_is_deterministic() -> None:
    env = make_env(TASKS_DIR / "drawer.yaml", episode_length=0.5)
    try:
        o1, _ = env.reset(seed=3)
        a = np.array([-10.0, 5.0, 0.0], dtype=np.float32)
        s1 = [env.step(a)[0] for _ in range(3)]
        o2, _ = env.reset(seed=3)
        s2 = [env.step(a)[0] for _ in range(3)]
        np.testing.assert_array_equal(o1, o2)
        for x, y in zip(s1, s2, strict=True):
            np.testing.assert_array_equal(x, y)
    finally:
        env.close()


def test_env_inner_loop_has_the_rollouts_speed_guard() -> None:
    """The env steps the arm with the speed guard :func:`run_rollouts` uses (0.7 of each joint's
    limit, the configured damping), and without it when ``rollout.speed_guard`` is 0."""
    from torchdoor.training.settings import load_config

    env = DoorEnv("door", episode_length=0.5)
    off = DoorEnv(
        "door", episode_length=0.5, config=load_config(overrides=["rollout.speed_guard=0"])
    )
    try:
        onset, damping = env.outer.guard
        np.testing.assert_allclose(onset, 0.7 * env.world.robot.velocity_limits)
        np.testing.assert_allclose(damping, env.robot.speed_guard_damping)
        assert off.outer.guard is None
    finally:
        env.close()
        off.close()


def test_episode_length_defaults_to_the_configs() -> None:
    from torchdoor.training.settings import load_config

    cfg = load_config(overrides=["rollout.episode_length=1.5"])
    env = DoorEnv("door", config=cfg)
    assert env.episode_length == 1.5 and env.max_steps == 30
    env.close()
