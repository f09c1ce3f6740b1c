"""PyBullet worlds, the lock-stepped roll-out and the batched multi-process simulator (task `door`).

Worker processes are started with ``spawn``; their entry point lives in
``torchdoor.backends.workers``, and this module only defines functions and fixtures at
import time, so a re-import by a child is harmless.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing as mp
import os
import signal
import threading
import time
from collections.abc import Iterator

import numpy as np
import pybullet as pb
import pytest
import torch

from torchdoor import quaternion as quat
from torchdoor.backends.pybullet.batch import WorldBatch
from torchdoor.backends.pybullet.world import World, step_worlds
from torchdoor.backends.workers import BatchedSimulator, WorkerError, balanced_shares
from torchdoor.interface import RolloutConfig, RolloutResult
from torchdoor.kinematics import ArmKinematics
from torchdoor.robots import load_robot
from torchdoor.rollout.episode import run_rollouts
from torchdoor.rollout.outer_step import inner_loop_law
from torchdoor.rollout.protocol import SimSetup
from torchdoor.tasks.schema import TaskSpec, load_task
from torchdoor.training.algorithm import Learner
from torchdoor.training.settings import Config, LearnerConfig

LWR4 = load_robot()  # these tests check the LWR4's physics; tests/test_robots.py every arm's

E = 4  # worlds (experiments) in the batched tests
DATASHEET_TORQUE = np.array([176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0])  # N m


# --------------------------------------------------------------------------- helpers


def _config() -> Config:
    """1 s roll-outs (T = 10 learning samples) with exploration noise sigma^2 = 50 N^2."""
    return Config(learner=LearnerConfig(sigma2=50.0), rollout=RolloutConfig(episode_length=1.0))


def _setup(task: TaskSpec, cfg: Config) -> SimSetup:
    return SimSetup(task, cfg.physics, cfg.rollout, cfg.controller, cfg.policy)


def _assert_same(a: RolloutResult, b: RolloutResult) -> None:
    """Bit-identical RolloutResults (every field)."""
    for f in dataclasses.fields(RolloutResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert x.shape == y.shape and x.dtype == y.dtype, f.name
        assert torch.equal(x, y), (
            f"{f.name} differs: max |diff| {(x.double() - y.double()).abs().max()}"
        )


def _alive(pid: int) -> bool:
    """True while ``pid`` exists and is not a zombie (no psutil)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            state = fh.read().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


def _close_and_check(sim: BatchedSimulator) -> None:
    """Close ``sim`` and assert that none of its worker processes is left, not even a zombie."""
    pids = sim.worker_pids()
    sim.close()
    assert not any(p.pid in pids for p in mp.active_children())
    assert not any(os.path.exists(f"/proc/{pid}") for pid in pids), pids


def _wait_dead(pid: int, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while _alive(pid):
        assert time.monotonic() < deadline, f"pid {pid} still alive"
        time.sleep(0.01)


# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def task() -> TaskSpec:
    return load_task("door")


@pytest.fixture(scope="module")
def cfg() -> Config:
    return _config()


@pytest.fixture(scope="module")
def world(task: TaskSpec) -> Iterator[World]:
    w = World(task)
    yield w
    w.close()


@pytest.fixture(scope="module")
def plans(task: TaskSpec, cfg: Config) -> list:
    """Two plans: fresh noise and an empty sampler; then after one update (phase tables valid)."""
    learner = Learner(cfg, task.target, E, seed=0)
    first = learner.plan()
    with BatchedSimulator(_setup(task, cfg), E, n_workers=0) as sim:
        learner.cycle(sim)  # one learning cycle: fills the importance sampler
    second = learner.plan()
    assert bool(second.valid.any())
    return [first, second]


@pytest.fixture(scope="module")
def reference(task: TaskSpec, cfg: Config, plans: list) -> list[RolloutResult]:
    """The in-process (n_workers = 0) results of ``plans``."""
    with BatchedSimulator(_setup(task, cfg), E, n_workers=0) as sim:
        return [sim.run(p) for p in plans]


@pytest.fixture(scope="module")
def sim1(task: TaskSpec, cfg: Config) -> Iterator[BatchedSimulator]:
    sim = BatchedSimulator(_setup(task, cfg), E, n_workers=1, timeout=60)
    yield sim
    _close_and_check(sim)


@pytest.fixture(scope="module")
def sim2(task: TaskSpec, cfg: Config) -> Iterator[BatchedSimulator]:
    sim = BatchedSimulator(_setup(task, cfg), E, n_workers=2, timeout=60)
    yield sim
    _close_and_check(sim)


# --------------------------------------------------------------------------- robot and world


def test_torque_limits(world: World) -> None:
    """Data-sheet limits in PyBullet and ArmKinematics; commands beyond them act as the limit."""
    r = world.robot
    np.testing.assert_array_equal(r.torque_limits, DATASHEET_TORQUE)
    np.testing.assert_array_equal(ArmKinematics().torque_limits.numpy(), DATASHEET_TORQUE)
    huge = np.array([1e5, -1e5, 1e5, -1e5, 1e5, -1e5, 1e5])

    # through the inner loop: tau_c far beyond the limits gives exactly the state that the
    # limit torques give (the clip acts on the total -D qdot + tau_c + g(q))
    damping = np.asarray(LWR4.joint_damping)
    world.reset()
    sid = pb.saveState(physicsClientId=world.client)
    try:
        world.inner_step(huge, damping)
        q_big, qd_big = r.state()
        pb.restoreState(sid, physicsClientId=world.client)
        q, qd = r.state()
        other = -damping * qd + r.gravity(q)
        world.inner_step(np.sign(huge + other) * DATASHEET_TORQUE - other, damping)
        q_lim, qd_lim = r.state()
        np.testing.assert_array_equal(q_big, q_lim)
        np.testing.assert_array_equal(qd_big, qd_lim)
        assert np.abs(qd_lim).max() > 0.1  # the limit torques did move the arm (0.38 rad/s)
    finally:
        pb.removeState(sid, physicsClientId=world.client)
    # the clip itself (PyBullet adds up TORQUE_CONTROL commands sent within one step, so the
    # commands are flushed with a step before the world is used again)
    np.testing.assert_array_equal(r.apply_torque(huge), np.sign(huge) * DATASHEET_TORQUE)
    inside = 0.5 * DATASHEET_TORQUE
    np.testing.assert_array_equal(r.apply_torque(inside), inside)
    pb.stepSimulation(physicsClientId=world.client)


def _hold(world: World, q0: np.ndarray, damping: np.ndarray, attach: bool) -> float:
    """Max |q - q0| (rad) after 1 s of the inner loop with tau_c = 0."""
    if attach:
        world.reset()
    else:
        if world.constraint is not None:
            pb.removeConstraint(world.constraint, physicsClientId=world.client)
            world.constraint = None
        world.mechanism.reset()
        world.robot.reset(q0)
    for _ in range(round(1.0 / world.dt)):
        world.inner_step(np.zeros(7), damping)
    q, _ = world.robot.state()
    return float(np.abs(q - q0).max())


def test_gravity_compensation_holds_free_arm(world: World) -> None:
    """No grasp, D = 0: measured drift 3e-36 rad at the grasp pose, <= 4e-15 at random poses."""
    assert _hold(world, world.q_grasp, np.zeros(7), attach=False) < 1e-9
    rng = np.random.default_rng(0)
    r = world.robot
    for _ in range(3):
        q0 = rng.uniform(0.8 * r.lower, 0.8 * r.upper)
        assert _hold(world, q0, np.zeros(7), attach=False) < 1e-9
    # the default damping with joint 7 reduced below its explicit-Euler bound is still exact
    damping = np.asarray(LWR4.joint_damping, dtype=float)
    damping[6] = 0.04
    assert _hold(world, world.q_grasp, damping, attach=False) < 1e-9


def test_gravity_compensation_holds_grasped_arm(world: World) -> None:
    """Grasped, latched door: measured 1.9e-7 rad (D = 0) and 1.1e-6 rad (default D) in 1 s."""
    assert _hold(world, world.q_grasp, np.zeros(7), attach=True) < 1e-6
    damping = np.asarray(LWR4.joint_damping)
    assert _hold(world, world.q_grasp, damping, attach=True) < 5e-6


@pytest.mark.parametrize(("joint", "drive"), [(5, 2.0), (6, 0.5)])
def test_speed_guard_keeps_a_driven_joint_below_its_limit(
    world: World, task: TaskSpec, joint: int, drive: float
) -> None:
    """A wrist joint of the free arm driven by a constant torque (joint 6: 2 N m, the shipped
    guard; the last joint: 0.5 N m, the fault-free wrist: armature and 2.0 N m s/rad):
    without the guard it passes its velocity limit within 0.1 s; with it, it settles where the
    guard balances the drive, ``(tau + D_g onset) / (D + D_g)`` (closed form: 0.93 and 0.76 of
    the limit; one 2 ms step of overshoot on joint 6), without oscillating."""
    damping = np.asarray(LWR4.joint_damping, dtype=float)
    d_g = np.asarray(LWR4.speed_guard_damping, dtype=float)
    if joint == 6:  # guarded by default: the wrist carries its motor's armature
        assert d_g[6] == 2.0 and LWR4.armature[6] > 0
    limits = world.robot.velocity_limits
    # turn toward the farther joint limit: 0.5 s at the guarded speed stays inside the range
    sign = 1.0 if world.q_grasp[joint] <= 0 else -1.0
    tau_c = np.zeros((1, 7))
    tau_c[0, joint] = sign * drive
    bias, gain = inner_loop_law(tau_c, damping)
    runs = {}
    try:
        for name, guard in (("off", None), ("on", (0.7 * limits, d_g))):
            if world.constraint is not None:
                pb.removeConstraint(world.constraint, physicsClientId=world.client)
                world.constraint = None
            world.robot.reset(world.q_grasp)
            speeds = []
            for _ in range(250):  # 0.5 s
                step_worlds([world], 1, bias, gain, guard)
                speeds.append(abs(world.robot.state()[1][joint]))
            runs[name] = np.array(speeds)
    finally:
        world.reset()
    limit = limits[joint]
    steady = (drive + d_g[joint] * 0.7 * limit) / (damping[joint] + d_g[joint])
    assert runs["off"][:50].max() > limit
    assert runs["on"].max() < limit
    np.testing.assert_allclose(runs["on"][-100:], steady, rtol=0.01)


def test_speed_guard_of_a_world_ignores_a_non_finite_neighbour(
    world: World, task: TaskSpec
) -> None:
    """Worlds stepped together are guarded row by row: a world whose state went NaN (a failed
    roll-out still being stepped with the batch) neither hides a healthy world's excess speed
    from the guard nor changes its trajectory — bit for bit the same as stepping it alone."""
    damping = np.asarray(LWR4.joint_damping, dtype=float)
    guard = (0.7 * world.robot.velocity_limits, np.asarray(LWR4.speed_guard_damping, dtype=float))
    joint, sign = 5, (1.0 if world.q_grasp[5] <= 0 else -1.0)
    tau_c = np.zeros((2, 7))
    tau_c[0, joint] = sign * 2.0  # past the guard's onset within 0.1 s
    bias, gain = inner_loop_law(tau_c, damping)
    broken = World(task)
    traces = []
    try:
        for worlds in ([world], [world, broken]):
            if world.constraint is not None:  # the free arm: nothing holds the wrist back
                pb.removeConstraint(world.constraint, physicsClientId=world.client)
                world.constraint = None
            world.robot.reset(world.q_grasp)
            broken.robot.reset(broken.q_grasp)
            for j in broken.robot.joints:  # a non-finite state, as a diverged world has
                pb.resetJointState(broken.robot.body, j, math.nan, math.nan, broken.client)
            trace = []
            for _ in range(100):
                q, qd = step_worlds(worlds, 1, bias[: len(worlds)], gain[: len(worlds)], guard)
                trace.append(np.concatenate([q[0], qd[0]]))
            traces.append(np.array(trace))
    finally:
        broken.close()
        world.reset()
    assert np.isnan(qd[1]).all()  # the neighbour really was non-finite
    assert np.abs(traces[0][:, 7 + joint]).max() > guard[0][joint]  # the guard had work to do
    np.testing.assert_array_equal(traces[1], traces[0])


def test_gravity_compensation_free_arm_default_damping(world: World) -> None:
    damping = np.asarray(LWR4.joint_damping)
    assert _hold(world, world.q_grasp, damping, attach=False) < 1e-6


def _pose_error(world: World, kin: ArmKinematics) -> tuple[float, float]:
    q, _ = world.robot.state()
    pos, quat_wxyz = kin.forward(torch.as_tensor(q, dtype=torch.float64).unsqueeze(0))
    p_pb, q_pb = world.robot.tool_pose()  # xyzw
    R_pb = np.asarray(pb.getMatrixFromQuaternion(q_pb.tolist())).reshape(3, 3)
    R_kin = quat.to_matrix(quat_wxyz)[0].numpy()
    E = R_kin.T @ R_pb  # rotation error; its angle via the skew part (exact for small angles)
    vee = np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]]) / 2
    dpos = float(np.linalg.norm(pos[0].numpy() - p_pb))
    return dpos, math.asin(min(1.0, float(np.linalg.norm(vee))))


def test_tool_pose_matches_kinematics(world: World, task: TaskSpec, cfg: Config) -> None:
    """PyBullet's tool link frame equals ArmKinematics.forward: measured 1.3e-8 m, 7e-8 rad."""
    kin = ArmKinematics(dtype=torch.float64)
    world.reset()
    dpos, dang = _pose_error(world, kin)
    assert dpos < 1e-6 and dang < 1e-6, (dpos, dang)
    # at the grasp the tool sits on the grip point
    assert world.grasp_error() < 1e-3
    # after a roll-out with exploration noise (the arm has moved the handle)
    plan = Learner(cfg, task.target, 1, seed=3).plan()
    q_start = world.q_grasp.copy()
    run_rollouts(
        WorldBatch([world]), ArmKinematics(), plan, cfg.rollout, cfg.controller, cfg.policy
    )
    q_end, _ = world.robot.state()
    assert np.abs(q_end - q_start).max() > 5e-3  # the arm moved (9e-3 rad at this seed)
    dpos, dang = _pose_error(world, kin)
    assert dpos < 1e-6 and dang < 1e-6, (dpos, dang)
    # and at random free-arm configurations
    rng = np.random.default_rng(1)
    r = world.robot
    for _ in range(5):
        r.reset(rng.uniform(0.9 * r.lower, 0.9 * r.upper))
        dpos, dang = _pose_error(world, kin)
        assert dpos < 1e-6 and dang < 1e-6, (dpos, dang)


# --------------------------------------------------------------------------- batched simulator


def test_results_identical_for_0_1_2_workers(
    plans: list, reference: list[RolloutResult], sim1: BatchedSimulator, sim2: BatchedSimulator
) -> None:
    """Same plan -> bit-identical RolloutResult with n_workers = 0, 1 and 2 (E = 4, 1 s)."""
    for plan, ref in zip(plans, reference, strict=True):
        assert ref.wrench.shape == (E, 10, 6)
        assert float(ref.wrench.abs().max()) > 1.0  # not a trivial roll-out
        _assert_same(sim1.run(plan), ref)
        _assert_same(sim2.run(plan), ref)
        _assert_same(sim2.run(plan), ref)  # worlds reused: still identical
    # not vacuous: another seed gives another trajectory
    other = Learner(_config(), 0.3, E, seed=1).plan()
    assert not torch.equal(sim2.run(other).tool_pos, reference[0].tool_pos)


def test_roll_outs_dealt_to_other_workers_give_the_same_results(
    plans: list, reference: list[RolloutResult], sim2: BatchedSimulator
) -> None:
    """A dealing by predicted length ([0, 2] | [1, 3]) returns the same results, in order."""
    for plan, ref in zip(plans, reference, strict=True):
        sim2._last_length[plan.greedy] = np.array([9, 9, 0, 0])  # as if 0 and 1 ran longest
        shares = sim2.shares(plan.greedy)
        assert [s.tolist() for s in shares] == [[0, 2], [1, 3]]
        _assert_same(sim2.run(plan), ref)
        assert torch.equal(torch.from_numpy(sim2._last_length[plan.greedy]), ref.length)


def test_a_plan_for_some_worlds_runs_only_those(
    plans: list, reference: list[RolloutResult], sim2: BatchedSimulator
) -> None:
    """A replay of some experiments (fewer rows than worlds) gives those rows of the full run,
    in the plan's order, and leaves the length predictions of full calls alone."""
    plan, ref = plans[1], reference[1]
    before = {k: v.copy() for k, v in sim2._last_length.items()}
    for rows in ([2], [3, 0, 1]):
        idx = torch.tensor(rows)
        got = sim2.run(plan.select(idx))
        _assert_same(got, ref.select(idx))
    assert sim2._last_length.keys() == before.keys()
    assert all(np.array_equal(sim2._last_length[k], before[k]) for k in before)
    with pytest.raises(ValueError, match="5 worlds"):
        sim2.run(Learner(_config(), 0.3, 5, seed=0).plan())


@pytest.mark.parametrize("workers", [0, 2])
def test_a_simulator_switched_to_another_task_gives_a_fresh_ones_results(
    workers: int, task: TaskSpec, cfg: Config, plans: list, reference: list[RolloutResult]
) -> None:
    """``load``: worlds of another task in the same processes, with the results of a
    simulator built for it (the door's reference after a drawer ran first)."""
    with BatchedSimulator(_setup(load_task("drawer"), cfg), E, n_workers=workers) as sim:
        pids = sim.worker_pids()
        drawer = sim.run(plans[0])
        assert bool(sim._last_length) == (workers > 0)  # dealing predictions: workers only
        sim.load(_setup(task, cfg))
        assert not sim._last_length  # predictions of the drawer's lengths are dropped
        assert sim.worker_pids() == pids  # no process was started
        for plan, ref in zip(plans, reference, strict=True):
            _assert_same(sim.run(plan), ref)
        assert not torch.equal(drawer.opening, reference[0].opening)
        sim.load(_setup(task, cfg))  # an equal setup changes nothing
        _assert_same(sim.run(plans[1]), reference[1])


@pytest.mark.slow
def test_a_shared_simulator_starts_new_workers_only_for_another_number_of_worlds(
    task: TaskSpec, cfg: Config
) -> None:
    from torchdoor.backends.workers import SharedSimulator

    with SharedSimulator(n_workers=1) as shared:
        a = shared.get(_setup(task, cfg), E)
        pids = a.worker_pids()
        b = shared.get(_setup(load_task("drawer"), cfg), E)  # run() loads the new setup
        assert b is a and b.worker_pids() == pids
        c = shared.get(_setup(task, cfg), E + 1)
        assert c is not a and c.n_worlds == E + 1 and not a._workers  # the old one closed
    assert shared.sim is None and not c._workers


def test_balanced_shares_balance_the_sums_within_the_sizes() -> None:
    cost = np.array([60, 15, 15, 60, 15, 60, 15, 15])
    a, b = balanced_shares(cost, [4, 4])
    assert sorted([*a.tolist(), *b.tolist()]) == list(range(8))  # every item once
    assert len(a) == len(b) == 4
    # two of the three long items must share a bin; the best split is 150 | 105
    assert sorted([cost[a].sum(), cost[b].sum()]) == [105, 150]
    # unequal sizes and equal costs: filled in turn, the larger bin takes the rest
    a, b = balanced_shares(np.ones(5), [3, 2])
    assert a.tolist() == [0, 2, 4] and b.tolist() == [1, 3]
    with pytest.raises(ValueError, match="5 costs"):
        balanced_shares(np.ones(5), [2, 2])


def test_same_seed_same_plan(task: TaskSpec, cfg: Config) -> None:
    a, b = (Learner(cfg, task.target, E, seed=7).plan() for _ in range(2))
    for f in ("weights", "time_noise", "weight_noise", "nu_table", "s_table", "terminal_cost"):
        assert torch.equal(getattr(a, f), getattr(b, f)), f


def test_worker_exception_reaches_caller(
    sim1: BatchedSimulator, plans: list, reference: list[RolloutResult]
) -> None:
    """A plan with wrongly shaped weights raises WorkerError carrying the worker's traceback."""
    bad = dataclasses.replace(plans[0], weights=torch.zeros(E, 3, 7))  # M = 7, basis has 10
    with pytest.raises(WorkerError) as info:
        sim1.run(bad)
    msg = str(info.value)
    assert "simulation worker 0 raised" in msg
    assert "Traceback (most recent call last)" in msg
    assert "run_rollouts" in msg and "RuntimeError" in msg
    # the worker survives and the next good plan gives the right answer
    _assert_same(sim1.run(plans[0]), reference[0])
    # a plan for more worlds than the simulator has is refused in the caller
    with pytest.raises(ValueError, match=f"plan is for {E + 1} worlds"):
        sim1.run(Learner(_config(), 0.3, E + 1, seed=0).plan())


def test_good_run_after_worker_error_with_two_workers(
    task: TaskSpec, cfg: Config, plans: list, reference: list[RolloutResult]
) -> None:
    sim = BatchedSimulator(_setup(task, cfg), E, n_workers=2, timeout=60)
    try:
        with pytest.raises(WorkerError):
            sim.run(dataclasses.replace(plans[0], weights=torch.zeros(E, 3, 7)))
        _assert_same(sim.run(plans[0]), reference[0])
    finally:
        _close_and_check(sim)


def test_worker_start_failure_reaches_caller(task: TaskSpec, cfg: Config) -> None:
    """A world that cannot be built (unreachable handle) fails the constructor, no orphans."""
    far = dataclasses.replace(task, position=(3.0, 0.0, 0.45))
    before = {p.pid for p in mp.active_children()}
    with pytest.raises(WorkerError, match=r"failed to start(.|\n)*GraspError"):
        BatchedSimulator(_setup(far, cfg), 2, n_workers=1, timeout=60)
    left = {p.pid for p in mp.active_children()} - before
    assert not left


def test_close_is_clean_and_idempotent(task: TaskSpec, cfg: Config, plans: list) -> None:
    with BatchedSimulator(_setup(task, cfg), E, n_workers=2, timeout=60) as sim:
        pids = sim.worker_pids()
        assert len(pids) == 2 and all(_alive(p) for p in pids)
        sim.run(plans[0])
    assert not any(p.pid in pids for p in mp.active_children())
    assert not any(os.path.exists(f"/proc/{pid}") for pid in pids)
    sim.close()  # idempotent
    assert sim.worker_pids() == []


def test_worker_killed_during_run_is_restarted(
    sim2: BatchedSimulator, plans: list, reference: list[RolloutResult]
) -> None:
    """SIGKILL one worker from a thread right after it received its share: same result."""
    victim_index = 1
    victim = sim2._workers[victim_index]
    old_pid = victim.proc.pid
    sent = threading.Event()
    original = victim.send_plan

    def send_and_signal(plan):
        original(plan)
        sent.set()

    victim.send_plan = send_and_signal  # instance attribute: only this worker, only this test

    def killer() -> None:
        assert sent.wait(30)
        os.kill(old_pid, signal.SIGKILL)

    thread = threading.Thread(target=killer)
    restarts = sim2.restarts
    try:
        thread.start()
        result = sim2.run(plans[1])
    finally:
        thread.join()
        del victim.send_plan
    assert sim2.restarts == restarts + 1  # the kill landed during the run
    assert sim2.worker_pids()[victim_index] != old_pid
    assert not _alive(old_pid)
    _assert_same(result, reference[1])
    _assert_same(sim2.run(plans[0]), reference[0])  # and the restarted worker keeps working


@pytest.mark.slow
def test_worker_killed_between_runs_is_restarted(
    task: TaskSpec, cfg: Config, plans: list, reference: list[RolloutResult]
) -> None:
    sim = BatchedSimulator(_setup(task, cfg), E, n_workers=1, timeout=60)
    try:
        _assert_same(sim.run(plans[0]), reference[0])
        pid = sim.worker_pids()[0]
        os.kill(pid, signal.SIGKILL)
        _wait_dead(pid)
        _assert_same(sim.run(plans[0]), reference[0])
        assert sim.restarts == 1
    finally:
        _close_and_check(sim)
