"""Sweeps on Ray: tasks × seeds × a settings grid, on one machine or a cluster.

    python -m torchdoor.sweep --tasks door drawer configs/tasks/variants/ --seeds 0 1 2 \\
        --grid learner.sigma2=30,50,80 --experiments 20 --rollouts 20 --out DIR [--address ADDR]

The unit of work is a **trial**: one learning run (:func:`torchdoor.apps.run.run`) of one task at
one seed with one point of the grid, executed as a Ray task that asks Ray for the CPUs it really
uses (its simulation worker processes, ``--workers``, at least one), so a 2-core machine runs the
right number at once and a cluster packs its nodes.

* ``--tasks``: built-in names, task YAML paths, or folders of YAML files.
* ``--backend``: the engine of every trial (``pybullet``, ``mujoco``; a trial of another
  engine than PyBullet is named by it and never mistaken for PyBullet's);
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
(:mod:`torchdoor.apps.search`): objective worst-task success, then mean roll-outs to learn, with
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
import sys
import time
from pathlib import Path

from torchdoor.apps.library import LIBRARY_HELP
from torchdoor.apps.trials import (
    TrialResult,
    aggregate,
    execute,
    finished,
    parse_grid,
    plan_trials,
    write_csv,
)
from torchdoor.backends import BACKENDS
from torchdoor.config import ConfigError
from torchdoor.training.settings import library_setting


# ---------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m torchdoor.sweep",
        description="Sweep tasks x seeds x a settings grid on Ray (local or a cluster).",
    )
    p.add_argument(
        "--tasks",
        nargs="+",
        default=["door", "sliding_door", "cabinet_door", "drawer", "flap"],
        help="task names, YAML files or folders (default: the paper's five)",
    )
    p.add_argument("--seeds", type=int, nargs="+", default=[0], help="learner seeds [0]")
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2",
        help="a setting and the values it takes (repeatable: their product)",
    )
    p.add_argument("--set", dest="fixed", action="append", default=[], metavar="KEY=VALUE",
                   help="a setting every trial shares (repeatable)")  # fmt: skip
    p.add_argument("--library", default=None, metavar="DIR", help=LIBRARY_HELP)
    p.add_argument("--robot", default=None, help="the arm (configs/robots name or YAML; lwr4)")
    p.add_argument(
        "--backend",
        default="pybullet",
        choices=sorted(BACKENDS),
        help="the engine every trial learns in (default pybullet)",
    )
    p.add_argument("-e", "--experiments", type=int, default=20, help="experiments per trial [20]")
    p.add_argument("-r", "--rollouts", type=int, default=20, help="roll-outs per experiment [20]")
    p.add_argument("--workers", type=int, default=1, help="simulation processes per trial")
    p.add_argument(
        "--out",
        type=Path,
        required=True,
        help="the sweep's folder: trials/<id>/ run folders, results.csv, results.md",
    )
    p.add_argument("--address", default=None, help="Ray cluster (auto, ray://...); none: local")
    p.add_argument("--retries", type=int, default=2, help="Ray retries of a dead trial")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--search", type=Path, metavar="SPACE.yaml", help="a Ray Tune settings search")
    p.add_argument("--samples", type=int, default=8, help="settings sampled by --search [8]")
    p.add_argument("--search-seed", type=int, default=0, help="seed of the search's sampler")
    return p


def _search(args: argparse.Namespace) -> int:
    from torchdoor.apps.search import run_search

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
    if args.library is not None:
        args.fixed.append(f"learner.library={library_setting(args.library)}")
    import torch

    # trials run here: the learner's tensors are small, intra-op threads would only contend
    # with the simulation workers for the cores (see torchdoor.apps.learn.main)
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
            backend=args.backend,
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
        f"sweep, {len(failed)} failed) in {time.monotonic() - t0:.0f} s\n"
        f"written: {args.out / 'results.csv'}, {args.out / 'results.md'}, and each trial's run "
        f"folder in {args.out / 'trials'}"
    )
    for r in failed:
        print(f"failed: {r.trial.trial_id}: {r.error}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
