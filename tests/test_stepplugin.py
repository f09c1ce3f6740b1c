"""The inner loop inside PyBullet (``torchdoor/backends/pybullet/stepplugin.py``,
``plugin/torchdoor_step.cpp``): the plugin is built by the install (these tests skip, saying so,
where no compiler built it), its law is numpy's bit for bit, its layouts are Python's by name,
and roll-outs, mechanism checks and learning are the same on both paths; without the plugin the
Python loop runs."""

from __future__ import annotations

import ctypes
import logging

import numpy as np
import pybullet as pb
import pytest
import torch

from torchdoor.backends.pybullet import stepplugin
from torchdoor.backends.pybullet.batch import WorldBatch
from torchdoor.backends.pybullet.feasibility import check_mechanism
from torchdoor.backends.pybullet.layout import MAILBOX, READ, Command
from torchdoor.backends.pybullet.world import PhysicsSettings, World, step_worlds
from torchdoor.robots import load_robot
from torchdoor.rollout.episode import run_rollouts
from torchdoor.rollout.outer_step import inner_loop_law
from torchdoor.tasks.schema import load_task
from torchdoor.training.algorithm import Learner
from torchdoor.training.settings import load_config

needs_plugin = pytest.mark.skipif(
    stepplugin.plugin_path() is None,
    reason="the step plugin is not built (no C++ compiler at install time): the inner loop "
    "runs in Python, the same roll-outs",
)


@needs_plugin
def test_the_plugins_layouts_and_commands_are_pythons_by_name() -> None:
    """Every field of :data:`layout.MAILBOX` (and so of :data:`layout.READ`) lies where the
    compiled plugin puts it, with its size, for arms of 1 to 16 joints, and every
    :class:`layout.Command` has the plugin's number; the plugin knows no other field."""
    stepplugin._pybullet_symbols_global()
    lib = ctypes.CDLL(str(stepplugin.plugin_path()))
    field, cmd = lib.torchdoor_field, lib.torchdoor_command
    field.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.POINTER(ctypes.c_int)]
    cmd.argtypes = [ctypes.c_char_p]
    size = ctypes.c_int(0)
    for n in range(1, 17):
        for name in MAILBOX.names:
            assert field(name.encode(), n, ctypes.byref(size)) == MAILBOX.offset(name, n), name
            assert size.value == MAILBOX.size(name, n), name
        assert field(b"no_such_field", n, ctypes.byref(size)) == -1
        last = MAILBOX.names[-1]
        assert MAILBOX.offset(last, n) + MAILBOX.size(last, n) == stepplugin.box_doubles(n)
    assert MAILBOX.names[-len(READ.names) :] == READ.names
    for c in Command:
        assert cmd(c.name.encode()) == int(c), c
    assert cmd(b"NO_SUCH_COMMAND") == -1


@needs_plugin
def test_the_install_built_the_plugin() -> None:
    """``pip install -e .`` compiles it where a compiler is found (CI's machines have one)."""
    path = stepplugin.plugin_path()
    assert path is not None and path.is_file()
    w = World(load_task("door"))  # physics.inner_loop: auto
    try:
        assert w.plugin is not None
    finally:
        w.close()


@needs_plugin
def test_the_plugins_law_is_numpys_bit_for_bit() -> None:
    """One row of the law, ``bias + gain [q; qdot] + g``, against numpy's ``(gain * x).sum(-1)``
    (its pairwise order) on 5,000 random rows with magnitudes over eight decades."""
    stepplugin._pybullet_symbols_global()
    lib = ctypes.CDLL(str(stepplugin.plugin_path()))
    row = lib.torchdoor_law_row
    row.restype = ctypes.c_double
    ptr = ctypes.POINTER(ctypes.c_double)
    row.argtypes = [ctypes.c_double, ptr, ptr, ctypes.c_int, ctypes.c_double]
    rng = np.random.default_rng(0)
    mismatches = 0
    for _ in range(100):
        K = int(rng.integers(1, 8))
        gain = rng.normal(size=(K, 7, 14)) * 10.0 ** rng.integers(-4, 4, size=(K, 7, 14))
        bias, x = rng.normal(size=(K, 7)), rng.normal(size=(K, 21)) * 10.0 ** rng.integers(-3, 3)
        tau = bias + (gain * x[:, None, :14]).sum(-1) + x[:, 14:]
        for k in range(K):
            xk = np.ascontiguousarray(x[k, :14])
            for i in range(7):
                g = np.ascontiguousarray(gain[k, i])
                got = row(bias[k, i], g.ctypes.data_as(ptr), xk.ctypes.data_as(ptr), 7,
                          x[k, 14 + i])  # fmt: skip
                mismatches += got != tau[k, i]
    assert mismatches == 0


@needs_plugin
def test_doubles_cross_the_plugin_arguments_exactly() -> None:
    """PyBullet passes a plugin's float arguments as float32; the int halves of a double's
    bits carry it exactly."""
    values = np.array([-0.04, 1 / 3, 1e-300, 12345.678901234567, -0.0])
    ints = stepplugin.as_ints(values)
    assert len(ints) == 2 * len(values) and all(-(2**31) <= i < 2**31 for i in ints)
    back = np.asarray(ints, dtype=np.int32).view(np.float64)
    assert np.array_equal(back, values) and np.signbit(back[-1])


@needs_plugin
def test_the_mailbox_reads_what_pybullets_own_calls_read() -> None:
    """After stepping with a law, the plugin's READ (one command, :meth:`World.after_step`)
    gives the values of the Python path's separate calls bit for bit (getJointStates,
    getLinkState with forward kinematics, getConstraintState, the latch), and the mailbox's
    q, qdot at the start of the last step are those getJointStates read there."""
    w = World(load_task("cabinet_door"), PhysicsSettings(inner_loop="plugin"))
    try:
        w.reset()
        D = np.asarray(w.robot_spec.joint_damping)
        bias, gain = inner_loop_law(np.full((1, 7), 0.5), D)
        step_worlds([w], 4, bias, gain, None)
        got = w.after_step()
        o, h, _, _ = w.mechanism.joint_positions()
        q, qd = w.joint_state()
        want = np.array([o, h, *w.robot.tool_pose()[0], *w.mechanism.grip_pose()[0], *q, *qd,
                         *w.grip_wrench(), float(w.mechanism.latched)])  # fmt: skip
        assert got.shape == (15 + 2 * 7,) and np.array_equal(got, want)
        assert np.any(got[-7:-1] != 0)  # the grasp carries a load
        # the state at the start of the last of the 4 steps, against a Python-path twin
        twin = World(load_task("cabinet_door"), PhysicsSettings(inner_loop="python"))
        try:
            twin.reset()
            q_start, qd_start = step_worlds([twin], 4, bias, gain, None)
            assert np.array_equal(w._box.pre_q, q_start[0])
            assert np.array_equal(w._box.pre_qd, qd_start[0])
        finally:
            twin.close()
    finally:
        w.close()


@needs_plugin
def test_the_plugin_refuses_a_short_mailbox_and_reads_without_one() -> None:
    w = World(load_task("door"), PhysicsSettings(inner_loop="plugin"))
    try:
        n = len(w.robot.joints)
        short = np.zeros(stepplugin.box_doubles(n) - 1)
        address = np.array([short.ctypes.data], dtype=np.uint64).view(np.int32).tolist()
        assert stepplugin.command(w.client, w.plugin, [Command.BOX, *address, short.size]) < 0
        assert stepplugin.command(w.client, w.plugin, [Command.BOX, 0, 0, 0]) == 0  # dropped
        assert stepplugin.command(w.client, w.plugin, [Command.READ, 0, 1, -1]) < 0
        assert stepplugin.command(w.client, w.plugin, [Command.LAW, 5]) < 0
    finally:
        w.close()


def _rollouts(task: str, robot: str, inner_loop: str, seed: int) -> object:
    cfg = load_config(overrides=[f"physics.inner_loop={inner_loop}", "rollout.episode_length=3.0"])
    spec, t = load_robot(robot), load_task(task)
    worlds = [World(t, cfg.physics, dt=cfg.rollout.dt, robot=spec) for _ in range(3)]
    try:
        assert all((w.plugin is not None) == (inner_loop == "plugin") for w in worlds)
        plan = Learner(cfg, t.target, 3, n_dims=6 if t.learn_torques else 3, seed=seed).plan()
        batch = WorldBatch(worlds)
        return run_rollouts(batch, spec.kinematics(), plan, cfg.rollout, cfg.controller, cfg.policy)
    finally:
        for w in worlds:
            w.close()


PAIRS = [("door", "lwr4"), ("knob_door", "lwr4"), ("cabinet_door", "iiwa"), ("drawer", "panda")]


@needs_plugin
@pytest.mark.parametrize(("task", "robot"), PAIRS)
def test_rollouts_are_the_same_on_both_paths(task: str, robot: str) -> None:
    """Exploring roll-outs (noise, the controller, the latch freed and the door opened) with the
    inner loop in Python and in the plugin: every recorded signal equal, bit for bit."""
    a, b = _rollouts(task, robot, "python", 1), _rollouts(task, robot, "plugin", 1)
    for name in a.__dataclass_fields__:
        assert torch.equal(getattr(a, name), getattr(b, name)), name
    assert bool(a.success.any()) or float(a.max_opening.max()) > 0  # it did move something


@needs_plugin
def test_a_law_acts_only_for_its_steps() -> None:
    """Past the steps a law was sent for, a stepSimulation steps the bare world (no torques,
    no springs), as it does on the Python path: a flush or a benchmark's bare stepping."""
    states = {}
    for mode in ("python", "plugin"):
        w = World(load_task("door"), PhysicsSettings(inner_loop=mode))
        try:
            w.reset()
            D = np.asarray(w.robot_spec.joint_damping)
            bias, gain = inner_loop_law(np.ones((1, 7)), D)
            step_worlds([w], 5, bias, gain, None)
            for _ in range(5):
                pb.stepSimulation(physicsClientId=w.client)
            states[mode] = np.concatenate([*w.robot.state(), w.mechanism.joint_positions()])
        finally:
            w.close()
    assert np.array_equal(states["python"], states["plugin"])


@needs_plugin
@pytest.mark.slow
def test_the_mechanism_checks_are_the_same_on_both_paths() -> None:
    for task, robot in (("cabinet_door", "lwr4"), ("knob_door", "panda")):
        reports = {}
        for mode in ("python", "plugin"):
            w = World(load_task(task), PhysicsSettings(inner_loop=mode), robot=load_robot(robot))
            try:
                reports[mode] = check_mechanism(w.task, world=w)
            finally:
                w.close()
        assert reports["python"].passed and reports["plugin"].passed
        assert reports["python"].figures == reports["plugin"].figures


def test_without_the_plugin_the_python_loop_runs_and_says_so_once(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    monkeypatch.setattr(stepplugin, "plugin_path", lambda: None)
    monkeypatch.setattr(stepplugin, "_said", set())
    with caplog.at_level(logging.WARNING, logger="torchdoor.backends.pybullet.stepplugin"):
        worlds = [World(load_task("door")) for _ in range(2)]
    try:
        assert all(w.plugin is None for w in worlds)
        said = [r for r in caplog.records if "inner loop runs in Python" in r.getMessage()]
        assert len(said) == 1
    finally:
        for w in worlds:
            w.close()
    with pytest.raises(stepplugin.PluginError, match=r"physics\.inner_loop: python"):
        World(load_task("door"), PhysicsSettings(inner_loop="plugin"))


@needs_plugin
@pytest.mark.slow
def test_learning_is_the_same_on_both_paths(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """A short learning run (2 experiments x 3 roll-outs, 2 workers) on each path: the same
    summary and weights."""
    from torchdoor.apps.run import run

    out = {}
    for mode in ("python", "plugin"):
        cfg = load_config(overrides=[f"physics.inner_loop={mode}", "learner.rollouts=3"])
        res = run(load_task("door"), cfg, 2, 2, 4, tmp_path / mode, progress=False,
                  tensorboard=False)  # fmt: skip
        out[mode] = res
    a, b = out["python"], out["plugin"]
    assert a.summary["terminal_cost"] == b.summary["terminal_cost"]
    assert torch.equal(a.learner.weights, b.learner.weights)


@needs_plugin
@pytest.mark.slow
def test_the_protocol_benchmark_times_both_paths_side_by_side() -> None:
    """``benchmarks/protocol_cost.py --paths python plugin``: one row per task with both wall
    times and their ratio, and the two paths' learning records agree."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).parents[1] / "benchmarks" / "protocol_cost.py"
    cmd = [sys.executable, str(script), "--paths", "python", "plugin", "--tasks", "drawer",
           "-e", "2", "-r", "2", "--workers", "1"]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=True).stdout
    rows = [line for line in out.splitlines() if line.startswith("| drawer |")]
    assert len(rows) == 1 and rows[0].endswith("| yes |"), out
    assert "python then plugin" in rows[0]
    assert "learning records agree on every task: True" in out
