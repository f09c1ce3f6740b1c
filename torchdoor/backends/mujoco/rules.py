"""torchdoor's mechanism rules in a MuJoCo model: the return springs and the latch.

MuJoCo has no latch that relatches, so the latch is a rule applied before every step, as
PyBullet's ``Mechanism.pre_step`` applies it: freed once the handle reaches
``latch.threshold`` (the opening joint's full range), engaged again once the handle is back
below it with the opening below ``latch.relatch_below`` (the opening joint's range cut to
``[lower, max(play, opening)]``). Each return spring is a joint force ``-k (q - rest)``. The
MuJoCo backend's worlds run these rules (in C where its inner loop builds, ``stepper.c``, the
same arithmetic) and so does the Franka twin's sim (:mod:`torchdoor.backends.franka.twin`).
"""

from __future__ import annotations

import mujoco

from torchdoor.tasks.schema import TaskSpec


class MechanismRules:
    """The springs and the latch of ``task`` in ``model``, whose opening and handle joints are
    ``opening_joint`` and ``handle_joint`` (joint ids).

    Attributes:
        latched: whether the latch holds now.
        opening_q, handle_q: the joints' qpos addresses.
    """

    def __init__(
        self, model: mujoco.MjModel, task: TaskSpec, opening_joint: int, handle_joint: int
    ) -> None:
        self.task = task
        self.opening_joint = opening_joint
        self.opening_q = int(model.jnt_qposadr[opening_joint])
        self.handle_q = int(model.jnt_qposadr[handle_joint])
        self.springs = [
            (int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j]), s.spring_stiffness,
             s.spring_rest)
            for j, s in ((opening_joint, task.opening), (handle_joint, task.handle))
            if s.spring_stiffness > 0
        ]  # fmt: skip
        self.latched = True

    def set_latch(self, model: mujoco.MjModel, latched: bool, opening: float = 0.0) -> None:
        """Engage the latch at ``opening`` (rad or m) or free it, in ``model``."""
        spec = self.task.opening
        upper = max(self.task.latch.play, opening) if latched else spec.upper
        model.jnt_range[self.opening_joint] = (spec.lower, upper)
        self.latched = latched

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData, latch: bool = True) -> bool:
        """The springs' forces for the coming step and the latch's rule (``latch=False``:
        springs only); whether the latch changed."""
        for adr_q, adr_v, stiffness, rest in self.springs:
            data.qfrc_applied[adr_v] = -stiffness * (data.qpos[adr_q] - rest)
        if not latch:
            return False
        handle, opening = data.qpos[self.handle_q], data.qpos[self.opening_q]
        spec = self.task.latch
        if self.latched:
            if handle >= spec.threshold:
                self.set_latch(model, False)
                return True
        elif handle < spec.threshold and opening < spec.relatch_below:
            self.set_latch(model, True, opening)
            return True
        return False


__all__ = ["MechanismRules"]
