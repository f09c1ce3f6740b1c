"""Bit-identity check of a restructuring step: hashes of fixed learning runs, before and after.

Runs a fixed set of short learning runs (default: the paper's five tasks, the knob door and the
variants ``door_push`` and ``drawer_lever``; 4 experiments x 6 roll-outs, seed 3, 2 workers)
and prints one SHA-256 per run over everything the run learned and recorded:

* every tensor of ``policy.pt`` that the learner made (weights, the phase tables of (22), the
  importance sampler) and its roll-outs to learn;
* the learning fields of ``summary.json`` (success, roll-outs to learn, greedy success rates,
  outcomes, faults, every terminal cost) — not its wall time, provenance or version.

Two checkouts that print the same hashes learned the same thing bit for bit. Compare with
``--compare FILE`` (a ``--out`` JSON of an earlier run); the exit code is 1 on any difference.
The hashes hold within one environment: ``--out`` records the versions of torch, numpy,
PyBullet, pytorch-kinematics and MuJoCo beside them, and a comparison that differs says where
the reference's packages were others (another numpy, say, may round the same code otherwise).

    python benchmarks/bit_identity.py --out /tmp/after.json --compare /tmp/before.json

This release's hashes (defaults: one noise stream per experiment, no library), the reference for
the next restructuring: ``benchmarks/reference/bit_identity_<robot>.json`` (lwr4, iiwa, panda),
``python benchmarks/bit_identity.py --robot iiwa --compare
benchmarks/reference/bit_identity_iiwa.json``; MuJoCo's (``--backend mujoco``, the LWR4):
``benchmarks/reference/bit_identity_mujoco.json``.

To hash another checkout (say the commit before a change) without installing it, point
``PYTHONPATH`` and ``TORCHDOOR_HOME`` at it:
``PYTHONPATH=/tmp/base TORCHDOOR_HOME=/tmp/base python benchmarks/bit_identity.py``.
"""

from __future__ import annotations

import argparse
import hashlib
import inspect
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

DEFAULT_TASKS = [
    "door",
    "sliding_door",
    "cabinet_door",
    "drawer",
    "flap",
    "knob_door",
    "configs/tasks/variants/door_push.yaml",
    "configs/tasks/variants/drawer_lever.yaml",
]
SUMMARY_FIELDS = (
    "success_rate",
    "rollouts_to_learn",
    "greedy_evaluated_after",
    "greedy_success_rate",
    "final_greedy_success",
    "outcomes",
    "exploration_faults",
    "terminal_cost",
    "greedy_terminal_cost",
)
POLICY_FIELDS = ("weights", "phase_tables", "sampler", "rollouts_to_learn")


def _feed(h: Any, obj: Any) -> None:
    """Feed a nested structure of tensors, numbers, strings, lists and dicts to hash ``h``."""
    import torch

    if isinstance(obj, torch.Tensor):
        t = obj.detach().cpu().contiguous()
        h.update(f"T{t.dtype}{tuple(t.shape)}".encode())
        h.update(t.numpy().tobytes())
    elif isinstance(obj, dict):
        for k in sorted(obj):
            h.update(f"K{k}".encode())
            _feed(h, obj[k])
    elif isinstance(obj, list | tuple):
        h.update(f"L{len(obj)}".encode())
        for v in obj:
            _feed(h, v)
    else:
        h.update(f"V{obj!r}".encode())


def run_hash(task_arg: str, args: argparse.Namespace) -> tuple[str, float]:
    """(sha256 of one run's learned tensors and summary, wall seconds)."""
    import torch

    try:  # the layout since the backends restructuring
        from torchdoor.apps.run import run
        from torchdoor.tasks.schema import load_task
        from torchdoor.training.settings import DEFAULT_CONFIG, load_config
    except ImportError:  # a checkout from before it
        from torchdoor.learner import DEFAULT_CONFIG, load_config  # type: ignore[no-redef]
        from torchdoor.sim.task import load_task  # type: ignore[no-redef]

        from torchdoor.learn import run  # type: ignore[no-redef]

    config = load_config(DEFAULT_CONFIG, [*args.set, f"learner.rollouts={args.rollouts}"])
    kwargs: dict[str, Any] = {"progress": False, "tensorboard": False}
    if args.robot is not None:
        if "robot" not in inspect.signature(run).parameters:
            raise SystemExit("this checkout has no --robot (torchdoor.apps.run.run takes no robot)")
        from torchdoor.robots import load_robot

        kwargs["robot"] = load_robot(args.robot)
    if args.backend != "pybullet":
        if "backend" not in inspect.signature(run).parameters:
            raise SystemExit("this checkout has no --backend (torchdoor.apps.run.run takes none)")
        kwargs["backend"] = args.backend
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        run(load_task(task_arg), config, args.experiments, args.workers, args.seed, Path(tmp),
            **kwargs)  # fmt: skip
        summary = json.loads((Path(tmp) / "summary.json").read_text())
        policy = torch.load(Path(tmp) / "policy.pt", weights_only=False)
    h = hashlib.sha256()
    _feed(h, {k: summary[k] for k in SUMMARY_FIELDS})
    _feed(h, {k: policy[k] for k in POLICY_FIELDS})
    return h.hexdigest(), time.monotonic() - t0


PACKAGES = ("torch", "numpy", "pybullet", "pytorch_kinematics", "mujoco")
ENVIRONMENT_KEY = "_environment"


def environment() -> dict[str, str]:
    """The versions of the packages a run's numbers depend on (and Python's): two machines
    with other versions may round differently, so hashes compare within one environment."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": sys.version.split()[0]}
    for name in PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "absent"
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tasks", nargs="+", default=DEFAULT_TASKS)
    p.add_argument("-e", "--experiments", type=int, default=4)
    p.add_argument("-r", "--rollouts", type=int, default=6)
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--robot", default=None, help="robot name or file (default: the LWR4)")
    p.add_argument("--backend", default="pybullet", help="the engine (pybullet, mujoco)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--out", type=Path, default=None, help="write the hashes here (JSON)")
    p.add_argument("--compare", type=Path, default=None, help="an earlier --out to compare with")
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    hashes: dict[str, str] = {}
    for task in args.tasks:
        digest, seconds = run_hash(task, args)
        hashes[task] = digest
        print(f"{Path(task).stem:<16} {digest[:16]}  ({seconds:.0f} s)", flush=True)
    env = environment()
    if args.out is not None:
        args.out.write_text(json.dumps({**hashes, ENVIRONMENT_KEY: env}, indent=2) + "\n")
    if args.compare is None:
        return 0
    before = json.loads(args.compare.read_text())
    differ = [t for t in hashes if before.get(t) != hashes[t]]
    same = len(hashes) - len(differ)
    print(f"{same} of {len(hashes)} runs identical to {args.compare}")
    for t in differ:
        print(f"  differs: {t}")
    was = before.get(ENVIRONMENT_KEY)
    if differ and was != env:
        changed = sorted(k for k in env if (was or {}).get(k) != env[k])
        print(
            f"  note: {args.compare} was made with other packages ({', '.join(changed)}: "
            f"{was or 'not recorded'} there, {env} here); hash the commit before the change "
            "on this machine instead (PYTHONPATH=... TORCHDOOR_HOME=..., see above)"
        )
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
