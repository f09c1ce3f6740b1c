"""``python -m torchdoor.export``: a task on an arm as a MuJoCo scene (MJCF) for your own tools.

Example::

    python -m torchdoor.export --task door --robot iiwa --out door_iiwa.xml

The scene is what torchdoor's MuJoCo backend simulates (:mod:`torchdoor.backends.mujoco.scene`):
the arm from its robot file's URDF with one torque motor per joint (gravity compensated, the
total clipped at the torque limits), the task's mechanism at its position and yaw, the grasp as
a weld at the arm's grasp configuration (the scene's ``home`` keyframe), no contacts. It loads in
plain ``mujoco`` (``mujoco.MjModel.from_xml_path``). The latch and the return springs are
torchdoor's rules, applied at every step by its worlds: in the exported scene the latch is open
and the springs are absent (each is listed in the file's header comment with its numbers).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from torchdoor.config import ConfigError


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m torchdoor.export", description=__doc__.split("\n")[0]
    )
    p.add_argument("--task", default="door", help="a file of configs/tasks or a task YAML (door)")
    p.add_argument("--robot", default=None, help="a file of configs/robots or a robot YAML (lwr4)")
    p.add_argument("--out", type=Path, required=True, help="the MJCF file to write")
    args = p.parse_args(argv)
    try:
        from torchdoor.robots import load_robot
        from torchdoor.tasks.schema import load_task

        task, robot = load_task(args.task), load_robot(args.robot)
        try:
            from torchdoor.backends.mujoco.world import export_scene
        except ImportError as exc:
            raise ConfigError(f"needs MuJoCo: pip install mujoco ({exc})") from None
        if args.out.parent and not args.out.parent.is_dir():
            raise ConfigError("no such folder", source=args.out.parent)
        export_scene(task, robot, args.out)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}: {task.name} on the {robot.name} (MJCF; load it with "
          f"mujoco.MjModel.from_xml_path)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
