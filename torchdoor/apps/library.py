"""``python -m torchdoor.library``: build and inspect a library of learned policies.

    python -m torchdoor.library add RUN... --out DIR [--robot lwr4]
    python -m torchdoor.library list DIR

``add`` takes run folders (``learn``'s ``--logdir``) or folders holding them (a ``report`` or
``sweep`` output: every ``policy.pt`` below it), keeps one entry per run (the medoid of its
learned experiments, in the grasp frame; :mod:`torchdoor.training.library`) and writes or
extends the library in ``DIR``. ``list`` prints its entries. Learning starts from a library
with ``python -m torchdoor.learn --library DIR`` (or ``--library default``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from torchdoor.config import ConfigError
from torchdoor.stats import markdown_table

if TYPE_CHECKING:
    from torchdoor.training.library import Library

LIBRARY_HELP = (
    "a policy library to start from: a folder (python -m torchdoor.library add), default (the "
    "LWR4's shipped one), default:<robot>, or none (the paper's method, from zero; the default)"
)


def run_folders(paths: list[Path]) -> list[Path]:
    """The run folders named by ``paths``: a folder with ``policy.pt`` is one; any other folder
    is searched below for them (sorted); a path that is neither is a :class:`ConfigError`."""
    out: list[Path] = []
    for path in paths:
        if (path / "policy.pt").is_file():
            out.append(path)
        elif path.is_dir():
            found = sorted(p.parent for p in path.rglob("policy.pt"))
            if not found:
                raise ConfigError("holds no run folder (no policy.pt below it)", source=path)
            out += found
        else:
            raise ConfigError("no such run folder", source=path)
    return out


def evaluate(
    library: Library,
    robot: str | None = None,
    backend: str = "pybullet",
    workers: int = 2,
    config_path: Path | None = None,
) -> dict[str, int]:
    """Try every entry once on every mechanism of the library (an exploration roll-out without
    noise, the controller acting, on ``robot``: default the first entry's arm) and record in
    each entry's ``opens`` the mechanisms it opened (and in what time, s); returns mechanism
    -> how many entries
    opened it. One batch of L worlds per mechanism, in ``workers`` processes."""
    import torch

    from torchdoor.backends import get
    from torchdoor.interface import FAULT_NONE, RolloutPlan
    from torchdoor.robots import load_robot
    from torchdoor.rollout.protocol import SimSetup
    from torchdoor.training.library import to_base_frame
    from torchdoor.training.settings import DEFAULT_CONFIG, load_config

    config = load_config(config_path or DEFAULT_CONFIG)
    arm = load_robot(robot or library.entries[0].robot)
    engine = get(backend)
    for e in library.entries:
        e.opens = {}
    counts: dict[str, int] = {}
    L, M = len(library), config.policy.n_kernels
    for name, task in library.mechanisms().items():
        D = 6 if task.learn_torques else 3
        weights = torch.stack([to_base_frame(e.weights, task, D) for e in library.entries])
        T = config.rollout.n_learn
        plan = RolloutPlan(
            weights=weights.float(),
            time_noise=torch.zeros(L, D, T),
            weight_noise=torch.zeros(L, D, M),
            nu_table=torch.zeros(L, 1, T),
            s_table=torch.ones(L, 1, T),
            terminal_cost=torch.ones(L, 1),
            valid=torch.zeros(L, 1, dtype=torch.bool),
            greedy=False,
        )
        setup = SimSetup(task, config.physics, config.rollout, config.controller, config.policy,
                         arm)  # fmt: skip
        sim = engine.simulator(setup, L, workers)
        try:
            result = sim.run(plan)
        finally:
            sim.close()
        opened = (result.success & (result.fault == FAULT_NONE)).tolist()
        for e, ok, t in zip(library.entries, opened, result.time_to_open.tolist(), strict=True):
            if ok:
                e.opens[name] = round(float(t), 3)  # type: ignore[index]
        counts[name] = int(sum(opened))
    return counts


def _table(library: Library) -> str:
    rows = []
    for e in library.entries:
        learned = [r for r in e.rollouts_to_learn if r is not None]
        mean = f"{sum(learned) / len(learned):.2f}" if learned else "-"
        g = ", ".join(f"{v:+.2f}" for v in e.gravity)
        opens = "-" if e.opens is None else str(len(e.opens))
        rows.append([e.name, e.task, e.robot, e.backend, e.seed, e.experiment,
                     int(e.weights.shape[0]), f"{len(learned)}/{len(e.rollouts_to_learn)}",
                     mean, f"({g})", opens])  # fmt: skip
    head = ["entry", "task", "robot", "world", "seed", "experiment", "dims",
            "source learned", "source roll-outs to learn", "gravity in grasp frame",
            "library mechanisms it opens"]  # fmt: skip
    return markdown_table(head, rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m torchdoor.library", description=__doc__.split("\n")[0]
    )
    sub = p.add_subparsers(dest="command", required=True)
    add = sub.add_parser("add", help="add runs' learned policies to a library folder")
    add.add_argument("runs", nargs="+", type=Path, help="run folders, or folders holding them")
    add.add_argument(
        "--out", type=Path, required=True, help="the library folder (made or extended)"
    )
    add.add_argument("--robot", default=None, help="keep only runs of this arm")
    add.add_argument("--take", choices=["opening", "policy"], default="opening",
                     help="an experiment's profile: the wrench that opened it (opening, the "
                     "default) or its final greedy policy (policy)")  # fmt: skip
    add.add_argument("--exclude-task", action="append", default=[], metavar="TASK",
                     help="leave out this task's runs (repeatable; leave-one-out)")  # fmt: skip
    add.add_argument("--no-evaluate", action="store_true",
                     help="do not try the entries on the library's mechanisms (then they are "
                     "tried in order of typicality, not of what they opened)")  # fmt: skip
    add.add_argument("--workers", type=int, default=2, help="processes for those tries [2]")
    ls = sub.add_parser("list", help="print a library's entries")
    ls.add_argument("library", help="a library folder, default or default:<robot>")
    args = p.parse_args(argv)
    from torchdoor.training.library import Library

    try:
        if args.command == "list":
            library = Library.load(args.library)
            print(_table(library))
            print(f"{len(library)} entries in {library.path}")
            return 0
        library = Library.load(args.out) if (args.out / "library.json").is_file() else Library()
        before = len(library)
        skipped = 0
        for folder in run_folders(args.runs):
            entry = library.add_run(folder, args.take)
            if (args.robot and entry.robot != args.robot) or entry.task in args.exclude_task:
                library.entries.pop()
                skipped += 1
        if not args.no_evaluate and library.entries:
            counts = evaluate(library, args.robot, workers=args.workers)
            print("entries that opened each of the library's mechanisms: "
                  + ", ".join(f"{k} {v}/{len(library)}" for k, v in counts.items()))  # fmt: skip
        library.save(args.out)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(_table(library))
    print(f"added {len(library) - before} entries ({skipped} runs left out by --robot / "
          f"--exclude-task); {len(library)} in {args.out}/library.json and entries.pt")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
