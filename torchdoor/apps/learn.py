"""``python -m torchdoor.learn``: learn to open a mechanism (Algorithm 1), E experiments at
once.

Example::

    python -m torchdoor.learn --task door --experiments 20 --rollouts 20 --workers 2 \\
        --seed 0 --logdir runs/door

The run folder it writes, and the wiring of settings, learner, backend and logging, are
:mod:`torchdoor.apps.run`; this module is the command line.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from torchdoor.apps.library import LIBRARY_HELP
from torchdoor.backends import BACKENDS
from torchdoor.config import ConfigError, from_mapping, load_yaml, to_dict
from torchdoor.robots import DEFAULT_ROBOT, RobotSpec, load_robot
from torchdoor.stats import markdown_table
from torchdoor.tasks.schema import TaskSpec, load_task, task_path
from torchdoor.training.settings import (
    DEFAULT_CONFIG,
    Config,
    config_from_mapping,
    is_run_file,
    library_setting,
    load_config,
)

log = logging.getLogger("torchdoor")


def format_table(summary: dict[str, Any]) -> str:
    """The final table printed by the CLI."""
    m, s = summary["mean_rollouts_to_learn"], summary["std_rollouts_to_learn"]
    rtl = f"{m:.1f} ± {s:.1f}" if m is not None else "never"
    rows = [
        ("task", summary["task"]),
        ("robot", summary.get("robot", DEFAULT_ROBOT)),
        ("experiments x roll-outs", f"{summary['experiments']} x {summary['rollouts']}"),
        ("success rate", f"{100 * summary['success_rate']:.0f} %"),
        ("roll-outs to learn (mean ± std)", rtl),
        ("wall time", f"{summary['wall_time_s']:.1f} s"),
    ]
    return markdown_table(["metric", "value"], rows)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m torchdoor.learn",
        description="Learn to open a latched mechanism with PI² and a compliant controller.",
    )
    p.add_argument(
        "--task",
        default=None,
        help="a file of configs/tasks (name) or a path to a task YAML (default door)",
    )
    p.add_argument(
        "--robot",
        default=None,
        help="a file of configs/robots (name: lwr4, iiwa, panda) or a path to a robot YAML "
        "(default lwr4)",
    )
    p.add_argument(
        "--backend",
        default=None,
        choices=sorted(BACKENDS),
        help="the engine the worlds run in (default pybullet; docs/backends.md)",
    )
    p.add_argument(
        "--host",
        default=None,
        help="--backend franka: the robot's address (or a twin's: python -m torchdoor.twin)",
    )
    p.add_argument(
        "--grasp",
        type=Path,
        default=None,
        metavar="FILE",
        help="--backend franka: the grasp configuration (JSON: robot, q); default the run "
        "folder's grasp.json, else the configuration the arm holds at the start (saved there)",
    )
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="--backend franka: rehearse the whole run on a simulated twin of the arm and the "
        "task (franky-sim, a loopback address of its own) into RUN/dry-run, then stop",
    )
    p.add_argument(
        "--experiments", type=int, default=None, help="independent experiments E (default 8)"
    )
    p.add_argument(
        "--rollouts", type=int, default=None, help="roll-outs per experiment (default: learn.yaml)"
    )
    p.add_argument(
        "--workers", type=int, default=None, help="simulation processes, 0 = in-process (default 2)"
    )
    p.add_argument("--seed", type=int, default=None, help="random seed (default 0)")
    p.add_argument(
        "--logdir", type=Path, default=None, help="output folder (default runs/TASK-sSEED-TIME)"
    )
    p.add_argument(
        "--config",
        type=Path,
        default=DEFAULT_CONFIG,
        help="learner settings YAML (default: the shipped learn.yaml), or a run's config.yaml: "
        "its task, experiments, seed and workers too, unless given here",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a setting, e.g. --set learner.sigma2=30 (repeatable)",
    )
    p.add_argument("--library", default=None, metavar="DIR", help=LIBRARY_HELP)
    p.add_argument(
        "--resume", type=Path, default=None, metavar="DIR", help="continue an interrupted run"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--print-config",
        action="store_true",
        help="print every setting (after --config and --set) with its meaning, then exit",
    )
    return p


def _attribute_docs(cls: type) -> dict[str, str]:
    """``name -> first sentence`` from the ``Attributes:`` section of a dataclass docstring."""
    import inspect
    import re

    docs: dict[str, str] = {}
    text = inspect.getdoc(cls) or ""
    if "Attributes:" not in text:
        return docs
    current: list[str] = []
    for line in text.split("Attributes:", 1)[1].splitlines():
        m = re.match(r"^    (\w+(?:, \w+)*): (.*)$", line)
        if m:
            current = m.group(1).split(", ")
            for n in current:
                docs[n] = m.group(2).strip()
        elif line.startswith("        ") and current:
            for n in current:
                if not docs[n].endswith("."):
                    docs[n] += " " + line.strip()
    return {k: v.split(". ")[0].rstrip(".") for k, v in docs.items()}


def describe_config(config: Config) -> str:
    """Every setting of ``config`` as YAML, each with the meaning ``configs/learn.yaml`` gives
    it (units, the paper's value) or, for settings it does not list, its docstring's, and its
    default."""
    notes: dict[str, str] = {}
    section = ""
    for line in DEFAULT_CONFIG.read_text().splitlines():
        body, _, comment = line.partition("#")
        if body.strip().endswith(":") and not body.startswith(" "):
            section = body.strip()[:-1]
        elif body.startswith("  ") and ":" in body:
            notes[f"{section}.{body.split(':')[0].strip()}"] = comment.strip()
    defaults = to_dict(Config())
    out = []
    for name, values in to_dict(config).items():
        meaning = _attribute_docs(type(getattr(config, name)))
        out.append(f"{name}:")
        for key, value in values.items():
            note = notes.get(f"{name}.{key}") or meaning.get(key, "")
            note = f"{note} (default {yaml.safe_dump(defaults[name][key]).splitlines()[0]})"
            text = yaml.safe_dump({key: value}, default_flow_style=True).strip()[1:-1]
            out.append(f"  {text:<40} # {note}")
    return "\n".join(out)


def _given(cli: int | None, saved: int | None, default: int) -> int:
    """A command-line value, else the repeated run's, else the default."""
    return cli if cli is not None else saved if saved is not None else default


def _run_config(path: Path) -> dict[str, Any]:
    """The task, robot, experiments, seed and workers of a run's ``config.yaml`` (``{}`` for a
    settings file such as learn.yaml)."""
    data = load_yaml(path)
    if not is_run_file(data):
        return {}
    return {k: data.get(k) for k in ("task", "robot", "experiments", "seed", "workers")}


def _run_robot(folder: Path, name: str | None) -> RobotSpec:
    """The robot of a run folder: its ``robot.yaml``, else the one named in its config.yaml
    (a run of a release before robot files: the LWR4)."""
    file = folder / "robot.yaml"
    return load_robot(file if file.is_file() else name)


def _failure_code(exc: Exception, logdir: Path | None) -> int | None:
    """The exit code and message of a run that failed (None: not one of torchdoor's failures,
    to be raised): an unreachable grasp (2), a dead simulation (1), a real arm's fault (1).
    Their modules are imported here, once something failed, not before a run starts."""
    from torchdoor.backends.franka.arm import ArmError
    from torchdoor.backends.pybullet.world import GraspError
    from torchdoor.backends.workers import WorkerError

    if isinstance(exc, GraspError):
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if isinstance(exc, WorkerError):
        print(f"error: the simulation failed: {exc}", file=sys.stderr)
        return 1
    if isinstance(exc, ArmError):  # a real arm: unreachable, died, a reset that failed
        print(f"error: {exc}", file=sys.stderr)
        print(f"the roll-outs so far are kept: continue with --resume {logdir}", file=sys.stderr)
        return 1
    return None


def _dry_run(
    task: TaskSpec,
    config: Config,
    experiments: int,
    seed: int,
    logdir: Path,
    robot: RobotSpec,
    options: dict[str, Any],
    progress: bool,
    task_name: str | None,
) -> int:
    """The whole franka run rehearsed on a twin of the arm and the task (franky-sim) into
    ``logdir/dry-run``: what it learned and every fault, then stop."""
    from torchdoor.apps.run import run
    from torchdoor.backends.franka.twin import Twin, free_loopback

    host = free_loopback()
    options = {k: v for k, v in options.items() if k != "host"}
    folder = logdir / "dry-run"
    print(f"dry run: a twin of the FR3 holding {task.name} on {host}, the run into {folder}")
    with Twin(task_name or task.name, host):
        result = run(task, config, experiments, 0, seed, folder, progress=progress, robot=robot,
                     backend="franka", backend_options={"host": host, **options})  # fmt: skip
    print(format_table(result.summary))
    faults = result.summary.get("exploration_faults", 0)
    print(f"dry run done: {faults} exploration roll-out(s) with a fault; logs in {folder}. "
          "Run again without --dry-run to drive the arm")  # fmt: skip
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.library is not None:
        args.overrides.append(f"learner.library={library_setting(args.library)}")
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(message)s")
    # the learner's tensors are small (E x D x M): intra-op threads would only contend with the
    # simulation workers for the cores (RolloutPlan.select: 0.06 ms with one, 16 ms with two
    # while the workers step); results are the same
    import torch  # (the settings import it; the simulators and the run wait for a valid config)

    torch.set_num_threads(1)
    if args.print_config:
        try:
            overrides = list(args.overrides)
            if args.rollouts is not None:
                overrides.append(f"learner.rollouts={args.rollouts}")
            print(describe_config(load_config(args.config, overrides)))
            return 0
        except ConfigError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    logdir: Path | None = None
    try:
        if args.resume is not None:
            saved = load_yaml(args.resume / "config.yaml")
            config = config_from_mapping(saved["config"], source=args.resume / "config.yaml")
            task = (
                load_task(args.resume / "task.yaml")
                if (args.resume / "task.yaml").is_file()
                else load_task(saved["task"])
            )
            experiments, seed = saved["experiments"], saved["seed"]
            workers = _given(args.workers, saved.get("workers"), 2)
            backend = args.backend or saved.get("backend", "pybullet")
            backend_options = dict(saved.get("backend_options") or {})
            if args.host is not None:
                backend_options["host"] = args.host
            if args.robot is not None:
                raise ConfigError(
                    "a resumed run keeps its robot (robot.yaml in the run folder)",
                    source="--robot",
                )
            robot = _run_robot(args.resume, saved.get("robot"))
            if args.rollouts is not None:  # continue a finished run for more roll-outs
                data = to_dict(config)
                data["learner"]["rollouts"] = args.rollouts
                config = from_mapping(Config, data, source="--rollouts")
            logdir = args.resume
        else:
            overrides = list(args.overrides)
            if args.rollouts is not None:
                overrides.append(f"learner.rollouts={args.rollouts}")
            if args.backend == "franka":  # no encoder on a real door: the arm measures progress
                from torchdoor.backends.franka.engine import arm_overrides

                overrides = arm_overrides(overrides)
            config = load_config(args.config, overrides)
            run_file = _run_config(args.config)  # --config RUN/config.yaml repeats that run
            saved_task = run_file.get("task")
            if args.task is None and saved_task is not None:
                task_file = Path(args.config).parent / "task.yaml"
                task = load_task(task_file if task_file.is_file() else saved_task)
            else:
                task_path(args.task or "door")
                task = load_task(args.task or "door")
            if args.robot is None and run_file:
                robot = _run_robot(Path(args.config).parent, run_file.get("robot"))
            else:
                robot = load_robot(args.robot)
            experiments = _given(args.experiments, run_file.get("experiments"), 8)
            workers = _given(args.workers, run_file.get("workers"), 2)
            backend = args.backend or run_file.get("backend", "pybullet")
            backend_options = {}
            if args.host is not None:
                backend_options["host"] = args.host
            seed = _given(args.seed, run_file.get("seed"), 0)
            if experiments < 1:
                raise ConfigError("must be >= 1", source="--experiments")
            if workers < 0:
                raise ConfigError("must be >= 0", source="--workers")
            arm = "" if robot.name == DEFAULT_ROBOT else f"-{robot.name}"
            logdir = args.logdir or (
                Path("runs") / f"{task.name}{arm}-s{seed}-{time.strftime('%Y%m%d-%H%M%S')}"
            )
            held = [f for f in ("checkpoint.pt", "summary.json") if (logdir / f).exists()]
            if held:
                raise ConfigError(
                    f"holds a run already ({held[0]}): continue it with --resume {logdir}, "
                    "or choose another --logdir",
                    source=logdir,
                )
            others = [p for p in logdir.iterdir() if p.name != "dry-run"] if logdir.is_dir() else []
            if others and not (logdir / "config.yaml").is_file():  # a rehearsal's folder is fine
                raise ConfigError(
                    "is not empty and is no torchdoor run (no config.yaml): choose a new or "
                    "empty --logdir",
                    source=logdir,
                )
        if args.grasp is not None:
            backend_options["grasp"] = args.grasp
        if backend != "franka" and (args.host or args.grasp or args.dry_run):
            raise ConfigError("--host, --grasp and --dry-run are options of --backend franka")
        if args.dry_run:
            return _dry_run(task, config, experiments, seed, logdir, robot, backend_options,
                            not args.no_progress, args.task)  # fmt: skip
        # the simulators, torch's learner and TensorBoard only now: a bad setting, task, robot
        # or folder is told before any of them is imported
        from torchdoor.apps.run import run

        result = run(
            task,
            config,
            experiments,
            workers,
            seed,
            logdir,
            resume=args.resume is not None,
            progress=not args.no_progress,
            robot=robot,
            backend=backend,
            backend_options=backend_options,
        )
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print(f"\n{exc}", file=sys.stderr)
        return 130
    except Exception as exc:
        code = _failure_code(exc, args.resume or logdir)
        if code is None:
            raise
        return code
    print(format_table(result.summary))
    print(f"logs, summary.json and policy.pt in {result.logdir}")
    # TensorBoard names a run by its folder below --logdir: the parent names this one
    # after its folder (pointed at the run folder itself, it would be ".")
    name = result.logdir.name
    print(f"watch it with: tensorboard --logdir {result.logdir.parent} "
          f"(this run: {name}; its experiments: {name}/eNN)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
