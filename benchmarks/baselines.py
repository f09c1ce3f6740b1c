"""Baselines against torchdoor: success within budget, episodes to first success and to learned.

Runs every method on the same tasks and seeds (see `baselines_methods.py` beside it for the
methods and the definitions) and prints one markdown table: median [IQR] over seeds, ``>B``
where a seed did not get there within its budget B, and the ratio of median episodes-to-learned
to torchdoor's.

    python benchmarks/baselines.py                                # door, seeds 0 1 2
    python benchmarks/baselines.py --tasks door drawer --seeds 0 1 2 3 4
    python benchmarks/baselines.py --methods torchdoor cmaes --budget-cmaes 400
    python benchmarks/baselines.py --budget-sac 200 --json runs/baselines.json

Default budgets (training episodes per seed): torchdoor, PI² without controller and controller
only 20 roll-outs (the paper's); CMA-ES 200 roll-outs (popsize 14, so 196); SAC 100 episodes
(~12k env steps at most, about 3-6 min per seed on 2 shared cores); PPO 200 episodes.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import torch
from baselines_methods import METHODS, format_table, run_method, summarize  # beside this script

DEFAULT_BUDGETS = {
    "torchdoor": 20,
    "pi2_no_controller": 20,
    "controller_only": 20,
    "cmaes": 200,
    "sac": 100,
    "ppo": 200,
}


def _available(method: str) -> bool:
    try:
        if method == "cmaes":
            import cma  # noqa: F401
        elif method in ("sac", "ppo"):
            import gymnasium  # noqa: F401
            import stable_baselines3  # noqa: F401
    except ImportError:
        return False
    return True


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tasks", nargs="+", default=["door"], help="task names or YAML paths")
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    for m in METHODS:
        p.add_argument(
            f"--budget-{m.replace('_', '-')}",
            dest=f"budget_{m}",
            type=int,
            default=DEFAULT_BUDGETS[m],
            help=f"training episodes per seed for {m} (default {DEFAULT_BUDGETS[m]})",
        )
    p.add_argument("--eval-every", type=int, default=5, help="SB3: evaluate every n episodes")
    p.add_argument("--workers", type=int, default=0, help="simulation processes (PI², CMA-ES)")
    p.add_argument("--config", type=Path, default=None, help="learner YAML (configs/learn.yaml)")
    p.add_argument("--json", type=Path, default=None, help="also write per-seed results here")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    torch.set_num_threads(args.threads)
    warnings.filterwarnings("ignore", message=".*normalized.*")
    results = []
    t_all = time.monotonic()
    for task in args.tasks:
        for method in args.methods:
            if not _available(method):
                print(f"skipping {method}: its package is not installed", file=sys.stderr)
                continue
            budget = getattr(args, f"budget_{method}")
            for seed in args.seeds:
                r = run_method(
                    method,
                    task,
                    seed,
                    budget,
                    n_workers=args.workers,
                    eval_every=args.eval_every,
                    config=args.config,
                )
                results.append(r)
                print(
                    f"{r.task} {method} seed {seed}: learned {r.learned}, first success "
                    f"{r.first_success}, {r.wall_s:.1f} s {r.notes}",
                    file=sys.stderr,
                    flush=True,
                )
    rows = summarize(results)
    print(format_table(rows))
    print(f"\ntotal wall time {time.monotonic() - t_all:.0f} s; command: {' '.join(sys.argv)}")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(
            json.dumps(
                {"results": [r.to_dict() for r in results], "rows": rows}, indent=2, default=str
            )
            + "\n"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
