"""ArmKinematics against PyBullet, finite differences, and the null-space projector identities."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest
import torch

from torchdoor.kinematics import (
    DEFAULT_URDF,
    ArmKinematics,
    damped_pinv,
    joint_limit_margin,
    nullspace_projector,
)

N_CONFIGS = 24
OFFSETS = [(0.0, 0.0, 0.0), (0.0, 0.0, 0.1), (0.03, -0.02, 0.12)]
F64 = torch.float64


def _random_q(n: int, seed: int, margin: float = 0.05) -> torch.Tensor:
    """``(n, 7)`` float64 configurations uniformly inside the limits (shrunk by ``margin``)."""
    kin = ArmKinematics(dtype=F64)
    g = torch.Generator().manual_seed(seed)
    u = torch.rand(n, kin.n_joints, generator=g, dtype=F64)
    return (kin.lower + margin) + u * (kin.upper - kin.lower - 2 * margin)


def _quat_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """``(B, 4)`` unit quaternions ``[w, x, y, z]`` -> ``(B, 3, 3)`` rotation matrices."""
    w, x, y, z = q.unbind(-1)
    return torch.stack(
        [
            1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
        ],
        dim=-1,
    ).reshape(*q.shape[:-1], 3, 3)  # fmt: skip


@pytest.fixture(scope="module")
def sim() -> Iterator[tuple[int, int, list[int], int]]:
    client = pb.connect(pb.DIRECT)
    body = pb.loadURDF(
        str(DEFAULT_URDF),
        useFixedBase=True,
        flags=pb.URDF_USE_INERTIA_FROM_FILE,
        physicsClientId=client,
    )
    joints, tool = [], -1
    for i in range(pb.getNumJoints(body, physicsClientId=client)):
        info = pb.getJointInfo(body, i, physicsClientId=client)
        if info[2] == pb.JOINT_REVOLUTE:
            joints.append(i)
        if info[12].decode() == "lwr4_tool":
            tool = i
    assert len(joints) == 7 and tool >= 0
    yield client, body, joints, tool
    pb.disconnect(client)


def _set(sim: tuple[int, int, list[int], int], q: np.ndarray) -> None:
    client, body, joints, _ = sim
    for j, qj in zip(joints, q, strict=True):
        pb.resetJointState(body, j, float(qj), 0.0, physicsClientId=client)


# --------------------------------------------------------------------------- construction


def test_attributes() -> None:
    kin = ArmKinematics()
    assert kin.n_joints == 7
    assert kin.joint_names == [f"lwr4_joint_{i}" for i in range(1, 8)]
    assert kin.dtype == torch.float32 and kin.device == torch.device("cpu")
    deg = torch.tensor([170, 120, 170, 120, 170, 120, 170], dtype=F64)
    torch.testing.assert_close(kin.upper.double(), torch.deg2rad(deg), atol=1e-6, rtol=0)
    torch.testing.assert_close(kin.lower.double(), -torch.deg2rad(deg), atol=1e-6, rtol=0)
    vel = torch.tensor([110, 110, 128, 128, 204, 184, 184], dtype=F64)
    torch.testing.assert_close(kin.velocity_limits.double(), torch.deg2rad(vel), atol=1e-6, rtol=0)
    torch.testing.assert_close(kin.torque_limits, torch.tensor([176.0, 176, 100, 100, 100, 38, 38]))
    assert kin.tool_offset.shape == (3,)


def test_missing_urdf_raises(tmp_path: Path) -> None:
    missing = tmp_path / "nope.urdf"
    with pytest.raises(FileNotFoundError, match=r"nope\.urdf"):
        ArmKinematics(missing)


def test_flange_height_at_zero() -> None:
    kin = ArmKinematics(dtype=F64)
    pos, quat = kin.forward(torch.zeros(1, 7, dtype=F64))
    torch.testing.assert_close(pos, torch.tensor([[0.0, 0.0, 1.1785]], dtype=F64))
    torch.testing.assert_close(quat, torch.tensor([[1.0, 0.0, 0.0, 0.0]], dtype=F64))


# --------------------------------------------------------------------------- against PyBullet


@pytest.mark.parametrize("offset", OFFSETS)
def test_forward_matches_pybullet(sim: tuple[int, int, list[int], int], offset) -> None:
    client, body, _, tool = sim
    kin = ArmKinematics(dtype=F64, tool_offset=offset)
    q = _random_q(N_CONFIGS, seed=1)
    pos, quat = kin.forward(q)
    pos_err = quat_err = 0.0
    for b in range(N_CONFIGS):
        _set(sim, q[b].numpy())
        state = pb.getLinkState(body, tool, computeForwardKinematics=True, physicsClientId=client)
        p_link, o_xyzw = np.array(state[4]), np.array(state[5])
        rot = np.array(pb.getMatrixFromQuaternion(o_xyzw)).reshape(3, 3)
        p_ref = p_link + rot @ np.array(offset)
        q_ref = o_xyzw[[3, 0, 1, 2]]  # xyzw -> wxyz
        qb = quat[b].numpy()
        pos_err = max(pos_err, float(np.abs(pos[b].numpy() - p_ref).max()))
        quat_err = max(quat_err, float(min(np.abs(qb - q_ref).max(), np.abs(qb + q_ref).max())))
    print(f"\nFK vs PyBullet, offset {offset}: max |dp| {pos_err:.2e} m, max |dq| {quat_err:.2e}")
    assert pos_err <= 1e-5
    assert quat_err <= 1e-5
    torch.testing.assert_close(quat.norm(dim=-1), torch.ones(N_CONFIGS, dtype=F64))


@pytest.mark.parametrize("offset", OFFSETS)
def test_jacobian_matches_pybullet(sim: tuple[int, int, list[int], int], offset) -> None:
    client, body, _, tool = sim
    kin = ArmKinematics(dtype=F64, tool_offset=offset)
    q = _random_q(N_CONFIGS, seed=2)
    J = kin.jacobian(q)
    assert J.shape == (N_CONFIGS, 6, 7)
    zeros = [0.0] * 7
    err = 0.0
    for b in range(N_CONFIGS):
        qb = q[b].tolist()
        _set(sim, q[b].numpy())
        # The tool link's inertial origin is zero, so PyBullet's link frame is its URDF frame.
        lin, ang = pb.calculateJacobian(
            body, tool, list(offset), qb, zeros, zeros, physicsClientId=client
        )
        J_ref = np.vstack([np.array(lin), np.array(ang)])
        err = max(err, float(np.abs(J[b].numpy() - J_ref).max()))
    print(f"\nJacobian vs PyBullet, offset {offset}: max error {err:.2e}")
    assert err <= 1e-6


@pytest.mark.parametrize("offset", OFFSETS)
def test_jacobian_matches_pk_locations(offset) -> None:
    """Our single-pass tool shift equals pytorch-kinematics' ``jacobian(locations=...)``."""
    kin = ArmKinematics(dtype=F64, tool_offset=offset)
    q = _random_q(N_CONFIGS, seed=3)
    ref = kin.chain.jacobian(q, locations=torch.tensor(offset, dtype=F64))
    torch.testing.assert_close(kin.jacobian(q), ref, atol=1e-12, rtol=0)


# --------------------------------------------------------------------------- finite differences


@pytest.mark.parametrize("offset", OFFSETS[:2])
def test_jacobian_matches_finite_differences(offset) -> None:
    """Central differences with h = 1e-6 along a random qdot: tolerance 1e-7 (O(h^2) + roundoff)."""
    kin = ArmKinematics(dtype=F64, tool_offset=offset)
    q = _random_q(N_CONFIGS, seed=4)
    qd = torch.randn(N_CONFIGS, 7, generator=torch.Generator().manual_seed(5), dtype=F64)
    h = 1e-6
    p_plus, quat_plus = kin.forward(q + h * qd)
    p_minus, quat_minus = kin.forward(q - h * qd)
    _, quat0, J = kin.forward_and_jacobian(q)
    v_fd = (p_plus - p_minus) / (2 * h)
    R0, Rp, Rm = (_quat_to_matrix(x) for x in (quat0, quat_plus, quat_minus))
    S = (Rp - Rm) / (2 * h) @ R0.transpose(-1, -2)  # ~ skew(omega)
    S = 0.5 * (S - S.transpose(-1, -2))
    w_fd = torch.stack([S[:, 2, 1], S[:, 0, 2], S[:, 1, 0]], dim=-1)
    twist = (J @ qd.unsqueeze(-1)).squeeze(-1)
    err_v = (twist[:, :3] - v_fd).abs().max().item()
    err_w = (twist[:, 3:] - w_fd).abs().max().item()
    print(f"\nJ qdot vs finite differences: linear {err_v:.2e} m/s, angular {err_w:.2e} rad/s")
    assert err_v <= 1e-7
    assert err_w <= 1e-7


# --------------------------------------------------------------------------- null space


def _random_spd(n: int, batch: int, seed: int) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    A = torch.randn(batch, n, n, generator=g, dtype=F64)
    return A @ A.transpose(-1, -2) + 0.5 * torch.eye(n, dtype=F64)


def test_damped_pinv_undamped_equals_pinv() -> None:
    J = ArmKinematics(dtype=F64).jacobian(_random_q(8, seed=6))
    torch.testing.assert_close(damped_pinv(J, 0.0), torch.linalg.pinv(J), atol=1e-9, rtol=0)
    Jp = damped_pinv(J, 1e-3)
    assert Jp.shape == (8, 7, 6)
    torch.testing.assert_close(J @ damped_pinv(J, 0.0), torch.eye(6, dtype=F64).expand(8, 6, 6))


def test_plain_projector() -> None:
    J = ArmKinematics(dtype=F64).jacobian(_random_q(N_CONFIGS, seed=7))
    tau = torch.randn(N_CONFIGS, 7, 1, generator=torch.Generator().manual_seed(8), dtype=F64)
    N = nullspace_projector(J, damping=0.0)
    assert N.shape == (N_CONFIGS, 7, 7)
    assert (J @ N).abs().max() < 1e-10
    torch.testing.assert_close(N @ N, N, atol=1e-10, rtol=0)
    torch.testing.assert_close(N, N.transpose(-1, -2), atol=1e-10, rtol=0)
    # the null-space torque maps to a zero wrench through the pseudo-inverse
    wrench = damped_pinv(J, 0.0).transpose(-1, -2) @ N.transpose(-1, -2) @ tau
    assert wrench.abs().max() < 1e-9
    # damped: J N = lambda^2 (J J^T + lambda^2 I)^-1 J, whose singular values
    # lambda^2 s / (s^2 + lambda^2) never exceed lambda / 2, whatever the configuration
    lam = 1e-3
    Nd = nullspace_projector(J, damping=lam)
    A = J @ J.transpose(-1, -2) + lam**2 * torch.eye(6, dtype=F64)
    torch.testing.assert_close(J @ Nd, lam**2 * torch.linalg.solve(A, J), atol=1e-12, rtol=0)
    assert torch.linalg.matrix_norm(J @ Nd, ord=2).max() <= lam / 2 * (1 + 1e-9)
    eig = torch.linalg.eigvalsh(0.5 * (Nd + Nd.transpose(-1, -2)))
    assert eig.min() > -1e-12 and eig.max() < 1 + 1e-12


def _check_dynamically_consistent(J: torch.Tensor, M: torch.Tensor) -> None:
    N = nullspace_projector(J, damping=0.0, mass_matrix=M)
    tau = torch.randn(J.shape[0], 7, 1, generator=torch.Generator().manual_seed(9), dtype=F64)
    assert (J @ N).abs().max() < 1e-9
    torch.testing.assert_close(N @ N, N, atol=1e-9, rtol=0)
    # no task-space acceleration from N^T tau_n: J M^-1 N^T tau = 0
    acc = J @ torch.linalg.solve(M, N.transpose(-1, -2) @ tau)
    assert acc.abs().max() < 1e-8
    # damped: J N = lambda^2 (J M^-1 J^T + lambda^2 I)^-1 J
    lam = 1e-3
    Nd = nullspace_projector(J, damping=lam, mass_matrix=M)
    A = J @ torch.linalg.solve(M, J.transpose(-1, -2)) + lam**2 * torch.eye(6, dtype=F64)
    torch.testing.assert_close(J @ Nd, lam**2 * torch.linalg.solve(A, J), atol=1e-10, rtol=0)


def test_dynamically_consistent_projector_random_mass() -> None:
    J = ArmKinematics(dtype=F64).jacobian(_random_q(N_CONFIGS, seed=10))
    _check_dynamically_consistent(J, _random_spd(7, N_CONFIGS, seed=11))


def test_dynamically_consistent_projector_pybullet_mass(
    sim: tuple[int, int, list[int], int],
) -> None:
    client, body, _, _ = sim
    q = _random_q(N_CONFIGS, seed=12)
    J = ArmKinematics(dtype=F64).jacobian(q)
    M = torch.tensor(
        np.stack(
            [
                np.array(pb.calculateMassMatrix(body, q[b].tolist(), physicsClientId=client))
                for b in range(N_CONFIGS)
            ]
        ),
        dtype=F64,
    )
    assert M.shape == (N_CONFIGS, 7, 7)
    _check_dynamically_consistent(J, M)


def test_joint_limit_margin() -> None:
    kin = ArmKinematics(dtype=F64)
    q = torch.zeros(3, 7, dtype=F64)
    q[1, 3] = kin.upper[3] - 0.1
    q[2, 0] = kin.lower[0] - 0.2  # beyond the limit: negative margin
    m = joint_limit_margin(q, kin.lower, kin.upper)
    assert m.shape == (3,)
    torch.testing.assert_close(m, torch.tensor([math.radians(120), 0.1, -0.2], dtype=F64))


# ---------------------------------------------------------------------- batching, dtypes, grads


def test_batched_equals_looped() -> None:
    kin = ArmKinematics(dtype=F64, tool_offset=(0.0, 0.01, 0.1))
    q = _random_q(16, seed=13)
    pos, quat, J = kin.forward_and_jacobian(q)
    pos2, quat2 = kin.forward(q)
    torch.testing.assert_close(pos, pos2)
    torch.testing.assert_close(quat, quat2)
    for b in range(16):
        pb_, qb_, Jb = kin.forward_and_jacobian(q[b : b + 1])
        torch.testing.assert_close(pos[b : b + 1], pb_, atol=1e-14, rtol=0)
        torch.testing.assert_close(quat[b : b + 1], qb_, atol=1e-14, rtol=0)
        torch.testing.assert_close(J[b : b + 1], Jb, atol=1e-14, rtol=0)
    N = nullspace_projector(J, mass_matrix=_random_spd(7, 16, seed=14))
    for b in range(2):
        Nb = nullspace_projector(J[b : b + 1], mass_matrix=_random_spd(7, 16, seed=14)[b : b + 1])
        torch.testing.assert_close(N[b : b + 1], Nb)


def test_float32_and_float64_agree() -> None:
    k32 = ArmKinematics(dtype=torch.float32, tool_offset=(0.0, 0.0, 0.1))
    k64 = k32.to(dtype=F64)
    assert k64 is not k32 and k32.dtype == torch.float32 and k64.dtype == F64
    assert k32.to(dtype=torch.float32) is k32
    assert k64.lower.dtype == F64 and k64.tool_offset.dtype == F64
    q = _random_q(8, seed=15)
    p32, o32, J32 = k32.forward_and_jacobian(q.float())
    p64, o64, J64 = k64.forward_and_jacobian(q)
    assert p32.dtype == o32.dtype == J32.dtype == torch.float32
    assert p64.dtype == o64.dtype == J64.dtype == F64
    torch.testing.assert_close(p32.double(), p64, atol=1e-5, rtol=0)
    torch.testing.assert_close(J32.double(), J64, atol=1e-5, rtol=0)
    s = torch.sign((o32.double() * o64).sum(-1, keepdim=True))
    torch.testing.assert_close(o32.double() * s, o64, atol=1e-5, rtol=0)
    N32 = nullspace_projector(J32)
    assert N32.dtype == torch.float32 and torch.isfinite(N32).all()


def test_mismatched_dtype_raises() -> None:
    k32 = ArmKinematics()
    with pytest.raises(TypeError, match=r"float64.*float32"):
        k32.forward(torch.zeros(2, 7, dtype=F64))
    with pytest.raises(TypeError, match=r"float64.*float32"):
        k32.forward_and_jacobian(torch.zeros(2, 7, dtype=F64))
    with pytest.raises(TypeError, match=r"float32.*float64"):
        k32.to(dtype=F64).jacobian(torch.zeros(2, 7))
    with pytest.raises(ValueError, match="shape"):
        k32.forward(torch.zeros(7))


def test_gradcheck() -> None:
    kin = ArmKinematics(dtype=F64, tool_offset=(0.0, 0.0, 0.1))
    q = _random_q(3, seed=16).requires_grad_(True)
    assert torch.autograd.gradcheck(lambda x: kin.forward(x), (q,), eps=1e-6, atol=1e-6)
    assert torch.autograd.gradcheck(kin.jacobian, (q,), eps=1e-6, atol=1e-6)


def test_position_gradient_is_jacobian() -> None:
    """d pos / d q from autograd equals the linear rows of the Jacobian."""
    kin = ArmKinematics(dtype=F64, tool_offset=(0.0, 0.0, 0.1))
    q = _random_q(4, seed=17)
    # rows are independent, so d(sum_b pos_b)/dq stacks the per-row Jacobians: (3, B, 7)
    jac = torch.autograd.functional.jacobian(lambda x: kin.forward(x)[0].sum(0), q)
    jac = jac.permute(1, 0, 2)
    assert torch.isfinite(jac).all()
    torch.testing.assert_close(jac, kin.jacobian(q)[:, :3, :], atol=1e-10, rtol=0)
