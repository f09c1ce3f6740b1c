"""``python -m torchdoor.generate``: latched mechanisms drawn over the paper's combination
space, each kept only if it passes every mechanism check for the arm.

    python -m torchdoor.generate --count 100 --seed 0 --out generated/s0
    python -m torchdoor.generate --count 20 --seed 3 --kinds drawer flap_top --robot iiwa \
        --out DIR
    python -m torchdoor.generate --count 100 --seed 0 --backend mujoco --out generated/mj-s0
    python -m torchdoor.report --tasks generated/s0 --experiments 10 --out reports/generated-s0

Writes one task file per kept mechanism (``DIR/genNNNN_<kind>_<handle>.yaml``, its
``description`` naming the combination), ``DIR/index.csv`` (file, kind, opening joint, handle
motion, side, pull or push, approach, yaw, height, masses, the designed unlatching and opening
forces, the checks' figures) and ``DIR/rejected.csv`` (each rejected sample with the check that
rejected it and why). Deterministic by seed: the same seed, kinds and robot give the same files.
The space: :mod:`torchdoor.tasks.combinations`, ``docs/task_schema.md`` (*The generator*).
"""

from __future__ import annotations

import argparse
import csv
import functools
import sys
import time
from collections import Counter
from pathlib import Path

from torchdoor.backends import BACKENDS, get
from torchdoor.config import ConfigError
from torchdoor.robots import load_robot
from torchdoor.tasks.combinations import KINDS, generate, task_yaml


def first_failure(task, robot, backend: str = "pybullet"):  # type: ignore[no-untyped-def]
    """The mechanism checks of ``task`` on ``robot`` in ``backend``, stopping at the first
    failure."""
    from torchdoor.backends import get

    return get(backend).check_mechanism(task, robot, stop_at_first=True)


INDEX_FIELDS = [
    "file",
    "kind",
    "opening_joint",
    "handle",
    "side",
    "direction",
    "approach",
    "yaw_deg",
    "grip_height_m",
    "panel_mass_kg",
    "handle_mass_kg",
    "unlatch",
    "unlatch_unit",
    "open_force_n",
    "target",
    "grasp_sigma",
    "grasp_limit_rad",
    "forced_time_to_open_s",
    "controller_time_to_open_s",
    "spring_return_time_s",
]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m torchdoor.generate", description=__doc__.split("\n")[0]
    )
    p.add_argument("--count", type=int, default=100, help="mechanisms to keep [100]")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="folder of the task files")
    p.add_argument(
        "--kinds",
        nargs="+",
        default=None,
        choices=sorted(KINDS),
        help="opening kinds to draw (default: all)",
    )
    p.add_argument("--robot", default=None, help="the arm the checks use (default lwr4)")
    p.add_argument(
        "--backend",
        default="pybullet",
        choices=sorted(BACKENDS),
        help="the engine the mechanism checks run in (default pybullet)",
    )
    p.add_argument(
        "--max-samples",
        type=int,
        default=None,
        help="give up after this many samples (default 10 x count)",
    )
    args = p.parse_args(argv)
    try:
        if args.count < 1:
            raise ConfigError("must be >= 1", source="--count")
        robot = load_robot(args.robot)
        get(args.backend)  # an engine that is not installed fails here, at once
        args.out.mkdir(parents=True, exist_ok=True)
    except (ConfigError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    t0 = time.monotonic()

    def progress(sample, report) -> None:  # type: ignore[no-untyped-def]
        mark = "kept" if report.passed else f"rejected ({report.failures[0].check})"
        print(
            f"sample {sample.index:4d} {sample.combination.kind:13s} "
            f"{sample.combination.handle:12s} {mark}",
            flush=True,
        )

    check = functools.partial(first_failure, backend=args.backend)
    got = generate(args.count, check, args.seed, args.kinds, robot, args.max_samples, progress)
    seconds = time.monotonic() - t0
    rows = []
    for sample, report in got.accepted:
        name = f"{sample.task.name}.yaml"
        (args.out / name).write_text(task_yaml(sample))
        c, t, f = sample.combination, sample.task, report.figures
        rows.append(
            {
                "file": name,
                "kind": c.kind,
                "opening_joint": t.opening.type,
                "handle": c.handle,
                "side": c.side,
                "direction": c.direction,
                "approach": c.approach,
                "yaw_deg": t.yaw_deg,
                "grip_height_m": round(sample.design["grip_height"], 3),
                "panel_mass_kg": round(sample.design["panel_mass"], 3),
                "handle_mass_kg": round(sample.design["handle_mass"], 3),
                "unlatch": round(sample.design["unlatch"], 3),
                "unlatch_unit": "N m" if t.learn_torques else "N",
                "open_force_n": round(sample.design["open_force"], 3),
                "target": t.target,
                **{
                    col: round(f[key], 4) if key in f else ""
                    for col, key in (
                        ("grasp_sigma", "grasp_sigma"),
                        ("grasp_limit_rad", "grasp_limit"),
                        ("forced_time_to_open_s", "forced_time_to_open"),
                        ("controller_time_to_open_s", "controller_time_to_open"),
                        ("spring_return_time_s", "spring_return_time"),
                    )
                },
            }
        )
    with (args.out / "index.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=INDEX_FIELDS)
        w.writeheader()
        w.writerows(rows)
    with (args.out / "rejected.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["sample", "kind", "handle", "check", "why"])
        for sample, report in got.rejected:
            first = report.failures[0]
            w.writerow(
                [
                    sample.index,
                    sample.combination.kind,
                    sample.combination.handle,
                    first.check,
                    first.message,
                ]
            )
    tried = len(got.accepted) + len(got.rejected)
    kinds = Counter(s.combination.kind for s, _ in got.accepted)
    why = Counter(r.failures[0].check for _, r in got.rejected)
    print(
        f"\n{len(got.accepted)} kept of {tried} samples (seed {args.seed}, robot {robot.name}), "
        f"{100 * len(got.rejected) / max(tried, 1):.0f} % rejected; "
        f"{seconds / max(len(got.accepted), 1):.1f} s per kept mechanism"
    )
    print("kept by kind: " + ", ".join(f"{k} {n}" for k, n in sorted(kinds.items())))
    if why:
        print("rejected by check: " + ", ".join(f"{k} {n}" for k, n in why.most_common()))
    print(f"task files, index.csv and rejected.csv in {args.out}")
    if len(got.accepted) < args.count:
        print(
            f"error: only {len(got.accepted)} of {args.count} kept within the sample limit",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
