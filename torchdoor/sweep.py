"""Sweeps on Ray: tasks × seeds × a settings grid, on one machine or a cluster.

    python -m torchdoor.sweep --tasks door drawer configs/tasks/variants/ --seeds 0 1 2 \\
        --grid learner.sigma2=30,50,80 --experiments 20 --rollouts 20 --out DIR [--address ADDR]

The unit of work is a **trial**: one learning run (:func:`torchdoor.learn.run`) of one task at
one seed with one point of the grid, executed as a Ray task that asks Ray for the CPUs it really
uses (its simulation worker processes, ``--workers``, at least one), so a 2-core machine runs the
right number at once and a cluster packs its nodes.

* ``--tasks``: built-in names, task YAML paths, or folders of YAML files.
* ``--robot``: the arm of every trial (a name of ``configs/robots`` or a robot YAML; default
  the LWR4).
* ``--grid key=v1,v2,...`` (repeatable): the cartesian product of every grid key's values; any
  key ``--set`` accepts. ``--set key=value`` (repeatable): fixed overrides for every trial.
* no ``--address``: a local Ray instance of its own is started and stopped by the command (a
  cluster that happens to run on the machine is left alone);
  ``--address auto`` or ``ray://host:port``: an existing cluster (``ray start --head``).

Output in ``--out DIR``:

* ``DIR/trials/<task>-s<seed>-<hash>/``: each trial's normal run folder (summary.json,
  policy.pt, TensorBoard events): ``tensorboard --logdir DIR/trials`` compares them all;
* ``DIR/results.csv``: one row per trial (task, seed, every grid key, robot, success_rate,
  learned, experiments, mean_rollouts_to_learn, wall_time_s, node (host), node_id (Ray's node id:
  two nodes on one host are told apart), status, error);
* ``DIR/results.md``: per task × setting, learned k / n with a 95 % Wilson interval and mean
  roll-outs to learn with a 95 % t-interval; per setting, its worst task.

``--search SPACE.yaml --samples N`` runs a settings search on Ray Tune instead of a grid
(:mod:`torchdoor.search`): objective worst-task success, then mean roll-outs to learn, with
early stopping of settings that trail on the first tasks.

Rerunning with the same ``--out`` skips trials whose summary.json exists (resume). A trial whose
process or node dies is retried by Ray (``--retries``) and, if it keeps failing, recorded as
failed with its error: the sweep finishes and says so (exit 1). A retried or rerun trial whose
folder a killed attempt left behind continues from that attempt's last checkpoint (the same
result as a fresh run: a run is a pure function of its seed), its TensorBoard events purged
past it; an attempt killed before its first checkpoint leaves nothing that is kept. Ctrl-C
cancels the running trials, writes the tables of the finished ones and exits 130.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import hashlib
import itertools
import json
import os
import statistics
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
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
    config_digest: str = ""  # sha1 of that file's text, so an edited file is a new trial
    robot: str = ""  # robot name or YAML path ("" = the default arm, the LWR4)
    robot_digest: str = ""  # sha1 of the robot file's text (a path), so an edit is a new trial

    @property
    def overrides(self) -> list[str]:
        return [*self.fixed, *(f"{k}={v}" for k, v in self.grid)]

    @property
    def trial_id(self) -> str:
        """``<task>[-<robot>]-s<seed>-<hash>``: the hash names the task file, the robot, the
        settings file and its overrides, the grid point and the protocol (experiments x
        roll-outs). The default arm adds nothing (its trials keep the names they had)."""
        fields: list = [self.task, self.overrides, self.experiments, self.rollouts,
                        self.config_digest]  # fmt: skip
        if self.robot:
            fields += [self.robot, self.robot_digest]
        key = json.dumps(fields, sort_keys=True)
        arm = f"-{Path(self.robot).stem}" if self.robot else ""
        return f"{self.task_name}{arm}-s{self.seed}-{hashlib.sha1(key.encode()).hexdigest()[:8]}"

    def load_robot(self):  # -> torchdoor.robots.RobotSpec
        from torchdoor.robots import load_robot

        return load_robot(self.robot or None)

    def load_config(self):  # -> torchdoor.learner.Config
        """The trial's settings: its YAML (or the shipped one) + overrides + roll-outs."""
        from torchdoor.learner import DEFAULT_CONFIG, load_config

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


def plan_trials(
    tasks: list[str],
    seeds: list[int],
    grid: list[tuple[str, list[str]]],
    fixed: list[str],
    experiments: int = 20,
    rollouts: int = 20,
    config: str | Path | None = None,
    robot: str | Path | None = None,
) -> list[Trial]:
    """Every (task, grid point, seed), each checked to load (a bad key fails here, at once).

    ``config`` is a learner settings YAML (default: the shipped ``learn.yaml``); ``robot`` the
    arm of every trial (default: the LWR4)."""
    from torchdoor.robots import load_robot, robot_path
    from torchdoor.sim.task import expand_tasks, load_task

    names = [str(t) for t in expand_tasks(tasks)]
    loaded = {t: load_task(t).name for t in names}
    cfg_path, digest = "", ""
    if config is not None:
        cfg_path = str(config)
        digest = _digest(config)
    arm, arm_digest = "", ""
    if robot is not None and str(robot) != DEFAULT_ROBOT:
        load_robot(robot)  # checks the file against its URDF, now
        arm, arm_digest = str(robot), _digest(robot_path(robot))
    keys = [k for k, _ in grid]
    points = list(itertools.product(*(vals for _, vals in grid))) if grid else [()]
    trials = []
    for point in points:
        pairs = tuple(zip(keys, point, strict=True))
        proto = (tuple(fixed), experiments, rollouts, cfg_path, digest, arm, arm_digest)
        Trial("", "", 0, pairs, *proto).load_config()  # validates every key and value
        for task in names:
            for seed in seeds:
                trials.append(Trial(task, loaded[task], seed, pairs, *proto))
    return trials


# ---------------------------------------------------------------------------- one trial
def run_trial(trial: Trial, workers: int, out: str, simulator: Any = None) -> dict:
    """Run one trial into ``out/trials/<id>`` (in a Ray worker, or here); its summary dict, the
    host's name and the Ray node id (``""`` outside Ray).

    A folder that an earlier attempt (killed, or retried by Ray) left behind is continued from
    its checkpoint, the events past it purged; one without a checkpoint is cleared first.

    ``simulator``: a :class:`torchdoor.sim.batched.SharedSimulator` whose workers to use (see
    :func:`torchdoor.learn.run`), or ``None`` for workers of its own."""
    import socket

    from torchdoor.learn import run
    from torchdoor.sim.task import load_task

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
            "needs Ray: pip install 'torchdoor[sweep]' (or ray[tune])", source="torchdoor.sweep"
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
        from torchdoor.sim.batched import SharedSimulator

        # one set of worker processes for the trials run here, switched from task to task
        shared = SharedSimulator(workers)
        try:
            for t in todo:
                try:
                    got = run_trial(t, workers, str(out), shared)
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
            shared.close()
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


# ---------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m torchdoor.sweep",
        description="Sweep tasks x seeds x a settings grid on Ray (local or a cluster).",
    )
    p.add_argument("--tasks", nargs="+", default=["door", "sliding_door", "cabinet_door",
                                                  "drawer", "flap"])  # fmt: skip
    p.add_argument("--seeds", type=int, nargs="+", default=[0])
    p.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2")
    p.add_argument("--set", dest="fixed", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--robot", default=None, help="the arm (configs/robots name or YAML; lwr4)")
    p.add_argument("-e", "--experiments", type=int, default=20)
    p.add_argument("-r", "--rollouts", type=int, default=20)
    p.add_argument("--workers", type=int, default=1, help="simulation processes per trial")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--address", default=None, help="Ray cluster (auto, ray://...); none: local")
    p.add_argument("--retries", type=int, default=2, help="Ray retries of a dead trial")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--search", type=Path, metavar="SPACE.yaml", help="a Ray Tune settings search")
    p.add_argument("--samples", type=int, default=8, help="settings sampled by --search [8]")
    p.add_argument("--search-seed", type=int, default=0, help="seed of the search's sampler")
    return p


def _search(args: argparse.Namespace) -> int:
    from torchdoor.search import run_search

    if args.grid:
        raise ConfigError("--grid and --search exclude each other", source="args")
    rows = run_search(
        args.search,
        args.samples,
        args.tasks,
        args.seeds,
        args.fixed,
        args.experiments,
        args.rollouts,
        args.workers,
        args.out,
        args.address,
        args.search_seed,
        args.robot,
    )
    print((args.out / "search.md").read_text())
    failed = [r for r in rows if str(r["status"]).startswith("failed")]
    print(f"{len(rows)} settings searched ({len(failed)} failed); tables in {args.out}")
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    import torch

    # trials run here: the learner's tensors are small, intra-op threads would only contend
    # with the simulation workers for the cores (see torchdoor.learn.main)
    torch.set_num_threads(1)
    t0 = time.monotonic()
    try:
        if args.experiments < 1 or args.rollouts < 1 or args.workers < 0:
            raise ConfigError("experiments and rollouts must be >= 1, workers >= 0", source="args")
        if args.search is not None:
            args.out.mkdir(parents=True, exist_ok=True)
            return _search(args)
        grid = parse_grid(args.grid)
        trials = plan_trials(
            args.tasks,
            args.seeds,
            grid,
            args.fixed,
            args.experiments,
            args.rollouts,
            robot=args.robot,
        )
        args.out.mkdir(parents=True, exist_ok=True)
        keys = [k for k, _ in grid]
        try:
            results = execute(
                trials,
                args.out,
                args.workers,
                args.address,
                args.retries,
                progress=not args.no_progress,
            )
        except KeyboardInterrupt:
            done = [TrialResult(t, "done", s) for t in trials if (s := finished(t, args.out))]
            write_csv(done, keys, args.out / "results.csv")
            (args.out / "results.md").write_text(aggregate(done, keys))
            print(f"\ninterrupted: {len(done)} finished trials in {args.out}", file=sys.stderr)
            return 130
    except (ConfigError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    write_csv(results, keys, args.out / "results.csv")
    table = aggregate(results, keys)
    (args.out / "results.md").write_text(table)
    failed = [r for r in results if r.status == "failed"]
    print(table)
    print(
        f"{len(results)} trials ({sum(r.status == 'skipped' for r in results)} from an earlier "
        f"sweep, {len(failed)} failed) in {time.monotonic() - t0:.0f} s; tables in {args.out}"
    )
    for r in failed:
        print(f"failed: {r.trial.trial_id}: {r.error}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
