"""The named layouts PyBullet's worlds exchange, defined once: Python reads them only by name.

* :class:`Command` — the step plugin's commands (``enum Command`` in ``plugin/torchdoor_step.cpp``);
* :data:`MAILBOX` — the plugin's mailbox (``BOX_LAYOUT`` there): the law Python writes, the state
  at the start of the latest tick, and what the READ command writes (:data:`READ`);
* :data:`AFTER_STEP` — one world's state row after an outer step
  (:meth:`torchdoor.backends.pybullet.world.World.after_step`), on either inner-loop path.

A field's size is ``a + b n + c n^2`` for an arm of n joints. ``tests/test_stepplugin.py`` checks
that the compiled plugin agrees with every entry (it answers offsets and sizes by name).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class Command(IntEnum):
    """The step plugin's commands (first integer argument of ``executePluginCommand``)."""

    ARM = 1
    MECHANISM = 2
    LAW = 3
    LATCH = 4
    QUERY = 5
    OFF = 6
    LIMITS = 7
    BOX = 8
    READ = 9


@dataclass(frozen=True)
class Layout:
    """Named fields laid out one after another in a flat float64 array.

    Attributes:
        fields: ``(name, (a, b, c))`` in order; a field of an n-joint arm has ``a + b n + c n^2``
            values.
    """

    fields: tuple[tuple[str, tuple[int, int, int]], ...]

    def size(self, name: str, n: int) -> int:
        a, b, c = dict(self.fields)[name]
        return a + b * n + c * n * n

    def offset(self, name: str, n: int) -> int:
        at = 0
        for field, _ in self.fields:
            if field == name:
                return at
            at += self.size(field, n)
        raise KeyError(f"no field {name!r} in {self.names}")

    def slice(self, name: str, n: int) -> slice:
        """Where ``name`` lies in the array of an n-joint arm."""
        at = self.offset(name, n)
        return slice(at, at + self.size(name, n))

    def slices(self, n: int) -> dict[str, slice]:
        return {name: self.slice(name, n) for name in self.names}

    def length(self, n: int) -> int:
        return sum(self.size(name, n) for name in self.names)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.fields)


ONE, THREE, N = (1, 0, 0), (3, 0, 0), (0, 1, 0)

READ = Layout(
    (
        ("opening", ONE),  # the mechanism's opening joint position, rad or m
        ("handle", ONE),  # its handle joint position
        ("tool", THREE),  # the tool link's frame origin, world frame, m
        ("grip_origin", THREE),  # the grip link's frame origin, world frame, m
        ("grip_quat", (4, 0, 0)),  # its orientation, xyzw
        ("q", N),  # the arm's joint positions, rad
        ("qd", N),  # joint speeds, rad/s
        ("reaction", (6, 0, 0)),  # the grasp constraint's reaction [F; M], N and N m
        ("latched", ONE),  # 1.0 while the latch holds
    )
)
"""What the plugin's READ command writes after a step (the values PyBullet's own
``getJointStates``, ``getLinkState(computeForwardKinematics=True)`` and ``getConstraintState``
return)."""

MAILBOX = Layout(
    (
        ("bias", N),  # the law's bias (n,) N m: Python writes, LAW copies
        ("gain", (0, 0, 2)),  # its gain (n, 2n), row-major
        ("pre_q", N),  # q at the start of the latest tick the law acted in, rad
        ("pre_qd", N),  # qdot there, rad/s
        *READ.fields,
    )
)
"""The mailbox: a numpy array of doubles Python owns and hands the plugin once (BOX)."""

AFTER_STEP = Layout(
    (
        ("opening", ONE),
        ("handle", ONE),
        ("tool", THREE),  # the tool point, world frame, m
        ("grip", THREE),  # the grip point, world frame, m
        ("q", N),
        ("qd", N),
        ("grip_wrench", (6, 0, 0)),  # what the arm exerts on the mechanism, base frame
        ("latched", ONE),
    )
)
"""One world's state after an outer step (:meth:`World.after_step`)."""

__all__ = ["AFTER_STEP", "MAILBOX", "READ", "Command", "Layout"]
