"""The Franka backend's pieces that need no robot: the 1 kHz callback's law and safety, the shared
block, grasp files, the reset's impedance, the backend's refusals (franky not needed)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from torchdoor.backends.franka.callback import SafetyLimits, TorqueLoop, breach
from torchdoor.backends.franka.shared import RING, SharedBlock
from torchdoor.backends.franka.world import (
    FrankaOptions,
    load_grasp,
    save_grasp,
    track_law,
    workspace_box,
)
from torchdoor.config import ConfigError
from torchdoor.interface import (
    FAULT_CALLBACK,
    FAULT_JOINT_LIMIT,
    FAULT_LATE,
    FAULT_NONE,
    FAULT_NONFINITE,
    FAULT_VELOCITY,
    FAULT_WORKSPACE,
    FAULT_WRENCH,
)
from torchdoor.rollout.outer_step import inner_loop_law

N = 7


def _limits(**kw: object) -> SafetyLimits:
    base = dict(
        lower=-np.full(N, 2.0), upper=np.full(N, 2.0), velocity=np.full(N, 1.5),
        torque=np.full(N, 30.0), max_force=50.0, max_moment=10.0, hold_damping=np.full(N, 4.0),
    )  # fmt: skip
    base.update(kw)
    return SafetyLimits(**base)  # type: ignore[arg-type]


class _Motion:
    def __init__(self) -> None:
        self.sent: list[np.ndarray] = []

    def set_torque(self, tau: np.ndarray) -> None:
        self.sent.append(np.array(tau))


class _Seconds:
    def __init__(self, s: float) -> None:
        self.s = s

    def to_sec(self) -> float:
        return self.s


def _state(q: np.ndarray, dq: np.ndarray, ee=(0.5, 0.0, 0.5), f=(0.0,) * 6) -> SimpleNamespace:
    return SimpleNamespace(q=list(q), dq=np.asarray(dq), O_T_EE=SimpleNamespace(translation=ee),
                           O_F_ext_hat_K=np.asarray(f))  # fmt: skip


@pytest.fixture
def block():
    b = SharedBlock(N)
    yield b
    b.close()


def _tick(loop: TorqueLoop, q: np.ndarray, dq: np.ndarray, **kw: object) -> np.ndarray:
    loop(_state(q, dq, **kw), _Seconds(0.001), _Seconds(0.0), _Seconds(0.0), None)
    return loop.motion.sent[-1]


def test_the_callback_evaluates_the_outer_steps_law_with_its_guard(block: SharedBlock) -> None:
    """The torque of a tick is the affine law of ``inner_loop_law`` with the speed guard (the
    MuJoCo worlds' Python inner loop's arithmetic), gravity excluded, clipped at the limits."""
    rng = np.random.default_rng(0)
    tau_c = rng.normal(size=(1, N))
    nt = rng.normal(size=(1, N, N)) * 0.1
    damping = np.linspace(0.5, 2.0, N)
    bias, gain = inner_loop_law(tau_c, damping, (nt, rng.normal(size=(1, N)), 5.0, 0.5))
    onset, gd = np.full(N, 0.4), np.full(N, 10.0)
    loop = TorqueLoop(block, _limits(), _Motion())
    block.write_law(bias[0], gain[0], (onset, gd))
    q, dq = rng.uniform(-1, 1, N), rng.uniform(-0.8, 0.8, N)
    tau = _tick(loop, q, dq)
    x = np.concatenate([q, dq])
    expected = bias[0] + gain[0] @ x
    excess = np.abs(dq) - onset
    expected -= gd * np.sign(dq) * np.maximum(excess, 0.0)
    np.testing.assert_allclose(tau, np.clip(expected, -30, 30), rtol=1e-12, atol=1e-12)
    assert block.fault[0] == FAULT_NONE
    np.testing.assert_array_equal(block.read_state()["q"], q)
    assert block.read_state()["ticks"][0] == 1.0


def test_a_law_being_written_is_skipped_not_waited_for(block: SharedBlock) -> None:
    """With the sequence count odd (a writer mid-way) the callback keeps the law it had."""
    loop = TorqueLoop(block, _limits(), _Motion())
    block.write_law(np.full(N, 1.0), np.zeros((N, 2 * N)), None)
    q, dq = np.zeros(N), np.zeros(N)
    np.testing.assert_allclose(_tick(loop, q, dq), 1.0)
    block.law_seq[0] += 1  # the writer has begun...
    block.bias[:] = 2.0
    np.testing.assert_allclose(_tick(loop, q, dq), 1.0)
    block.law_seq[0] += 1  # ...and finished
    np.testing.assert_allclose(_tick(loop, q, dq), 2.0)


@pytest.mark.parametrize(
    ("q", "dq", "ee", "f", "code"),
    [
        (np.full(N, 2.1), np.zeros(N), (0.5, 0, 0.5), (0,) * 6, FAULT_JOINT_LIMIT),
        (np.zeros(N), np.r_[0, 0, 2.0, 0, 0, 0, 0], (0.5, 0, 0.5), (0,) * 6, FAULT_VELOCITY),
        (np.zeros(N), np.zeros(N), (1.5, 0, 0.5), (0,) * 6, FAULT_WORKSPACE),
        (np.zeros(N), np.zeros(N), (0.5, 0, 0.5), (60, 0, 0, 0, 0, 0), FAULT_WRENCH),
        (np.zeros(N), np.zeros(N), (0.5, 0, 0.5), (0, 0, 0, 0, 11, 0), FAULT_WRENCH),
        (np.r_[np.nan, np.zeros(N - 1)], np.zeros(N), (0.5, 0, 0.5), (0,) * 6, FAULT_NONFINITE),
    ],
)
def test_a_breach_is_a_named_fault_and_a_hold(block, q, dq, ee, f, code) -> None:
    """Each client-side limit raises its own fault; the tick's torque is then the hold's pure
    damping, and it stays a hold until the fault is cleared."""
    block.ws_low[:], block.ws_high[:] = (-1, -1, 0), (1, 1, 1)
    lim = _limits()
    assert breach(lim, q, dq, np.asarray(ee, float), np.asarray(f, float),
                  (block.ws_low, block.ws_high))[0] == code  # fmt: skip
    loop = TorqueLoop(block, lim, _Motion())
    block.write_law(np.full(N, 5.0), np.zeros((N, 2 * N)), None)
    tau = _tick(loop, q, dq, ee=ee, f=f)
    assert block.fault[0] == code
    np.testing.assert_allclose(tau, np.clip(-4.0 * np.nan_to_num(dq), -30, 30))
    tau = _tick(loop, np.zeros(N), np.zeros(N))  # back inside: still a hold
    np.testing.assert_allclose(tau, 0.0)


def test_a_nonfinite_law_is_refused(block: SharedBlock) -> None:
    loop = TorqueLoop(block, _limits(), _Motion())
    block.write_law(np.full(N, np.nan), np.zeros((N, 2 * N)), None)
    tau = _tick(loop, np.zeros(N), np.full(N, 0.1))
    assert block.fault[0] == FAULT_NONFINITE
    assert np.isfinite(tau).all()


def test_a_slow_callback_is_a_late_fault(block: SharedBlock) -> None:
    """Ticks over the budget are counted; ``late_ticks`` of them in a row are FAULT_LATE."""
    loop = TorqueLoop(block, _limits(budget=-1.0, late_ticks=3), _Motion())
    for i in range(3):
        assert block.fault[0] == FAULT_NONE, i
        _tick(loop, np.zeros(N), np.zeros(N))
    assert block.fault[0] == FAULT_LATE
    assert block.late[0] == 3


def test_an_exception_in_the_callback_holds_the_arm(block: SharedBlock) -> None:
    """franky prints and swallows a callback's exception: the loop catches it itself, raises
    a fault and commands zero torque."""
    loop = TorqueLoop(block, _limits(), _Motion())
    block.dq[:] = 0.5  # the last speeds it saw
    loop(SimpleNamespace(), _Seconds(0.001), None, None, None)  # no fields at all
    assert block.fault[0] == FAULT_CALLBACK
    np.testing.assert_allclose(loop.motion.sent[-1], -4.0 * 0.5)  # the hold's damping
    assert block.state_seq[0] % 2 == 0  # the state lock is left even


def test_the_duration_ring_keeps_the_last_entries_in_order(block: SharedBlock) -> None:
    block.durations[:] = np.arange(RING)
    block.ring_pos[0] = RING + 5
    d = block.callback_durations()
    assert len(d) == RING and d[0] == 5 and d[-1] == 4


def test_the_resets_law_is_a_joint_impedance() -> None:
    k, d = np.linspace(10, 70, N), np.linspace(1, 7, N)
    q_ref = np.linspace(-1, 1, N)
    bias, gain = track_law(q_ref, k, d)
    q, dq = np.linspace(0.3, -0.2, N), np.linspace(-0.1, 0.1, N)
    tau = bias[0] + gain[0] @ np.concatenate([q, dq])
    np.testing.assert_allclose(tau, k * (q_ref - q) - d * dq, atol=1e-12)


def test_grasp_files_are_checked_against_the_robot(tmp_path) -> None:
    path = tmp_path / "grasp.json"
    q = np.linspace(-1, 1, N)
    save_grasp(path, "fr3", q, "test")
    np.testing.assert_array_equal(load_grasp(path, "fr3", N), q)
    with pytest.raises(ConfigError, match="a grasp of the fr3, not of the panda"):
        load_grasp(path, "panda", N)
    path.write_text(json.dumps({"robot": "fr3", "q": [0.0] * 6}))
    with pytest.raises(ConfigError, match="holds 6 joint values, the fr3 has 7"):
        load_grasp(path, "fr3", N)
    path.write_text("not json")
    with pytest.raises(ConfigError, match="is no grasp file"):
        load_grasp(path, "fr3", N)


def test_the_default_workspace_is_a_box_around_the_grasp() -> None:
    low, high = workspace_box(FrankaOptions(host="x"), np.array([0.6, 0.0, 0.3]))
    np.testing.assert_allclose(low, [0.0, -0.6, -0.05])
    np.testing.assert_allclose(high, [1.2, 0.6, 0.9])
    box = ((0, 0, 0), (1, 1, 1))
    low, high = workspace_box(FrankaOptions(host="x", workspace=box), np.zeros(3))
    np.testing.assert_allclose(high, 1.0)


def test_the_backend_refuses_what_a_franka_cannot_do() -> None:
    from torchdoor.backends import get
    from torchdoor.config import to_dict
    from torchdoor.robots import load_robot
    from torchdoor.rollout.protocol import SimSetup
    from torchdoor.tasks.schema import load_task
    from torchdoor.training.settings import Config, config_from_mapping

    data = to_dict(Config())
    data["rollout"]["progress"] = "arm"
    arm = config_from_mapping(data, source="test")
    task = load_task("door")

    def setup(config: Config, robot: str) -> SimSetup:
        return SimSetup(task, config.physics, config.rollout, config.controller, config.policy,
                        load_robot(robot))  # fmt: skip

    with pytest.raises(ConfigError, match="drives an FR3"):
        get("franka", host="127.0.0.2").check_reach(setup(arm, "panda"))
    with pytest.raises(ConfigError, match="progress=arm"):
        get("franka", host="127.0.0.2").check_reach(setup(Config(), "fr3"))
    with pytest.raises(ConfigError, match="--host"):
        get("franka").check_reach(setup(arm, "fr3"))
    with pytest.raises(ConfigError, match="unknown franka option"):
        get("franka", host="127.0.0.2", speed=3).check_reach(setup(arm, "fr3"))
    with pytest.raises(ConfigError, match="run in a simulator"):
        get("franka", host="127.0.0.2").check_mechanism(task, None)


def test_learn_refuses_franka_options_on_a_simulator(capsys) -> None:
    from torchdoor.apps.learn import main

    assert main(["--host", "127.0.0.2", "--rollouts", "1", "--experiments", "1"]) == 2
    assert "options of --backend franka" in capsys.readouterr().err


def test_the_twin_serves_on_a_loopback_address_only(capsys) -> None:
    from torchdoor.apps.twin import main

    assert main(["--host", "10.0.0.7", "--duration", "0"]) == 2
    assert "loopback" in capsys.readouterr().err


def test_a_rehearsals_folder_is_no_obstacle_to_the_real_run(tmp_path, capsys) -> None:
    """``--dry-run`` writes RUN/dry-run; the real run into RUN is then accepted (here it
    fails later, on the missing arm, not on the folder)."""
    from torchdoor.apps.learn import main

    (tmp_path / "dry-run").mkdir()
    (tmp_path / "dry-run" / "summary.json").write_text("{}")
    code = main(["--backend", "franka", "--robot", "fr3", "--logdir", str(tmp_path),
                 "--rollouts", "1", "--experiments", "1", "--no-progress"])  # fmt: skip
    err = capsys.readouterr().err
    assert "no torchdoor run" not in err
    assert code == 2 and "--host" in err


def test_a_law_left_in_the_block_is_not_adopted_and_a_law_expires(block: SharedBlock) -> None:
    """A new loop (a start, a recovery) holds until a law is written after it; a law past its
    deadline (robot time) is a hold: a learner that stops handing laws over leaves no push."""
    block.write_law(np.full(N, 5.0), np.zeros((N, 2 * N)), None)  # a stale push
    loop = TorqueLoop(block, _limits(), _Motion())
    np.testing.assert_allclose(_tick(loop, np.zeros(N), np.full(N, 0.1)), -0.4)  # damping
    block.write_law(np.full(N, 5.0), np.zeros((N, 2 * N)), None, deadline=0.0015)
    np.testing.assert_allclose(_tick(loop, np.zeros(N), np.zeros(N)), 5.0)  # at t = 1 ms
    np.testing.assert_allclose(_tick(loop, np.zeros(N), np.full(N, 0.1)), -0.4)  # at 2 ms
    assert block.fault[0] == FAULT_NONE  # an expired law is a hold, not a fault


def test_a_relaxed_loop_lets_a_reset_bring_a_breaching_arm_back(block: SharedBlock) -> None:
    loop = TorqueLoop(block, _limits(), _Motion())
    block.write_law(np.full(N, 1.0), np.zeros((N, 2 * N)), None)
    block.relaxed[0] = 1.0
    np.testing.assert_allclose(_tick(loop, np.full(N, 2.1), np.zeros(N)), 1.0)
    assert block.fault[0] == FAULT_NONE
    _tick(loop, np.zeros(N), np.full(N, 3.0))  # its speed limit still holds
    assert block.fault[0] == FAULT_VELOCITY


def test_a_nonfinite_tool_point_or_wrench_is_a_fault(block: SharedBlock) -> None:
    loop = TorqueLoop(block, _limits(), _Motion())
    _tick(loop, np.zeros(N), np.zeros(N), ee=(np.nan, 0.0, 0.5))
    assert block.fault[0] == FAULT_NONFINITE


def test_a_run_on_a_real_arm_is_judged_by_the_arm_with_its_margin(tmp_path, capsys) -> None:
    """``--backend franka`` sets ``rollout.progress: arm`` and the chosen ``arm_margin``
    (:data:`ARM_MARGIN`) unless the command sets them; the run folder's config.yaml says so
    (written before the arm is reached: nothing listens at the address here)."""
    import yaml

    from torchdoor.apps.learn import main
    from torchdoor.backends.franka.engine import ARM_MARGIN, arm_overrides

    assert arm_overrides([]) == ["rollout.progress=arm", f"rollout.arm_margin={ARM_MARGIN}"]
    assert arm_overrides(["rollout.arm_margin=0.05"]) == ["rollout.arm_margin=0.05",
                                                          "rollout.progress=arm"]  # fmt: skip
    for extra, margin in (([], ARM_MARGIN), (["--set", "rollout.arm_margin=0.05"], 0.05)):
        run = tmp_path / f"run{margin}"
        code = main(["--backend", "franka", "--robot", "fr3", "--host", "127.0.0.254",
                     "--logdir", str(run), "--rollouts", "1", "--experiments", "1",
                     "--no-progress", *extra])  # fmt: skip
        assert code != 0 and "cannot reach the arm at 127.0.0.254" in capsys.readouterr().err
        rollout = yaml.safe_load((run / "config.yaml").read_text())["config"]["rollout"]
        assert rollout["progress"] == "arm" and rollout["arm_margin"] == margin
