"""``python -m torchdoor.replay DIR``: play a saved policy (greedy: learned forces only).

With ``--gui`` it opens the PyBullet GUI (needs a display); otherwise it renders the roll-out
off-screen with PyBullet's software renderer and writes an animated GIF. A run learned in MuJoCo
is played in MuJoCo (``--backend`` chooses another engine), rendered by MuJoCo's own renderer
off-screen (an OpenGL context: ``MUJOCO_GL=egl`` is set where no display is; without one the
roll-out still runs and says why no GIF was written). The policy runs on the
arm it was learned with (``policy.pt`` records it), or on another with ``--robot``: a policy is a
wrench profile in the base frame, so it can be tried on any arm that reaches the task.

Example::

    python -m torchdoor.replay runs/door --experiment 0 --gif door.gif
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

if not os.environ.get("DISPLAY"):
    # MuJoCo picks its OpenGL platform when it is first imported (pytorch-kinematics imports
    # it): without a display, off-screen EGL, unless the user chose one
    os.environ.setdefault("MUJOCO_GL", "egl")

import torch
import yaml

from torchdoor.backends.pybullet import pb
from torchdoor.backends.pybullet.batch import WorldBatch
from torchdoor.backends.pybullet.world import World
from torchdoor.config import ConfigError, from_mapping
from torchdoor.interface import RolloutPlan, RolloutResult
from torchdoor.robots import RobotSpec, load_robot, robot_from_mapping
from torchdoor.rollout.episode import run_rollouts
from torchdoor.storage import POLICY_FORMAT, load_tensors
from torchdoor.tasks.schema import TaskSpec
from torchdoor.training.settings import Config, config_from_mapping


def load_policy(path: Path) -> tuple[dict, TaskSpec, Config, RobotSpec]:
    """Read ``policy.pt`` (a file or the run folder holding it): its tensors, task, settings
    and robot (the LWR4 for a file of a release before robot files)."""
    path = path / "policy.pt" if path.is_dir() else path
    if not path.is_file():
        raise ConfigError("no policy.pt here (run python -m torchdoor.learn first)", source=path)
    data = load_tensors(path)
    if not isinstance(data, dict) or data.get("format") != POLICY_FORMAT:
        found = data.get("format", "no format") if isinstance(data, dict) else type(data).__name__
        raise ConfigError(
            f"{found!r}: this torchdoor replays {POLICY_FORMAT} files (learn the policy again)",
            source=path,
        )
    task = from_mapping(TaskSpec, data["task"], source=f"{path}:task")
    config = config_from_mapping(data["config"], source=f"{path}:config")
    saved = data.get("robot")
    robot = load_robot() if saved is None else robot_from_mapping(saved, f"{path}:robot")
    return data, task, config, robot


def greedy_plan(data: dict, config: Config, experiment: int) -> RolloutPlan:
    """The greedy plan of one experiment: its policy weights and the phase tables the learner
    evaluated it with (``Learner.policy_plan``, saved in ``policy.pt``)."""
    w = data["weights"]
    E, D, M = w.shape
    if not 0 <= experiment < E:
        raise ConfigError(f"must be in 0..{E - 1}", source="--experiment")
    T = config.rollout.n_learn
    e = slice(experiment, experiment + 1)
    tables = {k: v[e].clone() for k, v in data["phase_tables"].items()}
    return RolloutPlan(
        weights=w[e].clone(),
        time_noise=torch.zeros(1, D, T),
        weight_noise=torch.zeros(1, D, M),
        **tables,
        greedy=True,
    )


def run_backend(run_dir: Path) -> str:
    """The engine a run folder (or the folder of its ``policy.pt``) was learned in, from its
    ``config.yaml`` (``pybullet`` where it has none or does not say)."""
    folder = run_dir if run_dir.is_dir() else run_dir.parent
    try:
        saved = yaml.safe_load((folder / "config.yaml").read_text())
    except (OSError, yaml.YAMLError):
        return "pybullet"
    return str(saved.get("backend", "pybullet")) if isinstance(saved, dict) else "pybullet"


def replay(
    run_dir: Path,
    experiment: int = 0,
    gui: bool = False,
    gif: Path | None = None,
    fps: int = 10,
    size: tuple[int, int] = (320, 240),
    robot: RobotSpec | None = None,
    backend: str = "pybullet",
) -> tuple[RolloutResult, int]:
    """Play experiment ``experiment`` of a saved run in ``backend``; returns the result and
    the frames written. ``robot``: the arm to play it on (default: the one it was learned
    with)."""
    data, task, config, learned_on = load_policy(run_dir)
    robot = robot or learned_on
    if backend == "mujoco":
        if gui:
            raise ConfigError("the GUI is PyBullet's: replay with --backend pybullet", "--gui")
        return _replay_in_mujoco(data, task, config, robot, experiment, gif, fps, size)
    if backend != "pybullet":
        raise ConfigError(f"unknown backend {backend!r} (pybullet, mujoco)", source="--backend")
    world = World(task, config.physics, gui=gui, dt=config.rollout.dt, robot=robot)
    kin = robot.kinematics()
    plan = greedy_plan(data, config, experiment)
    frames = []
    every = max(1, round(1.0 / (fps * config.rollout.outer_dt)))
    # look at the middle between the robot's base and the mechanism, from the robot's left rear
    target = [0.5 * p for p in world.mechanism.position]
    view = pb.computeViewMatrixFromYawPitchRoll(target, 2.3, -50.0, -20.0, 0.0, 2)
    proj = pb.computeProjectionMatrixFOV(50.0, size[0] / size[1], 0.05, 10.0)

    def grab(step: int, t: float) -> None:
        if gui:
            time.sleep(config.rollout.outer_dt)
        if gif is not None and step % every == 0:
            img = pb.getCameraImage(
                size[0],
                size[1],
                view,
                proj,
                renderer=pb.ER_TINY_RENDERER,
                physicsClientId=world.client,
            )
            frames.append(bytes(bytearray(img[2])))

    try:
        result = run_rollouts(
            WorldBatch([world]),
            kin,
            plan,
            config.rollout,
            config.controller,
            config.policy,
            on_outer_step=grab,
        )
    finally:
        world.close()
    if gif is not None and frames:
        from PIL import Image

        images = [
            Image.frombytes("RGBA", size, f).convert("P", palette=Image.ADAPTIVE) for f in frames
        ]
        images[0].save(
            gif, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0
        )
    return result, len(frames)


def _replay_in_mujoco(
    data: dict,
    task: TaskSpec,
    config: Config,
    robot: RobotSpec,
    experiment: int,
    gif: Path | None,
    fps: int,
    size: tuple[int, int],
) -> tuple[RolloutResult, int]:
    """:func:`replay` in one MuJoCo world, rendered by ``mujoco.Renderer`` (the same view as
    PyBullet's: the middle between base and mechanism, from the arm's left rear)."""
    from torchdoor.backends import get
    from torchdoor.rollout.protocol import SimSetup

    get("mujoco")  # a named error where mujoco is not installed
    import mujoco

    setup = SimSetup(task, config.physics, config.rollout, config.controller, config.policy, robot)
    worlds = get("mujoco").worlds(setup, 1)
    plan = greedy_plan(data, config, experiment)
    frames: list = []
    every = max(1, round(1.0 / (fps * config.rollout.outer_dt)))
    renderer = None
    if gif is not None:
        model = worlds.models[0]
        model.vis.headlight.ambient[:] = 0.45  # the visual options only: no physics changes
        model.vis.headlight.diffuse[:] = 0.7
        try:
            renderer = mujoco.Renderer(model, size[1], size[0])
        except Exception as exc:  # no OpenGL context here: the roll-out still runs
            print(f"no GIF: MuJoCo cannot render here ({exc})", file=sys.stderr)
    camera = mujoco.MjvCamera()  # PyBullet's camera yaw -50 is MuJoCo's azimuth 40
    camera.lookat[:] = [
        0.5 * p - b for p, b in zip(task.position, robot.base_position, strict=True)
    ]
    camera.distance, camera.azimuth, camera.elevation = 2.3, 40.0, -20.0

    def grab(step: int, t: float) -> None:
        if renderer is not None and step % every == 0:
            renderer.update_scene(worlds.datas[0], camera)
            frames.append(renderer.render().copy())

    try:
        result = run_rollouts(worlds, robot.kinematics(), plan, config.rollout,
                              config.controller, config.policy, on_outer_step=grab)  # fmt: skip
    finally:
        worlds.close()
        if renderer is not None:
            renderer.close()
    if gif is not None and frames:
        from PIL import Image

        images = [Image.fromarray(f).convert("P", palette=Image.ADAPTIVE) for f in frames]
        images[0].save(
            gif, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0
        )
    return result, len(frames)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m torchdoor.replay", description=__doc__.split("\n")[0]
    )
    p.add_argument(
        "run", type=Path, help="a run folder of python -m torchdoor.learn (or policy.pt)"
    )
    p.add_argument("--experiment", type=int, default=0)
    p.add_argument("--gui", action="store_true", help="open the PyBullet GUI (needs a display)")
    p.add_argument(
        "--gif",
        type=Path,
        default=None,
        help="write an animated GIF (default: RUN/replay_<robot>_e<experiment>.gif)",
    )
    p.add_argument("--fps", type=int, default=10)
    p.add_argument(
        "--robot", default=None, help="play it on this arm (name or YAML; default: the run's)"
    )
    p.add_argument(
        "--backend",
        default=None,
        choices=["mujoco", "pybullet"],
        help="the engine to play it in (default: the one the run learned in)",
    )
    args = p.parse_args(argv)
    try:
        _, task, _, learned_on = load_policy(args.run)
        robot = learned_on if args.robot is None else load_robot(args.robot)
        gif = args.gif
        if gif is None and not args.gui:  # named by the arm: another arm's replay never
            folder = args.run if args.run.is_dir() else args.run.parent  # overwrites the run's
            gif = folder / f"replay_{robot.name}_e{args.experiment}.gif"
        backend = args.backend or run_backend(args.run)
        result, n = replay(
            args.run, args.experiment, args.gui, gif, args.fps, robot=robot, backend=backend
        )
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    opened = bool(result.success[0])
    t = float(result.time_to_open[0])
    measure = float(result.final_opening[0])
    unit = "rad" if task.opening.type == "revolute" else "m"
    print(
        f"experiment {args.experiment} of {task.name} on the {robot.name}, in {backend}: "
        f"{'opened' if opened else 'did not open'} ({measure:.3f} {unit} of the target "
        f"{task.target:g} {unit}"
        + (f", in {t:.2f} s)" if opened else ")")
        + (f"; {n} frames -> {gif}" if gif and n else "")
    )
    return 0 if math.isfinite(measure) else 1


if __name__ == "__main__":
    sys.exit(main())
