"""The batched simulator: N worker processes x K worlds, one message per roll-out.

:class:`BatchedSimulator` splits the E roll-outs of a learning cycle into shares, one per worker.
A worker owns its share's worlds (any backend's, built inside the worker by the backend's
factory, ``spawn`` start method; PyBullet's by default) and runs whole roll-outs there with
:func:`torchdoor.rollout.episode.run_rollouts`; only the plan and the recorded signals cross the
process boundary (as numpy arrays). All randomness lives in the learner's plan and a world is
reset before each roll-out, so a roll-out does not depend on which world runs it: each call
deals the E roll-outs to the workers so that their predicted lengths (the same experiments'
lengths in the last call of the same kind, greedy or exploring) balance
(:func:`balanced_shares`), and the results come back in experiment order. With
``n_workers=0`` the worlds live in the calling process (no multiprocessing).

A worker exception reaches the caller as :class:`WorkerError` with the worker's traceback; a
worker that dies or stops answering within ``timeout`` seconds is restarted and its share of the
roll-out is run again (the roll-out is a pure function of the plan, so the rerun is identical).
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import logging
import multiprocessing as mp
import os
import time
import traceback
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

import numpy as np
import torch

from torchdoor.interface import RolloutPlan, RolloutResult
from torchdoor.rollout.episode import run_rollouts
from torchdoor.rollout.protocol import SimSetup, Worlds

log = logging.getLogger(__name__)


class WorkerError(RuntimeError):
    """A simulation worker failed; the message carries the worker's traceback."""


def _plan_to_numpy(plan: RolloutPlan) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in dataclasses.fields(plan):
        v = getattr(plan, f.name)
        out[f.name] = v.numpy() if isinstance(v, torch.Tensor) else v
    return out


def _plan_from_numpy(d: dict[str, Any]) -> RolloutPlan:
    return RolloutPlan(
        **{k: torch.from_numpy(v) if isinstance(v, np.ndarray) else v for k, v in d.items()}
    )


def _result_to_numpy(r: RolloutResult) -> dict[str, np.ndarray]:
    return {f.name: getattr(r, f.name).numpy() for f in dataclasses.fields(r)}


def _result_from_numpy(d: dict[str, np.ndarray]) -> RolloutResult:
    return RolloutResult(**{k: torch.from_numpy(v) for k, v in d.items()})


WorldsFactory = Callable[[SimSetup, int], Worlds]
"""``make(setup, K)``: K worlds of a backend (a module-level function: it is pickled into the
worker processes)."""


def pybullet_worlds(setup: SimSetup, n_worlds: int) -> Worlds:
    """K PyBullet worlds of ``setup`` (the default factory)."""
    from torchdoor.backends.pybullet.batch import WorldBatch
    from torchdoor.backends.pybullet.world import World

    return WorldBatch(
        [
            World(setup.task, setup.physics, dt=setup.rollout.dt, robot=setup.robot)
            for _ in range(n_worlds)
        ]
    )


class _LocalShare:
    """K worlds and their kinematics in the current process."""

    def __init__(self, setup: SimSetup, n_worlds: int, make: WorldsFactory) -> None:
        self.setup = setup
        self.worlds = make(setup, n_worlds)
        self.kin = setup.robot.kinematics()

    def run(self, plan: RolloutPlan) -> RolloutResult:
        """One roll-out per row of ``plan`` (at most K), on the first worlds."""
        if plan.n_worlds > self.worlds.n_worlds:
            raise ValueError(f"plan has {plan.n_worlds} worlds, this share {self.worlds.n_worlds}")
        s = self.setup
        worlds = self.worlds.first(plan.n_worlds)
        return run_rollouts(worlds, self.kin, plan, s.rollout, s.controller, s.policy)

    def close(self) -> None:
        self.worlds.close()


def _worker_main(conn: Connection, setup: SimSetup, n_worlds: int, make: WorldsFactory) -> None:
    """Worker process: build K worlds, then answer ``("run", plan)`` until ``("stop",)``."""
    torch.set_num_threads(1)
    try:
        share = _LocalShare(setup, n_worlds, make)
        conn.send(("ready", os.getpid()))
    except BaseException:
        conn.send(("error", traceback.format_exc()))
        return
    try:
        while True:
            msg = conn.recv()
            if msg[0] == "stop":
                break
            if msg[0] == "load":  # another task: new worlds, the same process
                try:
                    share.close()
                    share = _LocalShare(msg[1], n_worlds, make)
                    conn.send(("ready", os.getpid()))
                except Exception:
                    conn.send(("error", traceback.format_exc()))
                continue
            if msg[0] == "run":
                try:
                    result = share.run(_plan_from_numpy(msg[1]))
                    conn.send(("ok", _result_to_numpy(result)))
                except Exception:
                    conn.send(("error", traceback.format_exc()))
    except (EOFError, KeyboardInterrupt, BrokenPipeError):
        pass
    finally:
        share.close()


class _Worker:
    def __init__(
        self,
        ctx: Any,
        setup: SimSetup,
        n_worlds: int,
        worker_id: int,
        timeout: float,
        make: WorldsFactory,
    ) -> None:
        self.make = make
        self.setup, self.n_worlds, self.worker_id, self.timeout = (
            setup,
            n_worlds,
            worker_id,
            timeout,
        )
        self.ctx = ctx
        self.start()

    def start(self) -> None:
        parent, child = self.ctx.Pipe()
        self.conn = parent
        self.proc = self.ctx.Process(
            target=_worker_main,
            args=(child, self.setup, self.n_worlds, self.make),
            daemon=True,
            name=f"torchdoor-sim-{self.worker_id}",
        )
        self.proc.start()
        child.close()
        self.pending = True

    def wait_ready(self) -> None:
        # start-up (imports, URDF, IK) takes seconds whatever the roll-out timeout is
        kind, payload = self.receive(max(self.timeout, 120.0))
        if kind == "error":
            raise WorkerError(f"simulation worker {self.worker_id} failed to start:\n{payload}")
        self.pending = False

    def load(self, setup: SimSetup) -> None:
        """Send another setup; :meth:`wait_ready` reads the answer. A restart uses it too."""
        self.setup = setup
        self.conn.send(("load", setup))
        self.pending = True

    def send_plan(self, plan: RolloutPlan) -> None:
        self.conn.send(("run", _plan_to_numpy(plan)))

    def receive(self, timeout: float) -> tuple[str, Any]:
        """Next message, or raise ``TimeoutError`` / ``EOFError`` if the worker is gone or hung."""
        deadline = time.monotonic() + timeout
        while True:
            if self.conn.poll(0.2):
                try:
                    return self.conn.recv()
                except EOFError:
                    raise EOFError(
                        f"worker {self.worker_id} closed its connection "
                        f"(exit code {self.proc.exitcode})"
                    ) from None
            if not self.proc.is_alive():
                # drain a last message sent just before exiting
                if self.conn.poll(0):
                    return self.conn.recv()
                raise EOFError(f"worker {self.worker_id} died (exit code {self.proc.exitcode})")
            if time.monotonic() > deadline:
                raise TimeoutError(f"worker {self.worker_id} gave no answer within {timeout:.0f} s")

    def stop(self) -> None:
        with contextlib.suppress(Exception):
            self.conn.send(("stop",))
        self.proc.join(timeout=5)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(timeout=5)
        with contextlib.suppress(Exception):
            self.conn.close()

    def restart(self) -> None:
        with contextlib.suppress(Exception):
            self.proc.kill()
        self.proc.join(timeout=5)
        with contextlib.suppress(Exception):
            self.conn.close()
        self.start()
        self.wait_ready()


def balanced_shares(cost: np.ndarray, sizes: list[int]) -> list[np.ndarray]:
    """Deal items with predicted costs to bins of given capacities so that the bins' sums balance.

    Longest-first greedy (LPT) with capacities: items in order of decreasing cost (ties by
    index) each go to the bin with the smallest sum that still has room (ties by bin index).

    Args:
        cost: (N,) predicted cost of each item (here: a roll-out's length in samples).
        sizes: capacity of each bin, summing to at least N (here: worlds per worker).

    Returns:
        One ascending index array per bin (possibly empty).
    """
    cost = np.asarray(cost, dtype=float)
    if cost.ndim != 1 or len(cost) > sum(sizes):
        raise ValueError(f"{len(cost)} costs for bins of sizes {sizes}")
    load = np.zeros(len(sizes))
    bins: list[list[int]] = [[] for _ in sizes]
    for i in np.argsort(-cost, kind="stable"):
        room = [b for b in range(len(sizes)) if len(bins[b]) < sizes[b]]
        b = min(room, key=lambda j: (load[j], j))
        bins[b].append(int(i))
        load[b] += cost[i]
    return [np.sort(np.array(b, dtype=np.int64)) for b in bins]


class BatchedSimulator:
    """Run one roll-out per row of a plan (up to ``n_worlds``), across ``n_workers`` processes.

    Args:
        setup: task and configuration.
        n_worlds: E, the number of worlds (one per experiment).
        n_workers: processes; 0 runs every world in this process.
        timeout: seconds a worker may take for one roll-out before it counts as hung.
        max_restarts: restarts of dead or hung workers allowed per call before giving up.
        worlds: the backend's factory of K worlds (default PyBullet's, :func:`pybullet_worlds`).
    """

    def __init__(
        self,
        setup: SimSetup,
        n_worlds: int,
        n_workers: int = 0,
        timeout: float = 300.0,
        max_restarts: int = 3,
        worlds: WorldsFactory | None = None,
    ) -> None:
        if n_worlds < 1:
            raise ValueError(f"n_worlds must be >= 1, got {n_worlds}")
        self.make = worlds or pybullet_worlds
        self.setup = setup
        self.n_worlds = n_worlds
        self.n_workers = min(max(n_workers, 0), n_worlds)
        self.timeout = timeout
        self.max_restarts = max_restarts
        self.restarts = 0
        self._local: _LocalShare | None = None
        self._workers: list[_Worker] = []
        # lengths (E,) of the last call's roll-outs, greedy (True) and exploring (False)
        self._last_length: dict[bool, np.ndarray] = {}
        if self.n_workers == 0:
            self._local = _LocalShare(setup, n_worlds, self.make)
            self.sizes = [n_worlds]
        else:
            bounds = np.linspace(0, n_worlds, self.n_workers + 1).round().astype(int)
            self.sizes = [int(b - a) for a, b in itertools.pairwise(bounds)]
            ctx = mp.get_context("spawn")
            try:
                for i, size in enumerate(self.sizes):
                    self._workers.append(_Worker(ctx, setup, size, i, timeout, self.make))
                for w in self._workers:
                    w.wait_ready()
            except BaseException:
                self.close()
                raise

    def shares(self, greedy: bool) -> list[np.ndarray]:
        """The experiments (ascending indices) each worker runs in the next call of this kind.

        Contiguous blocks until a call of the same kind (greedy or exploring) has run; after
        that, :func:`balanced_shares` of that call's roll-out lengths, so that no worker idles
        while another still steps long roll-outs.
        """
        last = self._last_length.get(greedy)
        if last is None:
            bounds = np.cumsum([0, *self.sizes])
            return [np.arange(a, b) for a, b in itertools.pairwise(bounds)]
        return balanced_shares(last, self.sizes)

    def run(self, plan: RolloutPlan) -> RolloutResult:
        """One roll-out per row of ``plan``; returns the results in the plan's order.

        A plan for all E worlds is dealt by :meth:`shares`; a plan for fewer rows (a replay of
        some experiments only) is dealt evenly and leaves the length predictions alone.
        """
        n_rows = plan.n_worlds
        if not 1 <= n_rows <= self.n_worlds:
            raise ValueError(f"plan is for {n_rows} worlds, simulator has {self.n_worlds}")
        if self._local is not None:
            return self._local.run(plan)
        if not self._workers:
            raise RuntimeError("BatchedSimulator is closed")
        n = len(self._workers)
        full = n_rows == self.n_worlds
        shares = self.shares(plan.greedy) if full else balanced_shares(np.ones(n_rows), self.sizes)
        plans = [plan.select(torch.from_numpy(idx)) for idx in shares]
        busy = [i for i in range(n) if len(shares[i]) > 0]
        parts: list[RolloutResult | None] = [None] * n
        errors: list[str] = []
        unsent: set[int] = set()
        for i in busy:
            try:
                self._workers[i].send_plan(plans[i])
            except OSError:  # BrokenPipeError/ConnectionResetError: died since the last call
                unsent.add(i)
        restarts = 0
        for i in busy:
            w = self._workers[i]
            while parts[i] is None:
                try:
                    if i in unsent:
                        raise EOFError(f"worker {i} died before its plan could be sent")
                    kind, payload = w.receive(self.timeout)
                except (EOFError, TimeoutError, OSError) as exc:
                    restarts += 1
                    self.restarts += 1
                    if restarts > self.max_restarts:
                        # leave no worker with an unread reply behind
                        for j in busy:
                            if j >= i:
                                self._workers[j].restart()
                        raise WorkerError(
                            f"giving up after {restarts - 1} restarts: {exc}"
                        ) from exc
                    log.warning("%s; restarting it and running its roll-outs again", exc)
                    w.restart()
                    unsent.discard(i)
                    try:
                        w.send_plan(plans[i])
                    except OSError:
                        unsent.add(i)
                    continue
                if kind == "error":
                    errors.append(f"simulation worker {i} raised:\n{payload}")
                    break  # keep reading the other workers' replies: no stale message is left
                parts[i] = _result_from_numpy(payload)
        if errors:
            raise WorkerError("\n".join(errors))
        dealt = RolloutResult.concat([p for p in parts if p is not None])
        order = torch.from_numpy(np.argsort(np.concatenate(shares)))  # back to the plan's order
        result = dealt.select(order)
        if full:
            self._last_length[plan.greedy] = result.length.numpy().copy()
        return result

    def load(self, setup: SimSetup) -> None:
        """Switch to another task or configuration, keeping the worker processes.

        Each worker closes its worlds and builds ``n_worlds`` new ones from ``setup``: the
        same worlds a new simulator would build, without the seconds a process takes to start
        (imports). Roll-outs are a pure function of their plan and setup, so the results are
        those of a fresh simulator. The length predictions of :meth:`shares` start over. An
        equal setup changes nothing.
        """
        if setup == self.setup:
            return
        self._last_length = {}
        self.setup = setup
        if self._local is not None:
            self._local.close()
            self._local = _LocalShare(setup, self.n_worlds, self.make)
            return
        if not self._workers:
            raise RuntimeError("BatchedSimulator is closed")
        try:
            for w in self._workers:
                w.load(setup)
            for w in self._workers:
                w.wait_ready()
        except (EOFError, TimeoutError, OSError) as exc:
            # a worker that died on the way is started again with the new setup
            log.warning("%s; restarting the simulation workers", exc)
            for w in self._workers:
                w.restart()

    def worker_pids(self) -> list[int]:
        return [w.proc.pid for w in self._workers if w.proc.pid is not None]

    def close(self) -> None:
        """Stop the workers (no orphans) or close the local worlds. Idempotent."""
        for w in self._workers:
            w.stop()
        self._workers = []
        if self._local is not None:
            self._local.close()
            self._local = None

    def __enter__(self) -> BatchedSimulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class SharedSimulator:
    """One :class:`BatchedSimulator` for runs made one after another (a sweep, a protocol over
    tasks and seeds): its workers start at the first run and are switched to each next one's
    setup (:meth:`BatchedSimulator.load`), so only a change of the number of worlds starts new
    processes. Close it (or use it as a context manager) when the runs are done."""

    def __init__(self, n_workers: int, worlds: WorldsFactory | None = None) -> None:
        self.n_workers = n_workers
        self.make = worlds
        self.sim: BatchedSimulator | None = None

    def get(self, setup: SimSetup, n_worlds: int) -> BatchedSimulator:
        """A simulator of ``n_worlds`` worlds: the open one, or a new one built for ``setup``
        (the caller loads ``setup`` into an open one: :meth:`BatchedSimulator.load`)."""
        if self.sim is None or self.sim.n_worlds != n_worlds:
            self.close()
            self.sim = BatchedSimulator(setup, n_worlds, n_workers=self.n_workers, worlds=self.make)
        return self.sim

    def close(self) -> None:
        if self.sim is not None:
            self.sim.close()
            self.sim = None

    def __enter__(self) -> SharedSimulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
