"""A settings search on Ray Tune: which one ``learn.yaml`` serves every mechanism?

    python -m torchdoor.sweep --search SPACE.yaml --samples N --tasks cabinet_door door \\
        --seeds 0 1 --experiments 20 --rollouts 20 --out DIR

``SPACE.yaml`` maps setting keys (any key ``--set`` accepts) to a distribution, one of::

    learner.sigma2: {uniform: [20, 100]}
    controller.v_on: {loguniform: [0.005, 0.04]}
    learner.decay: {choice: [0.95, 0.97, 0.99]}
    policy.n_kernels: {randint: [6, 15]}       # low inclusive, high exclusive

Each Tune trial is one sampled setting evaluated on every task × seed of the sweep, one sweep
trial (a normal run folder under ``DIR/trials/``) after the other, so finished runs are reused
when the search is repeated. After each task it reports to Tune

* ``worst_success``: the lowest learned fraction over the tasks so far (the objective),
* ``mean_rollouts_to_learn``: over every learned experiment so far (the tie-break),
* ``score`` = ``worst_success - 1e-4 * mean_rollouts_to_learn / rollouts`` (what Tune maximises:
  worst-task success first, then fewer roll-outs),

and ASHA (``ray.tune.schedulers.ASHAScheduler``, time = tasks evaluated) stops a setting early
once it trails the others on the first tasks: put the hardest task first. Samples come from Tune's
random search (``BasicVariantGenerator``, seeded by ``--search-seed``). Results:
``DIR/search.csv`` (one row per sampled setting) and ``DIR/search.md`` (sorted by score).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from torchdoor.config import ConfigError, load_yaml
from torchdoor.stats import markdown_table

DISTRIBUTIONS = ("uniform", "loguniform", "choice", "randint")


def load_space(path: str | Path) -> dict[str, tuple[str, list[Any]]]:
    """``SPACE.yaml`` -> ``{key: (distribution, arguments)}``, every key and value checked."""
    from torchdoor.training.settings import DEFAULT_CONFIG, load_config

    data = load_yaml(Path(path))
    if not isinstance(data, dict) or not data:
        raise ConfigError("expected a mapping of setting keys to distributions", source=path)
    space: dict[str, tuple[str, list[Any]]] = {}
    for key, spec in data.items():
        if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
            raise ConfigError(
                f"expected one of {{{', '.join(DISTRIBUTIONS)}: [...]}}, got {spec!r}",
                source=path,
                key=key,
            )
        kind, args = next(iter(spec.items()))
        if not isinstance(args, list) or not args:
            raise ConfigError(f"{kind} needs a list of values", source=path, key=key)
        if kind != "choice":
            if len(args) != 2 or not all(isinstance(a, int | float) for a in args):
                raise ConfigError(f"{kind} needs [low, high]", source=path, key=key)
            if not args[0] < args[1] or (kind == "loguniform" and args[0] <= 0):
                raise ConfigError(f"{kind} needs 0 < low < high", source=path, key=key)
        space[str(key)] = (kind, list(args))
        samples = args if kind == "choice" else [args[0]]
        for value in samples:  # the settings loader checks each key and value, here, at once
            load_config(DEFAULT_CONFIG, [f"{key}={value}"])
    return space


def _tune_space(space: dict[str, tuple[str, list[Any]]]) -> dict[str, Any]:
    from ray import tune

    make = {
        "uniform": lambda a: tune.uniform(*a),
        "loguniform": lambda a: tune.loguniform(*a),
        "choice": tune.choice,
        "randint": lambda a: tune.randint(*a),
    }
    return {key: make[kind](args) for key, (kind, args) in space.items()}


def score(worst_success: float, mean_rollouts: float, rollouts: int) -> float:
    """Worst-task success first, then fewer roll-outs to learn (a never-learned task: R + 1)."""
    m = mean_rollouts if math.isfinite(mean_rollouts) else rollouts + 1.0
    return worst_success - 1e-4 * m / rollouts


def evaluate(setting: dict[str, Any], plan: dict[str, Any]) -> None:
    """Tune's trainable: one sampled ``setting`` on every task × seed of ``plan``."""
    from ray import tune

    from torchdoor.apps.trials import Trial, finished, run_trial

    out = Path(plan["out"])
    grid = tuple((k, str(v)) for k, v in sorted(setting.items()))
    worst, learned_rtl = 1.0, []
    for i, (task, name) in enumerate(plan["tasks"]):
        rtl: list[int | None] = []
        for seed in plan["seeds"]:
            trial = Trial(
                task,
                name,
                seed,
                grid,
                tuple(plan["fixed"]),
                plan["experiments"],
                plan["rollouts"],
                robot=plan["robot"],
                robot_digest=plan["robot_digest"],
            )
            summary = finished(trial, out) or run_trial(trial, plan["workers"], str(out))["summary"]
            rtl += summary["rollouts_to_learn"]
        learned = [r for r in rtl if r is not None]
        worst = min(worst, len(learned) / len(rtl))
        learned_rtl += learned
        mean = sum(learned_rtl) / len(learned_rtl) if learned_rtl else math.inf
        tune.report(
            {
                "worst_success": worst,
                "mean_rollouts_to_learn": mean,
                "score": score(worst, mean, plan["rollouts"]),
                "tasks_done": i + 1,
            }
        )


def run_search(
    space_path: str | Path,
    samples: int,
    tasks: list[str],
    seeds: list[int],
    fixed: list[str],
    experiments: int,
    rollouts: int,
    workers: int,
    out: Path,
    address: str | None = None,
    search_seed: int = 0,
    robot: str | None = None,
) -> list[dict[str, Any]]:
    """Run the search; one row per sampled setting (sorted by score), also written to
    ``out/search.csv`` and ``out/search.md``. ``robot``: the arm (default: the LWR4)."""
    from torchdoor.apps.trials import plan_trials, ray_session
    from torchdoor.tasks.schema import expand_tasks, load_task

    arm = plan_trials(tasks[:1] if tasks else None, [0], [], list(fixed), robot=robot)[0]

    space = load_space(space_path)
    names = [str(t) for t in expand_tasks(tasks)]
    plan = {
        "tasks": [(t, load_task(t).name) for t in names],
        "seeds": list(seeds),
        "fixed": list(fixed),
        "experiments": experiments,
        "rollouts": rollouts,
        "workers": workers,
        "out": str(out.resolve()),
        "robot": arm.robot,
        "robot_digest": arm.robot_digest,
    }
    try:
        from ray import tune
        from ray.tune.schedulers import ASHAScheduler
        from ray.tune.search import BasicVariantGenerator
    except ImportError:
        raise ConfigError(
            "needs Ray Tune: pip install 'torchdoor[sweep]'", source="--search"
        ) from None
    with ray_session(address):
        trainable = tune.with_resources(
            tune.with_parameters(_trainable, plan=plan), {"cpu": max(1, workers)}
        )
        tuner = tune.Tuner(
            trainable,
            param_space=_tune_space(space),
            tune_config=tune.TuneConfig(
                metric="score",
                mode="max",
                num_samples=samples,
                search_alg=BasicVariantGenerator(random_state=search_seed),
                scheduler=ASHAScheduler(
                    time_attr="tasks_done", max_t=len(names), grace_period=1, reduction_factor=2
                ),
            ),
            run_config=tune.RunConfig(
                storage_path=str((out / "tune").resolve()), name="search", verbose=0
            ),
        )
        grid = tuner.fit()
    rows = []
    for result in grid:
        if result.error is not None or not result.metrics:
            lines = str(result.error).strip().splitlines() or ["unknown error"]
            rows.append({**result.config, "status": f"failed: {lines[-1]}"})
            continue
        m = result.metrics
        rows.append(
            {
                **result.config,
                "worst_success": m["worst_success"],
                "mean_rollouts_to_learn": m["mean_rollouts_to_learn"],
                "score": m["score"],
                "tasks_done": m["tasks_done"],
                "status": "done" if m["tasks_done"] == len(names) else "stopped early",
            }
        )
    rows.sort(key=lambda r: -r.get("score", -math.inf))
    _write(rows, list(space), out)
    return rows


def _trainable(config: dict[str, Any], plan: dict[str, Any]) -> None:
    evaluate(config, plan)


def _write(rows: list[dict[str, Any]], keys: list[str], out: Path) -> None:
    fields = [*keys, "worst_success", "mean_rollouts_to_learn", "score", "tasks_done", "status"]
    with (out / "search.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    head = [*keys, "worst-task success", "mean roll-outs", "tasks", "status"]
    cells = []
    for r in rows:
        vals = [f"{r[k]:.4g}" if isinstance(r.get(k), float) else str(r.get(k)) for k in keys]
        ws, mr = r.get("worst_success"), r.get("mean_rollouts_to_learn")
        cells.append(
            [
                *vals,
                "–" if ws is None else f"{100 * ws:.0f} %",
                "–" if mr is None or not math.isfinite(mr) else f"{mr:.2f}",
                r.get("tasks_done", "–"),
                r["status"],
            ]
        )
    (out / "search.md").write_text(markdown_table(head, cells) + "\n")
