"""Trials: one learning run of a task at a seed with one point of a settings grid, run here or as
Ray tasks, and their tables — the machinery ``torchdoor.apps.sweep``, ``torchdoor.apps.report`` and
``torchdoor.apps.search`` share (a trial's folder is a normal run folder of
``torchdoor.apps.learn``).

* :class:`Trial`, :func:`plan_trials` (every task x grid point x seed, checked to load at once),
  :func:`run_trial` (one trial into ``out/trials/<id>``; a folder a killed attempt left is
  continued from its checkpoint);
* :func:`execute` (the unfinished trials, in this process or on Ray: a local instance of its own,
  or the cluster at ``address``), :func:`ray_session`;
* :func:`write_csv`, :func:`aggregate` (the results tables).
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import itertools
import json
import os
import statistics
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from torchdoor.config import ConfigError
from torchdoor.robots import DEFAULT_ROBOT
from torchdoor.stats import markdown_table, mean_interval, wilson

RESULT_FIELDS = [
    "robot",
    "success_rate",
    "learned",
    "experiments",
    "mean_rollouts_to_learn",
    "wall_time_s",
    "node",
    "node_id",
    "status",
    "error",
]


@dataclass(frozen=True)
class Trial:
    """One learning run of the sweep: a task at a seed with one point of the grid."""

    task: str  # built-in name or YAML path, as given
    task_name: str
    seed: int
    grid: tuple[tuple[str, str], ...]  # (key, value) of every grid key, in --grid order
    fixed: tuple[str, ...] = ()  # --set overrides shared by every trial
    experiments: int = 20
    rollouts: int = 20
    config: str = ""  # learner settings YAML ("" = the shipped learn.yaml)
    robot: str = ""  # robot name or YAML path ("" = the default arm, the LWR4)
    robot_digest: str = ""  # sha1 of the robot file's text (a path), so an edit is a new trial
    settings_digest: str = ""  # settings_digest of load_config() ("": computed when asked)
    backend: str = ""  # the engine ("" = the default, PyBullet)

    @property
    def overrides(self) -> list[str]:
        return [*self.fixed, *(f"{k}={v}" for k, v in self.grid)]

    @property
    def trial_id(self) -> str:
        """``<task>[-<robot>]-s<seed>-<hash>``: the hash names the task file, the robot, the
        learner settings the trial resolves to (the settings file with its overrides and grid
        point: :func:`settings_digest`, so an edit of the shipped ``learn.yaml`` is a new trial
        and an override that restates a default is not) and the protocol (experiments x
        roll-outs). The default arm and the default backend (PyBullet) add nothing to the name;
        another backend adds its name (``door-mujoco-s0-...``)."""
        settings = self.settings_digest or settings_digest(self.load_config())
        fields: list = [self.task, settings, self.experiments, self.rollouts]
        if self.robot:
            fields += [self.robot, self.robot_digest]
        if self.backend:
            fields += ["backend", self.backend]
        key = json.dumps(fields, sort_keys=True)
        arm = f"-{Path(self.robot).stem}" if self.robot else ""
        arm += f"-{self.backend}" if self.backend else ""
        return f"{self.task_name}{arm}-s{self.seed}-{hashlib.sha1(key.encode()).hexdigest()[:8]}"

    def load_robot(self):  # -> torchdoor.robots.RobotSpec
        from torchdoor.robots import load_robot

        return load_robot(self.robot or None)

    def load_config(self):  # -> torchdoor.training.algorithm.Config
        """The trial's settings: its YAML (or the shipped one) + overrides + roll-outs."""
        from torchdoor.training.settings import DEFAULT_CONFIG, load_config

        path = Path(self.config) if self.config else DEFAULT_CONFIG
        return load_config(path, [*self.overrides, f"learner.rollouts={self.rollouts}"])


@dataclass
class TrialResult:
    trial: Trial
    status: str  # "done", "skipped" (finished in an earlier sweep), "failed"
    summary: dict[str, Any] = field(default_factory=dict)
    node: str = ""  # host name
    error: str = ""
    node_id: str = ""  # Ray's node id ("" where no Ray ran the trial)

    def row(self) -> dict[str, Any]:
        s = self.summary
        learned = sum(r is not None for r in s.get("rollouts_to_learn", []))
        row: dict[str, Any] = {"task": self.trial.task_name, "seed": self.trial.seed}
        row.update(dict(self.trial.grid))
        row.update(
            {
                "robot": s.get("robot", Path(self.trial.robot).stem or DEFAULT_ROBOT),
                "success_rate": s.get("success_rate", ""),
                "learned": learned if s else "",
                "experiments": s.get("experiments", ""),
                "mean_rollouts_to_learn": s.get("mean_rollouts_to_learn", ""),
                "wall_time_s": s.get("wall_time_s", ""),
                "node": self.node,
                "node_id": self.node_id,
                "status": self.status,
                "error": self.error,
            }
        )
        return row


# ---------------------------------------------------------------------------- planning
def parse_grid(specs: list[str]) -> list[tuple[str, list[str]]]:
    """``["learner.sigma2=30,50"]`` -> ``[("learner.sigma2", ["30", "50"])]`` (checked)."""
    grid: list[tuple[str, list[str]]] = []
    for spec in specs:
        key, sep, values = spec.partition("=")
        key = key.strip()
        if not sep or not key or not values.strip():
            raise ConfigError(f"expected key=v1,v2,... got {spec!r}", source="--grid")
        if key in {k for k, _ in grid}:
            raise ConfigError(f"{key} given twice", source="--grid")
        grid.append((key, [v.strip() for v in values.split(",") if v.strip()]))
    return grid


def settings_digest(config: Any) -> str:
    """sha1 (12 hex digits) of a resolved learner configuration
    (``torchdoor.training.algorithm.Config``): every setting's value, whatever file or override it
    came from."""
    text = json.dumps(asdict(config), sort_keys=True, default=repr)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def plan_trials(
    tasks: list[str],
    seeds: list[int],
    grid: list[tuple[str, list[str]]],
    fixed: list[str],
    experiments: int = 20,
    rollouts: int = 20,
    config: str | Path | None = None,
    robot: str | Path | None = None,
    backend: str = "pybullet",
) -> list[Trial]:
    """Every (task, grid point, seed), each checked to load (a bad key fails here, at once).

    ``config`` is a learner settings YAML (default: the shipped ``learn.yaml``); ``robot`` the
    arm of every trial (default: the LWR4); ``backend`` the engine of every trial (checked to
    exist and be installed, now)."""
    from torchdoor.backends import get
    from torchdoor.robots import load_robot, robot_path
    from torchdoor.tasks.schema import expand_tasks, load_task

    get(backend)  # an unknown or missing engine fails here, at once
    engine = "" if backend == "pybullet" else backend
    names = [str(t) for t in expand_tasks(tasks)]
    loaded = {t: load_task(t).name for t in names}
    cfg_path = "" if config is None else str(config)
    arm, arm_digest = "", ""
    if robot is not None and str(robot) != DEFAULT_ROBOT:
        load_robot(robot)  # checks the file against its URDF, now
        arm, arm_digest = str(robot), _digest(robot_path(robot))
    keys = [k for k, _ in grid]
    points = list(itertools.product(*(vals for _, vals in grid))) if grid else [()]
    trials = []
    for point in points:
        pairs = tuple(zip(keys, point, strict=True))
        proto = (tuple(fixed), experiments, rollouts, cfg_path, arm, arm_digest)
        resolved = Trial("", "", 0, pairs, *proto).load_config()  # validates every key and value
        settings = settings_digest(resolved)
        for task in names:
            for seed in seeds:
                trials.append(Trial(task, loaded[task], seed, pairs, *proto, settings, engine))
    return trials


# ---------------------------------------------------------------------------- one trial
def run_trial(trial: Trial, workers: int, out: str, simulator: Any = None) -> dict:
    """Run one trial into ``out/trials/<id>`` (in a Ray worker, or here); its summary dict, the
    host's name and the Ray node id (``""`` outside Ray).

    A folder that an earlier attempt (killed, or retried by Ray) left behind is continued from
    its checkpoint, the events past it purged; one without a checkpoint is cleared first.

    ``simulator``: a :class:`torchdoor.backends.workers.SharedSimulator` whose workers to
    use (see
    :func:`torchdoor.apps.run.run`), or ``None`` for workers of its own."""
    import socket

    from torchdoor.apps.run import run
    from torchdoor.tasks.schema import load_task

    logdir = Path(out) / "trials" / trial.trial_id
    resume = (logdir / "checkpoint.pt").is_file()
    if logdir.is_dir() and not resume:
        _clear_attempt(logdir)
    res = run(
        load_task(trial.task),
        trial.load_config(),
        trial.experiments,
        workers,
        trial.seed,
        logdir,
        progress=False,
        tensorboard=True,
        simulator=simulator,
        robot=trial.load_robot(),
        resume=resume,
        backend=trial.backend or "pybullet",
    )
    return {"summary": res.summary, "node": socket.gethostname(), "node_id": _ray_node_id()}


def _clear_attempt(logdir: Path) -> None:
    """Remove what an attempt killed before its first checkpoint wrote (events, run files)."""
    import shutil

    for path in logdir.iterdir():
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink()


def _ray_node_id() -> str:
    """The id of the Ray node this runs on, ``""`` outside Ray."""
    try:
        import ray
    except ImportError:
        return ""
    if not ray.is_initialized():
        return ""
    return str(ray.get_runtime_context().get_node_id())


def _digest(path: str | Path) -> str:
    """sha1 (12 hex digits) of a file's bytes; a :class:`ConfigError` naming it if unreadable."""
    try:
        return hashlib.sha1(Path(path).read_bytes()).hexdigest()[:12]
    except OSError as exc:
        raise ConfigError(f"cannot read it ({exc.strerror})", source=path) from None


def finished(trial: Trial, out: Path) -> dict[str, Any] | None:
    path = out / "trials" / trial.trial_id / "summary.json"
    return json.loads(path.read_text()) if path.is_file() else None


# ---------------------------------------------------------------------------- execution
@contextlib.contextmanager
def ray_session(address: str | None) -> Iterator[Any]:
    """The ``ray`` module, connected: to the cluster at ``address``, or to a local instance
    (every CPU of this machine) started here and stopped on exit. An already initialised Ray
    is used as it is."""
    try:
        import ray
    except ImportError:
        raise ConfigError(
            "needs Ray: pip install 'torchdoor[sweep]' (or ray[tune])",
            source="torchdoor.apps.sweep",
        ) from None
    started_here = not ray.is_initialized()
    if started_here:
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address is None:
            # "local": an instance of its own, even where a cluster runs on this machine (an
            # address of None would join it, and refuse num_cpus)
            address = "local"
            kwargs["num_cpus"] = os.cpu_count() or 1
        ray.init(address=address, **kwargs)
    try:
        yield ray
    finally:
        if started_here:
            ray.shutdown()


def execute(
    trials: list[Trial],
    out: Path,
    workers: int,
    address: str | None = None,
    retries: int = 2,
    progress: bool = True,
    use_ray: bool = True,
) -> list[TrialResult]:
    """Run the unfinished trials; finished ones are read back. Results in trial order.

    ``use_ray``: as Ray tasks (a local instance, or the cluster at ``address``); otherwise one
    after the other in this process (no Ray needed). Either way a trial that raises is recorded
    as failed with its error and the others go on; Ctrl-C propagates."""
    results: dict[Trial, TrialResult] = {}
    todo = []
    for t in trials:
        s = finished(t, out)
        if s is not None:
            results[t] = TrialResult(t, "skipped", s, node="(earlier sweep)")
        else:
            todo.append(t)
    if not todo:
        return [results[t] for t in trials]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(trials), initial=len(trials) - len(todo), unit="trial")
    if not use_ray:
        from torchdoor.backends import get
        from torchdoor.backends.workers import SharedSimulator

        # one set of worker processes per backend for the trials run here, switched from task
        # to task
        shared: dict[str, Any] = {}
        try:
            for t in todo:
                engine = t.backend or "pybullet"
                if engine not in shared:
                    shared[engine] = SharedSimulator(workers, worlds=get(engine).factory)
                try:
                    got = run_trial(t, workers, str(out), shared[engine])
                    results[t] = TrialResult(
                        t, "done", got["summary"], node=got["node"], node_id=got["node_id"]
                    )
                except (KeyboardInterrupt, ConfigError):
                    raise
                except Exception as exc:  # a trial that failed: recorded, the others go on
                    results[t] = TrialResult(t, "failed", error=f"{type(exc).__name__}: {exc}")
                if bar is not None:
                    bar.update(1)
        finally:
            for sim in shared.values():
                sim.close()
            if bar is not None:
                bar.close()
        return [results[t] for t in trials]
    with ray_session(address) as ray:
        remote = ray.remote(run_trial).options(
            num_cpus=max(1, workers), max_retries=retries, retry_exceptions=False
        )
        pending = {remote.remote(t, workers, str(out)): t for t in todo}
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                ref = ready[0]
                t = pending.pop(ref)
                try:
                    got = ray.get(ref)
                    results[t] = TrialResult(
                        t, "done", got["summary"], node=got["node"], node_id=got["node_id"]
                    )
                except Exception as exc:  # a trial that failed (after Ray's retries)
                    cause = getattr(exc, "cause", None) or exc
                    msg = str(cause).strip().splitlines()
                    error = msg[-1] if msg else type(exc).__name__
                    results[t] = TrialResult(t, "failed", error=error)
                if bar is not None:
                    bar.update(1)
        except KeyboardInterrupt:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
        finally:
            if bar is not None:
                bar.close()
    return [results[t] for t in trials]


# ---------------------------------------------------------------------------- tables
def write_csv(results: list[TrialResult], keys: list[str], path: Path) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["task", "seed", *keys, *RESULT_FIELDS])
        w.writeheader()
        for r in results:
            w.writerow(r.row())


def aggregate(results: list[TrialResult], keys: list[str]) -> str:
    """Markdown: per task × setting, learned k / n (Wilson) and roll-outs to learn (t);
    then, per setting, the worst task (lowest learned fraction, then most roll-outs)."""

    def setting(r: TrialResult) -> str:
        return ", ".join(f"{k}={v}" for k, v in r.trial.grid) or "(shipped learn.yaml)"

    cells: dict[tuple[str, str], list[TrialResult]] = {}
    for r in results:
        cells.setdefault((setting(r), r.trial.task_name), []).append(r)
    table = []
    worst: dict[str, tuple[float, float, str]] = {}
    for (sett, task), rs in cells.items():
        ok = [r for r in rs if r.status != "failed"]
        rtl = [x for r in ok for x in r.summary.get("rollouts_to_learn", [])]
        learned = [float(x) for x in rtl if x is not None]
        n, k = len(rtl), len(learned)
        lo, hi = wilson(k, n) if n else (float("nan"), float("nan"))
        m = statistics.fmean(learned) if learned else float("nan")
        mlo, mhi = mean_interval(learned)
        ci = f" ({mlo:.2f}–{mhi:.2f})" if len(learned) > 1 else ""
        share = f"{100 * lo:.0f}–{100 * hi:.0f} %" if n else "–"
        mean = f"{m:.2f}{ci}" if learned else "–"
        table.append([sett, task, len(rs), f"{k}/{n}", share, mean, len(rs) - len(ok)])
        frac = k / n if n else 0.0
        cur = worst.get(sett)
        if cur is None or (frac, -m) < (cur[0], -cur[1]):
            worst[sett] = (frac, m, task)
    head = ["setting", "task", "trials", "learned", "95 % CI", "roll-outs to learn (95 % CI)",
            "failed"]  # fmt: skip
    worst_rows = [
        [sett, task, f"{100 * frac:.0f} %", f"{m:.2f}".replace("nan", "–")]
        for sett, (frac, m, task) in worst.items()
    ]
    worst_head = ["setting", "worst task", "learned", "mean roll-outs to learn"]
    return markdown_table(head, table) + "\n\n" + markdown_table(worst_head, worst_rows) + "\n"
