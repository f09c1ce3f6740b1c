"""``python -m torchdoor.report``: the paper's protocol over tasks and seeds, with statistics.

A preset of :mod:`torchdoor.apps.sweep`: the same trials (one learning run per task and seed, one
set of learner settings), the same folders and tables, plus the paper's table and figures. Runs
every task (default: the shipped tasks, the paper's five first; or names, YAML files and folders of
YAML files given to ``--tasks``) at every seed of ``--seeds`` with E experiments x R roll-outs,
and writes to ``--out`` (default ``reports/``):

* ``trials/<task>-s<seed>-<hash>/`` — each run's folder (summary.json, policy.pt, TensorBoard
  events); a rerun with the same ``--out`` reuses every trial whose task, settings and protocol
  are unchanged (the hash names them);
* ``results.csv`` / ``results.md`` — the sweep's tables (one row per trial; per task);
* ``paper_table.md`` / ``.json`` — per task: learned k / n with its 95 % Wilson interval, mean
  roll-outs to learn with its 95 % t-interval, the 90th percentile (an experiment that never
  learned counts as > R), the misses by kind (never opened / opened, not learned / learned,
  lost), exploration faults, how hard the learned policies push (median / 90th percentile over
  experiments of the final greedy roll-out's peak force, RMS force and force rate,
  :mod:`torchdoor.effort`) and wall time, beside the paper's figures (100 %, ~6, drawer ~10);
* ``fig_learned_fraction.png`` — the fraction of experiments learned after each roll-out, one
  curve per task (one curve of all tasks for more than 12: a generated set), the paper's ~6 / ~10
  marked;
* ``fig2_terminal_cost.png`` / ``fig4_force_profiles.png`` — the paper's Fig. 2 and Fig. 4 for
  the first seed, one panel per task (the first 12), from its trials' summary.json and policy.pt.

Without ``--address`` the trials run one after the other in this process (no Ray needed); with
``--address auto`` or ``ray://host:port`` they run as Ray tasks on that cluster, exactly as
``torchdoor.apps.sweep`` runs them. "Learned" is the README's definition: the greedy policy succeeds
after that roll-out and in every greedy evaluation after it.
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
from matplotlib.ticker import MaxNLocator

from torchdoor.apps import monitor
from torchdoor.apps.library import LIBRARY_HELP
from torchdoor.apps.trials import Trial, TrialResult, aggregate, execute, plan_trials, write_csv
from torchdoor.backends import BACKENDS
from torchdoor.config import ConfigError
from torchdoor.robots import DEFAULT_ROBOT
from torchdoor.stats import MISS_KINDS, markdown_table, mean_interval, percentile, wilson
from torchdoor.storage import load_tensors
from torchdoor.training.settings import DEFAULT_CONFIG, Config, library_setting

PAPER = {"drawer": ("100 %", 10.0)}
PAPER_DEFAULT = ("100 %", 6.0)

__all__ = ["main", "markdown", "paper_figures", "task_rows"]


def task_rows(
    summaries: dict[tuple[str, str], list[dict[str, Any]]], R: int
) -> list[dict[str, Any]]:
    """Per (robot, task), the statistics of all its experiments over all seeds."""
    rows = []
    for (robot, name), ss in summaries.items():
        rtl = [r for s in ss for r in s["rollouts_to_learn"]]
        outcomes = [o for s in ss for o in s["outcomes"]]
        learned = [float(r) for r in rtl if r is not None]
        n, k = len(rtl), len(learned)
        lo, hi = wilson(k, n)
        p90 = percentile([float(r) if r is not None else R + 1.0 for r in rtl], 0.9)
        mlo, mhi = mean_interval(learned)
        rows.append(
            {
                "robot": robot,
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
                "final_greedy_effort": _effort_quantiles(ss),
            }
        )
    return rows


FIGURE_WIDTH = 8.4  # inches at the figures' 120 dpi: at least 1008 px wide, as a learn run's
LEGEND_PT = 10  # legends and labels readable at the figure's own size
MAX_CURVES = 12  # tasks drawn one by one in the figures; more are pooled (or left out of Fig. 2/4)
EFFORT_COLUMNS = ("peak_force", "rms_force", "force_rate", "time_to_open")


def _effort_quantiles(ss: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Median and 90th percentile over all experiments of the final greedy roll-outs' wrench
    figures (``summary.json``'s ``final_greedy_effort``; runs without them are left out)."""
    values: dict[str, list[float]] = {}
    for s in ss:
        for name, vs in (s.get("final_greedy_effort") or {}).items():
            values.setdefault(name, []).extend(vs)
    return {
        name: {"median": statistics.median(vs), "p90": percentile(vs, 0.9)}
        for name, vs in values.items()
        if vs
    }


def _median_p90(effort: dict[str, dict[str, float]], name: str) -> str:
    q = effort.get(name)
    return "–" if q is None else f"{q['median']:.1f} / {q['p90']:.1f}"


def markdown(rows: list[dict[str, Any]], R: int) -> str:
    head = ["robot", "task", "learned", "95 % CI", "roll-outs to learn (95 % CI)", "p90",
            "paper", "never opened", "opened, not learned", "learned, lost", "faults",
            "peak force (N)", "RMS force (N)", "force rate (N/s)", "time to open (s)",
            "time"]  # fmt: skip
    cells = []
    for r in rows:
        lo, hi = r["learned_ci95"]
        m = r["mean_rollouts_to_learn"]
        ci = r["mean_ci95"]
        rtl = "–" if m is None else f"{m:.2f}" + (f" ({ci[0]:.2f}–{ci[1]:.2f})" if ci else "")
        p90 = r["p90_rollouts_to_learn"]
        base = Path(r["task"]).stem
        paper = PAPER.get(base, PAPER_DEFAULT)
        miss = r["misses"]
        cells.append(
            [
                r.get("robot", DEFAULT_ROBOT),
                base,
                f"{r['learned']}/{r['experiments']}",
                f"{100 * lo:.0f}–{100 * hi:.0f} %",
                rtl,
                f"{p90:.0f}" if p90 is not None else f">{R}",
                f"{paper[0]} / ~{paper[1]:.0f}",
                *(miss[kind] for kind in MISS_KINDS),
                r["exploration_faults"],
                *(_median_p90(r.get("final_greedy_effort", {}), k) for k in EFFORT_COLUMNS),
                f"{r['wall_time_s'] / 60:.1f} min",
            ]
        )
    return markdown_table(head, cells)


def learned_fraction_figure(
    summaries: dict[tuple[str, str], list[dict[str, Any]]], R: int, path: Path
) -> None:
    robots = {robot for robot, _ in summaries}
    width = max(FIGURE_WIDTH, 6.0 * len(robots))
    fig, axes = plt.subplots(1, len(robots), figsize=(width, 4.2), squeeze=False, sharey=True)
    x = list(range(0, R + 1))
    order = sorted(robots, key=lambda r: (r != DEFAULT_ROBOT, r))
    for ax, robot in zip(axes[0], order, strict=True):
        per_task = {t: ss for (r, t), ss in summaries.items() if r == robot}
        if len(per_task) > MAX_CURVES:  # a generated set: one curve of all its tasks
            per_task = {f"all {len(per_task)} tasks": [s for ss in per_task.values() for s in ss]}
        _learned_fraction(ax, per_task, x, R)
        ax.set_title(robot)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # roll-outs are whole
    axes[0][0].set_ylabel("fraction of experiments learned")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _learned_fraction(ax: plt.Axes, summaries: dict[str, list[dict[str, Any]]], x, R) -> None:
    for name, ss in summaries.items():
        rtl = [r for s in ss for r in s["rollouts_to_learn"]]
        frac = [sum(r is not None and r <= i for r in rtl) / len(rtl) for i in x]
        ax.step(x, frac, where="post", label=f"{Path(name).stem} (n={len(rtl)})")
    for v, label in ((6, "paper ~6"), (10, "paper drawer ~10")):
        if v > R:
            continue
        ax.axvline(v, color="grey", ls=":", lw=1)
        ax.text(v + 0.1, 0.02, label, color="grey", fontsize=LEGEND_PT, rotation=90)
    ax.set_xlabel("roll-outs")
    ax.set_ylim(0, 1.02)
    ax.set_xlim(0, R)
    ax.legend(fontsize=LEGEND_PT, loc="lower right")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m torchdoor.report", description=__doc__.split("\n")[0]
    )
    p.add_argument("--experiments", type=int, default=20, help="experiments per task and seed [20]")
    p.add_argument("--rollouts", type=int, default=20, help="roll-outs per experiment [20]")
    p.add_argument("--workers", type=int, default=2, help="simulation processes per trial")
    p.add_argument("--seeds", type=int, nargs="+", default=[0], help="seeds [0]")
    p.add_argument(
        "--tasks", nargs="+", default=None, help="task names, YAML files or folders (default: all)"
    )
    p.add_argument(
        "--config",
        type=Path,
        default=DEFAULT_CONFIG,
        help="the learner's settings file (default: the shipped learn.yaml)",
    )
    p.add_argument(
        "--robots",
        "--robot",
        nargs="+",
        default=None,
        help="the arms (configs/robots names or YAML files; default lwr4)",
    )
    p.add_argument(
        "--backend",
        default="pybullet",
        choices=sorted(BACKENDS),
        help="the engine every trial learns in (default pybullet)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a setting for every trial (repeatable), e.g. learner.sigma2=30",
    )
    p.add_argument("--library", default=None, metavar="DIR", help=LIBRARY_HELP)
    p.add_argument("--out", type=Path, default=Path("reports"),
                   help="the report's folder: tables, figures, trials/ [reports]")  # fmt: skip
    p.add_argument("--address", default=None, help="run the trials on this Ray cluster")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--page",
        type=Path,
        default=None,
        help="also write the results as a page (markdown with the command and commit, the "
        "learned-fraction figure beside it), e.g. docs/results.md",
    )
    args = p.parse_args(argv)
    if args.library is not None:
        args.overrides.append(f"learner.library={library_setting(args.library)}")
    torch.set_num_threads(1)  # the learner's small tensors, the cores to the workers (learn.main)
    try:
        if args.experiments < 1 or args.rollouts < 1 or args.workers < 0:
            raise ConfigError("experiments and rollouts must be >= 1, workers >= 0", source="args")
        trials = [
            t
            for robot in args.robots or [None]
            for t in plan_trials(
                args.tasks,
                args.seeds,
                [],
                args.overrides,
                args.experiments,
                args.rollouts,
                None if args.config == DEFAULT_CONFIG else args.config,
                robot=robot,
                backend=args.backend,
            )
        ]
        config = trials[0].load_config()
        args.out.mkdir(parents=True, exist_ok=True)
        t0 = time.monotonic()
        results = execute(
            trials,
            args.out,
            args.workers,
            args.address,
            progress=not args.no_progress,
            use_ray=args.address is not None,
        )
    except (ConfigError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    total = time.monotonic() - t0
    write_csv(results, [], args.out / "results.csv")
    (args.out / "results.md").write_text(aggregate(results, []))
    summaries: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in results:
        if r.status != "failed":
            key = (r.summary.get("robot", DEFAULT_ROBOT), r.trial.task_name)
            summaries.setdefault(key, []).append(r.summary)
    rows = task_rows(summaries, args.rollouts)
    overrides = " + " + " ".join(args.overrides) if args.overrides else ""
    arms = "; ".join(
        f"{a.name}: {a.description}" for a in dict.fromkeys(t.load_robot() for t in trials)
    )
    engine = "" if args.backend == "pybullet" else f", in {args.backend}"
    text = (
        f"Protocol ({arms}{engine}): "
        f"{args.experiments} experiments x {args.rollouts} roll-outs per task and "
        f"seed, seeds {args.seeds}, {args.workers} worker processes, greedy evaluation after "
        f"every {config.learner.greedy_every} roll-out(s); one set of learner settings "
        f"({args.config.name}{overrides}) for every task.\n\n{markdown(rows, args.rollouts)}\n\n"
        'Force cells "a / b": the median / 90th percentile over experiments of each '
        "experiment's final greedy roll-out (peak and RMS force in N, force rate in N/s); "
        "time: the wall time of the task's trials.\n\n"
        f"Wall time of this invocation: {total / 60:.1f} min.\n"
    )
    (args.out / "paper_table.md").write_text(text)
    (args.out / "paper_table.json").write_text(json.dumps(rows, indent=2) + "\n")
    if summaries:
        learned_fraction_figure(summaries, args.rollouts, args.out / "fig_learned_fraction.png")
        first = [r for r in results if r.status != "failed" and r.trial.seed == args.seeds[0]
                 and r.trial.robot == trials[0].robot]  # fmt: skip
        paper_figures(first[:MAX_CURVES], config, args.out)  # a panel per trial
    if args.page is not None:
        write_page(args.page, text, results, args.out, argv)
    print(text)
    written = [args.out / n for n in ("paper_table.md", "paper_table.json", "results.csv",
                                      "results.md", "fig_learned_fraction.png")]  # fmt: skip
    written += sorted(args.out.glob("fig*_*.png"))
    names = ", ".join(str(p) for p in dict.fromkeys(written) if p.is_file())
    print(f"written: {names}; each trial's run folder in {args.out / 'trials'}")
    if args.page is not None:
        print(f"page: {args.page}")
    failed = [r for r in results if r.status == "failed"]
    for r in failed:
        print(f"failed: {r.trial.trial_id}: {r.error}", file=sys.stderr)
    return 1 if failed else 0


def write_page(
    page: Path, table: str, results: list[TrialResult], out: Path, argv: list[str] | None
) -> None:
    """The results as a page of their own: the command that made them, the torchdoor commit
    every trial ran (from their ``summary.json``), the table, and ``fig_learned_fraction.png``
    copied beside the page as ``<page>_learned_fraction.png``."""
    import shutil

    args = sys.argv[1:] if argv is None else argv
    command = " ".join(["python -m torchdoor.report", *args])
    commits = sorted(
        {str(r.summary.get("git_commit"))[:7] for r in results if r.status != "failed"}
    )
    page.parent.mkdir(parents=True, exist_ok=True)
    figure = out / "fig_learned_fraction.png"
    image = ""
    if figure.is_file():
        # named after the page, so that two pages in one folder keep their own figures
        copy = page.parent / f"{page.stem}_learned_fraction.png"
        shutil.copyfile(figure, copy)
        image = f"\n![learned fraction after each roll-out]({copy.name})\n"
    page.write_text(
        "# Results of this release\n\n"
        f"Made by `{command}` at torchdoor commit {', '.join(commits)} (each trial's "
        '`summary.json` records its commit); rerun it to regenerate this page. "Learned": the '
        "greedy policy succeeds after that roll-out and in every greedy evaluation after it. "
        "The force columns are the median / 90th percentile over experiments of each "
        "experiment's final greedy roll-out (`torchdoor.effort`: peak and RMS of the applied "
        "force, and the RMS of its rate of change, lower is smoother).\n\n"
        f"{table}{image}"
    )


def paper_figures(results: list[TrialResult], config: Config, out: Path) -> None:
    """Fig. 2 and Fig. 4, one panel per trial, from the trials' summary.json and policy.pt."""
    with_costs = [r for r in results if r.summary.get("terminal_cost")]
    if with_costs:
        fig, axes = plt.subplots(
            1,
            len(with_costs),
            figsize=(max(FIGURE_WIDTH, 4.2 * len(with_costs)), 3.6),
            squeeze=False,
        )
        for ax, r in zip(axes[0], with_costs, strict=True):
            s = r.summary
            greedy = s.get("greedy_terminal_cost") or None
            monitor.draw_costs(
                ax,
                torch.tensor(s["terminal_cost"]),
                torch.tensor(s["greedy_evaluated_after"]) if greedy else None,
                torch.tensor(greedy) if greedy else None,
                r.trial.task_name,
            )
        axes[0][0].set_ylabel("terminal cost")
        axes[0][0].legend(fontsize=LEGEND_PT)
        fig.tight_layout()
        fig.savefig(out / "fig2_terminal_cost.png", dpi=120)
        plt.close(fig)
    policies = [(r.trial, _policy_weights(out, r.trial)) for r in results]
    policies = [(t, w) for t, w in policies if w is not None]
    if not policies:
        return
    n, D = len(policies), max(w.shape[1] for _, w in policies)
    size = (max(FIGURE_WIDTH, 4.2 * n), 2.0 * D + 0.6)
    fig, axes = plt.subplots(D, n, figsize=size, squeeze=False, sharex=True)
    for j, (trial, w) in enumerate(policies):
        column = [axes[d][j] for d in range(D)]
        monitor.draw_forces(
            column, w, config.policy.basis(), config.rollout.episode_length, trial.task_name
        )
        for ax in column[w.shape[1] :]:
            ax.set_visible(False)
        column[-1].set_xlabel("time at nominal phase (s)")
    fig.tight_layout()
    fig.savefig(out / "fig4_force_profiles.png", dpi=120)
    plt.close(fig)


def _policy_weights(out: Path, trial: Trial) -> torch.Tensor | None:
    path = out / "trials" / trial.trial_id / "policy.pt"
    return load_tensors(path)["weights"] if path.is_file() else None


if __name__ == "__main__":
    sys.exit(main())
