"""Simulator faults during learning: non-finite states, hung workers, and how they are reported.

* A world whose state goes non-finite mid roll-out (NaN written into the arm's joint state
  through PyBullet, from a patched inner loop in this process, on both of its paths) ends that
  roll-out with ``FAULT_NONFINITE``; it is costed above every possible success, the other
  experiments are untouched, and learning goes on with finite weights.
* A worker stopped with SIGSTOP during a roll-out is detected by the simulator's timeout,
  restarted, and its share is rerun: the result equals the unfaulted one bit for bit.
* ``torchdoor.apps.run.run`` logs every fault as a warning (``monitor.fault_messages``).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest
import torch
from interrupting import interrupt_simulator_at

from torchdoor.apps import monitor
from torchdoor.apps.run import run
from torchdoor.backends.pybullet import stepplugin
from torchdoor.backends.pybullet import world as world_module
from torchdoor.backends.pybullet.world import PhysicsSettings, World
from torchdoor.backends.workers import BatchedSimulator
from torchdoor.interface import (
    FAULT_GRASP,
    FAULT_JOINT_LIMIT,
    FAULT_NONE,
    FAULT_NONFINITE,
    FAULT_VELOCITY,
    RolloutConfig,
    RolloutResult,
)
from torchdoor.rollout.outer_step import fault_codes
from torchdoor.rollout.protocol import SimSetup
from torchdoor.tasks.schema import TaskSpec, load_task
from torchdoor.training.algorithm import Learner
from torchdoor.training.settings import Config, LearnerConfig

E = 2


def _config(rollouts: int = 3, inner_loop: str = "auto") -> Config:
    """1 s roll-outs (T = 10 learning samples), the inner loop on the given path."""
    return Config(
        learner=LearnerConfig(rollouts=rollouts, sigma2=50.0),
        rollout=RolloutConfig(episode_length=1.0),
        physics=PhysicsSettings(inner_loop=inner_loop),
    )


def _setup(task: TaskSpec, cfg: Config) -> SimSetup:
    return SimSetup(task, cfg.physics, cfg.rollout, cfg.controller, cfg.policy)


def _assert_same(a: RolloutResult, b: RolloutResult) -> None:
    for f in dataclasses.fields(RolloutResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert torch.equal(x, y), f.name


@pytest.fixture(scope="module")
def task() -> TaskSpec:
    return load_task("door")


class NanInjector:
    """Patch for the inner loop (both paths: :mod:`torchdoor.backends.pybullet.world`'s Python loop
    and the step plugin's): after ``after_s`` of a roll-out, writes NaN joint positions and
    velocities into the first world stepped (world 0 with ``n_workers=0``) at the end of an outer
    step, so that PyBullet steps on with the NaN, for the next ``budget`` roll-outs of it."""

    def __init__(self, budget: int, inner_loop: str, after_s: float = 0.21) -> None:
        self.budget, self.after_s, self.inner_loop = budget, after_s, inner_loop
        self.target: World | None = None
        self.injected = 0

    def wrap(self, stepper):
        def stepped(worlds, *args, **kwargs):
            out = stepper(worlds, *args, **kwargs)
            if self.target is None and worlds:
                self.target = worlds[0]
            for world in worlds:
                if world is self.target and self.budget > 0 and world.time >= self.after_s:
                    r = world.robot
                    for j in r.joints:
                        pb.resetJointState(
                            r.body, j, math.nan, math.nan, physicsClientId=world.client
                        )
                    self.budget -= 1
                    self.injected += 1
            return out

        return stepped


@pytest.fixture(params=["plugin", "python"] if stepplugin.plugin_path() else ["python"])
def inner_loop(request: pytest.FixtureRequest) -> str:
    """The inner loop's path: the step plugin's where it is built, and the Python loop."""
    return request.param


@pytest.fixture
def nan_world(monkeypatch: pytest.MonkeyPatch, inner_loop: str) -> Iterator[NanInjector]:
    inj = NanInjector(budget=1, inner_loop=inner_loop)
    for name in ("_step_worlds_in_python", "_step_worlds_in_pybullet"):
        monkeypatch.setattr(world_module, name, inj.wrap(getattr(world_module, name)))
    yield inj


# --------------------------------------------------------------------------- (a) non-finite


def test_nonfinite_state_is_a_costed_failure_and_learning_goes_on(
    task: TaskSpec, nan_world: NanInjector
) -> None:
    cfg = _config(inner_loop=nan_world.inner_loop)
    learner = Learner(cfg, task.target, E, seed=0)
    clean = Learner(cfg, task.target, E, seed=0)
    with BatchedSimulator(_setup(task, cfg), E, n_workers=0) as sim:
        rec = learner.cycle(sim)  # exploration roll-out: world 0 goes NaN at 0.21 s
        assert nan_world.injected == 1
        assert rec.fault.tolist() == [FAULT_NONFINITE, FAULT_NONE]
        assert not bool(rec.success[0])
        # costed as the worst failure: above C_fail, the largest cost any success can reach
        cc, rc = cfg.controller, cfg.rollout
        c_fail = cfg.costs.failure_offset(
            rc.episode_length, cc.v_d, math.hypot(cc.max_force, cc.max_torque)
        )
        assert rec.terminal_cost[0].item() == pytest.approx(c_fail + cfg.costs.fail_weight)
        assert rec.terminal_cost[0].item() > c_fail >= rc.episode_length
        assert math.isfinite(rec.total_cost[0].item())
        # the learner's state stays finite: the NaN roll-out is kept out of the update
        assert bool(torch.isfinite(learner.weights).all())
        assert bool(torch.isfinite(learner.sampler.terminal_cost[learner.sampler.valid]).all())
        for v in learner.sampler.extras.values():
            assert bool(torch.isfinite(v).all())
        assert monitor.fault_messages(rec)[0] == (
            "roll-out 1, experiment 0: exploration roll-out ended early (non-finite state); "
            "costed as a failure"
        )
        # learning goes on: more cycles, finite weights, the healthy experiment never faults
        # (world 0 itself stays broken: see test_world_recovers_after_nonfinite_state)
        for _ in range(2):
            nxt = learner.cycle(sim)
            assert nxt.fault[1].item() == FAULT_NONE
            assert bool(torch.isfinite(learner.weights).all())
        assert learner.rollout_index == 3
        # the healthy experiment learned exactly as in a run without the fault
        nan_world.budget = 0
        for _ in range(3):
            clean.cycle(sim)
    for a, b in zip(learner.history, clean.history, strict=True):
        assert torch.equal(a.terminal_cost[1], b.terminal_cost[1])
    assert torch.equal(learner.weights[1], clean.weights[1])


# --------------------------------------------------------------------------- (b) hung worker


@pytest.mark.slow
def test_hung_worker_is_detected_restarted_and_rerun(task: TaskSpec) -> None:
    """SIGSTOP one worker right after it received its share; a 2 s timeout finds it."""
    cfg = _config()
    plan = Learner(cfg, task.target, E, seed=4).plan()
    with BatchedSimulator(_setup(task, cfg), E, n_workers=0) as local:
        reference = local.run(plan)
    # workers start (and restart) under the generous timeout; roll-outs under a small one
    sim = BatchedSimulator(_setup(task, cfg), E, n_workers=2, timeout=120)
    sim.timeout = 2.0
    victim = sim._workers[1]
    old_pid = victim.proc.pid
    sent = threading.Event()
    original = victim.send_plan

    def send_and_signal(p) -> None:
        original(p)
        sent.set()

    victim.send_plan = send_and_signal

    def stopper() -> None:
        assert sent.wait(60)
        os.kill(old_pid, signal.SIGSTOP)

    thread = threading.Thread(target=stopper)
    try:
        thread.start()
        t0 = time.monotonic()
        result = sim.run(plan)
        elapsed = time.monotonic() - t0
        thread.join()
        del victim.send_plan
        assert sim.restarts == 1
        assert elapsed >= sim.timeout  # it was the timeout that caught the hang
        new_pid = sim.worker_pids()[1]
        assert new_pid != old_pid and not os.path.exists(f"/proc/{old_pid}")
        _assert_same(result, reference)
        _assert_same(sim.run(plan), reference)  # the replacement keeps working
    finally:
        thread.join()
        sim.close()


# --------------------------------------------------------------------------- (c) logging


def test_run_logs_the_fault(
    task: TaskSpec, nan_world: NanInjector, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.WARNING, logger="torchdoor"):
        res = run(
            task,
            _config(2, inner_loop=nan_world.inner_loop),
            E,
            0,
            0,
            tmp_path,
            progress=False,
            tensorboard=False,
        )
    assert nan_world.injected == 1
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert warnings and all(r.name == "torchdoor" for r in warnings)
    assert warnings[0].getMessage() == (
        "roll-out 1, experiment 0: exploration roll-out ended early (non-finite state); "
        "costed as a failure"
    )
    assert all("experiment 0" in r.getMessage() for r in warnings)  # only the faulted world
    assert res.summary["exploration_faults"] >= 1
    assert res.summary["rollouts"] == 2  # the run went on to the end
    assert (tmp_path / "summary.json").is_file()


def test_world_recovers_after_nonfinite_state(task: TaskSpec) -> None:
    import numpy as np

    w = World(task)
    try:
        w.reset()
        for _ in range(10):
            w.inner_step([0.0] * 7, [1.0] * 7)
        for j in w.robot.joints:
            pb.resetJointState(w.robot.body, j, math.nan, math.nan, physicsClientId=w.client)
        w.inner_step([0.0] * 7, [1.0] * 7)  # one more physics step with the NaN arm
        w.reset()
        assert np.isfinite(w.mechanism.grip_pose()[0]).all()
        for _ in range(10):
            w.inner_step([0.0] * 7, [1.0] * 7)
        assert np.isfinite(w.robot.state()[0]).all()
    finally:
        w.close()


def test_fault_codes_name_the_first_fault_in_order() -> None:
    """One world per case (roll-outs and the gymnasium env share this test): a healthy world,
    each fault alone, and worlds with several, where the earlier fault in the order non-finite,
    speed, limit, grasp wins. A NaN or infinity in the joint state or the opening is non-finite
    whatever else is wrong; a NaN grasp error alone is no fault (its comparison is false), as
    the slip test has always read it."""
    lower, upper, vel = -np.ones(7), np.ones(7), np.full(7, 2.0)
    q, qd = np.zeros((10, 7)), np.zeros((10, 7))
    opening, err = np.zeros(10), np.zeros(10)
    qd[1, 3] = 2.5  # speed
    q[2, 6] = 1.2  # limit
    err[3] = 0.05  # grasp slip
    q[4, 0], err[4] = -1.5, 0.05  # limit and slip: limit
    qd[5, 2], q[5, 1] = -3.0, 1.5  # speed and limit: speed
    opening[6], qd[6, 0] = math.nan, 9.0  # NaN opening and speed: non-finite
    q[7, 5], err[7] = math.nan, math.nan  # NaN joint and slip: non-finite
    qd[8, 4] = math.inf  # an infinite speed: non-finite, not a speed fault
    err[9] = math.nan  # a NaN slip alone
    codes = fault_codes(q, qd, opening, err, lower, upper, vel, 0.02)
    assert codes.tolist() == [
        FAULT_NONE,
        FAULT_VELOCITY,
        FAULT_JOINT_LIMIT,
        FAULT_GRASP,
        FAULT_JOINT_LIMIT,
        FAULT_VELOCITY,
        FAULT_NONFINITE,
        FAULT_NONFINITE,
        FAULT_NONFINITE,
        FAULT_NONE,
    ]


@pytest.mark.slow
@pytest.mark.parametrize("cut_at", [3, 6], ids=["right-after", "later"])
def test_resume_after_a_faulted_rollout_is_exact(
    task: TaskSpec,
    nan_world: NanInjector,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    cut_at: int,
) -> None:
    """Roll-out 1 faults (a NaN state in world 0); the run is cut at simulator call ``cut_at``
    (the 2nd or 3rd cycle) and resumed: the summary and weights equal the uninterrupted run's,
    so a world that faulted carries nothing of it into later roll-outs."""

    def learn(folder: str, resume: bool = False):  # 4 roll-outs, the injector's inner loop
        cfg = _config(4, inner_loop=nan_world.inner_loop)
        return run(task, cfg, E, 0, 0, tmp_path / folder, resume=resume, progress=False,
                   tensorboard=False)  # fmt: skip

    straight = learn("a")
    assert nan_world.injected == 1 and straight.summary["exploration_faults"] >= 1
    nan_world.budget, nan_world.target = 1, None
    original = BatchedSimulator.run
    interrupt_simulator_at(monkeypatch, cut_at)
    with pytest.raises(KeyboardInterrupt):
        learn("b")
    monkeypatch.setattr(BatchedSimulator, "run", original)
    assert nan_world.injected == 2  # the cut run faulted the same way before its cut
    resumed = learn("b", resume=True)
    a, b = dict(straight.summary), dict(resumed.summary)
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b
    assert torch.equal(straight.learner.weights, resumed.learner.weights)
