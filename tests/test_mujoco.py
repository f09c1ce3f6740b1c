"""The MuJoCo backend: the task files compiled to MJCF, its worlds against PyBullet's, the
export, and learning end to end (``--backend mujoco``)."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

mujoco = pytest.importorskip("mujoco", reason="the MuJoCo backend needs: pip install mujoco")

from torchdoor.backends import get  # noqa: E402
from torchdoor.backends.mujoco.scene import build_spec  # noqa: E402
from torchdoor.backends.mujoco.world import MuJoCoWorlds  # noqa: E402
from torchdoor.interface import PhysicsSettings  # noqa: E402
from torchdoor.robots import load_robot  # noqa: E402
from torchdoor.rollout.episode import run_rollouts  # noqa: E402
from torchdoor.rollout.protocol import SimSetup  # noqa: E402
from torchdoor.tasks.schema import builtin_tasks, load_task  # noqa: E402
from torchdoor.training.algorithm import Learner  # noqa: E402
from torchdoor.training.settings import load_config  # noqa: E402

CFG = load_config()


def _physics(mode: str) -> PhysicsSettings:
    return dataclasses.replace(CFG.physics, inner_loop=mode)


def _setup(task: str, robot: str = "lwr4") -> SimSetup:
    c = CFG
    return SimSetup(load_task(task), c.physics, c.rollout, c.controller, c.policy,
                    load_robot(robot))  # fmt: skip


@pytest.mark.parametrize("robot", ["lwr4", "iiwa", "panda"])
def test_every_shipped_task_compiles_on_every_arm(robot: str) -> None:
    """The arm's 7 joints and motors, the mechanism's two joints, one weld, at the inner step."""
    for name in builtin_tasks():
        spec, names = build_spec(load_task(name), load_robot(robot), dt=0.002)
        model = spec.compile()
        assert (model.nq, model.nu, model.neq) == (9, 7, 1), name
        assert model.opt.timestep == 0.002
        assert model.body(names.grip_body).id > 0 and model.body(names.tool_body).id > 0


def test_the_arm_holds_itself_under_gravity_compensation() -> None:
    """No law, no grasp: gravity compensation alone holds the LWR4 within 1e-6 rad over 1 s."""
    w = MuJoCoWorlds(load_task("door"), load_robot("lwr4"), CFG.physics, 0.002, 1)
    w.reset()
    m, d = w.models[0], w.datas[0]
    d.eq_active[w.ix.weld] = 0
    q0 = d.qpos[w.ix.arm_q].copy()
    for _ in range(500):
        d.ctrl[:] = 0.0
        mujoco.mj_step(m, d)
    assert np.abs(d.qpos[w.ix.arm_q] - q0).max() < 1e-6


@pytest.mark.parametrize("robot", ["lwr4", "iiwa", "panda"])
@pytest.mark.parametrize("mode", ["plugin", "python"])
def test_mujocos_kinematics_are_pytorch_kinematics(robot: str, mode: str) -> None:
    """The tool poses and Jacobians the worlds read from MuJoCo (the outer step's, in place of
    pytorch-kinematics) are pytorch-kinematics' on the robot file's URDF, at 8 configurations
    inside the limits (position 1e-5 m, orientation and Jacobian 1e-5), in C and in Python."""
    setup = _setup("door", robot)
    worlds = MuJoCoWorlds(setup.task, setup.robot, _physics(mode), 0.002, 8)
    rng = np.random.default_rng(0)
    lo, hi = worlds.limits.lower, worlds.limits.upper
    q = lo + (hi - lo) * rng.uniform(0.1, 0.9, size=(8, len(lo)))
    for k in range(8):
        worlds.datas[k].qpos[worlds.ix.arm_q] = q[k]
        worlds._readout(k)
    pos, quat, J = worlds.tool_kinematics()
    ref_pos, ref_quat, ref_J = setup.robot.kinematics().forward_and_jacobian(
        torch.tensor(q, dtype=torch.float32)
    )
    assert (pos - ref_pos).abs().max() < 1e-5
    assert (quat - ref_quat).abs().max() < 1e-5  # the same sign convention too
    assert (J - ref_J).abs().max() < 1e-5


def test_the_grasp_starts_closed_and_the_latch_holds() -> None:
    """After reset the tool is at the grip (< 1e-5 m) and the weld is satisfied; a push on the
    latched opening moves it at most the latch's play (plus the limit's softness)."""
    task = load_task("door")
    w = MuJoCoWorlds(task, load_robot("lwr4"), CFG.physics, 0.002, 1)
    w.reset()
    s = w.state([0])
    assert s.grasp_error[0] < 1e-5 and s.latched[0]
    m, d = w.models[0], w.datas[0]
    for _ in range(500):  # 20 N m opening the door, nothing on the handle
        d.qfrc_applied[w.ix.opening_v] = 20.0
        mujoco.mj_step(m, d)
    assert d.qpos[w.ix.opening_q] < task.latch.play + 2e-3


def test_a_handle_pressed_on_its_stop_stays_on_it() -> None:
    """The flap's bolt, held on its lower stop by its spring's 3 N preload while the first
    exploration roll-outs of seed 2 push it (up to 15 N), sinks < 0.1 mm past the stop (PyBullet's
    hard limit: none; with MuJoCo's default limit impedance 0.4-0.75 mm, which the controller took
    for a motion to follow), and experiment 1 opens the flap as fast as in PyBullet."""
    setup = _setup("flap")
    out = {}
    for name in ("pybullet", "mujoco"):
        worlds = get(name).worlds(setup, 2)
        plan = Learner(CFG, setup.task.target, 2, seed=2).plan()
        try:
            out[name] = run_rollouts(worlds, setup.robot.kinematics(), plan, CFG.rollout,
                                     CFG.controller, CFG.policy)  # fmt: skip
        finally:
            worlds.close()
    lower = setup.task.handle.lower
    assert float(out["pybullet"].handle.min()) > lower - 1e-6
    assert float(out["mujoco"].handle.min()) > lower - 1e-4
    assert bool(out["mujoco"].success[1]) and bool(out["pybullet"].success[1])
    assert float(out["mujoco"].time_to_open[1]) == pytest.approx(
        float(out["pybullet"].time_to_open[1]), abs=0.3
    )


@pytest.mark.parametrize("task", ["door", "sliding_door", "flap", "knob_door"])
def test_rollouts_agree_with_pybullet(task: str) -> None:
    """The same plan (seed 0, two experiments, the controller exploring) in both engines: the
    same experiments open, at nearly the same time and opening."""
    setup = _setup(task)
    t = setup.task
    out = {}
    for name in ("pybullet", "mujoco"):
        worlds = get(name).worlds(setup, 2)
        plan = Learner(CFG, t.target, 2, n_dims=6 if t.learn_torques else 3, seed=0).plan()
        try:
            out[name] = run_rollouts(worlds, setup.robot.kinematics(), plan, CFG.rollout,
                                     CFG.controller, CFG.policy)  # fmt: skip
        finally:
            worlds.close()
    pb_r, mj_r = out["pybullet"], out["mujoco"]
    assert torch.equal(pb_r.success, mj_r.success)
    assert (pb_r.fault == 0).all() and (mj_r.fault == 0).all()
    assert (pb_r.length - mj_r.length).abs().max() <= 5  # learning samples of 0.1 s
    assert (pb_r.max_opening - mj_r.max_opening).abs().max() < 0.03


@pytest.mark.parametrize(("task", "robot"), [("door", "lwr4"), ("drawer_knob", "iiwa")])
def test_the_compiled_inner_loop_is_the_python_loop_bit_for_bit(task: str, robot: str) -> None:
    """The C stepper (``stepper.c``) and the Python loop of :class:`MuJoCoWorlds` give the
    same roll-outs to the last bit (seed 1, four experiments, the controller exploring)."""
    from torchdoor.backends.mujoco import stepper

    if stepper.load() is None:
        pytest.skip("no C compiler built the MuJoCo inner loop")
    out = []
    for mode in ("python", "plugin"):
        cfg = load_config(overrides=[f"physics.inner_loop={mode}"])
        setup = SimSetup(load_task(task), cfg.physics, cfg.rollout, cfg.controller, cfg.policy,
                         load_robot(robot))  # fmt: skip
        worlds = get("mujoco").worlds(setup, 4)
        assert (worlds._lib is None) == (mode == "python")
        t = setup.task
        plan = Learner(cfg, t.target, 4, n_dims=6 if t.learn_torques else 3, seed=1).plan()
        out.append(run_rollouts(worlds, setup.robot.kinematics(), plan, cfg.rollout,
                                cfg.controller, cfg.policy))  # fmt: skip
    for f in out[0].__dataclass_fields__:
        assert torch.equal(getattr(out[0], f), getattr(out[1], f)), f


def test_the_exported_scene_loads_in_plain_mujoco(tmp_path: Path) -> None:
    """``python -m torchdoor.export`` writes MJCF that a process without torchdoor loads; its
    ``home`` keyframe is the grasp, where the weld holds (constraint error < 1e-5)."""
    from torchdoor.apps.export import main

    out = tmp_path / "scene.xml"
    assert main(["--task", "cabinet_door", "--robot", "iiwa", "--out", str(out)]) == 0
    code = (
        "import sys, json, mujoco\n"
        f"m = mujoco.MjModel.from_xml_path({str(out)!r}); d = mujoco.MjData(m)\n"
        "mujoco.mj_resetDataKeyframe(m, d, 0); mujoco.mj_forward(m, d)\n"
        "print(json.dumps([m.nq, m.nu, m.neq, float(abs(d.efc_pos[:6]).max()),\n"
        "                  any(k.startswith('torchdoor') for k in sys.modules)]))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    nq, nu, neq, err, imported = json.loads(res.stdout.strip().splitlines()[-1])
    assert (nq, nu, neq) == (9, 7, 1) and err < 1e-5 and not imported


@pytest.mark.parametrize("robot", ["lwr4", "iiwa", "panda"])
def test_every_shipped_task_passes_the_checks_on_mujoco(robot: str) -> None:
    """The mechanism checks in MuJoCo's worlds pass every shipped task on every arm, with
    times to open within 25 % (+0.1 s) of PyBullet's: the two engines' mechanisms agree."""
    from torchdoor.backends.mujoco.probe import check_mechanism as on_mujoco
    from torchdoor.backends.pybullet.feasibility import check_mechanism as on_pybullet

    arm = load_robot(robot)
    for name in builtin_tasks():
        task = load_task(name)
        mj, pb = on_mujoco(task, arm), on_pybullet(task, arm)
        assert mj.passed, f"{name} on the {robot}: " + "; ".join(map(str, mj.failures))
        assert mj.checked == pb.checked
        for key in ("forced_time_to_open", "controller_time_to_open"):
            assert abs(mj.figures[key] - pb.figures[key]) <= 0.25 * pb.figures[key] + 0.1, key


def test_a_mechanism_that_fails_on_pybullet_fails_on_mujoco_by_the_same_check() -> None:
    """A latch that the handle's weakest push frees (threshold 0.01) and a handle out of reach
    fail the same checks in both engines; ``torchdoor.check --backend mujoco`` says so."""
    from torchdoor.apps.check import main
    from torchdoor.backends.mujoco.probe import check_mechanism as on_mujoco
    from torchdoor.backends.pybullet.feasibility import check_mechanism as on_pybullet

    door = load_task("door")
    weak = dataclasses.replace(door, name="weak", latch=dataclasses.replace(door.latch,
                               threshold=0.01))  # fmt: skip
    far = dataclasses.replace(door, name="far", position=(3.0, 0.0, 0.45))
    for task in (weak, far):
        mj, pb = on_mujoco(task, stop_at_first=True), on_pybullet(task, stop_at_first=True)
        assert not mj.passed and mj.failures[0].check == pb.failures[0].check
    assert main(["--backend", "mujoco", "--tasks", "door"]) == 0


@pytest.mark.slow
def test_learning_on_mujoco_end_to_end(tmp_path: Path) -> None:
    """The learner on MuJoCo worlds in worker processes: the door, 4 x 6, every experiment
    learns; the run folder says which backend ran it."""
    from torchdoor.apps.learn import main

    args = ["--backend", "mujoco", "--experiments", "4", "--rollouts", "6", "--workers", "2",
            "--no-progress", "--logdir", str(tmp_path / "run")]  # fmt: skip
    assert main(args) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["success_rate"] == 1.0
    assert "backend: mujoco" in (tmp_path / "run" / "config.yaml").read_text()


def test_a_mujoco_trial_is_its_own_trial(tmp_path: Path) -> None:
    """``report --backend mujoco``: the trials run in MuJoCo (their run folders say so), are
    named by the engine (never mistaken for PyBullet's trials of the same task and seed), and
    the table says which engine made it; PyBullet's trial names are unchanged."""
    from torchdoor.apps.report import main
    from torchdoor.apps.trials import plan_trials

    pb, mj = (
        plan_trials(["door"], [0], [], [], 2, 2, backend=b)[0] for b in ("pybullet", "mujoco")
    )
    assert pb.trial_id.startswith("door-s0-") and mj.trial_id.startswith("door-mujoco-s0-")
    assert (pb.trial_id[-8:] != mj.trial_id[-8:]) and pb.backend == ""
    args = ["--backend", "mujoco", "--tasks", "door", "--experiments", "2", "--rollouts", "2",
            "--workers", "0", "--no-progress", "--out", str(tmp_path)]  # fmt: skip
    assert main(args) == 0
    assert "in mujoco" in (tmp_path / "paper_table.md").read_text()
    config = (tmp_path / "trials" / mj.trial_id / "config.yaml").read_text()
    assert "backend: mujoco" in config


def test_a_mujoco_run_replays_in_mujoco(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """``replay`` plays a run in the engine it learned in (its config.yaml says which): the
    greedy roll-out of the run's last evaluation again, rendered by MuJoCo where an OpenGL
    context exists (EGL here; the roll-out runs without one and says why no GIF came)."""
    from torchdoor.apps.learn import main as learn
    from torchdoor.apps.replay import main as replay

    run = tmp_path / "run"
    assert learn(["--backend", "mujoco", "--experiments", "2", "--rollouts", "3", "--workers",
                  "0", "--no-progress", "--logdir", str(run)]) == 0  # fmt: skip
    final = json.loads((run / "summary.json").read_text())["final_greedy_success"][0]
    capsys.readouterr()
    gif = tmp_path / "e0.gif"
    assert replay([str(run), "--gif", str(gif)]) == 0
    out = capsys.readouterr()
    assert "in mujoco" in out.out
    assert ("did not open" not in out.out) == final
    assert gif.is_file() or "MuJoCo cannot render here" in out.err
    assert replay([str(run), "--backend", "pybullet", "--gif", str(tmp_path / "pb.gif")]) == 0
    assert "in pybullet" in capsys.readouterr().out
