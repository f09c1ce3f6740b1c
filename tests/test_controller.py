"""The compliant outer loop of Sec. II (``torchdoor.controller``), pure torch.

Every test builds its :class:`ControllerConfig` explicitly, so changes of the defaults (gains,
thresholds) do not change what is tested. Figures quoted in comments were measured with the seeds
used here; the assertions keep a margin of roughly 1.3-1.5x.
"""

from __future__ import annotations

import math

import pytest
import torch

from torchdoor import quaternion as quat
from torchdoor.controller import (
    ControllerConfig,
    MovingDetector,
    OuterLoop,
    clip_norm,
    joint_torque,
    niemeyer_slotine,
    posture_torque,
    update_direction,
)
from torchdoor.kinematics import ArmKinematics, nullspace_projector

F64 = torch.float64
DT_OUTER = 0.05  # paper: outer loop period, s


def _gen(seed: int) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def _unit(x: torch.Tensor) -> torch.Tensor:
    return x / x.norm(dim=-1, keepdim=True)


def _angle_deg(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Angle (deg) between rows of unit vectors ``a`` and ``b``."""
    return torch.rad2deg(torch.acos((a * b).sum(-1).clamp(-1.0, 1.0)))


def _cfg(**kw) -> ControllerConfig:
    """A fully specified configuration (independent of the library defaults)."""
    base = dict(
        kp=50.0,
        ko=50.0,
        v_d=0.2,
        omega_d=0.5,
        lam=100.0,
        lam_o=10.0,
        max_force=40.0,
        max_torque=20.0,
        v_on=0.04,
        v_off=0.015,
        n_on=2,
        n_off=2,
        gamma_on=0.0,
        null_stiffness=5.0,
        null_damping=0.5,
        pinv_damping=1e-2,
        torques=False,
        power_gate=True,
        ki=0.0,
    )
    base.update(kw)
    return ControllerConfig(**base)


def _random_q(kin: ArmKinematics, n: int, seed: int, margin: float = 0.3) -> torch.Tensor:
    u = torch.rand(n, kin.n_joints, generator=_gen(seed), dtype=kin.dtype)
    return (kin.lower + margin) + u * (kin.upper - kin.lower - 2 * margin)


@pytest.fixture(scope="module")
def kin64() -> ArmKinematics:
    return ArmKinematics(dtype=F64)


# --------------------------------------------------------------------------- direction filter


def _straight_motion(lam: float, seed: int, n_steps: int = 200, batch: int = 512):
    """Filter a noisy straight motion in ``batch`` worlds, starting 90 deg off the true direction.

    Motion: 0.1 m/s for DT_OUTER = 0.05 s, i.e. 5 mm per sample along a random unit ``u``, plus
    isotropic Gaussian noise of 1 mm (std, per component, per sample).
    Returns (angle errors (n_steps, batch) deg, raw per-sample errors, max | |d| - 1 |).
    """
    g = _gen(seed)
    u = _unit(torch.randn(batch, 3, generator=g, dtype=F64))
    d = _unit(torch.linalg.cross(u, torch.randn(batch, 3, generator=g, dtype=F64)))
    errs, raw, norm_err = [], [], 0.0
    for _ in range(n_steps):
        delta = 0.005 * u + 0.001 * torch.randn(batch, 3, generator=g, dtype=F64)
        d = update_direction(d, delta, lam)
        norm_err = max(norm_err, float((d.norm(dim=-1) - 1).abs().max()))
        errs.append(_angle_deg(d, u))
        raw.append(_angle_deg(_unit(delta), u))
    return torch.stack(errs), torch.stack(raw), norm_err


def _first_step_below(x: torch.Tensor, level: float) -> int:
    below = x < level
    assert bool(below.any()), f"never below {level}"
    return int(below.float().argmax()) + 1


@pytest.mark.parametrize(
    ("lam", "mean_level", "max_steps", "steady_mean", "steady_q95"),
    [
        # measured: mean < 5 deg after 33 steps (3 seeds); steady mean 3.3 deg, 95 % 6.4 deg
        (20.0, 5.0, 45, 4.5, 9.0),
        # measured: mean < 10 deg after 5 steps; steady mean 8.2 deg, 95 % 16.0 deg
        (100.0, 10.0, 8, 11.0, 21.0),
    ],
)
def test_direction_converges_on_noisy_straight_motion(
    lam: float, mean_level: float, max_steps: int, steady_mean: float, steady_q95: float
) -> None:
    """5 mm/sample along u + 1 mm/component noise, 512 worlds starting orthogonal to u."""
    err, raw, norm_err = _straight_motion(lam, seed=0)
    assert norm_err < 1e-12  # unit norm at every step
    assert _first_step_below(err.mean(1), mean_level) <= max_steps
    steady = err[50:]
    assert float(steady.mean()) < steady_mean
    assert float(steady.quantile(0.95)) < steady_q95
    # it filters: raw per-sample direction error is 14.3 deg on average
    assert float(steady.mean()) < 0.8 * float(raw.mean())


def test_direction_noiseless_error_decreases_monotonically() -> None:
    """Without noise and lam |dp| <= 1, every step turns d toward the motion, never past it."""
    u = torch.tensor([[1.0, 0.0, 0.0]], dtype=F64)
    for x in (0.1, 0.5, 1.0):  # lam * |delta|
        for start_deg in (10.0, 90.0, 170.0):
            th = math.radians(start_deg)
            d = torch.tensor([[math.cos(th), math.sin(th), 0.0]], dtype=F64)
            prev = start_deg
            for _ in range(200):
                d = update_direction(d, (x / 100.0) * u, 100.0)
                ang = float(_angle_deg(d, u))
                assert ang <= prev + 1e-9
                assert float(d[0, 1]) >= -1e-12  # no overshoot to the other side
                prev = ang
            assert prev < 1.0, (x, start_deg, prev)


def test_direction_converges_at_high_speed() -> None:
    u = torch.tensor([[1.0, 0.0, 0.0]], dtype=F64)
    th = math.radians(30.0)
    d = torch.tensor([[math.cos(th), math.sin(th), 0.0]], dtype=F64)
    for _ in range(40):
        d = update_direction(d, 0.025 * u, 100.0)  # 0.5 m/s for 0.05 s: lam |dp| = 2.5
    assert float(_angle_deg(d, u)) < 1.0


def test_direction_special_cases() -> None:
    u = torch.tensor([[0.0, 0.0, 1.0]], dtype=F64)
    # no direction yet: the first displacement sets it exactly
    d = update_direction(torch.zeros(1, 3, dtype=F64), 0.003 * u, 100.0)
    torch.testing.assert_close(d, u)
    # no motion: unchanged
    d0 = _unit(torch.tensor([[1.0, 2.0, 3.0]], dtype=F64))
    torch.testing.assert_close(update_direction(d0, torch.zeros(1, 3, dtype=F64), 100.0), d0)
    # both zero: stays zero (no NaN)
    z = update_direction(torch.zeros(1, 3, dtype=F64), torch.zeros(1, 3, dtype=F64), 100.0)
    assert torch.equal(z, torch.zeros(1, 3, dtype=F64))
    # exactly reversed motion is a fixed point of (5) (the projector removes it) ...
    d = -u.clone()
    for _ in range(20):
        d = update_direction(d, 0.005 * u, 100.0)
    torch.testing.assert_close(d, -u)
    # ... which any noise escapes: measured cos > 0 after 11 samples, > 0.95 after 20
    g = _gen(3)
    d = -u.clone()
    for _ in range(40):
        d = update_direction(d, 0.005 * u + 0.001 * torch.randn(1, 3, generator=g, dtype=F64), 100)
    assert float((d * u).sum()) > 0.9


# --------------------------------------------------------------------------- force / torque law


@pytest.mark.parametrize(("gain", "desired"), [(50.0, 0.2), (50.0, 0.5), (8.0, 1.5)])
def test_niemeyer_slotine_sign_zero_and_brake(gain: float, desired: float) -> None:
    """F = gain d (desired - |v|): zero at desired, along d below, opposite above, <= full brake."""
    d = _unit(torch.randn(64, 3, generator=_gen(1), dtype=F64))
    cap = 1e6
    at = niemeyer_slotine(d, torch.full((64,), desired, dtype=F64), gain, desired, cap)
    assert float(at.abs().max()) == 0.0
    for frac in (0.0, 0.3, 0.99):  # below desired: along d, magnitude gain (desired - speed)
        s = torch.full((64,), frac * desired, dtype=F64)
        f = niemeyer_slotine(d, s, gain, desired, cap)
        torch.testing.assert_close(f, gain * (desired - s).unsqueeze(-1) * d)
        assert bool(((f * d).sum(-1) > 0).all())
    for frac in (1.01, 1.7, 2.0):  # above: opposite to d
        s = torch.full((64,), frac * desired, dtype=F64)
        f = niemeyer_slotine(d, s, gain, desired, cap)
        torch.testing.assert_close(f, gain * (desired - s).unsqueeze(-1) * d)
        assert bool(((f * d).sum(-1) < 0).all())
    for frac in (2.5, 10.0, 1e6):  # the speed error is limited to a full brake, -desired
        s = torch.full((64,), frac * desired, dtype=F64)
        f = niemeyer_slotine(d, s, gain, desired, cap)
        torch.testing.assert_close(f, -gain * desired * d)
    # a negative (bogus) speed cannot ask for more than +gain * desired either
    f = niemeyer_slotine(d, torch.full((64,), -5.0, dtype=F64), gain, desired, cap)
    torch.testing.assert_close(f, gain * desired * d)


def test_niemeyer_slotine_cap_and_nonfinite_direction() -> None:
    d = _unit(torch.randn(32, 3, generator=_gen(2), dtype=F64))
    speed = torch.linspace(0.0, 1.0, 32, dtype=F64)
    f = niemeyer_slotine(d, speed, 50.0, 0.2, cap=3.0)  # uncapped |F| up to 10 N
    n = f.norm(dim=-1)
    assert float(n.max()) <= 3.0 + 1e-12
    uncapped = 50.0 * (0.2 - speed).clamp(-0.2, 0.2).abs()
    torch.testing.assert_close(n, uncapped.clamp(max=3.0))
    # direction preserved by the cap
    nz = n > 0
    torch.testing.assert_close(
        _unit(f[nz]) * torch.sign((f[nz] * d[nz]).sum(-1, keepdim=True)), d[nz]
    )
    # clip_norm leaves short rows untouched, bit for bit
    x = torch.tensor([[0.3, 0.4, 0.0], [30.0, 40.0, 0.0]], dtype=F64)
    y = clip_norm(x, 1.0)
    assert torch.equal(y[0], x[0])
    torch.testing.assert_close(y[1], torch.tensor([0.6, 0.8, 0.0], dtype=F64))


def test_torque_law_in_outer_loop_matches_force_law_structure() -> None:
    """(11) is (6) with Ko, omega_d and the rotational direction: checked through OuterLoop."""
    cfg = _cfg(torques=True, ko=50.0, omega_d=0.5, max_torque=30.0)
    axis = _unit(torch.tensor([[0.2, -0.5, 0.8]], dtype=F64))
    for omega, expect in ((0.3, 50 * 0.2), (0.5, 0.0), (0.8, -50 * 0.3), (5.0, -50 * 0.5)):
        loop = OuterLoop(1, cfg, DT_OUTER, dtype=F64)
        out = None
        for k in range(4):
            q = quat.exp(0.5 * k * DT_OUTER * omega * axis)
            out = loop.observe(torch.zeros(1, 3, dtype=F64), q)
        assert out is not None
        torch.testing.assert_close(out["ang_speed"], torch.tensor([omega], dtype=F64))
        torch.testing.assert_close(out["wrench"][:, 3:], expect * axis, atol=1e-9, rtol=1e-9)
    # and the cap
    loop = OuterLoop(1, _cfg(torques=True, max_torque=5.0), DT_OUTER, dtype=F64)
    for k in range(4):
        out = loop.observe(torch.zeros(1, 3, dtype=F64), quat.exp(0.5 * k * DT_OUTER * 0.1 * axis))
    torch.testing.assert_close(out["wrench"][:, 3:], 5.0 * axis)  # uncapped: 50 * 0.4 = 20


# --------------------------------------------------------------------------- joint torque (12)


@pytest.mark.parametrize("tool_offset", [(0.0, 0.0, 0.0), (0.02, -0.01, 0.12)])
def test_virtual_work(tool_offset: tuple[float, float, float]) -> None:
    """tau = J^T [F; M] gives tau . qdot = F . v + M . omega, with v, omega by finite differences.

    Measured: the finite-difference identity holds to ~1e-9 relative (h = 1e-6).
    """
    kin = ArmKinematics(tool_offset=tool_offset, dtype=F64)
    B = 32
    g = _gen(5)
    q = _random_q(kin, B, seed=4)
    qd = torch.randn(B, 7, generator=g, dtype=F64)
    w = torch.randn(B, 6, generator=g, dtype=F64) * torch.tensor([20.0] * 3 + [3.0] * 3, dtype=F64)
    _, _, J = kin.forward_and_jacobian(q)
    tau = joint_torque(J, w)
    torch.testing.assert_close(tau, torch.einsum("bij,bi->bj", J, w))
    h = 1e-6
    p1, q1 = kin.forward(q + h * qd)
    p0, q0 = kin.forward(q - h * qd)
    v = (p1 - p0) / (2 * h)
    omega = quat.angular_velocity(q1, q0, 2 * h)
    power_joint = (tau * qd).sum(-1)
    power_task = (w[:, :3] * v).sum(-1) + (w[:, 3:] * omega).sum(-1)
    scale = tau.abs().sum(-1) * qd.abs().max(-1).values
    rel = ((power_joint - power_task).abs() / scale).max()
    assert float(rel) < 1e-7, float(rel)


def test_nullspace_torque_exerts_no_tool_wrench(kin64: ArmKinematics) -> None:
    """(J^+)^T tau = 0 for tau = joint_torque(J, 0, tau_n): the posture torque maps to no wrench.

    What is asserted: the *static* property of the plain projector (the tool wrench that balances
    tau through the exact pseudo-inverse vanishes). Exact (pinv_damping = 0): measured 1e-15
    relative. With the controller's pinv_damping d = 1e-2 the residual equals the closed form
    [(J J^T)^-1 - (J J^T + d^2 I)^-1] J tau_n and obeys its singular-value bound.
    The *dynamic* property J M^-1 N^T tau_n = 0 does not hold for the plain projector and is not
    required; it is checked here only for the mass-weighted projector (random SPD M).
    """
    q = _random_q(kin64, 256, seed=6)
    # away from singularities (the exact pseudo-inverse loses digits as 1 / sigma_min)
    q = q[torch.linalg.svdvals(kin64.jacobian(q))[:, -1] > 0.05][:64]
    B = q.shape[0]
    assert B == 64
    qd = torch.randn(B, 7, generator=_gen(7), dtype=F64)
    q_pref = _random_q(kin64, B, seed=8)
    _, _, J = kin64.forward_and_jacobian(q)
    tau_n = posture_torque(q, qd, q_pref, 5.0, 0.5)
    torch.testing.assert_close(tau_n, 5.0 * (q_pref - q) - 0.5 * qd)
    zero = torch.zeros(B, 6, dtype=F64)
    Jp_T = torch.linalg.pinv(J).transpose(-1, -2)  # (B, 6, 7)

    tau = joint_torque(J, zero, tau_n, pinv_damping=0.0)
    wrench = (Jp_T @ tau.unsqueeze(-1)).squeeze(-1)
    rel = wrench.norm(dim=-1) / tau_n.norm(dim=-1)
    assert float(rel.max()) < 1e-10
    # ... and the null-space torque is not trivially zero
    assert float((tau.norm(dim=-1) / tau_n.norm(dim=-1)).min()) > 1e-2

    damp = 1e-2
    tau = joint_torque(J, zero, tau_n, pinv_damping=damp)
    wrench = (Jp_T @ tau.unsqueeze(-1)).squeeze(-1)
    JJt = J @ J.transpose(-1, -2)
    eye = torch.eye(6, dtype=F64)
    closed = (torch.linalg.inv(JJt) - torch.linalg.inv(JJt + damp**2 * eye)) @ J
    torch.testing.assert_close(wrench, (closed @ tau_n.unsqueeze(-1)).squeeze(-1))
    # leak bound: |wrench| <= d^2 / (s (s^2 + d^2)) |tau_n|, s = sigma_min(J). Measured leaks:
    # up to 0.44 N per N m of posture torque at sigma_min ~ 0.05; 0.023 at the door's grasp pose
    # (sigma_min = 0.158)
    s_min = torch.linalg.svdvals(J)[:, -1]
    bound = damp**2 / (s_min * (s_min**2 + damp**2)) * tau_n.norm(dim=-1)
    assert bool((wrench.norm(dim=-1) <= bound * (1 + 1e-9)).all())

    # superposition: the wrench part is untouched by the null-space term
    w = torch.randn(B, 6, generator=_gen(9), dtype=F64)
    both = joint_torque(J, w, tau_n, pinv_damping=0.0)
    torch.testing.assert_close((Jp_T @ both.unsqueeze(-1)).squeeze(-1), w)

    # dynamics (not required of the plain projector): with a random SPD M the plain N^T tau_n
    # accelerates the tool; the mass-weighted projector does not
    A = torch.randn(B, 7, 7, generator=_gen(10), dtype=F64)
    M = A @ A.transpose(-1, -2) + 0.1 * torch.eye(7, dtype=F64)
    plain = (nullspace_projector(J, 0.0).transpose(-1, -2) @ tau_n.unsqueeze(-1)).squeeze(-1)
    acc_plain = J @ torch.linalg.solve(M, plain.unsqueeze(-1))
    Nd = nullspace_projector(J, 0.0, mass_matrix=M)
    acc_dyn = J @ torch.linalg.solve(M, Nd.transpose(-1, -2) @ tau_n.unsqueeze(-1))
    assert float(acc_dyn.norm(dim=(-1, -2)).max()) < 1e-8 * float(
        acc_plain.norm(dim=(-1, -2)).max()
    )


# --------------------------------------------------------------------------- moving detector


def _detector(**kw) -> MovingDetector:
    return MovingDetector(1, _cfg(**kw))


def _feed(det: MovingDetector, speeds: list[float], driven: list[bool] | None = None) -> list[bool]:
    out = []
    for i, s in enumerate(speeds):
        dr = None if driven is None else torch.tensor([driven[i]])
        out.append(bool(det.update(torch.tensor([s]), dr)[0]))
    return out


def test_moving_detector_spike_does_not_switch() -> None:
    det = _detector(v_on=0.04, v_off=0.015, n_on=2, n_off=2)
    assert _feed(det, [0.0, 0.5, 0.0, 0.5, 0.0, 0.5, 0.01]) == [False] * 7
    det = _detector(n_on=3)
    assert _feed(det, [0.1, 0.1, 0.0, 0.1, 0.1, 0.1]) == [False] * 5 + [True]


def test_moving_detector_sustained_speed_switches_and_drops() -> None:
    det = _detector(v_on=0.04, v_off=0.015, n_on=2, n_off=2)
    # on after n_on fast samples, stays on through a single slow sample and the band
    speeds = [0.05, 0.05, 0.01, 0.05, 0.03, 0.02, 0.03, 0.01, 0.01, 0.05]
    expect = [False, True, True, True, True, True, True, True, False, False]
    assert _feed(det, speeds) == expect
    # samples in the hysteresis band (v_off <= s <= v_on) never switch it on
    det = _detector(v_on=0.04, v_off=0.015)
    assert not any(_feed(det, [0.03] * 20))
    # n_on = 1: the first fast sample switches
    det = _detector(n_on=1, n_off=3)
    assert _feed(det, [0.05, 0.0, 0.0, 0.0]) == [True, True, True, False]


def test_moving_detector_driven_gate() -> None:
    det = _detector(v_on=0.04, v_off=0.015, n_on=2, n_off=2)
    # fast but not driven: never moving
    assert not any(_feed(det, [0.2] * 10, [False] * 10))
    # driven and fast: on; undriven samples count as slow even at speed
    det = _detector(v_on=0.04, v_off=0.015, n_on=2, n_off=2)
    out = _feed(det, [0.2] * 6, [True, True, True, False, False, True])
    assert out == [False, True, True, True, False, False]


def test_moving_detector_batched_worlds_independent() -> None:
    cfg = _cfg(n_on=2, n_off=2)
    g = _gen(11)
    speeds = torch.rand(40, 8, generator=g) * 0.08
    driven = torch.rand(40, 8, generator=g) > 0.2
    batched = MovingDetector(8, cfg)
    singles = [MovingDetector(1, cfg) for _ in range(8)]
    for k in range(40):
        b = batched.update(speeds[k], driven[k])
        s = torch.cat(
            [d.update(speeds[k, i : i + 1], driven[k, i : i + 1]) for i, d in enumerate(singles)]
        )
        assert torch.equal(b, s)


# --------------------------------------------------------------------------- outer loop


def _straight_pose(k: int, p0, u, v, axis, omega, q0):
    pos = p0 + (k * DT_OUTER * v) * u
    q = quat.multiply(quat.exp(0.5 * k * DT_OUTER * omega * axis), q0)
    return pos, q


def test_outer_loop_observe_straight_motion() -> None:
    """Constant 0.1 m/s along u and 0.3 rad/s about a: speeds, directions, wrench and flags."""
    cfg = _cfg(
        kp=50.0,
        v_d=0.2,
        ko=50.0,
        omega_d=0.5,
        max_torque=20.0,
        torques=True,
        force_on_translation=False,
    )
    u = _unit(torch.tensor([[0.3, -0.4, 0.5]], dtype=F64))
    a = _unit(torch.tensor([[-0.1, 0.7, 0.2]], dtype=F64))
    p0 = torch.tensor([[0.5, -0.2, 0.6]], dtype=F64)
    q0 = quat.normalize(torch.tensor([[0.9, 0.1, -0.3, 0.2]], dtype=F64))
    loop = OuterLoop(1, cfg, DT_OUTER, dtype=F64)
    outs = [loop.observe(*_straight_pose(k, p0, u, 0.1, a, 0.3, q0)) for k in range(6)]
    # first sample: no displacement yet, no direction, no wrench
    assert float(outs[0]["speed"]) == 0.0
    assert float(outs[0]["wrench"].abs().max()) == 0.0
    for out in outs[1:]:
        torch.testing.assert_close(out["lin_vel"], 0.1 * u)
        torch.testing.assert_close(out["ang_vel"], 0.3 * a)
        torch.testing.assert_close(out["speed"], torch.tensor([0.1], dtype=F64))
        torch.testing.assert_close(out["ang_speed"], torch.tensor([0.3], dtype=F64))
        torch.testing.assert_close(out["wrench"][:, :3], 50.0 * 0.1 * u)  # 5 N along u
        torch.testing.assert_close(out["wrench"][:, 3:], 50.0 * 0.2 * a)  # 10 N m about a
    torch.testing.assert_close(loop.d_p, u)
    torch.testing.assert_close(loop.d_o, a)
    assert [bool(o["moving"]) for o in outs] == [False, False, True, True, True, True]
    # forces only (the paper's experiments): torque part zero
    loop = OuterLoop(1, _cfg(torques=False), DT_OUTER, dtype=F64)
    for k in range(3):
        out = loop.observe(*_straight_pose(k, p0, u, 0.1, a, 0.3, q0))
    assert float(out["wrench"][:, 3:].abs().max()) == 0.0


def test_outer_loop_integral_term_closed_form_reset_and_cap() -> None:
    """ki: at a constant 0.1 m/s below v_d = 0.2 the push grows by ki (v_d - v) dt per step
    while moving, and drops to the proportional law (6) once the motion has stopped."""
    ki = 100.0
    u = _unit(torch.tensor([[0.3, -0.4, 0.5]], dtype=F64))
    a = torch.tensor([[0.0, 0.0, 1.0]], dtype=F64)
    p0, q0 = torch.zeros(1, 3, dtype=F64), quat.identity(1, dtype=F64)
    loop = OuterLoop(1, _cfg(ki=ki), DT_OUTER, dtype=F64)
    outs = [loop.observe(*_straight_pose(k, p0, u, 0.1, a, 0.0, q0)) for k in range(7)]
    assert [bool(o["moving"]) for o in outs] == [False, False, True, True, True, True, True]
    for k, out in enumerate(outs):
        steps = max(k - 1, 0)  # moving from the third sample (n_on = 2) on
        integral = ki * (0.2 - 0.1) * DT_OUTER * steps
        torch.testing.assert_close(out["integral"][:, :3], integral * u)
        if k:
            torch.testing.assert_close(out["wrench"][:, :3], (50.0 * 0.1 + integral) * u)
    # the tool stops: one slow sample keeps "moving" (n_off = 2), the next resets the term
    stop = _straight_pose(6, p0, u, 0.1, a, 0.0, q0)
    still = [loop.observe(*stop) for _ in range(2)]
    assert [bool(o["moving"]) for o in still] == [True, False]
    assert float(still[1]["integral"].abs().max()) == 0.0
    torch.testing.assert_close(still[1]["wrench"][:, :3], 50.0 * 0.2 * u)  # (6) at standstill
    # capped with the rest of the push at max_force
    loop = OuterLoop(1, _cfg(ki=1e5, max_force=12.0), DT_OUTER, dtype=F64)
    for k in range(6):
        out = loop.observe(*_straight_pose(k, p0, u, 0.1, a, 0.0, q0))
    torch.testing.assert_close(out["wrench"][:, :3].norm(dim=-1), torch.tensor([12.0], dtype=F64))
    # ki = 0: no integral, the paper's law
    loop = OuterLoop(1, _cfg(ki=0.0), DT_OUTER, dtype=F64)
    for k in range(6):
        out = loop.observe(*_straight_pose(k, p0, u, 0.1, a, 0.0, q0))
    assert float(out["integral"].abs().max()) == 0.0
    torch.testing.assert_close(out["wrench"][:, :3], 5.0 * u)


def test_integral_term_follows_translation_where_torques_act() -> None:
    """With torques on, a knob turned in place (0.6 rad/s, the tool creeping at 2 mm/s, below
    v_off) is a motion (``gamma_on``) but winds no integral up; the same loop translating at
    0.1 m/s grows it by ki (v_d - v) dt per step once the translation itself counts as moving
    (n_on = 2)."""
    ki = 100.0
    cfg = _cfg(ki=ki, torques=True, gamma_on=0.1, power_gate=False)
    u = _unit(torch.tensor([[0.3, -0.4, 0.5]], dtype=F64))
    a = torch.tensor([[0.0, 0.0, 1.0]], dtype=F64)
    p0, q0 = torch.zeros(1, 3, dtype=F64), quat.identity(1, dtype=F64)
    loop = OuterLoop(1, cfg, DT_OUTER, dtype=F64)
    turning = [loop.observe(*_straight_pose(k, p0, u, 0.002, a, 0.6, q0)) for k in range(8)]
    assert bool(turning[-1]["moving"])
    assert max(float(o["integral"].abs().max()) for o in turning) == 0.0
    loop = OuterLoop(1, cfg, DT_OUTER, dtype=F64)
    outs = [loop.observe(*_straight_pose(k, p0, u, 0.1, a, 0.3, q0)) for k in range(6)]
    for k, out in enumerate(outs):
        integral = ki * (0.2 - 0.1) * DT_OUTER * max(k - 1, 0)
        torch.testing.assert_close(out["integral"][:, :3], integral * u)


@pytest.mark.parametrize("force_on_translation", [True, False])
def test_force_law_follows_translation_where_torques_act(force_on_translation: bool) -> None:
    """A knob turned in place (0.6 rad/s about a, the tool creeping 2 mm/s along u): with
    ``force_on_translation`` the controller's force is zero while its torque (11) turns the
    knob; without it (6) pushes kp v_d along the direction of the creep. Translating at 0.1 m/s
    the force is (6)'s, 5 N along u, from the step the translation counts as moving (n_on = 2)."""
    cfg = _cfg(
        kp=50.0,
        v_d=0.2,
        ko=0.5,
        omega_d=1.0,
        ki=0.0,
        torques=True,
        gamma_on=0.1,
        power_gate=False,
        force_on_translation=force_on_translation,
    )
    u = _unit(torch.tensor([[0.3, -0.4, 0.5]], dtype=F64))
    a = torch.tensor([[0.0, 0.0, 1.0]], dtype=F64)
    p0, q0 = torch.zeros(1, 3, dtype=F64), quat.identity(1, dtype=F64)
    loop = OuterLoop(1, cfg, DT_OUTER, dtype=F64)
    turning = [loop.observe(*_straight_pose(k, p0, u, 0.002, a, 0.6, q0)) for k in range(8)]
    assert bool(turning[-1]["moving"])
    for out in turning[2:]:
        torch.testing.assert_close(out["wrench"][:, 3:], 0.5 * (1.0 - 0.6) * a)  # (11)
        force = out["wrench"][:, :3]
        if force_on_translation:
            assert float(force.abs().max()) == 0.0
        else:
            torch.testing.assert_close(force, 50.0 * (0.2 - 0.002) * u)
    loop = OuterLoop(1, cfg, DT_OUTER, dtype=F64)
    outs = [loop.observe(*_straight_pose(k, p0, u, 0.1, a, 0.0, q0)) for k in range(5)]
    assert [bool(o["moving"]) for o in outs] == [False, False, True, True, True]
    for out in outs[2:]:
        torch.testing.assert_close(out["wrench"][:, :3], 50.0 * 0.1 * u)


def test_outer_loop_power_gate() -> None:
    """Motion along the applied force counts as moving; motion against it (spring-back) not."""
    cfg = _cfg(power_gate=True)
    u = torch.tensor([[1.0, 0.0, 0.0]], dtype=F64)
    a = torch.tensor([[0.0, 0.0, 1.0]], dtype=F64)
    p0, q0 = torch.zeros(1, 3, dtype=F64), quat.identity(1, dtype=F64)
    for sign, expect in ((1.0, True), (-1.0, False)):
        loop = OuterLoop(1, cfg, DT_OUTER, dtype=F64)
        applied = torch.cat([sign * 3.0 * u, torch.zeros(1, 3, dtype=F64)], dim=-1)
        moving = [
            bool(loop.observe(*_straight_pose(k, p0, u, 0.1, a, 0.0, q0), applied)["moving"])
            for k in range(5)
        ]
        assert moving[-1] is expect
    # gate off: the same spring-back motion does count
    loop = OuterLoop(1, _cfg(power_gate=False), DT_OUTER, dtype=F64)
    applied = torch.cat([-3.0 * u, torch.zeros(1, 3, dtype=F64)], dim=-1)
    for k in range(5):
        out = loop.observe(*_straight_pose(k, p0, u, 0.1, a, 0.0, q0), applied)
    assert bool(out["moving"])


def test_outer_loop_batched_equals_looped() -> None:
    """B worlds in one OuterLoop give what B separate single-world loops give, step by step."""
    B, steps = 6, 30
    cfg = _cfg(torques=True, power_gate=True)
    g = _gen(12)
    vel = 0.15 * torch.randn(steps, B, 3, generator=g, dtype=F64)
    rot = 0.5 * torch.randn(steps, B, 3, generator=g, dtype=F64)
    pos = torch.cumsum(vel * DT_OUTER, 0)
    q = [quat.identity(B, dtype=F64)]
    for k in range(1, steps):
        q.append(quat.multiply(quat.exp(0.5 * DT_OUTER * rot[k]), q[-1]))
    batched = OuterLoop(B, cfg, DT_OUTER, dtype=F64)
    singles = [OuterLoop(1, cfg, DT_OUTER, dtype=F64) for _ in range(B)]
    applied = None
    for k in range(steps):
        ob = batched.observe(pos[k], q[k], applied)
        os_ = [
            s.observe(
                pos[k, i : i + 1], q[k][i : i + 1], None if applied is None else applied[i : i + 1]
            )
            for i, s in enumerate(singles)
        ]
        for key, val in ob.items():
            ref = torch.cat([o[key] for o in os_])
            if val.dtype == torch.bool:
                assert torch.equal(val, ref), key
            else:
                torch.testing.assert_close(val, ref, rtol=1e-12, atol=1e-12)
        applied = ob["wrench"]


def test_batched_equals_looped_pure_functions(kin64: ArmKinematics) -> None:
    B = 16
    g = _gen(13)
    d = _unit(torch.randn(B, 3, generator=g, dtype=F64))
    delta = 0.01 * torch.randn(B, 3, generator=g, dtype=F64)
    speed = 0.4 * torch.rand(B, generator=g, dtype=F64)
    q = _random_q(kin64, B, seed=14)
    _, _, J = kin64.forward_and_jacobian(q)
    w = torch.randn(B, 6, generator=g, dtype=F64)
    tau_n = torch.randn(B, 7, generator=g, dtype=F64)

    def loop(fn, *args):
        return torch.cat([fn(*(a[i : i + 1] for a in args)) for i in range(B)])

    close = dict(rtol=1e-12, atol=1e-12)
    torch.testing.assert_close(
        update_direction(d, delta, 100.0),
        loop(lambda a, b: update_direction(a, b, 100.0), d, delta),
        **close,
    )
    torch.testing.assert_close(
        niemeyer_slotine(d, speed, 50.0, 0.2, 3.0),
        loop(lambda a, b: niemeyer_slotine(a, b, 50.0, 0.2, 3.0), d, speed),
        **close,
    )
    torch.testing.assert_close(
        joint_torque(J, w, tau_n, 1e-2),
        loop(lambda a, b, c: joint_torque(a, b, c, 1e-2), J, w, tau_n),
        **close,
    )


def test_float32_matches_float64() -> None:
    """The controller runs in float32 in the simulator: same wrench as float64 to ~1e-5 N."""
    cfg = _cfg(torques=True)
    B, steps = 8, 20
    g = _gen(15)
    vel = 0.15 * torch.randn(steps, B, 3, generator=g, dtype=F64)
    pos = torch.cumsum(vel * DT_OUTER, 0) + 0.5
    loops = {dt: OuterLoop(B, cfg, DT_OUTER, dtype=dt) for dt in (torch.float32, F64)}
    for k in range(steps):
        q = quat.identity(B, dtype=F64)
        o64 = loops[F64].observe(pos[k], q)
        o32 = loops[torch.float32].observe(pos[k].float(), q.float())
        torch.testing.assert_close(o32["wrench"].double(), o64["wrench"], atol=2e-4, rtol=1e-4)


# --------------------------------------------------------------------------- gradients


def test_gradcheck_niemeyer_slotine() -> None:
    g = _gen(16)
    d = _unit(torch.randn(5, 3, generator=g, dtype=F64)).requires_grad_()
    # away from the kinks: speeds strictly inside (0, 2 v_d), norms away from the cap
    speed = torch.tensor([0.05, 0.12, 0.19, 0.27, 0.33], dtype=F64, requires_grad=True)
    assert torch.autograd.gradcheck(
        lambda a, b: niemeyer_slotine(a, b, 50.0, 0.2, 40.0), (d, speed)
    )
    # in the capped regime (|F| > cap) too
    assert torch.autograd.gradcheck(lambda a, b: niemeyer_slotine(a, b, 50.0, 0.2, 1.0), (d, speed))


def test_gradcheck_update_direction() -> None:
    g = _gen(17)
    d = _unit(torch.randn(5, 3, generator=g, dtype=F64)).requires_grad_()
    delta = (0.005 * torch.randn(5, 3, generator=g, dtype=F64)).requires_grad_()
    assert torch.autograd.gradcheck(lambda a, b: update_direction(a, b, 100.0), (d, delta))
    assert torch.autograd.gradcheck(lambda a, b: update_direction(a, b, 10.0), (d, delta))


def test_gradcheck_joint_torque(kin64: ArmKinematics) -> None:
    q = _random_q(kin64, 3, seed=18)
    _, _, J = kin64.forward_and_jacobian(q)
    g = _gen(19)
    J = J.detach().requires_grad_()
    w = torch.randn(3, 6, generator=g, dtype=F64, requires_grad=True)
    tau_n = torch.randn(3, 7, generator=g, dtype=F64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda a, b, c: joint_torque(a, b, c, 1e-2), (J, w, tau_n))


def test_limit_torque_is_the_gradient_of_its_potential() -> None:
    """``limit_torque`` = -dU/dq of U = gain m / 3 sum(rho_lo^3 + rho_hi^3) (autograd), zero
    in the interior, ``gain`` at a limit, pointing away from the nearer limit."""
    from torchdoor.controller import limit_torque

    lower = torch.tensor([-1.0, -2.0, 0.0], dtype=torch.float64)
    upper = torch.tensor([1.0, 2.0, 3.0], dtype=torch.float64)
    m, k = 0.3, 4.0
    q = torch.tensor([[-0.95, 0.1, 2.9], [0.85, -1.75, 1.5]], dtype=torch.float64,
                     requires_grad=True)  # fmt: skip
    rho_lo = (1 - (q - lower) / m).clamp_min(0)
    rho_hi = (1 - (upper - q) / m).clamp_min(0)
    U = (k * m / 3 * (rho_lo**3 + rho_hi**3)).sum()
    (grad,) = torch.autograd.grad(U, q)
    tau = limit_torque(q.detach(), lower, upper, m, k)
    assert torch.allclose(tau, -grad, atol=1e-12)
    assert tau[0, 1] == 0 and tau[1, 2] == 0  # farther than the margin: nothing
    assert tau[0, 0] > 0 and tau[0, 2] < 0 and tau[1, 0] < 0 and tau[1, 1] > 0
    at = limit_torque(lower.view(1, -1), lower, upper, m, k)
    assert torch.allclose(at, torch.full((1, 3), k, dtype=torch.float64))


def test_limit_avoidance_in_the_outer_step_moves_no_tool(kin64: ArmKinematics) -> None:
    """Through the outer step's ``N^T``: the avoidance maps to (almost) no tool wrench, as the
    posture torque of (12) (the damped pseudo-inverse leaves a small residual)."""
    from torchdoor.controller import limit_torque

    q = torch.tensor([[0.3, 1.9, -0.4, -1.9, 0.5, 1.8, 0.2]], dtype=torch.float64)
    _, _, J = kin64.forward_and_jacobian(q)
    lower, upper = (
        torch.full((7,), -2.0, dtype=torch.float64),
        torch.full((7,), 2.0, dtype=torch.float64),
    )
    tau = limit_torque(q, lower, upper, 0.3, 5.0)
    assert tau.abs().sum() > 1.0  # joints 2, 4 and 6 are within the margin
    N = nullspace_projector(J, damping=1e-4)
    tau_null = (N.transpose(-1, -2) @ tau.unsqueeze(-1)).squeeze(-1)
    wrench = torch.linalg.pinv(J.transpose(-1, -2)) @ tau_null.unsqueeze(-1)
    assert wrench.abs().max() < 1e-3 * tau.abs().max()


@pytest.mark.parametrize("space", ["nullspace", "joint"])
def test_the_outer_step_adds_the_limit_avoidance_where_limit_space_says(
    kin64: ArmKinematics, space: str
) -> None:
    """``controller.limit_space``: the outer step's ``tau_c`` holds ``N^T`` times the avoidance
    torque (``nullspace``: no tool wrench) or the torque itself (``joint``: the joint pushed
    back whatever the tool's wrench), on top of ``J^T [F; M]``; gain 0 adds nothing."""
    from types import SimpleNamespace

    import numpy as np

    from torchdoor.controller import ControllerConfig, limit_torque
    from torchdoor.interface import RolloutConfig
    from torchdoor.rollout.outer_step import OuterStep
    from torchdoor.rollout.protocol import ArmLimits

    q = torch.tensor([[0.3, 1.9, -0.4, -1.9, 0.5, 1.8, 0.2]], dtype=torch.float64)
    _, _, J = kin64.forward_and_jacobian(q)
    wrench = torch.tensor([[3.0, -2.0, 1.0, 0.1, 0.0, -0.2]], dtype=torch.float64)
    ones = np.ones(7)
    worlds = SimpleNamespace(
        limits=ArmLimits(-2.0 * ones, 2.0 * ones, ones, 50 * ones),
        robot=SimpleNamespace(speed_guard_damping=ones),
        q_grasp=q.numpy(),
        task=SimpleNamespace(target=0.3),
    )
    rollout = RolloutConfig(joint_limit_margin=0.0)

    def law(**kw: object) -> tuple[np.ndarray, np.ndarray]:
        step = OuterStep(worlds, rollout, ControllerConfig(**kw), ones)  # type: ignore[arg-type]
        return step.joint_law(J, wrench, q.numpy())

    plain, n_t = law(limit_space=space)
    tau, _ = law(limit_gain=5.0, limit_space=space)
    lim = limit_torque(q, -2.0 * torch.ones(7, dtype=torch.float64),
                       2.0 * torch.ones(7, dtype=torch.float64), 0.3, 5.0).numpy()  # fmt: skip
    assert np.abs(lim).sum() > 1.0  # joints 2, 4 and 6 are within the margin
    expected = n_t[0] @ lim[0] if space == "nullspace" else lim[0]
    np.testing.assert_allclose(tau[0] - plain[0], expected, atol=1e-12)
    if space == "joint":  # joint 2 (1.9 rad, 0.1 from its limit) is pushed back as it is
        assert tau[0, 1] - plain[0, 1] < -1.0
