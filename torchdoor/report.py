"""``python -m torchdoor.report``: the paper's protocol over tasks and seeds, with statistics.

Runs every task (default: the five of ``configs/tasks``; or names, YAML files and folders of YAML
files given to ``--tasks``) at every seed of ``--seeds`` with E experiments x R roll-outs and one
set of learner settings, and writes to ``--out`` (default ``reports/``):

* ``runs/<task>-s<seed>/`` — each run's folder (summary.json, policy.pt, TensorBoard events); a
  rerun with the same ``--out`` reuses every run whose summary.json matches the protocol;
* ``paper_table.md`` / ``.json`` — per task: learned k / n with its 95 % Wilson interval, mean
  roll-outs to learn with its 95 % t-interval, the 90th percentile (an experiment that never
  learned counts as > R), the misses by kind (never opened / opened, not learned / learned,
  lost), exploration faults and wall time, beside the paper's figures (100 %, ~6, drawer ~10);
* ``fig_learned_fraction.png`` — the fraction of experiments learned after each roll-out, one
  curve per task, the paper's ~6 / ~10 marked;
* ``fig2_terminal_cost.png`` / ``fig4_force_profiles.png`` — the paper's Fig. 2 and Fig. 4 for
  the first seed (from runs made by this invocation).

"Learned" is the README's definition: the greedy policy succeeds after that roll-out and in
every greedy evaluation after it.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import torch

from torchdoor.config import ConfigError, to_dict
from torchdoor.learn import DEFAULT_CONFIG, RunResult, load_config, run
from torchdoor.sim.task import TaskSpec, builtin_tasks, load_task
from torchdoor.stats import MISS_KINDS, mean_interval, percentile, wilson

PAPER = {"drawer": ("100 %", 10.0)}
PAPER_DEFAULT = ("100 %", 6.0)
ORDER = ["door", "sliding_door", "cabinet_door", "drawer", "flap"]


def expand_tasks(items: list[str] | None) -> list[str]:
    """Task arguments -> task names or file paths (folders give their ``*.yaml`` files)."""
    if not items:
        return sorted(builtin_tasks(), key=lambda n: ORDER.index(n) if n in ORDER else len(ORDER))
    out: list[str] = []
    for item in items:
        path = Path(item)
        if path.is_dir():
            files = sorted(path.glob("*.yaml"))
            if not files:
                raise ConfigError("folder holds no *.yaml task files", source=item)
            out += [str(f) for f in files]
        else:
            out.append(item)
    return out


def task_rows(summaries: dict[str, list[dict[str, Any]]], R: int) -> list[dict[str, Any]]:
    """Per task, the statistics of all its experiments over all seeds."""
    rows = []
    for name, ss in summaries.items():
        rtl = [r for s in ss for r in s["rollouts_to_learn"]]
        outcomes = [o for s in ss for o in s["outcomes"]]
        learned = [float(r) for r in rtl if r is not None]
        n, k = len(rtl), len(learned)
        lo, hi = wilson(k, n)
        p90 = percentile([float(r) if r is not None else R + 1.0 for r in rtl], 0.9)
        mlo, mhi = mean_interval(learned)
        rows.append(
            {
                "task": name,
                "seeds": [s["seed"] for s in ss],
                "learned": k,
                "experiments": n,
                "learned_ci95": [lo, hi],
                "mean_rollouts_to_learn": statistics.fmean(learned) if learned else None,
                "mean_ci95": [mlo, mhi] if k >= 2 else None,
                "p90_rollouts_to_learn": p90 if p90 <= R else None,
                "misses": {kind: outcomes.count(kind) for kind in MISS_KINDS},
                "exploration_faults": sum(s["exploration_faults"] for s in ss),
                "wall_time_s": sum(s["wall_time_s"] for s in ss),
            }
        )
    return rows


def markdown(rows: list[dict[str, Any]], R: int) -> str:
    head = (
        "| task | learned | 95 % CI | roll-outs to learn (95 % CI) | p90 | paper | never opened"
        " | opened, not learned | learned, lost | faults | time |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for r in rows:
        lo, hi = r["learned_ci95"]
        m = r["mean_rollouts_to_learn"]
        ci = r["mean_ci95"]
        rtl = "–" if m is None else f"{m:.1f}" + (f" ({ci[0]:.1f}–{ci[1]:.1f})" if ci else "")
        p90 = r["p90_rollouts_to_learn"]
        base = Path(r["task"]).stem
        paper = PAPER.get(base, PAPER_DEFAULT)
        miss = r["misses"]
        lines.append(
            f"| {base} | {r['learned']}/{r['experiments']} | {100 * lo:.0f}–{100 * hi:.0f} % "
            f"| {rtl} | {f'{p90:.0f}' if p90 is not None else f'>{R}'} "
            f"| {paper[0]} / ~{paper[1]:.0f} | {miss['never opened']} "
            f"| {miss['opened, not learned']} | {miss['learned, lost']} "
            f"| {r['exploration_faults']} | {r['wall_time_s'] / 60:.1f} min |"
        )
    return "\n".join(lines)


def learned_fraction_figure(summaries: dict[str, list[dict[str, Any]]], R: int, path: Path):
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    x = list(range(0, R + 1))
    for name, ss in summaries.items():
        rtl = [r for s in ss for r in s["rollouts_to_learn"]]
        frac = [sum(r is not None and r <= i for r in rtl) / len(rtl) for i in x]
        ax.step(x, frac, where="post", label=f"{Path(name).stem} (n={len(rtl)})")
    for v, label in ((6, "paper ~6"), (10, "paper drawer ~10")):
        if v > R:
            continue
        ax.axvline(v, color="grey", ls=":", lw=1)
        ax.text(v + 0.1, 0.02, label, color="grey", fontsize=7, rotation=90)
    ax.set_xlabel("roll-outs")
    ax.set_ylabel("fraction of experiments learned")
    ax.set_ylim(0, 1.02)
    ax.set_xlim(0, R)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _reusable(summary_path: Path, protocol: dict[str, Any]) -> dict[str, Any] | None:
    if not summary_path.is_file():
        return None
    s = json.loads(summary_path.read_text())
    done = s.get("protocol") == protocol and s.get("rollouts") == protocol["rollouts"]
    return s if done and "outcomes" in s else None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m torchdoor.report", description=__doc__.split("\n")[0]
    )
    p.add_argument("--experiments", type=int, default=20)
    p.add_argument("--rollouts", type=int, default=20)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seeds", type=int, nargs="+", default=[0], help="seeds [0]")
    p.add_argument(
        "--tasks", nargs="+", default=None, help="task names, YAML files or folders (default: all)"
    )
    p.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--out", type=Path, default=Path("reports"))
    args = p.parse_args(argv)
    try:
        config = load_config(args.config, [*args.overrides, f"learner.rollouts={args.rollouts}"])
        tasks: list[TaskSpec] = [load_task(n) for n in expand_tasks(args.tasks)]
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    protocol = {
        "experiments": args.experiments,
        "rollouts": args.rollouts,
        "config": to_dict(config),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    summaries: dict[str, list[dict[str, Any]]] = {}
    first: dict[str, RunResult] = {}
    for task in tasks:
        for seed in args.seeds:
            logdir = args.out / "runs" / f"{task.name}-s{seed}"
            summary = _reusable(logdir / "summary.json", protocol)
            if summary is None:
                res = run(task, config, args.experiments, args.workers, seed, logdir)
                summary = {**res.summary, "protocol": protocol}
                (logdir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
                if seed == args.seeds[0]:
                    first[task.name] = res
            summaries.setdefault(task.name, []).append(summary)
            print(
                f"{task.name} seed {seed}: {summary['success_rate'] * 100:.0f} % learned, "
                f"{summary['mean_rollouts_to_learn']} roll-outs to learn",
                flush=True,
            )
    total = time.monotonic() - t0
    rows = task_rows(summaries, args.rollouts)
    text = (
        f"Protocol: {args.experiments} experiments x {args.rollouts} roll-outs per task and "
        f"seed, seeds {args.seeds}, {args.workers} worker processes, greedy evaluation after "
        f"every {config.learner.greedy_every} roll-out(s); one set of learner settings "
        f"({args.config.name}{' + ' + ' '.join(args.overrides) if args.overrides else ''}) "
        f"for every task.\n\n{markdown(rows, args.rollouts)}\n\n"
        f"Wall time of this invocation: {total / 60:.1f} min.\n"
    )
    (args.out / "paper_table.md").write_text(text)
    (args.out / "paper_table.json").write_text(json.dumps(rows, indent=2) + "\n")
    learned_fraction_figure(summaries, args.rollouts, args.out / "fig_learned_fraction.png")
    if first:
        _figures(first, config, args.out)
    print(text)
    return 0


def _figures(results: dict[str, RunResult], config, out: Path) -> None:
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
        f = basis.evaluate(res.learner.policy_plan().weights, s, grid=True)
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
