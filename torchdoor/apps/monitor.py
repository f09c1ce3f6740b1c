"""TensorBoard logging and the paper's figures (Fig. 2: terminal cost; Fig. 4: force profiles).

Scalars are means, percentiles or costs, which TensorBoard's smoothing draws faithfully; the
0/1 greedy success of each experiment is an image instead (a grid of experiments x roll-outs),
which no smoothing can turn into a 0.94. Figures are tagged as the paper's (``Fig. 2 …``,
``Fig. 4 …``) and drawn at 840 x 520 px with integer roll-out ticks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import torch
from matplotlib.ticker import MaxNLocator
from torch import Tensor
from torch.utils.tensorboard import SummaryWriter

from torchdoor.effort import FIGURES
from torchdoor.interface import FAULT_NAMES
from torchdoor.training.algorithm import CycleRecord

AXES = ("x", "y", "z", "rx", "ry", "rz")
FIGURE_SIZE = (8.4, 5.2)  # inches at TensorBoard's 100 dpi: 840 x 520 px
FIG2_TAG = "Fig. 2 terminal cost"
FIG4_TAG = "Fig. 4 learned force profiles"
SUCCESS_TAG = "greedy success per experiment"


def log_cycle(
    writer: SummaryWriter, rec: CycleRecord, per_experiment: ExperimentWriters | None = None
) -> None:
    """Scalars of one learning cycle, step = roll-out count (1-based).

    Groups, in TensorBoard's (alphabetical) order, the learning curves first: ``explore/*`` and
    ``greedy/*`` (means over experiments; the terminal cost also as 10th/50th/90th percentiles
    and as a histogram over experiments), then ``policy_effort/*`` (the wrench figures of
    :mod:`torchdoor.effort`, median over experiments of the exploring roll-outs, median and
    90th percentile of the greedy ones). ``per_experiment``: the writers of
    :class:`ExperimentWriters`; each gets its experiment's ``per_experiment/<signal>``
    (:data:`PER_EXPERIMENT`), so TensorBoard draws one chart per signal with one colour per
    experiment (it colours by run). Each experiment's 0/1 greedy success is the image
    :func:`success_figure`, not a scalar.
    """
    step = rec.index + 1
    cost = rec.terminal_cost.float()
    writer.add_scalar("explore/terminal_cost", cost.mean().item(), step)
    for q in (10, 50, 90):
        writer.add_scalar(f"explore/terminal_cost_p{q}", cost.quantile(q / 100).item(), step)
    writer.add_histogram("explore/terminal_cost_over_experiments", cost, step)
    writer.add_scalar("explore/total_cost", rec.total_cost.mean().item(), step)
    writer.add_scalar("explore/opening", rec.opening.mean().item(), step)
    writer.add_scalar("explore/success_rate", rec.success.float().mean().item(), step)
    writer.add_scalar("explore/time_to_open", rec.time_to_open.mean().item(), step)
    writer.add_scalar("explore/controller_fraction", rec.controller_fraction.mean().item(), step)
    writer.add_scalar("explore/faults", (rec.fault != 0).sum().item(), step)
    writer.add_scalar("explore/sigma2", rec.sigma2, step)
    if rec.effort is not None:  # how hard and how smoothly it pushed (torchdoor.effort)
        for name in FIGURES:
            writer.add_scalar(
                f"policy_effort/explore_{name}_median", rec.effort[name].median().item(), step
            )
    if per_experiment is not None:
        per_experiment.log(step, terminal_cost=rec.terminal_cost, opening=rec.opening,
                           time_to_open=rec.time_to_open)  # fmt: skip
    if rec.greedy is not None:
        g = rec.greedy
        writer.add_scalar("greedy/success_rate", g["success"].float().mean().item(), step)
        writer.add_scalar("greedy/terminal_cost", g["terminal_cost"].mean().item(), step)
        writer.add_scalar("greedy/total_cost", g["total_cost"].mean().item(), step)
        writer.add_scalar("greedy/opening", g["opening"].mean().item(), step)
        writer.add_scalar("greedy/time_to_open", g["time_to_open"].mean().item(), step)
        for name in [*FIGURES, "commanded_peak_force"]:
            if name in g:
                writer.add_scalar(
                    f"policy_effort/greedy_{name}_median", g[name].median().item(), step
                )
                writer.add_scalar(
                    f"policy_effort/greedy_{name}_p90", g[name].float().quantile(0.9).item(), step
                )
        if per_experiment is not None:
            per_experiment.log(step, greedy_terminal_cost=g["terminal_cost"])


PER_EXPERIMENT = ("terminal_cost", "opening", "time_to_open", "greedy_terminal_cost")


class ExperimentWriters:
    """One TensorBoard run per experiment, ``RUN/eNN`` (E writers), holding only
    ``per_experiment/<signal>``: TensorBoard colours a chart's lines by run, so each experiment
    gets its own colour on every per-experiment chart (tags ``eNN_<signal>`` inside one run would
    all be drawn in the run's one colour). With ``tensorboard --logdir`` the run's parent folder
    they are listed as ``<run>/e00``, … under the run; the run-name filter (``e\\d+$``) hides
    them. ``purge_step``: as :class:`SummaryWriter`'s, for ``--resume``."""

    def __init__(self, logdir: Path, experiments: int, purge_step: int | None = None) -> None:
        self.writers = [
            SummaryWriter(str(logdir / f"e{e:02d}"), purge_step=purge_step)
            for e in range(experiments)
        ]

    def log(self, step: int, **signals: Tensor) -> None:
        """Write ``signals`` (name -> (E,)) as ``per_experiment/<name>`` of each experiment."""
        for name, values in signals.items():
            for writer, value in zip(self.writers, values.tolist(), strict=True):
                writer.add_scalar(f"per_experiment/{name}", value, step)

    def close(self) -> None:
        for writer in self.writers:
            writer.close()


def log_layout(writer: SummaryWriter) -> None:
    """TensorBoard's Custom Scalars tab for :func:`log_cycle`'s tags: the terminal cost over
    experiments as a 10–90 % band around the median, and each per-experiment signal of every
    experiment on one chart (the runs of :class:`ExperimentWriters`, one colour each)."""
    band = ["explore/terminal_cost_p50", "explore/terminal_cost_p10", "explore/terminal_cost_p90"]
    writer.add_custom_scalars(
        {
            "explore": {"terminal cost over experiments (median, 10-90 %)": ["Margin", band]},
            "per experiment": {
                name: ["Multiline", [rf"^per_experiment/{name}$"]] for name in PER_EXPERIMENT
            },
        }
    )


def log_hparams(
    writer: SummaryWriter, hparams: dict[str, Any], metrics: dict[str, float], step: int
) -> None:
    """The run's settings and results in TensorBoard's HParams tab, in this run itself.

    ``hparams``: name -> bool, int, float or str, each shown as its own type (a bool as
    true/false, not 1.0000: ``torch``'s ``add_hparams`` files a bool as a number); a list or
    tuple is shown as its text. TensorBoard's own summaries (``hparams_config_pb``,
    ``hparams_pb``) are written to this writer's file, so the run keeps one entry in the run
    list (``SummaryWriter.add_hparams`` writes a nested run).
    """
    from tensorboard.plugins.hparams import summary_v2 as hp

    values = {k: (str(list(v)) if isinstance(v, list | tuple) else v) for k, v in hparams.items()}
    values = {k: v for k, v in values.items() if v is not None}
    domains = {k: hp.Discrete([False, True]) for k, v in values.items() if isinstance(v, bool)}
    config = hp.hparams_config_pb(
        hparams=[hp.HParam(k, domains.get(k)) for k in values],
        metrics=[hp.Metric(k) for k in metrics],
    )
    file_writer = writer._get_file_writer()
    file_writer.add_summary(config)
    file_writer.add_summary(hp.hparams_pb(values))
    for key, value in metrics.items():
        writer.add_scalar(key, value, step)


def fault_messages(rec: CycleRecord) -> list[str]:
    """Human-readable lines for the faults of one cycle (exploration and greedy)."""
    out = []
    for kind, faults in (("exploration", rec.fault), ("greedy", None)):
        if kind == "greedy":
            if rec.greedy is None:
                continue
            faults = rec.greedy["fault"]
        for e, code in enumerate(faults.tolist()):
            if code:
                out.append(
                    f"roll-out {rec.index + 1}, experiment {e}: {kind} roll-out ended early "
                    f"({FAULT_NAMES.get(code, code)}); costed as a failure"
                )
    return out


def draw_costs(
    ax: plt.Axes, costs: Tensor, greedy_x: Tensor | None, greedy: Tensor | None, title: str
) -> None:
    """Fig. 2 into ``ax``: exploration terminal cost (R, E) over roll-outs (mean over the
    experiments, and the band between their 10th and 90th percentiles: a mean ± std band dips
    below zero for a cost that cannot) and, if given, the greedy evaluations' mean (G, E) at
    roll-outs ``greedy_x``."""
    x = torch.arange(1, costs.shape[0] + 1)
    costs = costs.float()
    lo, hi = costs.quantile(0.1, dim=1), costs.quantile(0.9, dim=1)  # a band costs stay inside
    ax.plot(x, costs.mean(1), color="tab:red", label="exploration (mean)")
    ax.fill_between(x, lo, hi, color="tab:red", alpha=0.25, label="10–90 % of experiments")
    if greedy is not None and greedy_x is not None and len(greedy_x):
        ax.plot(greedy_x, greedy.mean(1), color="tab:blue", ls="--", label="greedy (mean)")
    ax.set_xlabel("roll-out")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_title(title)


def cost_figure(history: list[CycleRecord], title: str) -> plt.Figure:
    """Fig. 2 of the paper: terminal cost over roll-outs, mean and 10–90 % band (experiments)."""
    costs = torch.stack([h.terminal_cost for h in history])  # (R, E)
    greedy = [h.greedy["terminal_cost"] for h in history if h.greedy is not None]
    gx = torch.tensor([h.index + 1 for h in history if h.greedy is not None])
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    draw_costs(ax, costs, gx, torch.stack(greedy) if greedy else None, title)
    ax.set_ylabel("terminal cost")
    ax.legend(fontsize=10)
    fig.tight_layout()
    return fig


def draw_forces(
    axes: list[plt.Axes], weights: Tensor, basis: Any, episode_length: float, title: str
) -> None:
    """Fig. 4 into one axes per dimension: learned profiles (E, D, M) over the phase's time,
    mean and std over experiments."""
    T = 200
    t = torch.linspace(0, episode_length, T)
    s = torch.exp(-basis.alpha_s * t / episode_length)
    with torch.no_grad():
        f = basis.evaluate(weights, s, grid=True)  # (E, D, T)
    for d, ax in enumerate(axes[: f.shape[1]]):
        mean, std = f[:, d].mean(0), f[:, d].std(0, unbiased=False)
        ax.plot(t, mean, color="tab:red")
        ax.fill_between(t, mean - std, mean + std, color="tab:red", alpha=0.25)
        unit = "N" if d < 3 else "N m"
        ax.set_ylabel(f"{'F' if d < 3 else 'M'}{AXES[d][-1]} ({unit})")
    axes[0].set_title(title)


def force_figure(weights: Tensor, basis: Any, episode_length: float, title: str) -> plt.Figure:
    """Fig. 4 of the paper: learned force profiles over the phase's time, mean and std (E)."""
    D = weights.shape[1]
    fig, axes = plt.subplots(D, 1, figsize=(FIGURE_SIZE[0], max(FIGURE_SIZE[1], 1.4 * D + 0.6)),
                             sharex=True)  # fmt: skip
    axes = [axes] if D == 1 else list(axes)
    draw_forces(axes, weights, basis, episode_length, title)
    axes[-1].set_xlabel("time at nominal phase (s)")
    fig.tight_layout()
    return fig


FIGURE_EVERY = 5  # roll-outs between the figures refreshed in TensorBoard during a run


def log_figures(
    writer: SummaryWriter, learner: Any, episode_length: float, name: str, step: int
) -> None:
    """Fig. 2, Fig. 4 and the greedy successes of the learning so far, to TensorBoard's Images
    tab at ``step``."""
    if learner.history:
        writer.add_figure(FIG2_TAG, cost_figure(learner.history, f"{name}: terminal cost"), step)
        success = success_figure(learner.history, f"{name}: greedy success")
        if success is not None:
            writer.add_figure(SUCCESS_TAG, success, step)
    writer.add_figure(
        FIG4_TAG,
        force_figure(learner.weights, learner.basis, episode_length, f"{name}: learned forces"),
        step,
    )


def success_figure(history: list[CycleRecord], title: str) -> plt.Figure | None:
    """Each experiment's greedy evaluations as a grid (experiments x roll-outs): success,
    failure, or none that roll-out; ``None`` before the first evaluation."""
    rows = [(h.index + 1, h.greedy["success"]) for h in history if h.greedy is not None]
    if not rows:
        return None
    R = history[-1].index + 1
    E = rows[0][1].shape[0]
    grid = torch.full((E, R), float("nan"))
    for x, ok in rows:
        grid[:, x - 1] = ok.float()
    fig, ax = plt.subplots(figsize=FIGURE_SIZE)
    cmap = matplotlib.colors.ListedColormap(["tab:red", "tab:green"]).with_extremes(bad="white")
    ax.imshow(grid.numpy(), aspect="auto", cmap=cmap, vmin=0, vmax=1, interpolation="nearest",
              extent=(0.5, R + 0.5, E - 0.5, -0.5))  # fmt: skip
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("roll-out")
    ax.set_ylabel("experiment")
    ax.set_title(f"{title} (green: opened, red: did not)")
    fig.tight_layout()
    return fig


def save_figure(
    fig: plt.Figure, path: Path, writer: SummaryWriter | None, tag: str, step: int
) -> None:
    fig.savefig(path, dpi=120)
    if writer is not None:
        writer.add_figure(tag, fig, step)
    plt.close(fig)
