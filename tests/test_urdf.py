"""The LWR4 URDF: loads in PyBullet, has the data-sheet geometry, limits and plausible inertias."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterator

import numpy as np
import pybullet as pb
import pytest

from torchdoor.kinematics import DEFAULT_URDF

JOINTS = [f"lwr4_joint_{i}" for i in range(1, 8)]
LIMITS_DEG = [170, 120, 170, 120, 170, 120, 170]
EFFORTS = [176, 176, 100, 100, 100, 38, 38]
VELOCITIES_DEG = [110, 110, 128, 128, 204, 184, 184]
FLANGE_HEIGHT = 1.1785


@pytest.fixture(scope="module")
def robot() -> Iterator[tuple[int, int]]:
    client = pb.connect(pb.DIRECT)
    body = pb.loadURDF(
        str(DEFAULT_URDF),
        useFixedBase=True,
        flags=pb.URDF_USE_INERTIA_FROM_FILE,
        physicsClientId=client,
    )
    yield client, body
    pb.disconnect(client)


def _revolute(client: int, body: int) -> list[int]:
    n = pb.getNumJoints(body, physicsClientId=client)
    return [
        i
        for i in range(n)
        if pb.getJointInfo(body, i, physicsClientId=client)[2] == pb.JOINT_REVOLUTE
    ]


def _link_index(client: int, body: int, name: str) -> int:
    for i in range(pb.getNumJoints(body, physicsClientId=client)):
        if pb.getJointInfo(body, i, physicsClientId=client)[12].decode() == name:
            return i
    raise KeyError(name)


def test_urdf_exists() -> None:
    assert DEFAULT_URDF.is_file(), DEFAULT_URDF


def test_seven_revolute_joints(robot: tuple[int, int]) -> None:
    client, body = robot
    rev = _revolute(client, body)
    names = [pb.getJointInfo(body, i, physicsClientId=client)[1].decode() for i in rev]
    assert names == JOINTS


def test_flange_height_at_zero(robot: tuple[int, int]) -> None:
    client, body = robot
    for i in _revolute(client, body):
        pb.resetJointState(body, i, 0.0, 0.0, physicsClientId=client)
    tool = _link_index(client, body, "lwr4_tool")
    state = pb.getLinkState(body, tool, computeForwardKinematics=True, physicsClientId=client)
    pos, orn = np.array(state[4]), np.array(state[5])
    np.testing.assert_allclose(pos, [0.0, 0.0, FLANGE_HEIGHT], atol=1e-6)
    np.testing.assert_allclose(np.abs(orn), [0.0, 0.0, 0.0, 1.0], atol=1e-6)


def test_limits_match_data_sheet(robot: tuple[int, int]) -> None:
    client, body = robot
    for k, i in enumerate(_revolute(client, body)):
        info = pb.getJointInfo(body, i, physicsClientId=client)
        lower, upper, effort, velocity = info[8], info[9], info[10], info[11]
        lim = math.radians(LIMITS_DEG[k])
        assert lower == pytest.approx(-lim, abs=1e-5)
        assert upper == pytest.approx(lim, abs=1e-5)
        assert effort == pytest.approx(EFFORTS[k])
        assert velocity == pytest.approx(math.radians(VELOCITIES_DEG[k]), abs=1e-5)


def test_zero_joint_damping(robot: tuple[int, int]) -> None:
    client, body = robot
    for i in _revolute(client, body):
        info = pb.getJointInfo(body, i, physicsClientId=client)
        assert info[6] == 0.0, f"joint {info[1]} damping {info[6]}"  # jointDamping
        assert info[7] == 0.0, f"joint {info[1]} friction {info[7]}"  # jointFriction


def test_inertias_physical() -> None:
    root = ET.parse(DEFAULT_URDF).getroot()
    links = root.findall("link")
    assert {f"lwr4_link_{i}" for i in range(8)} <= {link.get("name") for link in links}
    for link in links:
        inertial = link.find("inertial")
        assert inertial is not None, link.get("name")
        mass = float(inertial.find("mass").get("value"))
        assert mass > 0
        a = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        inertia = np.array(
            [
                [a["ixx"], a["ixy"], a["ixz"]],
                [a["ixy"], a["iyy"], a["iyz"]],
                [a["ixz"], a["iyz"], a["izz"]],
            ]
        )
        principal = np.linalg.eigvalsh(inertia)
        assert principal.min() > 0, (link.get("name"), principal)
        i1, i2, i3 = principal  # ascending
        assert i1 + i2 >= i3 * (1 - 1e-9), (link.get("name"), principal)


def test_masses_match_cad() -> None:
    root = ET.parse(DEFAULT_URDF).getroot()
    masses = {
        link.get("name"): float(link.find("inertial/mass").get("value"))
        for link in root.findall("link")
    }
    expected = [1.21, 2.3, 2.3, 2.3, 2.3, 1.6, 1.49, 0.11]
    for i, m in enumerate(expected):
        assert masses[f"lwr4_link_{i}"] == pytest.approx(m)


def test_pybullet_uses_file_inertia(robot: tuple[int, int]) -> None:
    client, body = robot
    root = ET.parse(DEFAULT_URDF).getroot()
    by_name = {link.get("name"): link for link in root.findall("link")}
    for i in _revolute(client, body):
        name = pb.getJointInfo(body, i, physicsClientId=client)[12].decode()
        diag = pb.getDynamicsInfo(body, i, physicsClientId=client)[2]
        a = {k: float(v) for k, v in by_name[name].find("inertial/inertia").attrib.items()}
        inertia = np.array(
            [
                [a["ixx"], a["ixy"], a["ixz"]],
                [a["ixy"], a["iyy"], a["iyz"]],
                [a["ixz"], a["iyz"], a["izz"]],
            ]
        )
        # PyBullet reports the principal moments; compare them as sorted sets.
        np.testing.assert_allclose(np.sort(diag), np.linalg.eigvalsh(inertia), rtol=1e-5)
