"""The opening measured by the arm alone (:mod:`torchdoor.arm_progress`) against closed forms:
tool paths of a hinged panel whose handle is turned first, of a knob, of a drawer lifted to
unlatch; and against the mechanism's own joint in simulated roll-outs."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from torchdoor.arm_progress import ArmProgress, arm_progress
from torchdoor.quaternion import multiply


def _axis_quat(axis: list[float], angle: torch.Tensor) -> torch.Tensor:
    """Unit quaternions (T, 4) wxyz of ``angle`` (T,) rad about the unit ``axis``."""
    a = torch.tensor(axis, dtype=torch.float64)
    a = a / a.norm()
    half = angle[:, None] / 2
    return torch.cat([half.cos(), half.sin() * a], dim=-1)


def _rotate(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """``v`` (T, 3) rotated by ``q`` (T, 4)."""
    w, u = q[:, :1], q[:, 1:]
    t = 2 * torch.linalg.cross(u, v, dim=-1)
    return v + w * t + torch.linalg.cross(u, t, dim=-1)


def hinged_path(
    theta: torch.Tensor,
    phi: torch.Tensor,
    hinge: list[float],
    handle_axis: list[float],
    lever: list[float],
    radius: float = 0.7,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Tool poses (T, 3), (T, 4) of a grip on a handle turned by ``phi`` (T,) about
    ``handle_axis`` at the lever offset ``lever`` from its axis, on a panel turned by ``theta``
    (T,) about ``hinge`` through the origin, the handle ``radius`` m from it (along
    ``hinge x handle_axis``: the panel)."""
    T = theta.shape[0]
    q0 = torch.tensor([0.9, 0.1, -0.3, 0.2], dtype=torch.float64)
    q0 = (q0 / q0.norm()).expand(T, 4)
    qa, qn = _axis_quat(hinge, theta), _axis_quat(handle_axis, phi)
    out = torch.linalg.cross(torch.tensor(hinge, dtype=torch.float64),
                             torch.tensor(handle_axis, dtype=torch.float64), dim=-1)  # fmt: skip
    h0 = (radius * out / out.norm()).expand(T, 3)  # the handle across the hinge from it
    g = h0 + _rotate(qn, torch.tensor(lever, dtype=torch.float64).expand(T, 3))
    pos = torch.tensor([0.5, -0.2, 0.4], dtype=torch.float64) + _rotate(qa, g)
    return pos, multiply(multiply(qa, qn), q0)


def _two_phases(
    handle: float, opening: float, T: int = 80, overlap: int = 0
) -> tuple[torch.Tensor, torch.Tensor]:
    """A handle turned to ``handle`` over samples 0-30, then held while the opening goes to
    ``opening`` from sample ``30 - overlap`` on (``overlap`` samples of both at once)."""
    i = torch.arange(T, dtype=torch.float64)
    start = 30 - overlap
    phi = handle * (i / 30).clamp(max=1.0)
    theta = opening * ((i - start) / (T - 1 - start)).clamp(min=0.0)
    return phi, theta


@pytest.mark.parametrize(
    ("name", "hinge", "handle_axis", "lever"),
    [
        ("a door's lever turned down", [0, 0, 1], [1, 0, 0], [0.0, 0.09, 0.0]),
        ("a knob twisted (the grip on its axis)", [0, 0, 1], [1, 0, 0], [0.0, 0.0, 0.0]),
        ("a flap's lever", [0, 1, 0], [1, 0, 0], [0.0, 0.0, 0.08]),
        ("a tilted hinge", [0.2, 0.1, 1.0], [1.0, 0.0, -0.2], [0.0, 0.07, 0.0]),
    ],
)
def test_a_hinged_opening_is_the_twist_about_the_fitted_hinge(
    name: str, hinge: list[float], handle_axis: list[float], lever: list[float]
) -> None:
    """The handle turned 0.7 rad first reads as no opening; then the opening reads the panel's
    angle (1e-6 rad) once the grip has travelled 5 mm about the hinge, and the fitted axis is
    the hinge (1e-6)."""
    phi, theta = _two_phases(0.7, 0.45)
    pos, quat = hinged_path(theta, phi, hinge, handle_axis, lever)
    got = arm_progress(pos[None], quat[None], revolute=True)[0]
    assert got[:30].abs().max() == 0.0, name  # the handle's turn is not an opening
    travelled = theta * 0.7
    late = travelled > 0.02
    assert (got[late] - theta[late]).abs().max() < 1e-6, name
    est = ArmProgress(pos[:1], quat[:1], True)
    for t in range(1, pos.shape[0]):
        est.update(pos[t : t + 1], quat[t : t + 1])
    a = torch.tensor(hinge, dtype=torch.float64)
    assert 1 - abs(float(est.axis[0] @ (a / a.norm()))) < 1e-6


def test_a_handle_still_turning_as_the_panel_starts_blurs_the_fit_a_little() -> None:
    """The lever (0.7 rad) still turning over the first 8 samples of the panel's swing (a
    blur the fit cannot undo: those steps turn the grip about two axes at once): the opening
    reads within 0.03 rad of the panel's from 0.2 rad on (where a door's target lies), within
    0.01 rad at 0.45 rad, as the panel's own steps outweigh the blurred ones."""
    phi, theta = _two_phases(0.7, 0.45, overlap=8)
    pos, quat = hinged_path(theta, phi, [0, 0, 1], [1, 0, 0], [0.0, 0.09, 0.0])
    got = arm_progress(pos[None], quat[None], revolute=True)[0]
    err = (got - theta).abs()
    assert err[theta >= 0.2].max() < 0.03 and err[-1] < 0.01


def test_a_drawer_lifted_then_pulled_reads_its_pull() -> None:
    """A drawer lifted 2 cm to unlatch, then pulled 0.2 m along its axis: the arm reads the
    pull to within the lift's share (2 cm early on), 1 mm at the end."""
    T = 80
    s = torch.linspace(0, 1, T, dtype=torch.float64)
    lift = 0.02 * (s / 0.3).clamp(max=1.0)
    pull = 0.2 * ((s - 0.3) / 0.7).clamp(min=0.0)
    axis = torch.tensor([-0.8, 0.6, 0.0], dtype=torch.float64)
    pos = lift[:, None] * torch.tensor([0, 0, 1.0], dtype=torch.float64) + pull[:, None] * axis
    quat = torch.tensor([1.0, 0, 0, 0], dtype=torch.float64).expand(T, 4)
    got = arm_progress(pos[None], quat[None], revolute=False)[0]
    assert (got - pull).abs().max() <= 0.02 + 1e-9
    assert abs(float(got[-1] - pull[-1])) < 1e-3


def test_a_tool_turned_without_the_grip_carried_far_is_no_opening() -> None:
    """The grip carried 2 cm about a hinge 0.7 m away (0.03 rad: inside a latch's play) while
    the tool turns 0.5 rad more about that hinge's direction in the grasp's give: the rotation
    alone reads over 0.5 rad; the grip's displacement allows ~0.03 (at the steps' mean radius,
    which the give's late steps pull below 0.7 m), and the opening reads under 0.06."""
    T = 40
    i = torch.arange(T, dtype=torch.float64)
    theta = 0.03 * i / (T - 1)
    pos, quat = hinged_path(theta, torch.zeros(T, dtype=torch.float64), [0, 0, 1], [1, 0, 0],
                            [0.0, 0.0, 0.0])  # fmt: skip
    give = _axis_quat([0, 0, 1], 0.5 * (i / (T - 1)) ** 4)  # late, at no translation
    quat = multiply(give, quat)
    got = arm_progress(pos[None], quat[None], revolute=True)[0]
    assert float(got[-1]) < 0.06
    est = ArmProgress(pos[:1], quat[:1], True, chord_slack=1e9)
    for t in range(1, T):
        est.update(pos[t : t + 1], quat[t : t + 1])
    assert float(est.progress[0]) > 0.5  # the rotation alone: what the bound stops


def test_worlds_are_measured_independently() -> None:
    """K worlds at once are each what it is alone (the batch changes nothing)."""
    paths = [hinged_path(*reversed(_two_phases(h, o)), [0, 0, 1], [1, 0, 0], [0, 0.08, 0])
             for h, o in ((0.5, 0.3), (0.9, 0.5), (0.2, 0.1))]  # fmt: skip
    pos = torch.stack([p for p, _ in paths])
    quat = torch.stack([q for _, q in paths])
    together = arm_progress(pos, quat, revolute=True)
    for k in range(3):
        alone = arm_progress(pos[k : k + 1], quat[k : k + 1], revolute=True)[0]
        assert torch.allclose(together[k], alone, atol=1e-12)


def test_a_roll_out_judged_by_the_arm_ends_where_the_door_opened() -> None:
    """PyBullet, the door and the sliding door, 4 exploring experiments judged by the arm
    (``rollout.progress: arm``): every roll-out the arm calls open had the mechanism's own
    joint within 0.03 (rad or m) of the target, and none the arm missed reached it."""
    import dataclasses

    from torchdoor.backends import get
    from torchdoor.robots import load_robot
    from torchdoor.rollout.episode import run_rollouts
    from torchdoor.rollout.protocol import SimSetup
    from torchdoor.tasks.schema import load_task
    from torchdoor.training.algorithm import Learner
    from torchdoor.training.settings import load_config

    cfg = load_config()
    rollout = dataclasses.replace(cfg.rollout, progress="arm")
    for name in ("door", "sliding_door"):
        task = load_task(name)
        setup = SimSetup(task, cfg.physics, rollout, cfg.controller, cfg.policy, load_robot())
        worlds = get("pybullet").worlds(setup, 4)
        plan = Learner(cfg, task.target, 4, seed=0).plan()
        try:
            r = run_rollouts(worlds, setup.robot.kinematics(), plan, rollout, cfg.controller,
                             cfg.policy)  # fmt: skip
        finally:
            worlds.close()
        joint = r.max_mechanism_opening.numpy()
        ok = r.success.numpy()
        assert np.isfinite(joint).all() and ok.any(), name
        assert (joint[ok] >= task.target - 0.03).all(), (name, joint, ok)
        assert not (joint[~ok] >= task.target).any(), (name, joint, ok)
        assert math.isclose(float(r.max_opening[ok].min()), task.target, abs_tol=0.05)


def test_a_lever_pressed_then_pressed_again_is_no_opening() -> None:
    """A lever pressed 0.6 rad about x at 9 cm (not hinge evidence: under 0.15 m), then pressed
    0.03 rad more with the grasp's give making those steps look like a 0.2 m hinge (6 mm: past
    ``min_evidence``). The twist about the fitted axis reads the whole 0.63 rad; the chord from
    the hinge steps' own 6 mm allows ~0.036 rad, and the opening reads under 0.05. (Taken from the
    grip's displacement since the grasp, the press's 5.4 cm would let it read ~0.36.)"""
    press, again = 60, 6
    dphi = torch.cat([torch.full((press,), 0.6 / press), torch.full((again,), 0.03 / again)])
    radius = torch.cat([torch.full((press,), 0.09), torch.full((again,), 0.2)]).double()
    phi = torch.cat([torch.zeros(1), torch.cumsum(dphi, 0)]).double()
    tangent = torch.stack([torch.zeros_like(phi), -torch.sin(phi), torch.cos(phi)], dim=-1)
    steps = radius[:, None] * dphi.double()[:, None] * tangent[:-1]
    pos = torch.tensor([0.5, -0.2, 0.4], dtype=torch.float64) + torch.cat(
        [torch.zeros(1, 3, dtype=torch.float64), torch.cumsum(steps, 0)]
    )
    quat = _axis_quat([1, 0, 0], phi)
    got = arm_progress(pos[None], quat[None], revolute=True)[0]
    assert float(got.max()) < 0.05
    est = ArmProgress(pos[:1], quat[:1], True, chord_slack=1e9)
    for t in range(1, pos.shape[0]):
        est.update(pos[t : t + 1], quat[t : t + 1])
    assert float(est.evidence[0]) >= est.min_evidence  # the re-press passed as hinge evidence
    assert float(est.progress[0]) > 0.6  # the twist alone: what the chord bound stops
