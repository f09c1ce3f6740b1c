"""The recorder beside the outer step: a roll-out's signals at the learning rate.

:class:`Recorder` sums what changes every outer step (the applied and the policy's wrench, the
tool speeds, the controller flag, the phase, the grip's wrench) over each learning interval of
``learn_dt`` and writes the interval's means, with the state at its end, into (K, T) arrays; a
world that ends (success or fault) inside an interval writes it then. :meth:`Recorder.result`
pads every signal past a world's end with its last value (the paper's padding of early-finished
roll-outs) and returns the :class:`~torchdoor.interface.RolloutResult`.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from torchdoor.interface import FAULT_NONE, RolloutResult
from torchdoor.phase import pad_after
from torchdoor.rollout.outer_step import StepOutcome


def _finite_or_zero(x: np.ndarray) -> np.ndarray:
    """``x`` with every NaN and infinity replaced by 0 (``np.nan_to_num`` to 0, in two ufuncs)."""
    return np.where(np.isfinite(x), x, 0.0)


class Recorder:
    """The recorded signals of K roll-outs of T learning samples, ``outer_per_learn`` outer
    steps each (numpy while stepping: per-world tensor indexing costs more than physics).

    Args:
        K: worlds. T: learning samples per roll-out. outer_per_learn: outer steps per sample.
        episode_length: s (the time to open of a world that never opened).
    """

    def __init__(self, K: int, T: int, outer_per_learn: int, episode_length: float) -> None:
        self.T, self.opl = T, outer_per_learn
        self.rec = {
            "wrench": np.zeros((K, T, 6), np.float32),
            "policy_wrench": np.zeros((K, T, 6), np.float32),
            "speed": np.zeros((K, T), np.float32),
            "ang_speed": np.zeros((K, T), np.float32),
            "distance": np.zeros((K, T), np.float32),
            "phase": np.zeros((K, T), np.float32),
            "phase_mean": np.zeros((K, T), np.float32),
            "controller": np.zeros((K, T), np.float32),
            "opening": np.zeros((K, T), np.float32),
            "handle": np.zeros((K, T), np.float32),
            "latched": np.zeros((K, T), bool),
            "tool_pos": np.zeros((K, T, 3), np.float32),
            "grip_wrench": np.zeros((K, T, 6), np.float32),
        }
        self.length = np.full(K, T, dtype=np.int64)
        self.success = np.zeros(K, dtype=bool)
        self.t_open = np.full(K, episode_length, dtype=np.float32)
        self.max_open = np.zeros(K, dtype=np.float32)
        self.max_mechanism = np.zeros(K, dtype=np.float32)  # the mechanism's own joint
        self.mechanism_known = np.zeros(K, dtype=bool)  # a finite value of it was seen
        self.fault = np.zeros(K, dtype=np.int64)
        self.grasp_err = np.zeros(K, dtype=np.float32)
        self.active = np.ones(K, dtype=bool)
        # per-interval sums: wrench (6), policy wrench (6), speed, ang. speed, controller, phase
        self.acc = torch.zeros(K, 16)
        self.grip_acc = np.zeros((K, 6))  # the grasp's wrench at the end of each outer step

    def add_action(
        self,
        wrench: Tensor,
        policy_wrench: Tensor,
        speed: Tensor,
        ang_speed: Tensor,
        use_ctrl: Tensor,
        phase: Tensor,
    ) -> None:
        """Add one outer step's action of all K worlds to the interval's sums ((K, 6), (K, 6),
        then (K,) each: m/s, rad/s, bool, phase)."""
        self.acc += torch.cat(
            [
                wrench,
                policy_wrench,
                speed[:, None],
                ang_speed[:, None],
                use_ctrl.float()[:, None],
                phase[:, None],
            ],
            dim=1,
        )

    def add_outcome(
        self, step: int, t_end: float, out: StepOutcome, distance: Tensor, phase: Tensor
    ) -> None:
        """Record outer step ``step`` (ending at ``t_end`` s) of the worlds ``out.rows``; the
        travelled distance (K,) m and phase (K,) of every world at its end."""
        idx, s = out.rows, out.state
        opl = self.opl
        self.grip_acc[idx] += s.grip_wrench
        opening = out.progress
        self.max_open[idx] = np.fmax(self.max_open[idx], opening)  # a NaN never replaces a value
        self.max_mechanism[idx] = np.fmax(self.max_mechanism[idx], s.opening)
        self.mechanism_known[idx] |= np.isfinite(s.opening)
        self.grasp_err[idx] = np.fmax(self.grasp_err[idx], s.grasp_error)
        code, opened = out.fault, out.opened
        k = step // opl
        last_of_interval = (step + 1) % opl == 0
        write = np.ones(len(idx), bool) if last_of_interval else (code != FAULT_NONE) | opened
        if write.any():
            rec = self.rec
            rows = idx[write]
            mean = (self.acc[rows] / ((step % opl) + 1)).numpy()
            rec["wrench"][rows, k] = mean[:, 0:6]
            rec["policy_wrench"][rows, k] = mean[:, 6:12]
            rec["speed"][rows, k] = mean[:, 12]
            rec["ang_speed"][rows, k] = mean[:, 13]
            rec["controller"][rows, k] = mean[:, 14]
            rec["phase_mean"][rows, k] = mean[:, 15]
            rec["distance"][rows, k] = distance[rows].numpy()
            rec["phase"][rows, k] = phase[rows].numpy()
            rec["opening"][rows, k] = _finite_or_zero(opening[write])
            rec["handle"][rows, k] = _finite_or_zero(s.handle[write])
            rec["latched"][rows, k] = s.latched[write]
            rec["tool_pos"][rows, k] = np.nan_to_num(s.tool[write])
            grip = self.grip_acc[rows] / ((step % opl) + 1)
            rec["grip_wrench"][rows, k] = np.nan_to_num(grip, posinf=0.0, neginf=0.0)
        ended = idx[(code != FAULT_NONE) | opened]
        self.fault[idx] = np.where(code != FAULT_NONE, code, self.fault[idx])
        self.success[idx[opened]] = True
        self.t_open[idx[opened]] = t_end
        self.active[ended] = False
        self.length[ended] = k + 1
        if last_of_interval:
            self.acc.zero_()
            self.grip_acc[:] = 0.0

    def result(self) -> RolloutResult:
        """The recorded :class:`RolloutResult`, every signal padded past each world's end."""
        length = torch.from_numpy(self.length)
        # a world faulted before its first sample holds its first, as-yet-empty one
        rec = {k: pad_after(torch.from_numpy(v), length.clamp_min(1)) for k, v in self.rec.items()}
        return RolloutResult(
            **rec,
            length=length,
            success=torch.from_numpy(self.success),
            time_to_open=torch.from_numpy(self.t_open),
            max_opening=torch.from_numpy(self.max_open),
            final_opening=rec["opening"][:, -1],
            fault=torch.from_numpy(self.fault),
            max_grasp_error=torch.from_numpy(self.grasp_err),
            max_mechanism_opening=torch.from_numpy(
                np.where(self.mechanism_known, self.max_mechanism, np.float32(np.nan))
            ),
        )


__all__ = ["Recorder"]
