"""How much the grasp gives in each engine: the tool's rotation and slip relative to the grip.

Runs one batch of exploring roll-outs (the learner's first plan: seed, K experiments, the
controller exploring) of each task in each engine and measures, after every outer step, the
grip body's orientation and the grip point (the grasp's anchor) in the tool's frame against
their values at the first step: the peak relative rotation (mrad) and the grip point's slip (mm)
per roll-out, with the peak torque the arm put through the
grasp where the engine reports it. PyBullet holds the grasp with a ``JOINT_FIXED`` constraint
(its solver's error correction lets it give a little), MuJoCo with a soft weld equality
(``torchdoor.backends.mujoco.scene.WELD_SOLREF`` and MuJoCo's default ``solimp``): a knob twisted
through the grasp sees the difference.

    python benchmarks/grasp_compliance.py                       # knob door and flap, seed 0
    python benchmarks/grasp_compliance.py --tasks drawer_knob -k 8 --seed 1
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np


def _relative(p_tool, q_tool, p_grip, q_grip) -> tuple[np.ndarray, np.ndarray]:
    """The grip point and body in the tool's frame: position (3,) m, rotation matrix (3, 3)."""
    from scipy.spatial.transform import Rotation

    r_tool = Rotation.from_quat(q_tool, scalar_first=True)
    r_grip = Rotation.from_quat(q_grip, scalar_first=True)
    pos = r_tool.inv().apply(np.asarray(p_grip) - np.asarray(p_tool))
    return pos, (r_tool.inv() * r_grip).as_matrix()


def _probe(worlds, backend: str, grip: np.ndarray) -> Callable[[], list[tuple]]:
    """A function giving, per world, (tool pos, tool quat wxyz, grip point, grip body quat
    wxyz, grip torque N m or NaN) now, world frame; ``grip``: the grip point (3,) m in the grip
    body's frame (the weld's anchor)."""
    if backend == "mujoco":
        ix = worlds.ix

        def read() -> list[tuple]:
            out = []
            for k, d in enumerate(worlds.datas):
                torque = float(np.linalg.norm(worlds.readout(k)["wrench"][3:]))
                anchor = d.xpos[ix.grip] + d.xmat[ix.grip].reshape(3, 3) @ grip
                out.append((d.xpos[ix.tool], d.xquat[ix.tool], anchor, d.xquat[ix.grip], torque))
            return out

        return read
    import pybullet as pb

    def read() -> list[tuple]:
        out = []
        for w in worlds.members:
            tool = pb.getLinkState(
                w.robot.body, w.robot.tool_link, computeForwardKinematics=True,
                physicsClientId=w.client,
            )  # fmt: skip
            anchor, xyzw_g = w.mechanism.grip_pose()
            xyzw_t = np.asarray(tool[5])
            out.append((tool[4], np.roll(xyzw_t, 1), anchor, np.roll(np.asarray(xyzw_g), 1),
                        float("nan")))  # fmt: skip
        return out

    return read


def measure(task_name: str, backend: str, k: int, seed: int) -> dict[str, np.ndarray]:
    """Per roll-out (k,): peak relative rotation (rad), slip (m), peak grip torque (N m, NaN
    where unknown) and success, for the first exploring plan of ``seed``."""
    import torch

    from torchdoor.backends import get
    from torchdoor.robots import load_robot
    from torchdoor.rollout.episode import run_rollouts
    from torchdoor.rollout.protocol import SimSetup
    from torchdoor.tasks.schema import load_task
    from torchdoor.training.algorithm import Learner
    from torchdoor.training.settings import load_config

    torch.set_num_threads(1)
    cfg = load_config(overrides=[])
    setup = SimSetup(load_task(task_name), cfg.physics, cfg.rollout, cfg.controller, cfg.policy,
                     load_robot("lwr4"))  # fmt: skip
    worlds = get(backend).worlds(setup, k)
    t = setup.task
    plan = Learner(cfg, t.target, k, n_dims=6 if t.learn_torques else 3, seed=seed).plan()
    read = _probe(worlds, backend, np.asarray(t.grasp.grip, dtype=float))
    first: list[tuple | None] = [None] * k
    rot, slip, torque = np.zeros(k), np.zeros(k), np.zeros(k)

    def after(step: int, _t: float) -> None:
        for i, (pt, qt, pg, qg, tq) in enumerate(read()):
            pos, mat = _relative(pt, qt, pg, qg)
            if first[i] is None:
                first[i] = (pos, mat)
            p0, m0 = first[i]
            cos = np.clip((np.trace(m0.T @ mat) - 1.0) / 2.0, -1.0, 1.0)
            rot[i] = max(rot[i], float(np.arccos(cos)))
            slip[i] = max(slip[i], float(np.linalg.norm(pos - p0)))
            torque[i] = max(torque[i], tq) if np.isfinite(tq) else np.nan

    try:
        res = run_rollouts(worlds, setup.robot.kinematics(), plan, cfg.rollout, cfg.controller,
                           cfg.policy, on_outer_step=after)  # fmt: skip
    finally:
        worlds.close()
    return {"rotation": rot, "slip": slip, "torque": torque, "success": res.success.numpy()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=["knob_door", "flap"])
    ap.add_argument("--backends", nargs="+", default=["pybullet", "mujoco"])
    ap.add_argument("-k", type=int, default=8, help="roll-outs (experiments) per task")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print(f"first exploring roll-outs of seed {args.seed}, {args.k} per task, LWR4; peaks over "
          "each roll-out, median [max] over roll-outs\n")  # fmt: skip
    print("| task | engine | opened | grasp rotation (mrad) | grip point slip (mm) | "
          "grip torque (N m) |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for task in args.tasks:
        for backend in args.backends:
            m = measure(task, backend, args.k, args.seed)

            def cell(x: np.ndarray, scale: float) -> str:
                if not np.isfinite(x).all():
                    return "-"
                return f"{np.median(x) * scale:.2f} [{np.max(x) * scale:.2f}]"

            print(f"| {task} | {backend} | {int(m['success'].sum())}/{args.k} | "
                  f"{cell(m['rotation'], 1e3)} | {cell(m['slip'], 1e3)} | "
                  f"{cell(m['torque'], 1.0)} |")  # fmt: skip


if __name__ == "__main__":
    main()
