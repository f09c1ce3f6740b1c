"""A library's entries tried on other arms and in other worlds: which of its mechanisms each
entry opens, and what a new mechanism's first library tries would do (leave-one-out).

A library try is deterministic (an entry alone, no noise, the controller acting: what
``learner.library`` plays first), so trying every entry once on every mechanism tells exactly
what the tries of a run would give. For each ``ROBOT[:BACKEND]`` of ``--on``: the entries are
tried on the library's own mechanisms there (:func:`torchdoor.apps.library.evaluate`); then, for
each mechanism, the library without that mechanism's entries is ranked as a run would rank it
(``learner.library_order``, its own arm's tries deciding the order: the library as built), and
the table says whether its first and second tries open the mechanism on that arm.

    python benchmarks/library_transfer.py LIBRARY --on lwr4 iiwa panda lwr4:mujoco
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("library", type=Path, help="a library folder (python -m torchdoor.library)")
    p.add_argument("--on", nargs="+", default=["lwr4"], metavar="ROBOT[:BACKEND]")
    p.add_argument("--order", choices=["general", "cover"], default="general")
    p.add_argument("--tries", type=int, default=2)
    p.add_argument("--workers", type=int, default=2)
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    from torchdoor.apps.library import evaluate
    from torchdoor.training.library import Library, rank

    built = Library.load(args.library)  # its opens: the tries on its own arm, as built
    names = list(built.mechanisms())
    head = ["mechanism"]
    rows = {m: [m] for m in names}
    for spec in args.on:
        robot, _, backend = spec.partition(":")
        there = copy.deepcopy(built)
        counts = evaluate(there, robot, backend or "pybullet", args.workers)
        head += [f"{spec}: entries that open it", f"{spec}: first {args.tries} tries (LOO)"]
        for m in names:
            loo = built.without_task(m)  # ranked with the library's own tries
            order = rank(loo, built.mechanisms()[m], args.order)[: args.tries]
            opened_there = {e.name: m in (e.opens or {}) for e in there.entries}
            hits = ["opens" if opened_there[loo.entries[i].name] else "no" for i in order]
            rows[m] += [f"{counts[m]}/{len(there)}", ", ".join(hits)]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for m in names:
        print("| " + " | ".join(rows[m]) + " |")
    print(f"library {args.library} ({len(built)} entries), order {args.order}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
