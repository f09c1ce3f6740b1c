"""Robot files (``configs/robots``): every shipped arm's kinematics against PyBullet, its gravity
compensation, its limits and held joints, and what a robot file changes in the URDF.

References are independent of the code under test: PyBullet's own Jacobian and link poses for
pytorch-kinematics' chain, PyBullet's mass matrix for the armature, the data sheets for limits.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest
import torch

from torchdoor.backends.pybullet.arm import Robot
from torchdoor.backends.pybullet.world import World
from torchdoor.paths import ROBOTS_DIR
from torchdoor.robots import RobotSpec, builtin_robots, load_robot, robot_urdf
from torchdoor.tasks.schema import load_task

ROBOTS = sorted(p.stem for p in ROBOTS_DIR.glob("*.yaml"))


@pytest.fixture(scope="module", params=ROBOTS)
def arm(request: pytest.FixtureRequest) -> Iterator[tuple[RobotSpec, Robot]]:
    """A robot file and its arm alone in a PyBullet client."""
    spec = load_robot(request.param)
    client = pb.connect(pb.DIRECT)
    yield spec, Robot(client, spec)
    pb.disconnect(client)


def _random_configurations(robot: Robot, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.lower + 0.05, robot.upper - 0.05, size=(n, len(robot.joints)))


def test_the_shipped_arms() -> None:
    assert builtin_robots()[0] == "lwr4"  # the default first
    assert {"lwr4", "iiwa", "panda"} <= set(builtin_robots())
    for name in builtin_robots():
        spec = load_robot(name)
        assert spec.name == name and spec.description
        assert spec.n_joints == 7


def test_jacobian_matches_pybullet_at_20_configurations(arm: tuple[RobotSpec, Robot]) -> None:
    """pytorch-kinematics' Jacobian at the tool point of the robot file (float64) against
    PyBullet's ``calculateJacobian`` of the tool link: <= 1e-6 at 20 random configurations;
    the tool pose against PyBullet's link state (float32 there: 1e-6 m, 1e-5 rad)."""
    spec, robot = arm
    kin = spec.kinematics(torch.float64)
    qs = _random_configurations(robot, 20)
    pos, quat, J = kin.forward_and_jacobian(torch.as_tensor(qs))
    zeros = robot._zeros
    worst = 0.0
    for i, q in enumerate(qs):
        lin, ang = pb.calculateJacobian(
            robot.body, robot.tool_link, [0, 0, 0], q.tolist(), zeros, zeros,
            physicsClientId=robot.client,
        )  # fmt: skip
        ref = np.vstack([np.asarray(lin), np.asarray(ang)])
        worst = max(worst, float(np.abs(J[i].numpy() - ref).max()))
        robot.reset(q)
        p_pb, q_pb = robot.tool_pose()
        np.testing.assert_allclose(pos[i].numpy(), p_pb, atol=1e-6)
        ours = quat[i].numpy() / np.linalg.norm(quat[i].numpy())
        theirs = np.roll(q_pb, 1) / np.linalg.norm(q_pb)
        assert 2 * math.acos(min(1.0, abs(float(ours @ theirs)))) < 1e-5
    assert worst <= 1e-6, worst


def test_the_chain_is_the_arm_and_every_other_joint_is_held(arm) -> None:
    spec, robot = arm
    assert spec.kinematics().joint_names == spec.joint_names
    movable = [
        j for j in range(pb.getNumJoints(robot.body, physicsClientId=robot.client))
        if pb.getJointInfo(robot.body, j, physicsClientId=robot.client)[2] != pb.JOINT_FIXED
    ]  # fmt: skip
    assert movable == robot.joints  # e.g. the Panda's fingers are held: 7 DOF, not 9
    for j in robot.joints:  # the inner loop (1) is the only damping
        info = pb.getJointInfo(robot.body, j, physicsClientId=robot.client)
        assert info[6] == 0.0 and info[7] == 0.0, info[1]


def test_limits_are_the_robot_files(arm) -> None:
    """Limits in PyBullet's robot and in the kinematics are the URDF's where the robot file
    gives none, the robot file's where it does (the iiwa's data sheet, the Panda's soft limits)."""
    spec, robot = arm
    lim = spec.joint_limits()
    kin = spec.kinematics(torch.float64)
    for key, here, there in (
        ("lower", robot.lower, kin.lower), ("upper", robot.upper, kin.upper),
        ("velocity", robot.velocity_limits, kin.velocity_limits),
        ("effort", robot.torque_limits, kin.torque_limits),
    ):  # fmt: skip
        np.testing.assert_allclose(here, lim[key], rtol=1e-9)
        np.testing.assert_allclose(there.numpy(), lim[key], rtol=1e-9)
        given = getattr(spec.limits, key)
        if given is not None:
            np.testing.assert_array_equal(here, np.asarray(given, dtype=float))


def test_iiwa_limits_are_the_data_sheets() -> None:
    lim = load_robot("iiwa").joint_limits()
    assert lim["effort"] == [320, 320, 176, 176, 110, 40, 40]
    np.testing.assert_allclose(np.degrees(lim["velocity"]), [85, 85, 100, 75, 130, 135, 135],
                               atol=0.01)  # fmt: skip


def test_panda_limits_are_its_soft_limits() -> None:
    lim = load_robot("panda").joint_limits()
    assert lim["lower"][3] == -3.0718 and lim["upper"][3] == -0.0698
    assert lim["lower"][5] == -0.0175 and lim["upper"][5] == 3.7525
    assert lim["effort"] == [87, 87, 87, 87, 12, 12, 12]


def test_armature_adds_its_inertia_about_the_last_axis(arm) -> None:
    """The mass matrix's last diagonal entry (what the last joint turns, about its axis) grows
    by exactly the robot file's armature."""
    spec, robot = arm
    bare_spec = dataclasses.replace(spec, armature=None)
    client = pb.connect(pb.DIRECT)
    try:
        bare = Robot(client, bare_spec)
        added = spec.armature[-1] if spec.armature else 0.0
        assert robot.wrist_inertia == pytest.approx(bare.wrist_inertia + added, rel=1e-9)
        q = list(spec.rest_pose)
        m = np.asarray(pb.calculateMassMatrix(robot.body, q, physicsClientId=robot.client))
        assert m[-1, -1] == pytest.approx(robot.wrist_inertia, rel=1e-12)
    finally:
        pb.disconnect(client)


@pytest.mark.parametrize("robot", ROBOTS)
def test_gravity_compensation_holds_the_grasped_arm_still(robot: str) -> None:
    """Grasping the latched door, with the inner loop (1)-(2) and no outer torque: the tool
    drifts less than 1 mm over 6 s (the issue's bound) and the joints less than 1 mrad."""
    w = World(load_task("door"), robot=load_robot(robot))
    try:
        w.reset()
        p0, _ = w.robot.tool_pose()
        q0, _ = w.robot.state()
        damping = np.asarray(w.robot_spec.joint_damping)
        tau = np.zeros(w.robot.N_JOINTS)
        for _ in range(round(6.0 / w.dt)):
            w.inner_step(tau, damping)
        p1, _ = w.robot.tool_pose()
        q1, _ = w.robot.state()
        assert np.linalg.norm(p1 - p0) < 1e-3
        assert np.abs(q1 - q0).max() < 1e-3
    finally:
        w.close()


def test_a_tool_offset_adds_the_tool_link(tmp_path: Path) -> None:
    """The Panda's tool point named as an offset from its hand equals its grasp-target link
    (0.105 m beyond the hand): in PyBullet and in the kinematics."""
    panda = load_robot("panda")
    offset = dataclasses.replace(panda, tool_link="panda_hand", tool_offset=(0.0, 0.0, 0.105))
    assert offset.tool_frame == "torchdoor_tool"
    assert "torchdoor_tool" in robot_urdf(offset).read_text()
    client = pb.connect(pb.DIRECT)
    try:
        a, b = Robot(client, panda), Robot(client, offset)
        q = _random_configurations(a, 3, seed=1)
        ka, kb = panda.kinematics(torch.float64), offset.kinematics(torch.float64)
        torch.testing.assert_close(ka.forward(torch.as_tensor(q))[0], kb.forward(
            torch.as_tensor(q))[0], atol=1e-9, rtol=0)  # fmt: skip
        for qi in q:
            a.reset(qi)
            b.reset(qi)
            np.testing.assert_allclose(a.tool_pose()[0], b.tool_pose()[0], atol=1e-6)
    finally:
        pb.disconnect(client)


def test_the_lwr4s_urdf_is_used_as_it_is() -> None:
    """Nothing to rewrite for the LWR4 (its URDF has no damping, no held joints, no offset): its
    file is loaded itself, so its physics is the release before's."""
    lwr4 = load_robot()
    assert robot_urdf(lwr4) == lwr4.urdf_file()
    assert robot_urdf(load_robot("iiwa")) != load_robot("iiwa").urdf_file()  # damping zeroed


def test_a_robot_file_of_ones_own(tmp_path: Path) -> None:
    """A user's robot file: a path, its URDF beside it (relative), the name from the stem."""
    import shutil

    import yaml

    shutil.copy(load_robot().urdf_file(), tmp_path / "my_arm.urdf")
    data = yaml.safe_load((ROBOTS_DIR / "lwr4.yaml").read_text())
    data["urdf"] = "my_arm.urdf"
    path = tmp_path / "my_lwr.yaml"
    path.write_text(yaml.safe_dump(data))
    spec = load_robot(path)
    assert spec.name == "my_lwr" and Path(spec.urdf) == (tmp_path / "my_arm.urdf").resolve()
    assert spec.joint_names == load_robot().joint_names


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["iiwa", "panda"])
def test_another_arm_learns_the_door(tmp_path: Path, robot: str) -> None:
    """End to end on the new arms: the shipped learn.yaml learns the latched door (4 x 8)."""
    from torchdoor.apps.run import run
    from torchdoor.training.settings import load_config

    cfg = load_config(overrides=["learner.rollouts=8"])
    res = run(load_task("door"), cfg, 4, 2, 0, tmp_path, progress=False, tensorboard=False,
              robot=load_robot(robot))  # fmt: skip
    s = res.summary
    print(robot, "door, 4 x 8:", s["rollouts_to_learn"])
    assert s["robot"] == robot and s["success_rate"] >= 0.75
    assert sum(s["final_greedy_success"]) >= 3


@pytest.mark.slow
def test_a_run_folder_keeps_its_robot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--robot`` is recorded in the run folder (robot.yaml, config.yaml, summary.json,
    policy.pt); ``--resume`` continues on it, ``replay`` plays it there or, with ``--robot``, on
    another arm; ``--config RUN/config.yaml`` repeats it."""
    import json

    import yaml

    from torchdoor.apps.learn import main
    from torchdoor.apps.replay import load_policy
    from torchdoor.apps.replay import main as replay_main
    from torchdoor.storage import load_tensors

    run_dir = tmp_path / "run"
    argv = ["--robot", "iiwa", "--task", "door", "--experiments", "2", "--workers", "0",
            "--no-progress", "--logdir", str(run_dir)]  # fmt: skip
    assert main([*argv, "--rollouts", "1"]) == 0
    assert yaml.safe_load((run_dir / "config.yaml").read_text())["robot"] == "iiwa"
    assert load_robot(run_dir / "robot.yaml") == load_robot("iiwa")
    assert json.loads((run_dir / "summary.json").read_text())["robot"] == "iiwa"
    assert load_tensors(run_dir / "policy.pt")["robot"]["name"] == "iiwa"
    assert load_policy(run_dir)[3] == load_robot("iiwa")
    # resume for one more roll-out: on the iiwa; a --robot with --resume is refused
    assert main(["--resume", str(run_dir), "--rollouts", "2", "--no-progress"]) == 0
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["robot"] == "iiwa" and summary["rollouts"] == 2
    assert main(["--resume", str(run_dir), "--robot", "panda", "--no-progress"]) == 2
    # replay on the arm it was learned on, and on the Panda
    for extra in ([], ["--robot", "panda"]):
        capsys.readouterr()
        code = replay_main([str(run_dir), "--gif", str(tmp_path / "r.gif"), *extra])
        assert code == 0, capsys.readouterr().err
    # a run's config.yaml repeats it, robot included
    again = tmp_path / "again"
    assert main(["--config", str(run_dir / "config.yaml"), "--rollouts", "1", "--workers", "0",
                 "--no-progress", "--logdir", str(again)]) == 0  # fmt: skip
    assert json.loads((again / "summary.json").read_text())["robot"] == "iiwa"


def test_the_gymnasium_env_takes_a_robot() -> None:
    pytest.importorskip("gymnasium")
    import gymnasium

    env = gymnasium.make("torchdoor.envs:torchdoor/Door-v0", robot="panda")
    try:
        obs, _ = env.reset(seed=0)
        assert env.unwrapped.robot.name == "panda" and obs.shape == (27,)
        obs, *_ = env.step(env.action_space.sample())
        assert np.isfinite(obs).all()
    finally:
        env.close()
