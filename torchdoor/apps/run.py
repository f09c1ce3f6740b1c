"""A learning run: settings, the learner, a backend's simulator and logging, wired together.

:func:`run` learns a task in E experiments on a backend (``pybullet`` by default,
:func:`torchdoor.backends.get`) and writes the run folder: ``summary.json``, ``policy.pt``,
``config.yaml``, ``task.yaml``, ``robot.yaml``, TensorBoard events, the paper's Fig. 2 and Fig. 4
as PNG, and ``checkpoint.pt`` after every roll-out (atomically), so that an interrupted run
continues with ``resume=True`` and ends with the same summary. The command line is
:mod:`torchdoor.apps.learn`.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
import yaml

from torchdoor.backends import get as get_backend
from torchdoor.config import ConfigError, to_dict
from torchdoor.effort import FIGURES, UNITS
from torchdoor.robots import RobotSpec, load_robot
from torchdoor.rollout.protocol import SimSetup
from torchdoor.stats import miss_kind
from torchdoor.storage import (
    POLICY_FORMAT,
    atomic_save,
    atomic_write_text,
    load_tensors,
    provenance,
)
from torchdoor.tasks.schema import TaskSpec
from torchdoor.training.algorithm import CycleRecord, Learner
from torchdoor.training.settings import DEFAULT_CONFIG, Config, load_config

log = logging.getLogger("torchdoor")


@dataclass
class RunResult:
    """What :func:`run` returns: the summary (as written to summary.json) and the learner."""

    summary: dict[str, Any]
    learner: Learner
    logdir: Path


def summarize(
    learner: Learner,
    task: TaskSpec,
    seed: int,
    wall_time: float,
    n_workers: int,
    robot: RobotSpec | None = None,
) -> dict[str, Any]:
    """The run's summary: success rate, roll-outs to learn per experiment, timings."""
    rtl = learner.rollouts_to_learn()
    learned = [r for r in rtl if r is not None]
    t = torch.tensor(learned, dtype=torch.float64) if learned else torch.zeros(0)
    greedy_idx, greedy = learner.greedy_success_matrix()
    effort = final_greedy_effort(learner)
    explore = (
        torch.stack([h.success for h in learner.history])
        if learner.history
        else torch.zeros(0, learner.E, dtype=torch.bool)
    )
    return {
        "format": "torchdoor.summary/1",
        **provenance(),
        "task": task.name,
        "robot": (robot or load_robot()).name,
        "experiments": learner.E,
        "rollouts": learner.rollout_index,
        "seed": seed,
        "workers": n_workers,
        "success_rate": len(learned) / learner.E,
        "rollouts_to_learn": rtl,
        "mean_rollouts_to_learn": float(t.mean()) if learned else None,
        "std_rollouts_to_learn": float(t.std(unbiased=False)) if learned else None,
        "greedy_evaluated_after": greedy_idx,
        "greedy_success_rate": [float(v) for v in greedy.float().mean(1)] if greedy_idx else [],
        "final_greedy_success": [bool(v) for v in greedy[-1]] if greedy_idx else [],
        "outcomes": [
            miss_kind(r, greedy[:, e].tolist(), explore[:, e].tolist()) for e, r in enumerate(rtl)
        ],
        "exploration_faults": int(sum(int((h.fault != 0).sum()) for h in learner.history)),
        # Fig. 2's data: terminal cost (22) of every exploration roll-out (R lists of E) and of
        # every greedy evaluation (one list of E per entry of greedy_evaluated_after)
        "terminal_cost": [[round(float(c), 4) for c in h.terminal_cost] for h in learner.history],
        "greedy_terminal_cost": [
            [round(float(c), 4) for c in h.greedy["terminal_cost"]]
            for h in learner.history
            if h.greedy is not None
        ],
        # how hard the learned policies push: the final greedy roll-out of each experiment
        "peak_force": effort.get("peak_force", []),
        "rms_force": effort.get("rms_force", []),
        "final_greedy_effort": effort,
        "effort_units": {**UNITS, "time_to_open": "s"},
        "wall_time_s": round(wall_time, 3),
        **_library_fields(learner),
    }


def _library_fields(learner: Learner) -> dict[str, Any]:
    """``library``: the entries tried, in order; ``library_entry``: per experiment, the entry
    whose roll-out first opened the mechanism (its working policy came from it), or None
    (learned by exploration). Nothing where the run had no library."""
    if learner.prior is None:
        return {}
    tries = min(learner.cfg.learner.library_tries, len(learner.prior_names))
    return {
        "library": {
            "path": learner.cfg.learner.library,
            "entries": len(learner.prior_names),
            "tried": learner.prior_names[:tries],
        },
        "library_entry": [
            learner.prior_names[k] if k >= 0 else None for k in learner.library_source.tolist()
        ],
    }


def final_greedy_effort(learner: Learner) -> dict[str, list[float]]:
    """The wrench figures (:mod:`torchdoor.effort`) of each experiment's last greedy roll-out
    and its time to open (s; the episode's length where it did not): name -> E values (N,
    N m, N/s, s), or {} before any greedy evaluation."""
    last = next((h.greedy for h in reversed(learner.history) if h.greedy is not None), None)
    if last is None or "peak_force" not in last:
        return {}
    names = [*FIGURES, "commanded_peak_force", "time_to_open"]
    return {name: [round(float(v), 4) for v in last[name]] for name in names if name in last}


def save_policy(
    learner: Learner, task: TaskSpec, config: Config, path: Path, robot: RobotSpec | None = None
) -> None:
    """``policy.pt``: the policy of every experiment (weights and the phase tables of (22) it
    is replayed with, :meth:`Learner.policy_plan`) plus the sampler, task, robot and
    configuration."""
    plan = learner.policy_plan()
    atomic_save(
        {
            "format": POLICY_FORMAT,
            **provenance(),
            "weights": plan.weights,  # (E, D, M)
            "phase_tables": {
                "nu_table": plan.nu_table,  # (E, L, T) m
                "s_table": plan.s_table,  # (E, L, T)
                "terminal_cost": plan.terminal_cost,  # (E, L)
                "valid": plan.valid,  # (E, L) bool
                # (E,) bool: the phase follows the tables in time (``learner.elite_clock``)
                "clock": torch.zeros(plan.n_worlds, dtype=torch.bool)
                if plan.clock is None
                else plan.clock,
            },
            "task": to_dict(task),
            "robot": to_dict(robot or load_robot()),
            "config": to_dict(config),
            "sampler": learner.sampler.state_dict(),
            "rollouts_to_learn": learner.rollouts_to_learn(),
        },
        path,
    )


def _writable_folder(path: Path) -> None:
    """Create ``path`` (with parents) and check that files can be written in it; a
    :class:`ConfigError` naming it otherwise (exit 2 from the CLI, before any work is done)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".torchdoor-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(
            f"cannot write the run folder here ({exc.strerror or type(exc).__name__})",
            source=path,
        ) from None


LOCK_FILE = ".torchdoor.lock"
"""The file in a run folder that names the process writing it (``pid host``)."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process: alive
        return True
    return True


@contextlib.contextmanager
def hold_run_folder(path: Path) -> Iterator[None]:
    """Hold the run folder ``path`` for this process while the block runs: ``LOCK_FILE`` with
    this process's pid and host, removed at the end. A folder another live process holds is
    refused (:class:`ConfigError` naming it: two writers would mix their checkpoints and
    events); the lock of a process that is gone is taken over, said once on stderr. A lock from
    another host cannot be checked and is refused, with the file to remove if that run is
    gone."""
    lock = path / LOCK_FILE
    me = f"{os.getpid()} {socket.gethostname()}"
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                pid_text, _, host = lock.read_text().strip().partition(" ")
                pid = int(pid_text)
            except (OSError, ValueError):
                pid, host = -1, ""
            if host and host != socket.gethostname():
                raise ConfigError(
                    f"is held by process {pid} on {host}: wait for that run, or remove "
                    f"{lock} if it is gone",
                    source=path,
                ) from None
            if pid > 0 and pid != os.getpid() and _alive(pid):
                raise ConfigError(
                    f"is held by process {pid}, a run still writing it: wait for it to end, "
                    "or choose another --logdir",
                    source=path,
                ) from None
            print(f"{path}: taking over the lock of process {pid}, which is gone", file=sys.stderr)
            with contextlib.suppress(FileNotFoundError):
                lock.unlink()
            continue
        with os.fdopen(fd, "w") as f:
            f.write(me + "\n")
        break
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            if lock.read_text().strip() == me:
                lock.unlink()


class _InterruptedError(Exception):
    pass


@contextlib.contextmanager
def _sigterm_raises() -> Iterator[None]:
    """SIGTERM raises :class:`_InterruptedError` inside the block, so that it checkpoints like
    Ctrl-C. Only the main thread may install handlers: a run inside a Ray Tune trial or another
    threaded host runs without, and its host stops it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_signal(signum: int, frame: Any) -> None:
        raise _InterruptedError(signal.Signals(signum).name)

    old = signal.signal(signal.SIGTERM, on_signal)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


class _Checkpoint:
    """``checkpoint.pt``: the learner's state at a cycle boundary and the wall time so far.

    It only ever holds a cycle boundary: an interrupt inside a cycle (after its noise was drawn,
    or after its update but before its greedy evaluation) leaves the last one in place, so that
    a resumed run repeats the cut cycle exactly.
    """

    def __init__(self, path: Path, learner: Learner, elapsed_before: float) -> None:
        self.path, self.learner = path, learner
        self.elapsed_before = elapsed_before
        self.t0 = time.monotonic()
        self.saved_at = learner.rollout_index

    def elapsed(self) -> float:
        """Wall time of the run (s), including the time before a resume."""
        return self.elapsed_before + time.monotonic() - self.t0

    def save(self) -> None:
        self.saved_at = self.learner.rollout_index
        atomic_save(
            {"learner": self.learner.state_dict(), "wall_time_s": self.elapsed()}, self.path
        )


def _start_learner(
    task: TaskSpec, config: Config, experiments: int, seed: int, ckpt_path: Path, resume: bool
) -> tuple[Learner, float]:
    """A fresh learner, or the one saved in ``ckpt_path`` (``resume``); and its wall time so far."""
    dims = 6 if task.learn_torques else 3
    prior, names = None, []
    if config.learner.library != "none":
        from torchdoor.training.library import Library, prior_weights

        library = Library.load(config.learner.library)
        prior, names = prior_weights(
            library, task, dims, config.policy.n_kernels, config.learner.library_order
        )
    learner = Learner(config, task.target, experiments, n_dims=dims, seed=seed, prior=prior)
    learner.prior_names = names
    if prior is not None:  # how many of this library's own mechanisms each entry opened
        own = {e.task for e in library.entries}
        opened = {e.name: len(set(e.opens or {}) & own) for e in library.entries}
        learner.prior_scores = torch.tensor([float(opened[n]) for n in names])
    if not resume:
        return learner, 0.0
    if not ckpt_path.is_file():
        raise ConfigError("no checkpoint.pt to resume from", source=ckpt_path.parent)
    ckpt = load_tensors(ckpt_path)
    learner.load_state_dict(ckpt["learner"])
    log.info("resuming %s at roll-out %d", ckpt_path.parent, learner.rollout_index)
    return learner, float(ckpt.get("wall_time_s", 0.0))


def _write_run_files(
    logdir: Path,
    task: TaskSpec,
    config: Config,
    experiments: int,
    workers: int,
    seed: int,
    robot: RobotSpec,
    backend: str,
    backend_options: dict[str, Any] | None = None,
) -> None:
    """``config.yaml`` (usable as ``--config``), ``task.yaml`` and ``robot.yaml`` of the run."""
    run_config: dict[str, Any] = {
        "task": str(task.name),
        "robot": robot.name,
        "backend": backend,
        "experiments": experiments,
        "workers": workers,
        "seed": seed,
        "config": to_dict(config),
    }
    if backend_options:  # a real arm's address and grasp file, for --resume
        run_config["backend_options"] = {k: str(v) for k, v in backend_options.items()}
    (logdir / "config.yaml").write_text(yaml.safe_dump(run_config, sort_keys=False))
    (logdir / "task.yaml").write_text(yaml.safe_dump(to_dict(task), sort_keys=False))
    (logdir / "robot.yaml").write_text(yaml.safe_dump(to_dict(robot), sort_keys=False))


def _cycle_callbacks(
    learner: Learner, task: TaskSpec, config: Config, writer: Any, per_experiment: Any, bar: Any
) -> list[Callable[[CycleRecord], None]]:
    """What happens after each learning cycle: TensorBoard scalars (and figures every
    ``monitor.FIGURE_EVERY`` roll-outs), fault warnings, and the progress bar."""
    from torchdoor.apps import monitor

    def log_cycle(rec: CycleRecord) -> None:
        if writer is not None:
            monitor.log_cycle(writer, rec, per_experiment)
            if (rec.index + 1) % monitor.FIGURE_EVERY == 0:  # figures while it learns
                monitor.log_figures(
                    writer, learner, config.rollout.episode_length, task.name, rec.index + 1
                )
        for msg in monitor.fault_messages(rec):
            log.warning(msg)

    def show(rec: CycleRecord) -> None:
        if bar is not None:
            g = rec.greedy
            bar.set_postfix(
                greedy=f"{g['success'].float().mean():.2f}" if g is not None else "-",
                cost=f"{rec.terminal_cost.mean():.1f}",
            )
            bar.update(1)

    return [log_cycle, show]


def _write_results(
    logdir: Path,
    learner: Learner,
    task: TaskSpec,
    config: Config,
    summary: dict[str, Any],
    writer: Any,
    robot: RobotSpec,
    figures: bool = True,
) -> None:
    """``summary.json``, ``policy.pt``, the paper's Fig. 2 and Fig. 4 (with ``figures``), and
    the hparams entry."""
    from torchdoor.apps import monitor

    atomic_write_text(json.dumps(summary, indent=2) + "\n", logdir / "summary.json")
    save_policy(learner, task, config, logdir / "policy.pt", robot)
    if learner.history and figures:
        monitor.save_figure(
            monitor.cost_figure(learner.history, f"{task.name}: terminal cost"),
            logdir / "fig2_terminal_cost.png",
            writer,
            monitor.FIG2_TAG,
            learner.rollout_index,
        )
        monitor.save_figure(
            monitor.force_figure(
                learner.weights,
                learner.basis,
                config.rollout.episode_length,
                f"{task.name}: learned forces",
            ),
            logdir / "fig4_force_profiles.png",
            writer,
            monitor.FIG4_TAG,
            learner.rollout_index,
        )
    if writer is not None:
        # the run's identity first: TensorBoard's HParams tab shows the first columns ticked
        flat = {
            "task": task.name,
            "robot": robot.name,
            "seed": summary["seed"],
            "experiments": summary["experiments"],
        }
        flat.update(hparams_of(config))
        metrics = {"hparam/success_rate": summary["success_rate"]}
        if summary["mean_rollouts_to_learn"] is not None:
            metrics["hparam/mean_rollouts_to_learn"] = summary["mean_rollouts_to_learn"]
        monitor.log_hparams(writer, flat, metrics, learner.rollout_index)
        if "library_entry" in summary:  # which entry each experiment's working policy is from
            rows = [f"| e{e:02d} | {name or 'none (explored)'} |"
                    for e, name in enumerate(summary["library_entry"])]  # fmt: skip
            tried = ", ".join(summary["library"]["tried"]) or "none"
            writer.add_text(
                "library",
                f"library {summary['library']['path']}, tried: {tried}\n\n"
                "| experiment | first opened by |\n|---|---|\n" + "\n".join(rows),
                learner.rollout_index,
            )


def run(
    task: TaskSpec,
    config: Config,
    experiments: int,
    workers: int,
    seed: int,
    logdir: Path,
    resume: bool = False,
    progress: bool = True,
    tensorboard: bool = True,
    simulator: Any = None,
    robot: RobotSpec | None = None,
    backend: str = "pybullet",
    backend_options: dict[str, Any] | None = None,
    figures: bool = True,
) -> RunResult:
    """Learn ``task`` in ``experiments`` independent experiments; write logs to ``logdir``.

    ``robot``: the arm (a robot file, :func:`torchdoor.robots.load_robot`; default the LWR4).
    ``backend``: the engine the worlds run in (:func:`torchdoor.backends.get`), built with
    ``backend_options`` (a real arm's ``host`` and ``grasp``; the run folder is added as
    ``folder`` for the franka backend, which keeps the grasp there). ``figures=False`` leaves
    out Fig. 2 and Fig. 4 (a benchmark that discards the folder need not draw them).

    Interrupted (Ctrl-C or SIGTERM), it keeps the last cycle boundary in ``checkpoint.pt`` and
    raises :class:`KeyboardInterrupt` telling how to continue (``resume=True``).

    ``simulator``: a shared simulator (:class:`torchdoor.backends.workers.SharedSimulator`)
    whose workers this run uses (switched to this
    task with :meth:`BatchedSimulator.load` and left open; the results are those of a fresh
    simulator), so a series of runs starts its processes once; its ``n_workers`` replaces
    ``workers``. ``None`` starts ``workers`` processes for this run and stops them at its end.
    """
    if simulator is not None:
        workers = simulator.n_workers
    robot = robot or load_robot()
    options = dict(backend_options or {})
    extra = {"folder": logdir} if backend == "franka" else {}
    engine = get_backend(backend, **options, **extra)  # an unknown name fails before any file
    _writable_folder(logdir)
    with hold_run_folder(logdir):
        return _run_held(task, config, experiments, workers, seed, logdir, resume, progress,
                         tensorboard, simulator, robot, engine, backend, options,
                         figures=figures)  # fmt: skip


def _run_held(
    task: TaskSpec,
    config: Config,
    experiments: int,
    workers: int,
    seed: int,
    logdir: Path,
    resume: bool,
    progress: bool,
    tensorboard: bool,
    simulator: Any,
    robot: RobotSpec,
    engine: Any,
    backend: str,
    backend_options: dict[str, Any],
    figures: bool = True,
) -> RunResult:
    """:func:`run` in a run folder this process holds."""
    learner, elapsed_before = _start_learner(
        task, config, experiments, seed, logdir / "checkpoint.pt", resume
    )
    _write_run_files(logdir, task, config, experiments, workers, seed, robot, backend,
                     backend_options)  # fmt: skip
    writer = per_experiment = None
    if tensorboard:
        from torch.utils.tensorboard import SummaryWriter

        from torchdoor.apps import monitor

        purge = learner.rollout_index + 1 if resume else None
        writer = SummaryWriter(str(logdir), purge_step=purge)
        per_experiment = monitor.ExperimentWriters(logdir, experiments, purge)
        monitor.log_layout(writer)
    setup = SimSetup(task, config.physics, config.rollout, config.controller, config.policy, robot)
    engine.check_reach(setup)  # an unreachable handle fails here, in one clear line
    total = config.learner.rollouts
    ckpt = _Checkpoint(logdir / "checkpoint.pt", learner, elapsed_before)
    interrupted: str | None = None
    bar = None
    if simulator is None:
        sim = engine.simulator(setup, experiments, workers)
    else:
        sim = simulator.get(setup, experiments)
        sim.load(setup)  # nothing to do where get() has just built it for this setup
    ckpt.save()
    try:
        with _sigterm_raises():
            if progress:
                from tqdm import tqdm

                bar = tqdm(
                    total=total, initial=learner.rollout_index, desc=task.name, unit="roll-out"
                )
            log_cycle, show = _cycle_callbacks(learner, task, config, writer, per_experiment, bar)
            learner.learn(sim, total, on_cycle=[log_cycle, lambda _: ckpt.save(), show])
    except (KeyboardInterrupt, _InterruptedError) as exc:
        interrupted = str(exc) or "SIGINT"
    finally:
        if bar is not None:
            bar.close()
        if simulator is None:
            sim.close()
        if per_experiment is not None:
            per_experiment.close()
    if interrupted is not None:
        if writer is not None:
            writer.close()
        raise KeyboardInterrupt(
            f"interrupted ({interrupted}); checkpoint of {ckpt.saved_at} complete roll-outs "
            f"saved. Continue with: python -m torchdoor.learn --resume {logdir}"
        )
    summary = summarize(learner, task, seed, ckpt.elapsed(), workers, robot)
    _write_results(logdir, learner, task, config, summary, writer, robot, figures)
    if writer is not None:
        writer.close()
    return RunResult(summary=summary, learner=learner, logdir=logdir)


HEADLINE_SETTINGS = ("learner.rollouts", "learner.sigma2", "controller.kp", "controller.v_d")
"""Settings the HParams tab shows for every run, whether or not they differ from learn.yaml."""


def _flatten(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def hparams_of(config: Config) -> dict[str, Any]:
    """The settings a run's HParams entry shows: those that differ from the shipped learn.yaml,
    and the headline ones (:data:`HEADLINE_SETTINGS`), with their own types."""
    ours, shipped = _flatten(to_dict(config)), _flatten(to_dict(load_config(DEFAULT_CONFIG)))
    return {k: v for k, v in ours.items() if k in HEADLINE_SETTINGS or v != shipped.get(k)}
