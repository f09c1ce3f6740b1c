"""How far a mechanism has opened, measured by the arm alone: no encoder on the door.

A real door tells the robot nothing; what the robot knows is its own tool's path. The tool holds
the grip rigidly, so while a hinged panel turns by ``theta`` about its hinge axis ``a`` and the
handle (turned, lifted, pressed or twisted first, then held) turns by ``phi`` about an axis
``n`` across the hinge, the tool's rotation since the grasp is (world frame)

    q_rel = q_t q_0^-1 = q_a(theta) q_n(phi),   n ⟂ a,

whose *twist* about ``a`` (the swing-twist decomposition) is exactly ``theta``: ``theta =
2 atan2(v . a, w)`` for ``q_rel = (w, v)``. The hinge axis is not known either; it is fitted to
the path. A hinge turns the grip across its axis (``dp ⟂ a``), so of a step's rotation vector
``delta`` only its part across the step's motion, ``delta_perp = delta - (delta . e) e`` with
``e = dp / |dp|``, can be the hinge's (a lever or a knob turns about the panel's normal, the
direction in which the grip starts to move: that part drops out), and the step is one about a
hinge at radius ``|dp| / |delta_perp|``: a panel swings the grip on its whole radius, a lift or
a press moves it with next to no rotation (radii of metres). So only steps whose implied radius
lies in ``[min_radius, max_radius]`` (0.15–1.5 m) are hinge evidence, and the axis is the
principal axis of ``M = sum |dp| u u^T`` over them (``u = delta_perp / |delta_perp|``): the path
the grip travelled about each axis. Until
the hinge has ``min_evidence`` of such path (5 mm), the opening reads 0 (a turned handle is not
an open door). And the grip's displacement across the hinge over the hinge-evidence steps
(their ``dp`` summed: a handle's press, lift or twist before or between them does not count)
bounds the angle: a panel turned by ``theta`` at the steps' mean radius ``R`` moved it
``2 R sin(theta / 2)``, so the opening reads at most ``chord_slack`` (1.2) times the angle that
displacement allows: a rotation of the tool that did not carry the grip so far on a hinge's
path (a handle turned or re-pressed, the grasp's give, a push inside the latch's play) is no
opening, whatever a learner's policy makes of it.

A drawer's or a sliding door's opening is the tool's displacement since the grasp
along the principal direction of its translation increments (``sum dp dp^T``): a handle's own
travel (a latch pushed up, a lift) is at most its few centimetres early on.

:class:`ArmProgress` does this online for K worlds at once (torch, batched, float64 inside),
from the poses the outer loop has anyway; :func:`arm_progress` runs it over a recorded path.
Units: rad for a hinged opening, m for a sliding one, as the task's ``target``.
"""

from __future__ import annotations

import torch
from torch import Tensor

from torchdoor.quaternion import conjugate, multiply


def _principal_axis(m: Tensor) -> Tensor:
    """Unit eigenvector (K, 3) of the largest eigenvalue of the symmetric ``m`` (K, 3, 3)."""
    _, vecs = torch.linalg.eigh(m)
    return vecs[..., -1]


class ArmProgress:
    """The opening of K mechanisms from their tools' poses since the grasp.

    Args:
        pos0: tool positions at the grasp (K, 3) m, base frame.
        quat0: tool orientations there (K, 4) wxyz, base frame.
        revolute: the opening turns (progress in rad) or slides (in m).
        min_radius, max_radius: the hinge radii (m) a step may imply to count as hinge evidence.
        min_evidence: the path (m) about the hinge before a hinged opening reads above 0.
        chord_slack: how far the rotation may read beyond the angle the grip's displacement
            across the hinge allows (a factor).
    """

    def __init__(
        self,
        pos0: Tensor,
        quat0: Tensor,
        revolute: bool,
        min_radius: float = 0.15,
        max_radius: float = 1.5,
        min_evidence: float = 0.005,
        chord_slack: float = 1.2,
    ) -> None:
        self.revolute = revolute
        self.min_radius, self.max_radius, self.min_evidence = min_radius, max_radius, min_evidence
        self.chord_slack = chord_slack
        self.pos0 = pos0.detach().double().clone()
        self.quat0 = quat0.detach().double().clone()
        self.prev_pos = self.pos0.clone()
        self.prev_quat = self.quat0.clone()
        K = pos0.shape[0]
        self.moment = torch.zeros(K, 3, 3, dtype=torch.float64)
        self.evidence = torch.zeros(K, dtype=torch.float64)
        self.radius_sum = torch.zeros(K, dtype=torch.float64)  # evidence-weighted radii
        self.hinge_shift = torch.zeros(K, 3, dtype=torch.float64)  # dp summed over evidence
        self.progress = torch.zeros(K, dtype=torch.float64)
        self.axis = torch.zeros(K, 3, dtype=torch.float64)

    def update(self, pos: Tensor, quat: Tensor) -> Tensor:
        """Add the poses now (K, 3), (K, 4) and return every world's progress (K,) float64: rad
        or m, never negative (a world whose pose did not change adds nothing)."""
        pos, quat = pos.detach().double(), quat.detach().double()
        dp = pos - self.prev_pos
        if self.revolute:
            dq = multiply(quat, conjugate(self.prev_quat))
            dq = torch.where(dq[:, :1] < 0, -dq, dq)  # the short way
            half = torch.atan2(dq[:, 1:].norm(dim=-1), dq[:, 0])
            rotvec = 2.0 * half[:, None] * torch.nn.functional.normalize(dq[:, 1:], dim=-1)
            # a hinge turns the grip across its axis: the rotation's part along the grip's own
            # motion is a handle's (a lever or a knob turns about the panel's normal, the way
            # the grip starts to move), not the hinge's
            step = dp.norm(dim=-1)
            along = torch.nn.functional.normalize(dp, dim=-1)
            across = rotvec - (rotvec * along).sum(-1, keepdim=True) * along
            u = torch.nn.functional.normalize(across, dim=-1)
            radius = step / across.norm(dim=-1).clamp_min(1e-12)
            hinge = (radius >= self.min_radius) & (radius <= self.max_radius)
            # a step that turned the grip about its own motion too (a handle still turning
            # as the panel starts) is a blur of two axes: it counts by its share across
            purity = (across.norm(dim=-1) / rotvec.norm(dim=-1).clamp_min(1e-12)) ** 2
            w = torch.where(hinge, step * purity, torch.zeros_like(step))
            self.evidence = self.evidence + w
            self.radius_sum = self.radius_sum + w * radius
            self.moment = self.moment + w[:, None, None] * u[:, :, None] * u[:, None, :]
            self.hinge_shift = self.hinge_shift + torch.where(hinge[:, None], dp, 0.0)
            a = _principal_axis(self.moment)
            rel = multiply(quat, conjugate(self.quat0))
            twist = 2.0 * torch.atan2((rel[:, 1:] * a).sum(-1), rel[:, 0])
            twist = torch.remainder(twist + torch.pi, 2 * torch.pi) - torch.pi
            # the grip's displacement across the hinge on the hinge's own steps bounds the
            # angle: a panel turned by theta at radius R moved it 2 R sin(theta / 2); a handle's
            # turn or press, or the grasp's give, that rotates the tool without carrying it so
            # far on a hinge's path is no opening
            shift = self.hinge_shift
            chord = (shift - (shift * a).sum(-1, keepdim=True) * a).norm(dim=-1)
            radius_mean = self.radius_sum / self.evidence.clamp_min(1e-12)
            by_chord = 2.0 * torch.asin((chord / (2.0 * radius_mean)).clamp(max=1.0))
            seen = self.evidence >= self.min_evidence
            angle = torch.minimum(twist.abs(), self.chord_slack * by_chord)
            self.progress = torch.where(seen, angle, torch.zeros_like(twist))
            self.axis = a
        else:
            self.moment = self.moment + dp[:, :, None] * dp[:, None, :]
            d = _principal_axis(self.moment)
            self.progress = ((pos - self.pos0) * d).sum(-1).abs()
            self.axis = d
        self.prev_pos, self.prev_quat = pos, quat
        return self.progress


def arm_progress(pos: Tensor, quat: Tensor, revolute: bool) -> Tensor:
    """The arm-only progress (K, T) along recorded tool paths ``pos`` (K, T, 3) m and
    ``quat`` (K, T, 4) wxyz (base frame; sample 0 at the grasp)."""
    est = ArmProgress(pos[:, 0], quat[:, 0], revolute)
    out = [est.progress.clone()]
    for t in range(1, pos.shape[1]):
        out.append(est.update(pos[:, t], quat[:, t]).clone())
    return torch.stack(out, dim=1)


__all__ = ["ArmProgress", "arm_progress"]
