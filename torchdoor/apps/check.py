"""``python -m torchdoor.check``: the mechanism checks of a set of tasks on an arm, as a table.

    python -m torchdoor.check --robot iiwa                       # every shipped task
    python -m torchdoor.check --robot my_arm.yaml --tasks configs/tasks/variants
    python -m torchdoor.check --tasks my_cabinet.yaml            # a task file of one's own
    python -m torchdoor.check --backend mujoco                   # the same checks in MuJoCo

One row per task: the checks it passed or the ones it failed (by name, with what went wrong) and
the figures the checks measured (the grasp's margin, the times to open under a forced handle and
under the controller alone, the spring's return time). The checks are
:mod:`torchdoor.rollout.task_checks`, the ones the tests and the mechanism generator
apply, run in the chosen backend's world (``--backend``). Exit code 0 when every task passes,
1 when one fails, 2 for a bad argument or file.
"""

from __future__ import annotations

import argparse
import math
import sys
import textwrap

from torchdoor.backends import BACKENDS, get
from torchdoor.config import ConfigError
from torchdoor.robots import load_robot
from torchdoor.stats import markdown_table
from torchdoor.tasks.schema import expand_tasks, load_task

FIGURES = (
    ("grasp_sigma", "grasp σ", "{:.3f}"),
    ("grasp_limit", "limit margin (rad)", "{:.2f}"),
    ("forced_time_to_open", "forced open (s)", "{:.2f}"),
    ("controller_time_to_open", "controller open (s)", "{:.2f}"),
    ("spring_return_time", "spring return (s)", "{:.2f}"),
)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m torchdoor.check", description=__doc__.split("\n")[0]
    )
    p.add_argument("--robot", default=None, help="a file of configs/robots or a robot YAML (lwr4)")
    p.add_argument(
        "--backend",
        default="pybullet",
        choices=sorted(BACKENDS),
        help="the engine that runs the checks (default pybullet)",
    )
    p.add_argument(
        "--tasks",
        nargs="+",
        default=None,
        help="task names, YAML files or folders (default: the shipped tasks)",
    )
    args = p.parse_args(argv)
    try:
        robot = load_robot(args.robot)
        tasks = [load_task(t) for t in expand_tasks(args.tasks)]
        backend = get(args.backend)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    rows, failed = [], 0
    for task in tasks:
        try:
            report = backend.check_mechanism(task, robot)
        except ConfigError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        failed += not report.passed
        verdict = "all pass" if report.passed else "; ".join(map(str, report.failures))
        figures = []
        for key, _, fmt in FIGURES:
            value = report.figures.get(key)
            figures.append("–" if value is None or not math.isfinite(value) else fmt.format(value))
        rows.append([task.name, f"{len(report.checked) - len(report.failures)}/"
                     f"{len(report.checked)}", verdict, *figures])  # fmt: skip
    print(f"{robot.name}: {robot.description}\n")
    print(markdown_table(["task", "passed", "result", *(f[1] for f in FIGURES)], rows))
    print(f"\n{len(tasks) - failed} of {len(tasks)} tasks pass every check")
    legend = (
        "grasp σ: the smallest singular value of the tool Jacobian (6 x n; m/rad for the "
        "linear rows, 1 for the angular ones) met along the opening from the grasp (the grasp "
        "search wants >= 0.08); limit margin: the smallest distance of a joint to its limit "
        "along it (rad); forced open: seconds until 8 N on the handle and 6 N along the "
        "opening reach the target; controller open: seconds until the Niemeyer-Slotine "
        "controller alone opens the free mechanism; spring return: seconds until the handle's "
        "spring brings it back below 10 % of its latch threshold. – : not measured."
    )
    print("\n" + textwrap.fill(legend, width=100))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
