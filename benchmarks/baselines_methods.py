"""Baselines against torchdoor on the same tasks and seeds (``benchmarks/baselines.py``).

Every runner learns one task from one seed within a budget of training episodes (roll-outs) and
returns a :class:`SeedResult` with

* ``first_success``: the 1-based count of training episodes up to and including the first that
  opened the mechanism (exploration / behaviour policy, whatever the method explores with);
* ``learned``: the training-episode count after which the method's deterministic policy (greedy
  RBF profile, SB3 ``deterministic=True``, CMA-ES mean) succeeded at every evaluation up to the
  end of the budget (torchdoor's "roll-outs to learn"), ``None`` if it did not end learned;
* ``success``: ``learned is not None``.

Methods:

``torchdoor``
    :class:`torchdoor.training.algorithm.Learner` with ``configs/learn.yaml`` (the reference row);
    a greedy roll-out after every roll-out.
``pi2_no_controller``
    the same learner and RBF force policy with ``policy.explore_with_controller=false``: PI²
    explores with weight noise only, no compliant controller.
``controller_only``
    ``learner.sigma2=0``: no exploration noise, so the controller alone acts; with zero initial
    weights nothing ever pushes, the tool never moves and the controller never engages.
``cmaes``
    CMA-ES (``cma``) on the same D x M RBF weights, sigma0 = sqrt(50) N; every candidate is one
    greedy roll-out of the RBF policy (no controller, no noise) costed with
    :func:`torchdoor.costs.rollout_costs`; a generation (plus its mean, the evaluation) runs as
    one batched plan.
``sac``, ``ppo``
    stable-baselines3 on :class:`torchdoor.apps.envs.DoorEnv` (force action rescaled to [-1, 1],
    observation without mechanism state, the same costs as rewards), deterministic evaluation
    every ``eval_every`` training episodes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from torchdoor.backends.workers import BatchedSimulator
from torchdoor.interface import FAULT_NONE
from torchdoor.rollout.protocol import SimSetup
from torchdoor.stats import learned_after, markdown_table
from torchdoor.tasks.schema import TaskSpec, load_task
from torchdoor.training.algorithm import Learner
from torchdoor.training.settings import DEFAULT_CONFIG, Config, load_config

METHODS: tuple[str, ...] = (
    "torchdoor",
    "pi2_no_controller",
    "controller_only",
    "cmaes",
    "sac",
    "ppo",
)
OVERRIDES: dict[str, list[str]] = {
    "torchdoor": [],
    "pi2_no_controller": ["policy.explore_with_controller=false"],
    "controller_only": ["learner.sigma2=0"],
}


@dataclass
class SeedResult:
    """One method, task and seed. Episode counts are 1-based training episodes."""

    method: str
    task: str
    seed: int
    budget: int
    success: bool
    first_success: int | None
    learned: int | None
    wall_s: float
    eval_every: int = 1
    evaluations: list[tuple[int, bool]] = field(default_factory=list)
    notes: str = ""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _task(task: str | Path | TaskSpec) -> TaskSpec:
    return task if isinstance(task, TaskSpec) else load_task(task)


def _config(config: Config | str | Path | None, overrides: list[str] | None = None) -> Config:
    if isinstance(config, Config):
        if overrides:
            from torchdoor.config import apply_overrides, from_mapping, to_dict

            data = to_dict(config)
            apply_overrides(data, overrides)
            return from_mapping(Config, data, source="<config> + overrides")
        return config
    return load_config(DEFAULT_CONFIG if config is None else config, overrides)


# --------------------------------------------------------------------------- PI² family


def run_learner(
    task: str | Path | TaskSpec,
    seed: int,
    budget: int = 20,
    method: str = "torchdoor",
    overrides: list[str] | None = None,
    config: Config | str | Path | None = None,
    n_workers: int = 0,
) -> SeedResult:
    """torchdoor's Learner (E = 1) for ``budget`` roll-outs, greedy after every roll-out.

    ``method`` picks the overrides of :data:`OVERRIDES` (``torchdoor``, ``pi2_no_controller``,
    ``controller_only``); ``overrides`` are added after them.
    """
    spec = _task(task)
    ov = [*OVERRIDES.get(method, []), *(overrides or [])]
    ov += [f"learner.rollouts={budget}", "learner.greedy_every=1"]
    cfg = _config(config, ov)
    t0 = time.monotonic()
    learner = Learner(cfg, spec.target, 1, n_dims=6 if spec.learn_torques else 3, seed=seed)
    setup = SimSetup(spec, cfg.physics, cfg.rollout, cfg.controller, cfg.policy)
    first: int | None = None
    with BatchedSimulator(setup, 1, n_workers=n_workers) as sim:
        for rec in learner.learn(sim, budget):
            ok = bool(rec.success[0]) and int(rec.fault[0]) == FAULT_NONE
            if first is None and ok:
                first = rec.index + 1
    idx, mat = learner.greedy_success_matrix()
    evaluations = [(i, bool(mat[j, 0])) for j, i in enumerate(idx)]
    learned = learner.rollouts_to_learn()[0]
    return SeedResult(
        method=method,
        task=spec.name,
        seed=seed,
        budget=budget,
        success=learned is not None,
        first_success=first,
        learned=learned,
        wall_s=time.monotonic() - t0,
        evaluations=evaluations,
    )


# --------------------------------------------------------------------------- CMA-ES


def run_cmaes(
    task: str | Path | TaskSpec,
    seed: int,
    budget: int = 200,
    sigma0: float = math.sqrt(50.0),
    popsize: int | None = None,
    config: Config | str | Path | None = None,
    n_workers: int = 0,
) -> SeedResult:
    """CMA-ES on the RBF weights (D x M), each candidate one greedy roll-out.

    ``budget`` counts candidate roll-outs (training episodes); the generation's mean is rolled
    out alongside as the evaluation (not counted, like torchdoor's greedy roll-outs).
    """
    import cma

    spec = _task(task)
    cfg = _config(config)
    D = 6 if spec.learn_torques else 3
    M = cfg.policy.n_kernels
    t0 = time.monotonic()
    opts: dict[str, Any] = {"seed": 100_003 + seed, "verbose": -9}
    if popsize is not None:
        opts["popsize"] = popsize
    es = cma.CMAEvolutionStrategy([0.0] * (D * M), sigma0, opts)
    pop = int(es.popsize)
    n_gen = max(1, budget // pop)
    E = pop + 1
    learner = Learner(cfg, spec.target, E, n_dims=D, seed=seed)  # plan builder and costs only
    setup = SimSetup(spec, cfg.physics, cfg.rollout, cfg.controller, cfg.policy)
    first: int | None = None
    evaluations: list[tuple[int, bool]] = []
    with BatchedSimulator(setup, E, n_workers=n_workers) as sim:
        for g in range(n_gen):
            xs = es.ask()
            w = torch.from_numpy(np.stack([*xs, es.mean])).to(torch.float32).view(E, D, M)
            learner.weights = w
            r = sim.run(learner.plan(greedy=True))
            step, terminal = learner.costs(r)
            total = (terminal + step.sum(-1)).double()
            total = torch.nan_to_num(total, nan=1e6, posinf=1e6)
            es.tell(xs, total[:pop].tolist())
            ok = (r.success & (r.fault == FAULT_NONE)).tolist()
            if first is None:
                hits = [i for i in range(pop) if ok[i]]
                if hits:
                    first = g * pop + hits[0] + 1
            evaluations.append(((g + 1) * pop, bool(ok[pop])))
    learned = learned_after(evaluations)
    return SeedResult(
        method="cmaes",
        task=spec.name,
        seed=seed,
        budget=n_gen * pop,
        success=learned is not None,
        first_success=first,
        learned=learned,
        wall_s=time.monotonic() - t0,
        eval_every=pop,
        evaluations=evaluations,
        notes=f"popsize {pop}, {n_gen} generations, sigma0 {sigma0:.2f}",
    )


# --------------------------------------------------------------------------- stable-baselines3


def _sb3_model(algo: str, env: Any, seed: int, episode_steps: int, **kwargs: Any) -> Any:
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.logger import Logger

    if algo == "sac":
        params: dict[str, Any] = {"learning_starts": 100}
        params.update(kwargs)
        model = SAC("MlpPolicy", env, seed=seed, verbose=0, device="cpu", **params)
    elif algo == "ppo":
        # an update every 5 episodes (SB3's 2048 steps would be 17 episodes of 120 steps)
        params = {"n_steps": 5 * episode_steps, "batch_size": episode_steps}
        params.update(kwargs)
        model = PPO("MlpPolicy", env, seed=seed, verbose=0, device="cpu", **params)
    else:
        raise ValueError(f"unknown stable-baselines3 algorithm {algo!r} (sac or ppo)")
    # a logger with no outputs: SB3's default one makes a /tmp/SB3-<time> folder per model
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def run_sb3(
    algo: str,
    task: str | Path | TaskSpec,
    seed: int,
    budget: int = 100,
    eval_every: int = 5,
    config: Config | str | Path | None = None,
    observe_mechanism: bool = False,
    model_kwargs: dict[str, Any] | None = None,
    progress: Callable[[int, bool], None] | None = None,
) -> SeedResult:
    """SAC or PPO on :class:`torchdoor.apps.envs.DoorEnv` for ``budget`` training episodes.

    A deterministic evaluation episode (separate env) runs after every ``eval_every`` training
    episodes and after the last one.
    """
    from gymnasium.wrappers import RescaleAction
    from stable_baselines3.common.callbacks import BaseCallback

    from torchdoor.apps.envs import DoorEnv

    spec = _task(task)
    cfg = _config(config)
    t0 = time.monotonic()
    kw = {"config": cfg, "observe_mechanism": observe_mechanism}
    ep_len = cfg.rollout.episode_length

    def make() -> Any:
        raw = DoorEnv(spec, episode_length=ep_len, **kw)
        one = np.ones(raw.action_space.shape, dtype=np.float32)
        return RescaleAction(raw, -one, one)

    env, eval_env = make(), make()
    episode_steps = env.unwrapped.max_steps
    model = _sb3_model(algo, env, seed, episode_steps, **(model_kwargs or {}))
    state: dict[str, Any] = {"episodes": 0, "first": None, "evals": []}

    def evaluate() -> bool:
        obs, _ = eval_env.reset(seed=seed)
        while True:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, term, trunc, info = eval_env.step(action)
            if term or trunc:
                return bool(info["is_success"])

    class _Count(BaseCallback):
        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"], strict=True):
                if not done:
                    continue
                state["episodes"] += 1
                n = state["episodes"]
                ok = bool(info.get("is_success", False))
                if ok and state["first"] is None:
                    state["first"] = n
                if n % eval_every == 0 or n >= budget:
                    state["evals"].append((n, evaluate()))
                if progress is not None:
                    progress(n, ok)
            return state["episodes"] < budget

    try:
        model.learn(total_timesteps=budget * episode_steps + 1, callback=_Count())
    finally:
        env.close()
        eval_env.close()
    evaluations = state["evals"]
    learned = learned_after(evaluations)
    return SeedResult(
        method=algo,
        task=spec.name,
        seed=seed,
        budget=budget,
        success=learned is not None,
        first_success=state["first"],
        learned=learned,
        wall_s=time.monotonic() - t0,
        eval_every=eval_every,
        evaluations=evaluations,
        notes=f"{state['episodes']} episodes, {model.num_timesteps} env steps",
    )


# --------------------------------------------------------------------------- dispatch


def run_method(
    method: str,
    task: str | Path | TaskSpec,
    seed: int,
    budget: int,
    n_workers: int = 0,
    eval_every: int = 5,
    config: Config | str | Path | None = None,
) -> SeedResult:
    """Run one of :data:`METHODS` on one task and seed."""
    if method in OVERRIDES:
        return run_learner(task, seed, budget, method, config=config, n_workers=n_workers)
    if method == "cmaes":
        return run_cmaes(task, seed, budget, config=config, n_workers=n_workers)
    if method in ("sac", "ppo"):
        return run_sb3(method, task, seed, budget, eval_every=eval_every, config=config)
    raise ValueError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")


# --------------------------------------------------------------------------- table


def quantile(values: Sequence[float], q: float) -> float:
    """Linear-interpolation quantile that keeps ``inf`` (censored: never happened) as inf."""
    v = sorted(values)
    if not v:
        return math.nan
    pos = q * (len(v) - 1)
    lo, hi = math.floor(pos), math.ceil(pos)
    if math.isinf(v[lo]) or math.isinf(v[hi]):
        return math.inf
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


def _fmt_count(x: float, budget: int) -> str:
    if math.isinf(x):
        return f">{budget}"
    return f"{x:g}" if x == int(x) else f"{x:.1f}"


def median_iqr(values: Sequence[int | None], budget: int) -> tuple[float, str]:
    """Median (inf where most never got there) and ``"median [q25, q75]"``."""
    v = [math.inf if x is None else float(x) for x in values]
    med, q1, q3 = quantile(v, 0.5), quantile(v, 0.25), quantile(v, 0.75)
    text = f"{_fmt_count(med, budget)} [{_fmt_count(q1, budget)}, {_fmt_count(q3, budget)}]"
    return med, text


def _budget_text(r: SeedResult) -> str:
    if r.method in OVERRIDES:
        return f"{r.budget} roll-outs"
    if r.method == "cmaes":
        return f"{r.budget} roll-outs ({r.notes.split(',')[0]})"
    return f"{r.budget} episodes (eval /{r.eval_every})"


def summarize(results: Sequence[SeedResult]) -> list[dict[str, Any]]:
    """One row per (task, method) with success rate, medians/IQRs and the ratio to torchdoor."""
    rows: list[dict[str, Any]] = []
    keys: list[tuple[str, str]] = []
    for r in results:
        if (r.task, r.method) not in keys:
            keys.append((r.task, r.method))
    ref: dict[str, float] = {}
    for task, method in keys:
        rs = [r for r in results if r.task == task and r.method == method]
        budget = max(r.budget for r in rs)
        med_first, first = median_iqr([r.first_success for r in rs], budget)
        med_learn, learn = median_iqr([r.learned for r in rs], budget)
        row = {
            "task": task,
            "method": method,
            "budget": _budget_text(rs[0]),
            "budget_episodes": budget,
            "seeds": [r.seed for r in rs],
            "success_rate": sum(r.success for r in rs) / len(rs),
            "n_success": sum(r.success for r in rs),
            "n_seeds": len(rs),
            "first_success": first,
            "learned": learn,
            "median_learned": med_learn,
            "median_first": med_first,
            "wall_s_per_seed": sum(r.wall_s for r in rs) / len(rs),
        }
        if method == "torchdoor":
            ref[task] = med_learn
        rows.append(row)
    for row in rows:
        t = ref.get(row["task"])
        m = row["median_learned"]
        if t is None or math.isinf(t) or math.isnan(t):
            row["ratio"] = "n/a"
        elif math.isinf(m):
            row["ratio"] = f">{row['budget_episodes'] / t:.1f}x"
        else:
            row["ratio"] = f"{m / t:.2f}x"
    return rows


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """The markdown table of :func:`summarize` rows."""
    head = [
        "task",
        "method",
        "budget",
        "success within budget",
        "episodes to first success, median [IQR]",
        "episodes to learned, median [IQR]",
        "learned vs torchdoor",
        "wall s / seed",
    ]
    cells = []
    for r in rows:
        cells.append(
            [
                r["task"],
                r["method"],
                r["budget"],
                f"{r['n_success']}/{r['n_seeds']} ({100 * r['success_rate']:.0f} %)",
                r["first_success"],
                r["learned"],
                r["ratio"],
                f"{r['wall_s_per_seed']:.1f}",
            ]
        )
    return markdown_table(head, cells)


__all__ = [
    "METHODS",
    "OVERRIDES",
    "SeedResult",
    "format_table",
    "median_iqr",
    "quantile",
    "run_cmaes",
    "run_learner",
    "run_method",
    "run_sb3",
    "summarize",
]
