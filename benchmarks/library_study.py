"""Learning from a policy library, measured: each task learned without a library and with one
that does not contain it, side by side.

Source runs (``--runs``: run folders or a folder holding them, e.g. a report's ``trials/``) of
the arm ``--source-robot`` make the libraries (or ``--library``: the entries of a built library,
e.g. the shipped ``default``, with what each opened when it was built); each task of
``--tasks`` is then learned on ``--robot`` at each seed of ``--seeds`` in the variants of
``--variants``:

* ``none``: no library (the paper's method);
* ``loo``: leave-one-out, every source run but the task's own;
* ``unrelated``: only source runs of the other joint type (a hinged task gets the sliding
  mechanisms' entries and the other way round): a library that cannot know the task.

Prints, per task: experiments learned, mean roll-outs to learn (90th percentile) and, with a
library, how many experiments' working policy came from a library entry; then the mean over
tasks. Trials are kept in ``--out`` and reused when rerun (a summary.json there is read back).

    python benchmarks/library_study.py --runs runs/release/trials --source-robot lwr4 \\
        --seeds 0 --out runs/library-study
    python benchmarks/library_study.py --library default --seeds 0 --out runs/library-study
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any

DEFAULT_TASKS = ["door", "sliding_door", "cabinet_door", "drawer", "flap", "drawer_knob",
                 "knob_door"]  # fmt: skip


def build_libraries(args: argparse.Namespace, tasks: list[str]) -> dict[tuple[str, str], Path]:
    """(variant, task) -> library folder, made from the source runs once."""
    from torchdoor.apps.library import run_folders
    from torchdoor.tasks.schema import load_task
    from torchdoor.training.library import Library

    if args.library is not None:  # a built library: its entries, with what each opened
        full = Library([e for e in Library.load(args.library).entries
                        if e.robot == args.source_robot])  # fmt: skip
        if not full.entries:
            raise SystemExit(f"no entry of {args.source_robot} in the library {args.library}")
    else:
        full = Library()
        for folder in run_folders(args.runs):
            entry = full.add_run(folder, args.take)
            if entry.robot != args.source_robot:
                full.entries.pop()
        if not full.entries:
            raise SystemExit(f"no source run of {args.source_robot} in {args.runs}")
    if args.rank != "typical" and args.library is None:  # each entry tried on the mechanisms
        from torchdoor.apps.library import evaluate

        counts = evaluate(full, args.source_robot, workers=args.workers)
        print("entries opening each source mechanism:", counts, flush=True)
    types = {e.task: load_task(e.task).opening.type for e in full.entries}
    out: dict[tuple[str, str], Path] = {}
    for task in tasks:
        kind = load_task(task).opening.type
        for variant in args.variants:
            if variant == "none":
                continue
            keep = [
                e for e in full.entries
                if e.task != task and (variant == "loo" or types[e.task] != kind)
            ]  # fmt: skip
            folder = args.out / "libraries" / f"{variant}-{task}-{args.rank}"
            Library(keep).save(folder)
            out[(variant, task)] = folder
    return out


def trial(args: argparse.Namespace, task: str, seed: int, variant: str,
          library: Path | None) -> dict[str, Any]:  # fmt: skip
    from torchdoor.apps.run import run
    from torchdoor.robots import load_robot
    from torchdoor.tasks.schema import load_task
    from torchdoor.training.settings import DEFAULT_CONFIG, load_config

    tag = variant if variant == "none" else f"{variant}-{args.rank}{args.tag}"
    folder = args.out / "trials" / f"{task}-{args.robot}-{args.backend}-s{seed}-{tag}"
    if (folder / "summary.json").is_file():
        return json.loads((folder / "summary.json").read_text())
    sets = [f"learner.rollouts={args.rollouts}", *args.set]
    if library is not None:
        sets.append(f"learner.library={library.resolve()}")
        if args.rank != "typical":
            sets.append(f"learner.library_order={args.rank}")
    config = load_config(DEFAULT_CONFIG, sets)
    result = run(load_task(task), config, args.experiments, args.workers, seed, folder,
                 progress=False, tensorboard=False, robot=load_robot(args.robot),
                 backend=args.backend)  # fmt: skip
    return result.summary


def cell(summaries: list[dict[str, Any]], rollouts: int) -> tuple[str, float | None]:
    rtl = [r for s in summaries for r in s["rollouts_to_learn"]]
    learned = sorted(r for r in rtl if r is not None)
    if not learned:
        return f"0/{len(rtl)}", None
    mean = statistics.fmean(learned)
    from torchdoor.stats import percentile  # as the report's p90: a miss counts as R + 1

    p90 = percentile([float(r) if r is not None else rollouts + 1.0 for r in rtl], 0.9)
    from_lib = sum(1 for s in summaries for n in s.get("library_entry", []) if n is not None)
    lib = f" · {from_lib} by an entry" if "library_entry" in summaries[0] else ""
    return f"{len(learned)}/{len(rtl)} · {mean:.2f} (p90 {p90:.0f}){lib}", mean


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    source = p.add_mutually_exclusive_group(required=True)
    source.add_argument("--runs", type=Path, nargs="+", help="source run folders")
    source.add_argument("--library", help="a built library instead (a folder, default or "
                        "default:<robot>): its entries and what each opened")  # fmt: skip
    p.add_argument("--source-robot", default="lwr4", help="the arm of the source runs")
    p.add_argument("--robot", default="lwr4", help="the arm that learns")
    p.add_argument("--backend", default="pybullet", help="the world it learns in")
    p.add_argument("--tasks", nargs="+", default=DEFAULT_TASKS)
    p.add_argument("--seeds", type=int, nargs="+", default=[0])
    p.add_argument("--variants", nargs="+", default=["none", "loo", "unrelated"],
                   choices=["none", "loo", "unrelated"])  # fmt: skip
    p.add_argument("--take", choices=["opening", "policy"], default="opening")
    p.add_argument("--rank", choices=["general", "cover", "typical"], default="general",
                   help="the order of tries (learner.library_order, or typicality alone: the "
                   "library not tried on its own mechanisms)")  # fmt: skip
    p.add_argument("-e", "--experiments", type=int, default=20)
    p.add_argument("-r", "--rollouts", type=int, default=20)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a setting of the library variants' runs (repeatable)")  # fmt: skip
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--tag", default="", help="a suffix for the library trials' folders "
                   "(a variant of --set)")  # fmt: skip
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    libraries = build_libraries(args, args.tasks)
    head = ["task", *args.variants]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    means: dict[str, list[float]] = {v: [] for v in args.variants}
    for task in args.tasks:
        row = [task]
        for variant in args.variants:
            lib = libraries.get((variant, task))
            ss = [trial(args, task, s, variant, lib) for s in args.seeds]
            text, mean = cell(ss, args.rollouts)
            row.append(text)
            if mean is not None:
                means[variant].append(mean)
        lines.append("| " + " | ".join(row) + " |")
        print(lines[-1], flush=True)
    lines.append("| mean over tasks | " + " | ".join(
        f"{statistics.fmean(m):.2f}" if m else "-" for m in means.values()) + " |")  # fmt: skip
    print("\n".join(lines))
    print(f"robot {args.robot} in {args.backend}, source {args.source_robot} ({args.take}), "
          f"seeds {args.seeds}, "
          f"{args.experiments} x {args.rollouts}, settings {args.set or 'learn.yaml'}; "
          f"trials in {args.out / 'trials'}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
