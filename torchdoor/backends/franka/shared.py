"""The shared memory between the learner's process and the arm's 1 kHz control process.

One block of float64 fields (:func:`fields`) in a
:class:`multiprocessing.shared_memory.SharedMemory`:

* **the law** the outer step hands over (``bias`` (n,) N m, ``gain`` (n, 2n), the speed guard's
  ``onset`` (n,) rad/s and ``guard_damping`` (n,) N m s/rad, ``guard_on``, and its
  ``deadline``: the robot time (s) after which the callback holds the arm, so a learner that
  stops handing over laws — it hangs, it died, a roll-out ended — leaves no push acting),
  behind a sequence lock (``law_seq``, odd while it is written): the control callback copies
  it only when the count is even and unchanged across its copy, else keeps the law it had, so
  it never waits for the writer (x86-64's store order; a weakly ordered CPU would need
  barriers);
* **the state** the callback writes at every tick (``ticks``, the robot's ``robot_time`` (s),
  ``q``, ``dq``, ``tau`` (the torque commanded, gravity excluded), ``ee`` (3,) libfranka's
  end-effector point (``O_T_EE``: the frame set in Desk, the hand's TCP by default) in the
  base frame, ``f_ext`` (6,) libfranka's external wrench estimate), behind
  ``state_seq``;
* **safety**: ``fault`` (a ``FAULT_*`` code the callback raised, 0 none), ``fault_joint``,
  ``hold`` (1: the callback damps the arm to rest, whatever the law says), ``relaxed`` (1: the
  joint-limit and workspace tests are off, while a reset brings a breaching arm back), the
  workspace box
  ``ws_low``, ``ws_high`` (3,) m, base frame (set once the grasp is known; unbounded before);
* **timing**: the callback's own duration per tick in a ring of :data:`RING` entries
  (``durations`` (µs), ``ring_pos``), the longest wall gap between ticks (``gap_max`` s), the
  gaps over 2 ms (``gaps_over``) and the ticks whose callback ran past the budget (``late``).
"""

from __future__ import annotations

from multiprocessing import shared_memory

import numpy as np

RING = 1 << 16
"""Callback durations kept (the last 65 s at 1 kHz)."""


def fields(n: int) -> dict[str, tuple[int, ...]]:
    """Field name -> shape of the block of an arm of ``n`` joints."""
    return {
        "law_seq": (1,),
        "bias": (n,),
        "gain": (n, 2 * n),
        "onset": (n,),
        "guard_damping": (n,),
        "guard_on": (1,),
        "deadline": (1,),
        "state_seq": (1,),
        "ticks": (1,),
        "robot_time": (1,),
        "q": (n,),
        "dq": (n,),
        "tau": (n,),
        "ee": (3,),
        "f_ext": (6,),
        "fault": (1,),
        "fault_joint": (1,),
        "hold": (1,),
        "relaxed": (1,),
        "ws_low": (3,),
        "ws_high": (3,),
        "durations": (RING,),
        "ring_pos": (1,),
        "gap_max": (1,),
        "gaps_over": (1,),
        "late": (1,),
    }


class SharedBlock:
    """The block of an arm of ``n`` joints: created (``name=None``) or attached by name.

    Each field is a numpy view (``block.q``, ``block.gain``...). The creator unlinks it on
    :meth:`close`.
    """

    def __init__(self, n: int, name: str | None = None) -> None:
        layout = fields(n)
        size = sum(int(np.prod(s)) for s in layout.values()) * 8
        self.n = n
        self.owner = name is None
        self.shm = shared_memory.SharedMemory(name=name, create=self.owner, size=size)
        self.name = self.shm.name
        buf = np.ndarray((size // 8,), dtype=np.float64, buffer=self.shm.buf)
        if self.owner:
            buf[:] = 0.0
        self._views: dict[str, np.ndarray] = {}
        at = 0
        for key, shape in layout.items():
            count = int(np.prod(shape))
            self._views[key] = buf[at : at + count].reshape(shape)
            at += count
        if self.owner:
            self._views["ws_low"][:], self._views["ws_high"][:] = -np.inf, np.inf

    def __getattr__(self, key: str) -> np.ndarray:
        views = self.__dict__.get("_views")
        if views is not None and key in views:
            return views[key]
        raise AttributeError(key)

    # ------------------------------------------------------------------ the law (writer)
    def write_law(
        self,
        bias: np.ndarray,
        gain: np.ndarray,
        guard: tuple[np.ndarray, np.ndarray] | None,
        deadline: float = np.inf,
    ) -> None:
        """Hand a new affine law to the callback (the sequence lock around it), valid until the
        robot time ``deadline`` (s)."""
        seq = self._views["law_seq"]
        seq[0] += 1  # odd: being written
        self._views["deadline"][0] = deadline
        self._views["bias"][:] = bias
        self._views["gain"][:] = gain
        if guard is None:
            self._views["guard_on"][0] = 0.0
        else:
            self._views["onset"][:] = guard[0]
            self._views["guard_damping"][:] = guard[1]
            self._views["guard_on"][0] = 1.0
        seq[0] += 1  # even: complete

    # ------------------------------------------------------------------ the state (reader)
    def read_state(self) -> dict[str, np.ndarray]:
        """A consistent copy of the last tick's state (``ticks``, ``robot_time``, ``q``,
        ``dq``, ``tau``, ``ee``, ``f_ext``, ``fault``, ``fault_joint``)."""
        keys = ("ticks", "robot_time", "q", "dq", "tau", "ee", "f_ext", "fault", "fault_joint")
        seq = self._views["state_seq"]
        for _ in range(100_000):  # a writer holds it for microseconds
            s1 = seq[0]
            out = {k: self._views[k].copy() for k in keys}
            if s1 % 2 == 0 and seq[0] == s1:
                return out
        raise RuntimeError("the arm's state stayed locked: its control callback died mid-write")

    def callback_durations(self) -> np.ndarray:
        """The callback durations kept (µs), oldest first."""
        pos = int(self._views["ring_pos"][0])
        ring = self._views["durations"]
        if pos <= RING:
            return ring[:pos].copy()
        i = pos % RING
        return np.concatenate([ring[i:], ring[:i]])

    def close(self) -> None:
        self._views = {}
        self.shm.close()
        if self.owner:
            self.shm.unlink()


__all__ = ["RING", "SharedBlock", "fields"]
