"""Batched unit-quaternion algebra (paper Sec. II, eqs. 8-9).

Conventions
-----------
* A quaternion is a tensor of shape ``(..., 4)`` in **[w, x, y, z]** order, i.e. the
  paper's ``{eta, epsilon}`` with scalar part ``eta = w`` and vector part
  ``epsilon = (x, y, z)``. PyBullet uses ``[x, y, z, w]``; convert with
  :func:`from_xyzw` / :func:`to_xyzw`.
* A quaternion ``q`` describes the orientation of a body frame B in the base frame A,
  i.e. ``rotate(q, v_B) = v_A`` and ``to_matrix(q) = R_AB``.  Composition is the Hamilton
  product: ``R(q1 * q2) = R(q1) @ R(q2)``.
* ``log`` returns the *half* rotation vector (eq. 9): ``2 * log(q)`` is the rotation
  vector ``axis * angle`` (radians).

Every function works on arbitrary leading batch dimensions, takes dtype/device from its
inputs and is differentiable (with finite gradients at the identity for ``log``/``exp``).
"""

from __future__ import annotations

import torch
from torch import Tensor

__all__ = [
    "angular_velocity",
    "conjugate",
    "exp",
    "from_xyzw",
    "identity",
    "log",
    "multiply",
    "normalize",
    "rotate",
    "to_matrix",
    "to_xyzw",
]

# Below this squared norm of the vector part / rotation vector a Taylor series is used.
_SERIES_THRESHOLD_SQ = 1e-8


def _check_last(x: Tensor, n: int, name: str) -> None:
    if not isinstance(x, Tensor):
        raise TypeError(f"{name} must be a torch.Tensor, got {type(x).__name__}")
    if x.ndim < 1 or x.shape[-1] != n:
        raise ValueError(f"{name} must have shape (..., {n}), got {tuple(x.shape)}")


def identity(
    *batch_shape: int, dtype: torch.dtype | None = None, device: torch.device | str | None = None
) -> Tensor:
    """Identity quaternion(s) ``[1, 0, 0, 0]`` of shape ``(*batch_shape, 4)``."""
    q = torch.zeros(*batch_shape, 4, dtype=dtype, device=device)
    q[..., 0] = 1.0
    return q


# The Hamilton product's 16 terms: component c of q1 * q2 is the sum, left to right, of
# sign[c, i] * q1[a] * q2[b] with (a, b) = divmod(_TERMS[c, i], 4).
_TERMS = torch.tensor([[0, 5, 10, 15], [1, 4, 11, 14], [2, 7, 8, 13], [3, 6, 9, 12]])
_SIGNS = ((1, -1, -1, -1), (1, 1, 1, -1), (1, -1, 1, 1), (1, 1, -1, 1))
_CONJUGATE = (1, -1, -1, -1)
_constants: dict[tuple, Tensor] = {}


def _constant(values: tuple, like: Tensor) -> Tensor:
    """``values`` as a tensor of ``like``'s dtype and device (made once per dtype and device)."""
    key = (values, like.dtype, like.device)
    if key not in _constants:
        _constants[key] = torch.tensor(values, dtype=like.dtype, device=like.device)
    return _constants[key]


def multiply(q1: Tensor, q2: Tensor) -> Tensor:
    """Hamilton product ``q1 * q2``.

    Parameters
    ----------
    q1, q2 : Tensor, shape (..., 4)
        Quaternions in [w, x, y, z] order; leading dimensions broadcast.

    Returns
    -------
    Tensor, shape (broadcast(...), 4)
        ``q1 * q2``; as rotations, apply ``q2`` first then ``q1``
        (``to_matrix(q1 * q2) == to_matrix(q1) @ to_matrix(q2)``).

    Notes
    -----
    All 16 products in one outer product, each component their signed sum left to right:
    ``w = w1 w2 - x1 x2 - y1 y2 - z1 z2`` to the last bit (``a - b`` is ``a + (-b)`` in IEEE
    arithmetic), in a handful of tensor operations instead of thirty.
    """
    _check_last(q1, 4, "q1")
    _check_last(q2, 4, "q2")
    products = (q1.unsqueeze(-1) * q2.unsqueeze(-2)).flatten(-2)  # (..., 16): [a * 4 + b]
    terms = products[..., _TERMS.to(products.device)] * _constant(_SIGNS, products)
    return terms[..., 0] + terms[..., 1] + terms[..., 2] + terms[..., 3]


def conjugate(q: Tensor) -> Tensor:
    """Quaternion conjugate ``{eta, -epsilon}``, shape (..., 4): inverse of a unit quaternion."""
    _check_last(q, 4, "q")
    return q * _constant(_CONJUGATE, q)


def normalize(q: Tensor, eps: float = 1e-12) -> Tensor:
    """Scale quaternions ``(..., 4)`` to unit norm (norm clamped below by ``eps``)."""
    _check_last(q, 4, "q")
    return q / q.norm(dim=-1, keepdim=True).clamp_min(eps)


def log(q: Tensor) -> Tensor:
    """Quaternion logarithm, eq. (9): ``arccos(eta) * epsilon / |epsilon|``.

    Parameters
    ----------
    q : Tensor, shape (..., 4)
        Unit quaternions [w, x, y, z] (a non-unit, non-zero ``q`` is treated as ``q / |q|``;
        the real part ``log|q|`` is dropped).

    Returns
    -------
    Tensor, shape (..., 3)
        Half rotation vector ``axis * angle / 2`` (radians), in the frame in which ``q``'s
        vector part is expressed. The double cover is resolved: for ``w < 0`` the
        equivalent ``-q`` is used, so the result has norm ``<= pi/2`` (the short way).
        Returns 0 at the identity.

    Notes
    -----
    Computed as ``atan2(|eps|, w) / |eps| * eps`` (equal to ``arccos(w)`` for unit ``q``
    but accurate near the identity), with the series
    ``atan(x)/x = 1 - x^2/3 + x^4/5`` for tiny ``|eps|`` so that the gradient is finite
    (``d log / d eps = I / w``) at the identity. At exactly ``w = 0`` (a rotation by pi)
    the direction of the result is that of ``eps`` (the two short ways are equally long).
    """
    _check_last(q, 4, "q")
    q = torch.where(q[..., :1] < 0, -q, q)  # the short way: -q where w < 0
    w = q[..., 0]
    v = q[..., 1:]
    n2 = (v * v).sum(-1)
    small = n2 < _SERIES_THRESHOLD_SQ
    if not bool(small.any()):  # no series needed: the same numbers, a third of the operations
        n = torch.sqrt(n2)
        return (torch.atan2(n, w) / n).unsqueeze(-1) * v
    n_safe = torch.sqrt(torch.where(small, torch.ones_like(n2), n2))
    w_safe = torch.where(small, w, torch.ones_like(w))  # w > 0 whenever small (unit q)
    x2 = n2 / (w_safe * w_safe)
    series = (1.0 - x2 / 3.0 + x2 * x2 / 5.0) / w_safe
    exact = torch.atan2(n_safe, w) / n_safe
    factor = torch.where(small, series, exact)
    return factor.unsqueeze(-1) * v


def exp(v: Tensor) -> Tensor:
    """Quaternion exponential, the inverse of :func:`log`.

    Parameters
    ----------
    v : Tensor, shape (..., 3)
        Half rotation vectors ``axis * angle / 2`` (radians).

    Returns
    -------
    Tensor, shape (..., 4)
        Unit quaternions ``[cos|v|, sin|v| * v/|v|]`` ([w, x, y, z]); identity for ``v = 0``.
    """
    _check_last(v, 3, "v")
    t2 = (v * v).sum(-1)
    small = t2 < _SERIES_THRESHOLD_SQ
    t = torch.sqrt(torch.where(small, torch.ones_like(t2), t2))
    sinc = torch.where(small, 1.0 - t2 / 6.0 + t2 * t2 / 120.0, torch.sin(t) / t)
    cos = torch.where(small, 1.0 - t2 / 2.0 + t2 * t2 / 24.0, torch.cos(t))
    return torch.cat((cos.unsqueeze(-1), sinc.unsqueeze(-1) * v), dim=-1)


def angular_velocity(q_now: Tensor, q_prev: Tensor, dt: float | Tensor) -> Tensor:
    """Angular velocity from two successive orientations, eq. (8).

    ``omega = 2 * log(q_now * conj(q_prev)) / dt``.

    Parameters
    ----------
    q_now, q_prev : Tensor, shape (..., 4)
        Orientations of the body in the base frame at steps ``k`` and ``k-1``.
    dt : float or Tensor broadcastable to (...,)
        Sampling interval in seconds (the paper's eq. 8 omits it, i.e. gives rad/sample).

    Returns
    -------
    Tensor, shape (..., 3)
        Mean angular velocity over the interval in rad/s, expressed in the **base** frame.
    """
    _check_last(q_now, 4, "q_now")
    _check_last(q_prev, 4, "q_prev")
    rv = 2.0 * log(multiply(q_now, conjugate(q_prev)))
    if isinstance(dt, Tensor):
        dt = dt.unsqueeze(-1)
    return rv / dt


def from_xyzw(q: Tensor) -> Tensor:
    """Reorder PyBullet ``[x, y, z, w]`` quaternions ``(..., 4)`` to ``[w, x, y, z]``."""
    _check_last(q, 4, "q")
    return torch.cat((q[..., 3:], q[..., :3]), dim=-1)


def to_xyzw(q: Tensor) -> Tensor:
    """Reorder ``[w, x, y, z]`` quaternions ``(..., 4)`` to PyBullet ``[x, y, z, w]``."""
    _check_last(q, 4, "q")
    return torch.cat((q[..., 1:], q[..., :1]), dim=-1)


def to_matrix(q: Tensor) -> Tensor:
    """Rotation matrices ``R_AB`` (..., 3, 3) of unit quaternions (..., 4) [w, x, y, z]."""
    _check_last(q, 4, "q")
    w, x, y, z = q.unbind(-1)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    rows = (
        1 - 2 * (yy + zz),
        2 * (xy - wz),
        2 * (xz + wy),
        2 * (xy + wz),
        1 - 2 * (xx + zz),
        2 * (yz - wx),
        2 * (xz - wy),
        2 * (yz + wx),
        1 - 2 * (xx + yy),
    )
    return torch.stack(rows, dim=-1).reshape(*q.shape[:-1], 3, 3)


def rotate(q: Tensor, v: Tensor) -> Tensor:
    """Rotate vectors by unit quaternions: ``q * [0, v] * conj(q)``.

    Parameters
    ----------
    q : Tensor, shape (..., 4)
        Unit quaternions [w, x, y, z] (orientation of frame B in frame A).
    v : Tensor, shape (..., 3)
        Vectors expressed in frame B; leading dimensions broadcast with ``q``'s.

    Returns
    -------
    Tensor, shape (broadcast(...), 3)
        The same vectors expressed in frame A (``to_matrix(q) @ v``).
    """
    _check_last(q, 4, "q")
    _check_last(v, 3, "v")
    w = q[..., :1]
    e = q[..., 1:]
    e, v = torch.broadcast_tensors(e, v)
    t = 2.0 * torch.linalg.cross(e, v, dim=-1)
    return v + w * t + torch.linalg.cross(e, t, dim=-1)
