"""Tests for torchdoor.quaternion against independent references (Rodrigues' formula)."""

from __future__ import annotations

import math

import pytest
import pytorch_kinematics as pk
import torch

from torchdoor import quaternion as quat

DT = torch.float64


def _gen(seed: int = 0) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def _random_axis_angle(n: int, g: torch.Generator, max_angle: float = math.pi):
    axis = torch.randn(n, 3, generator=g, dtype=DT)
    axis = axis / axis.norm(dim=-1, keepdim=True)
    angle = torch.rand(n, generator=g, dtype=DT) * max_angle
    return axis, angle


def _quat_from_axis_angle(axis: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    half = angle.unsqueeze(-1) / 2
    return torch.cat((torch.cos(half), torch.sin(half) * axis), dim=-1)


def _rodrigues(axis: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """R = I + sin(a) K + (1 - cos(a)) K^2 (independent of the quaternion code)."""
    x, y, z = axis.unbind(-1)
    zero = torch.zeros_like(x)
    K = torch.stack((zero, -z, y, z, zero, -x, -y, x, zero), dim=-1).reshape(*x.shape, 3, 3)
    eye = torch.eye(3, dtype=axis.dtype).expand_as(K)
    a = angle[..., None, None]
    return eye + torch.sin(a) * K + (1 - torch.cos(a)) * (K @ K)


def _random_quats(n: int, seed: int = 0) -> torch.Tensor:
    return quat.normalize(torch.randn(n, 4, generator=_gen(seed), dtype=DT))


def test_to_matrix_matches_rodrigues():
    axis, angle = _random_axis_angle(64, _gen(1))
    q = _quat_from_axis_angle(axis, angle)
    torch.testing.assert_close(quat.to_matrix(q), _rodrigues(axis, angle))
    # also for -q (same rotation)
    torch.testing.assert_close(quat.to_matrix(-q), _rodrigues(axis, angle))


def test_product_matches_matrix_composition_and_broadcasts():
    q1 = _random_quats(32, 2)
    q2 = _random_quats(32, 3)
    torch.testing.assert_close(
        quat.to_matrix(quat.multiply(q1, q2)), quat.to_matrix(q1) @ quat.to_matrix(q2)
    )
    # broadcasting (4, 1, 4) x (1, 5, 4) -> (4, 5, 4)
    a = _random_quats(4, 4).view(4, 1, 4)
    b = _random_quats(5, 5).view(1, 5, 4)
    out = quat.multiply(a, b)
    assert out.shape == (4, 5, 4)
    torch.testing.assert_close(out[2, 3], quat.multiply(a[2, 0], b[0, 3]))


def test_conjugate_is_inverse():
    q = _random_quats(50, 6)
    ident = quat.identity(50, dtype=DT)
    torch.testing.assert_close(quat.multiply(q, quat.conjugate(q)), ident)
    torch.testing.assert_close(quat.multiply(quat.conjugate(q), q), ident)
    torch.testing.assert_close(
        quat.to_matrix(quat.conjugate(q)), quat.to_matrix(q).transpose(-1, -2)
    )


def test_rotate_matches_matrix():
    q = _random_quats(40, 7)
    v = torch.randn(40, 3, generator=_gen(8), dtype=DT)
    torch.testing.assert_close(quat.rotate(q, v), (quat.to_matrix(q) @ v.unsqueeze(-1)).squeeze(-1))
    # broadcasting one quaternion over many vectors
    vv = torch.randn(7, 3, generator=_gen(9), dtype=DT)
    torch.testing.assert_close(quat.rotate(q[0], vv), vv @ quat.to_matrix(q[0]).T)


def test_pytorch_kinematics_matrix_to_quaternion_matches_our_convention():
    # the matrix -> quaternion conversion of the batched kinematics (torchdoor.kinematics)
    g = _gen(10)
    axis, angle = _random_axis_angle(200, g)
    # include near-pi rotations about each axis (exercise the x/y/z Shepperd branches)
    extra_axis = torch.eye(3, dtype=DT).repeat(2, 1)
    extra_angle = torch.tensor([math.pi - 1e-3] * 3 + [math.pi] * 3, dtype=DT)
    axis = torch.cat((axis, extra_axis))
    angle = torch.cat((angle, extra_angle))
    R = _rodrigues(axis, angle)
    q = pk.matrix_to_quaternion(R)  # [w, x, y, z]
    torch.testing.assert_close(q.norm(dim=-1), torch.ones(len(q), dtype=DT))
    torch.testing.assert_close(quat.to_matrix(q), R)


def test_xyzw_converters():
    q = _random_quats(10, 11)
    xyzw = quat.to_xyzw(q)
    torch.testing.assert_close(xyzw[..., 3], q[..., 0])
    torch.testing.assert_close(xyzw[..., :3], q[..., 1:])
    torch.testing.assert_close(quat.from_xyzw(xyzw), q)


def test_log_is_half_rotation_vector_and_exp_inverts():
    axis, angle = _random_axis_angle(100, _gen(12), max_angle=math.pi - 1e-6)
    q = _quat_from_axis_angle(axis, angle)
    v = quat.log(q)
    torch.testing.assert_close(2 * v, axis * angle.unsqueeze(-1))
    torch.testing.assert_close(quat.exp(v), q)
    # arccos form of eq. (9) for w > 0
    torch.testing.assert_close(v.norm(dim=-1), torch.arccos(q[..., 0]))


def test_log_double_cover_short_way():
    q = _random_quats(200, 13)
    v = quat.log(q)
    torch.testing.assert_close(v, quat.log(-q))
    assert (v.norm(dim=-1) <= math.pi / 2 + 1e-12).all()
    # exp(log(q)) is q up to sign, i.e. the same rotation
    torch.testing.assert_close(quat.to_matrix(quat.exp(v)), quat.to_matrix(q))
    sign = torch.sign(q[..., :1])
    torch.testing.assert_close(quat.exp(v), q * sign)


def test_log_exp_identity_and_tiny_angles():
    ident = quat.identity(3, dtype=DT)
    assert torch.equal(quat.log(ident), torch.zeros(3, 3, dtype=DT))
    assert torch.equal(quat.exp(torch.zeros(2, 3, dtype=DT)), quat.identity(2, dtype=DT))
    axis, _ = _random_axis_angle(5, _gen(14))
    for a in (1e-9, 1e-5, 1e-4, 3e-4):  # both sides of the series threshold
        angle = torch.full((5,), a, dtype=DT)
        q = _quat_from_axis_angle(axis, angle)
        torch.testing.assert_close(2 * quat.log(q), axis * a, rtol=1e-10, atol=1e-18)
        torch.testing.assert_close(quat.exp(axis * a / 2), q, rtol=1e-12, atol=1e-18)


def test_angular_velocity_constant_rate():
    g = _gen(15)
    axis, _ = _random_axis_angle(16, g)
    omega = (torch.rand(16, generator=g, dtype=DT) - 0.5) * 8.0  # rad/s, both signs
    q0 = _random_quats(16, 16)
    dt = 0.01
    t = torch.tensor(0.37, dtype=DT)

    def q_base(tt):  # rotation about a fixed base-frame axis
        return quat.multiply(_quat_from_axis_angle(axis, omega * tt), q0)

    def q_body(tt):  # rotation about a fixed body-frame axis
        return quat.multiply(q0, _quat_from_axis_angle(axis, omega * tt))

    w_base = quat.angular_velocity(q_base(t + dt), q_base(t), dt)
    torch.testing.assert_close(w_base, axis * omega.unsqueeze(-1))
    w_body = quat.angular_velocity(q_body(t + dt), q_body(t), dt)
    torch.testing.assert_close(w_body, quat.rotate(q0, axis) * omega.unsqueeze(-1))
    # sign flips of the stored quaternions (double cover) do not matter
    w_flip = quat.angular_velocity(-q_base(t + dt), q_base(t), torch.full((16,), dt, dtype=DT))
    torch.testing.assert_close(w_flip, w_base)
    # zero motion
    assert torch.equal(quat.angular_velocity(q0, q0, dt).abs().max() < 1e-12, torch.tensor(True))


def test_gradcheck_log_exp():
    q = _random_quats(6, 17)
    q = q * torch.sign(q[..., :1])
    q.requires_grad_(True)
    assert torch.autograd.gradcheck(quat.log, (q,))
    v = (torch.randn(6, 3, generator=_gen(18), dtype=DT) * 0.7).requires_grad_(True)
    assert torch.autograd.gradcheck(quat.exp, (v,))
    # inside the series region
    qs = torch.tensor([[1.0, 1e-5, -2e-5, 3e-6]], dtype=DT, requires_grad=True)
    assert torch.autograd.gradcheck(quat.log, (qs,))
    vs = torch.tensor([[1e-5, -2e-5, 3e-6]], dtype=DT, requires_grad=True)
    assert torch.autograd.gradcheck(quat.exp, (vs,))
    q_prev = _random_quats(4, 19)
    q_now = _random_quats(4, 22).requires_grad_(True)
    assert torch.autograd.gradcheck(lambda a: quat.angular_velocity(a, q_prev, 0.1), (q_now,))


def test_log_gradient_finite_at_identity():
    q = quat.identity(1, dtype=DT).requires_grad_(True)
    (J,) = torch.autograd.functional.jacobian(quat.log, (q,))
    assert torch.isfinite(J).all()
    # d log / d eps = I at the identity, d log / d w = 0
    torch.testing.assert_close(J[0, :, 0, 1:], torch.eye(3, dtype=DT))
    torch.testing.assert_close(J[0, :, 0, 0], torch.zeros(3, dtype=DT))
    v = torch.zeros(1, 3, dtype=DT, requires_grad=True)
    quat.exp(v).sum().backward()
    assert torch.isfinite(v.grad).all()
    # float32 identity: no NaN either
    q32 = quat.identity(2).requires_grad_(True)
    quat.log(q32).sum().backward()
    assert torch.isfinite(q32.grad).all()


def test_dtype_preserved_and_shape_errors():
    q = quat.normalize(torch.randn(3, 4, generator=_gen(21)))
    assert quat.log(q).dtype == torch.float32
    assert quat.to_matrix(q).shape == (3, 3, 3)
    with pytest.raises(ValueError, match="q1"):
        quat.multiply(torch.zeros(3, 3), q)
    with pytest.raises(ValueError):
        quat.log(torch.zeros(3))
    with pytest.raises(ValueError):
        quat.exp(torch.zeros(2, 4))
    with pytest.raises(ValueError):
        quat.rotate(q, torch.zeros(3, 4))


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_product_is_the_written_out_hamilton_product_to_the_bit(dtype: torch.dtype) -> None:
    """The outer-product form of :func:`quat.multiply` rounds as the sixteen products summed
    left to right (``w1 w2 - x1 x2 - y1 y2 - z1 z2``, ...) and broadcasts as they do."""
    g = torch.Generator().manual_seed(4)
    q1 = torch.randn(50, 1, 4, generator=g, dtype=dtype)
    q2 = torch.randn(3, 4, generator=g, dtype=dtype)
    w1, x1, y1, z1 = q1.unbind(-1)
    w2, x2, y2, z2 = q2.unbind(-1)
    written = torch.stack(
        (
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ),
        dim=-1,
    )
    assert torch.equal(quat.multiply(q1, q2), written)
    assert torch.equal(quat.conjugate(q1), torch.cat((q1[..., :1], -q1[..., 1:]), dim=-1))


def test_log_without_tiny_rotations_takes_the_short_path_to_the_same_bits() -> None:
    """A batch with no rotation tiny enough for the series skips it: the same numbers as the
    rows of a batch that needs it."""
    g = torch.Generator().manual_seed(5)
    q = quat.normalize(torch.randn(20, 4, generator=g))
    tiny = quat.exp(torch.tensor([[1e-6, 0.0, 0.0]]))
    mixed = quat.log(torch.cat([q, tiny]))
    assert torch.equal(quat.log(q), mixed[:-1])
