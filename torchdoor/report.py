"""``python -m torchdoor.report``: the paper's protocol on all five tasks, as a table and figures.

Runs every task of ``configs/tasks`` (or ``--tasks``) with E experiments x R roll-outs, one set
of learner settings, and writes to ``--out`` (default ``reports/``):

* ``paper_table.md`` — success rate and roll-outs to learn (mean ± std) per task beside the
  paper's figures (100 %, ~6, drawer ~10), plus wall time;
* ``fig2_terminal_cost.png`` — terminal cost over roll-outs, mean ± std (the paper's Fig. 2);
* ``fig4_force_profiles.png`` — learned force profiles, mean ± std (the paper's Fig. 4);
* one run folder per task (summary.json, policy.pt, TensorBoard events).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import torch

from torchdoor.config import ConfigError
from torchdoor.learn import DEFAULT_CONFIG, load_config, run
from torchdoor.sim.task import builtin_tasks, load_task

PAPER = {"drawer": "100 % / ~10"}
PAPER_DEFAULT = "100 % / ~6"
ORDER = ["door", "sliding_door", "cabinet_door", "drawer", "flap"]


def _row(name: str, s: dict) -> str:
    m, sd = s["mean_rollouts_to_learn"], s["std_rollouts_to_learn"]
    rtl = f"{m:.1f} ± {sd:.1f}" if m is not None else "–"
    return (
        f"| {name} | {100 * s['success_rate']:.0f} % | {rtl} | {PAPER.get(name, PAPER_DEFAULT)} | "
        f"{s['wall_time_s']:.0f} s |"
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m torchdoor.report", description=__doc__.split("\n")[0]
    )
    p.add_argument("--experiments", type=int, default=20)
    p.add_argument("--rollouts", type=int, default=20)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--tasks", default=None, help="comma-separated task names (default: all)")
    p.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--out", type=Path, default=Path("reports"))
    args = p.parse_args(argv)
    try:
        config = load_config(args.config, [*args.overrides, f"learner.rollouts={args.rollouts}"])
        names = (
            args.tasks.split(",")
            if args.tasks
            else sorted(builtin_tasks(), key=lambda n: ORDER.index(n) if n in ORDER else len(ORDER))
        )
        tasks = [load_task(n) for n in names]
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    results = {}
    for task in tasks:
        res = run(task, config, args.experiments, args.workers, args.seed, args.out / task.name)
        results[task.name] = res
        print(
            f"{task.name}: {res.summary['success_rate'] * 100:.0f} % success, "
            f"{res.summary['mean_rollouts_to_learn']} roll-outs to learn",
            flush=True,
        )
    total = time.monotonic() - t0
    lines = [
        f"Protocol: {args.experiments} experiments x {args.rollouts} roll-outs per task, seed "
        f"{args.seed}, {args.workers} worker processes, greedy evaluation after every "
        f"{config.learner.greedy_every} roll-out(s); one set of learner settings "
        f"({args.config.name}) for every task.",
        "",
        "| task | success | roll-outs to learn (mean ± std) | paper (success / to learn) | time |",
        "|---|---|---|---|---|",
    ]
    lines += [_row(n, r.summary) for n, r in results.items()]
    lines += ["", f"Total wall time: {total / 60:.1f} min."]
    table = "\n".join(lines) + "\n"
    (args.out / "paper_table.md").write_text(table)
    (args.out / "paper_table.json").write_text(
        json.dumps({n: r.summary for n, r in results.items()}, indent=2) + "\n"
    )
    _figures(results, config, args.out)
    print(table)
    return 0


def _figures(results: dict, config, out: Path) -> None:
    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 2.8), squeeze=False)
    for ax, (name, res) in zip(axes[0], results.items(), strict=True):
        h = res.learner.history
        c = torch.stack([r.terminal_cost for r in h])
        x = torch.arange(1, c.shape[0] + 1)
        m, s = c.mean(1), c.std(1, unbiased=False)
        ax.plot(x, m, color="tab:red")
        ax.fill_between(x, m - s, m + s, color="tab:red", alpha=0.25)
        ax.set_title(name)
        ax.set_xlabel("roll-out")
    axes[0][0].set_ylabel("terminal cost")
    fig.tight_layout()
    fig.savefig(out / "fig2_terminal_cost.png", dpi=120)
    plt.close(fig)

    T = 200
    ep = config.rollout.episode_length
    t = torch.linspace(0, ep, T)
    fig, axes = plt.subplots(3, n, figsize=(3.2 * n, 5.5), squeeze=False, sharex=True)
    for j, (name, res) in enumerate(results.items()):
        basis = res.learner.basis
        s = torch.exp(-basis.alpha_s * t / ep)
        f = basis.evaluate(res.learner.weights, s, grid=True)
        for d in range(3):
            ax = axes[d][j]
            m, sd = f[:, d].mean(0), f[:, d].std(0, unbiased=False)
            ax.plot(t, m, color="tab:red")
            ax.fill_between(t, m - sd, m + sd, color="tab:red", alpha=0.25)
            if j == 0:
                ax.set_ylabel(f"F{'xyz'[d]} (N)")
        axes[0][j].set_title(name)
        axes[2][j].set_xlabel("time at nominal phase (s)")
    fig.tight_layout()
    fig.savefig(out / "fig4_force_profiles.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
