"""``python -m torchdoor.twin``: an FR3 twin holding a task's mechanism, to rehearse a real run.

Example::

    python -m torchdoor.twin --task door --host 127.0.0.5
    python -m torchdoor.learn --backend franka --host 127.0.0.5 --task door --robot fr3

franky-sim (``pip install "torchdoor[franka]"``) simulates an FR3 in MuJoCo that speaks
libfranka's own protocol on a loopback address; the twin puts the task's mechanism into its
scene from the same task file, the arm at the task's grasp configuration, the grasp as a weld
(:mod:`torchdoor.backends.franka.twin`). The learner talks to it exactly as to a real arm. Each
twin binds its own address (libfranka's ports are fixed), so several run side by side on
127.0.0.2, 127.0.0.3, ... Stop it with Ctrl-C (or SIGTERM).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from torchdoor.config import ConfigError


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m torchdoor.twin", description=__doc__.split("\n")[0])
    p.add_argument("--task", default="door", help="a file of configs/tasks or a task YAML (door)")
    p.add_argument(
        "--host", default="127.0.0.2", help="the loopback address to serve on (127.0.0.2)"
    )
    p.add_argument(
        "--state",
        type=Path,
        default=None,
        metavar="FILE",
        help="write the mechanism's state (opening, handle, latch) to this file "
        "after every step, for a test's assertions (the learner never reads it)",
    )
    p.add_argument(
        "--realtime",
        type=float,
        default=1.0,
        help="1: at most real time (default); 0: as fast as the sim steps",
    )
    p.add_argument("--duration", type=float, default=None, help="stop after this many s")
    args = p.parse_args(argv)
    try:
        from torchdoor.tasks.schema import load_task

        task = load_task(args.task)
        if not args.host.startswith("127."):
            raise ConfigError("a twin serves on a loopback address (127.x.y.z)", source="--host")
        try:
            from torchdoor.backends.franka.twin import serve
        except ImportError as exc:
            raise ConfigError(
                f'needs franky-sim: pip install "torchdoor[franka]" ({exc})'
            ) from None
        serve(task, args.host, args.state, args.realtime, args.duration)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: the twin could not serve on {args.host}: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
