"""Cost of the one-seed protocol: wall time and peak memory of the whole process tree.

Runs ``benchmarks/protocol.py`` (the paper's five tasks by default, one seed, 20 experiments x
20 roll-outs, 2 worker processes) in a child process with a fresh record folder, and samples
the memory of that child and all its descendants (the simulator's worker processes) from
``/proc`` every 0.2 s, as the sum of their proportional set sizes (PSS: shared library pages
counted once, not once per process). Prints a table with the wall time per task and in total
and the peak summed PSS (MiB), against the issue's budget (5 min, 2 GB). Linux only (``/proc``).

    python benchmarks/protocol_cost.py                       # five tasks, seed 0
    python benchmarks/protocol_cost.py --tasks door --seed 3
    python benchmarks/protocol_cost.py --robot panda         # another arm
    python benchmarks/protocol_cost.py --set physics.inner_loop=python  # the Python inner loop
    python benchmarks/protocol_cost.py --keep /tmp/records  # keep the learning records too
    python benchmarks/protocol_cost.py --paths python plugin --repeats 2  # the two inner loops
    python benchmarks/protocol_cost.py --checkouts /tmp/before /tmp/after  # two checkouts
    python benchmarks/protocol_cost.py --backends pybullet mujoco  # two engines
    python benchmarks/protocol_cost.py --backends pybullet mujoco --whole  # whole protocols
    python benchmarks/protocol_cost.py --backends pybullet mujoco --whole --workers 0 --jobs 2

With ``--paths A B`` it times the protocol on each inner-loop path (``physics.inner_loop``) side
by side in one run: every task on its own, the paths in turn (A B, then B A for the next task or
repeat, so that a drift of the machine falls on both), and prints per task the wall time of each
path, their ratio (A / B) and whether the learning records agree. ``--checkouts A B`` does the
same with two source checkouts (say this release and a change to it), each running its own
``benchmarks/protocol.py`` with ``PYTHONPATH`` and ``TORCHDOOR_HOME`` pointed at it (a checkout
needs its step plugin built in place: ``pip install -e .`` there, or a copy of the ``.so``).
With ``--whole`` each variant runs the whole protocol (every task) in one ``protocol.py``
process, its workers started once, as a user runs it: one wall time per variant and repeat.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

PAGE = os.sysconf("SC_PAGE_SIZE")
FIVE = ["door", "sliding_door", "cabinet_door", "drawer", "flap"]


def _children() -> dict[int, list[int]]:
    """Parent pid -> child pids of every process visible in /proc."""
    tree: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        tree.setdefault(ppid, []).append(int(entry))
    return tree


def _pss(pid: int) -> int:
    """Proportional set size (bytes) of one process: its private pages plus its share of pages
    it shares (torch's libraries in every worker count once over all of them, not per process).
    Falls back to the resident set size where ``smaps_rollup`` is missing."""
    try:
        for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
            if line.startswith("Pss:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return int(Path(f"/proc/{pid}/statm").read_text().split()[1]) * PAGE


def tree_memory(root: int) -> int:
    """Summed proportional set size (bytes) of ``root`` and all its descendants."""
    tree = _children()
    total, todo = 0, [root]
    while todo:
        pid = todo.pop()
        todo.extend(tree.get(pid, []))
        with contextlib.suppress(OSError, IndexError, ValueError):
            total += _pss(pid)
    return total


def run_protocol(
    args: argparse.Namespace,
    tasks: list[str],
    sets: list[str],
    keep: Path | None = None,
    checkout: Path | None = None,
    extra: tuple[str, ...] = (),
) -> tuple[list[dict], float, int]:
    """One ``protocol.py`` child over ``tasks`` with the ``--set`` values ``sets`` (of
    ``checkout``, run from its source, where given): its records, wall time (s) and the peak PSS
    of its process tree (bytes)."""
    protocol = Path(__file__).with_name("protocol.py")
    env = None
    if checkout is not None:
        protocol = checkout / "benchmarks" / "protocol.py"
        env = {**os.environ, "PYTHONPATH": str(checkout), "TORCHDOOR_HOME": str(checkout)}
    folder = contextlib.nullcontext(str(keep)) if keep is not None else None
    with folder or tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, str(protocol), "--tasks", *tasks, "--seeds", str(args.seed)]
        cmd += ["--workers", str(args.workers), "--jobs", str(args.jobs), "--out", out]
        cmd += ["-e", str(args.experiments), "-r", str(args.rollouts), *extra]
        for s in sets:
            cmd += ["--set", s]
        if args.robot is not None:
            cmd += ["--robot", args.robot]
        t0 = time.monotonic()
        proc = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
        )
        peak = [0]

        def sample() -> None:
            while proc.poll() is None:
                peak[0] = max(peak[0], tree_memory(proc.pid))
                time.sleep(0.2)

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        log, _ = proc.communicate()
        wall = time.monotonic() - t0
        sampler.join()
        if proc.returncode != 0:
            sys.exit(f"protocol.py failed (exit {proc.returncode}):\n{log[-4000:]}")
        records = [json.loads(p.read_text()) for p in sorted(Path(out).glob("*.json"))]
    return records, wall, peak[0]


def _learning(record: dict) -> tuple:
    """What must agree between the two paths: per experiment, its kind and roll-outs to learn."""
    return tuple(record["kinds"]), tuple(record.get("rollouts_to_learn", ()))


def _summary(learning: tuple) -> str:
    """``k/n, mean`` of one record's learning (:func:`_learning`)."""
    kinds, rtl = learning
    got = [r for r in rtl if r is not None]
    k = sum(kind == "learned" for kind in kinds)
    mean = f"{sum(got) / len(got):.2f}" if got else "-"
    return f"{k}/{len(kinds)}, {mean}"


def compare_paths(args: argparse.Namespace) -> None:
    """``--paths A B`` (two inner-loop paths) or ``--checkouts A B`` (two source checkouts):
    each task on both, in turn, side by side."""
    variants: dict[str, tuple[list[str], Path | None, tuple[str, ...]]]
    if args.checkouts:
        a, b = (str(c) for c in args.checkouts)
        variants = {a: ([], args.checkouts[0], ()), b: ([], args.checkouts[1], ())}
        what = "two checkouts"
    elif args.backends:
        a, b = args.backends
        variants = {x: ([], None, ("--backend", x)) for x in args.backends}
        what = "two backends"
    else:
        a, b = args.paths
        variants = {p: ([f"physics.inner_loop={p}"], None, ()) for p in args.paths}
        what = "two inner-loop paths"
    if args.whole:
        compare_whole(args, variants, what, a, b)
        return
    rows, totals, same = [], {a: 0.0, b: 0.0}, True
    turn = 0
    for _ in range(args.repeats):
        for task in args.tasks:
            order = (a, b) if turn % 2 == 0 else (b, a)
            turn += 1
            walls, learned = {}, {}
            for path in order:
                sets, checkout, extra = variants[path]
                records, wall, _ = run_protocol(
                    args, [task], [*args.set, *sets], None, checkout, extra
                )
                walls[path] = wall
                learned[path] = _learning(records[0])
                totals[path] += wall
            agree = learned[a] == learned[b]
            same &= agree
            rows.append((task, order, walls, {v: _summary(learned[v]) for v in (a, b)}, agree))
    print(
        f"one-seed protocol on {what}, seed {args.seed}, {args.robot or 'lwr4'}, "
        f"{args.workers} workers x {args.jobs} jobs, {args.experiments} x {args.rollouts} per "
        f"task, settings {args.set}; each cell one protocol.py process (start-up included)\n"
    )
    print(f"| task | order | {a} (s) | {b} (s) | {a} / {b} | learned, mean roll-outs to learn "
          f"({a}; {b}) | records agree |")  # fmt: skip
    print("|---|---|---:|---:|---:|---|---|")
    for task, order, walls, learned_, agree in rows:
        print(f"| {task} | {' then '.join(order)} | {walls[a]:.1f} | {walls[b]:.1f} | "
              f"{walls[a] / walls[b]:.2f} | {learned_[a]}; {learned_[b]} | "
              f"{'yes' if agree else 'NO'} |")  # fmt: skip
    print(f"\ntotal: {a} {totals[a]:.0f} s, {b} {totals[b]:.0f} s, {a} / {b} = "
          f"{totals[a] / totals[b]:.2f}; learning records agree on every task: {same}")  # fmt: skip


def compare_whole(
    args: argparse.Namespace,
    variants: dict[str, tuple[list[str], Path | None, tuple[str, ...]]],
    what: str,
    a: str,
    b: str,
) -> None:
    """``--whole``: the whole protocol (every task, one seed) in one ``protocol.py`` process
    per variant, as a user runs it (its workers start once for every task), the variants in
    turn (A B, then B A on the next repeat); per repeat the two wall times and their ratio,
    and per task the learning of each."""
    walls: dict[str, list[float]] = {a: [], b: []}
    learned: dict[str, dict[str, tuple]] = {a: {}, b: {}}
    for rep in range(args.repeats):
        for v in (a, b) if rep % 2 == 0 else (b, a):
            sets, checkout, extra = variants[v]
            records, wall, _ = run_protocol(
                args, list(args.tasks), [*args.set, *sets], None, checkout, extra
            )
            walls[v].append(wall)
            learned[v] = {r["task"]: _learning(r) for r in records}
    print(
        f"one-seed protocol on {what}, seed {args.seed}, {args.robot or 'lwr4'}, "
        f"{args.workers} workers x {args.jobs} jobs, {args.experiments} x {args.rollouts} per "
        f"task, tasks {' '.join(args.tasks)}, settings {args.set}; each cell the whole "
        "protocol in one protocol.py process (start-up included)\n"
    )
    print(f"| repeat | {a} (s) | {b} (s) | {a} / {b} |")
    print("|---|---:|---:|---:|")
    for i, (wa, wb) in enumerate(zip(walls[a], walls[b], strict=True)):
        print(f"| {i + 1} | {wa:.1f} | {wb:.1f} | {wa / wb:.2f} |")
    ta, tb = sum(walls[a]), sum(walls[b])
    print(f"\ntotal: {a} {ta:.0f} s, {b} {tb:.0f} s, {a} / {b} = {ta / tb:.2f}\n")
    print(f"| task | learned, mean roll-outs to learn ({a}; {b}) | records agree |")
    print("|---|---|---|")
    for task in sorted(learned[a]):
        la, lb = learned[a][task], learned[b].get(task)
        sb = _summary(lb) if lb is not None else "-"
        print(f"| {task} | {_summary(la)}; {sb} | {'yes' if la == lb else 'no'} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=FIVE)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--jobs", type=int, default=1, help="protocol.py --jobs: records run at once (processes)"
    )
    ap.add_argument("-e", "--experiments", type=int, default=20)
    ap.add_argument("-r", "--rollouts", type=int, default=20)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--robot", default=None, help="the arm (configs/robots name or YAML; lwr4)")
    ap.add_argument(
        "--keep", type=Path, help="write the records to this new folder (default: a temporary one)"
    )
    ap.add_argument(
        "--paths",
        nargs=2,
        metavar=("A", "B"),
        choices=["python", "plugin"],
        help="time both inner-loop paths side by side (e.g. --paths python plugin)",
    )
    ap.add_argument(
        "--checkouts",
        nargs=2,
        type=Path,
        metavar=("A", "B"),
        help="time two source checkouts side by side (each its own benchmarks/protocol.py)",
    )
    ap.add_argument(
        "--backends",
        nargs=2,
        metavar=("A", "B"),
        help="time the protocol on two backends side by side (e.g. --backends pybullet mujoco)",
    )
    ap.add_argument(
        "--repeats", type=int, default=1, help="with --paths, --checkouts or --backends: rounds"
    )
    ap.add_argument(
        "--whole",
        action="store_true",
        help="with --paths, --checkouts or --backends: each variant runs every task in one "
        "protocol.py process (the protocol as run), instead of one process per task",
    )
    args = ap.parse_args()
    if args.keep is not None and args.keep.exists() and any(args.keep.iterdir()):
        sys.exit(f"--keep {args.keep}: not empty (protocol.py would skip its finished records)")

    if args.paths or args.checkouts or args.backends:
        compare_paths(args)
        return
    records, wall, peak = run_protocol(args, args.tasks, args.set, args.keep)

    size = f"{args.experiments} x {args.rollouts}"
    arm = args.robot or "lwr4"
    print(
        f"one-seed protocol, seed {args.seed}, {arm}, {args.workers} workers x {args.jobs} "
        f"jobs, {size} per task, settings {args.set}\n"
    )
    print("| task | learned | wall time |")
    print("|---|---|---|")
    for r in records:
        k = sum(kind == "learned" for kind in r["kinds"])
        print(f"| {r['task']} | {k}/{len(r['kinds'])} | {r['wall_time_s']:.0f} s |")
    print(f"\ntotal wall time {wall:.0f} s ({wall / 60:.2f} min; budget 5 min)")
    print(f"peak memory of the process tree (PSS) {peak / 2**20:.0f} MiB (budget 2 GB)")


if __name__ == "__main__":
    main()
