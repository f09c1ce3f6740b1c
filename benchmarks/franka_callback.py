"""The Franka's 1 kHz torque callback: what one tick costs, alone and with the outer step running.

Rows, measured in one run:

* **offline**: :class:`torchdoor.backends.franka.callback.TorqueLoop` on recorded-like states
  (no robot): the callback's own Python cost, against the bare affine law ``bias + gain @ x``
  in numpy (the baseline, same run) — what the safety tests, the guard, the state copy and the
  timing bookkeeping add;
* **twin, idle**: the callback under libfranka's control loop against the twin (franky-sim on a
  loopback address), the law held constant;
* **twin, outer step running**: the same while the learner's process runs outer steps at
  ``outer_dt`` (forward kinematics and Jacobian in torch, the null-space projector, a new law
  handed over every 50 ms) — the callback's process is its own, so this row should match the
  idle one.

Durations are the callback's own (µs, from its first line to its last); ticks late are those
over the shipped budget (0.9 ms); gaps are wall time between two ticks (the sim free-runs at
about real time: a gap over 2 ms is a tick a real arm would have missed).

    python benchmarks/franka_callback.py --seconds 10
"""

from __future__ import annotations

import argparse
import time
from types import SimpleNamespace

import numpy as np
import torch


def offline(ticks: int) -> tuple[np.ndarray, np.ndarray]:
    from torchdoor.backends.franka.callback import SafetyLimits, TorqueLoop
    from torchdoor.backends.franka.shared import SharedBlock

    n = 7
    rng = np.random.default_rng(0)
    block = SharedBlock(n)
    limits = SafetyLimits(
        lower=-np.full(n, 2.5),
        upper=np.full(n, 2.5),
        velocity=np.full(n, 2.0),
        torque=np.full(n, 80.0),
        max_force=60.0,
        max_moment=15.0,
        hold_damping=np.full(n, 5.0),
    )
    block.write_law(
        rng.normal(size=n), rng.normal(size=(n, 2 * n)) * 0.1, (np.full(n, 1.5), np.full(n, 10.0))
    )

    class Motion:
        def set_torque(self, tau: np.ndarray) -> None:
            pass

    class Sec:
        def to_sec(self) -> float:
            return 0.001

    loop = TorqueLoop(block, limits, Motion())
    states = [
        SimpleNamespace(
            q=list(rng.uniform(-1, 1, n)),
            dq=rng.uniform(-0.5, 0.5, n),
            O_T_EE=SimpleNamespace(translation=[0.5, 0.0, 0.5]),
            O_F_ext_hat_K=np.zeros(6),
        )
        for _ in range(64)
    ]
    dt = Sec()
    for i in range(ticks):
        loop(states[i % 64], dt, dt, dt, None)
    ours = block.callback_durations()[-ticks:]
    bias, gain = block.bias.copy(), block.gain.copy()
    base = np.empty(ticks)
    for i in range(ticks):
        s = states[i % 64]
        t0 = time.perf_counter()
        x = np.concatenate([np.asarray(s.q, dtype=float), s.dq])
        _ = bias + gain @ x
        base[i] = (time.perf_counter() - t0) * 1e6
    block.close()
    return ours, base


def live(seconds: float) -> list[tuple[str, dict]]:
    from torchdoor.backends import get
    from torchdoor.backends.franka.twin import Twin, free_loopback
    from torchdoor.robots import load_robot
    from torchdoor.rollout.outer_step import OuterStep
    from torchdoor.rollout.protocol import SimSetup
    from torchdoor.tasks.schema import load_task
    from torchdoor.training.settings import DEFAULT_CONFIG, load_config

    c = load_config(DEFAULT_CONFIG, ["rollout.progress=arm"])
    setup = SimSetup(
        load_task("door"), c.physics, c.rollout, c.controller, c.policy, load_robot("fr3")
    )
    rows = []
    with Twin("door", free_loopback()) as twin:
        worlds = get("franka", host=twin.host).worlds(setup, 1)
        try:
            worlds.reset()
            b = worlds.arm.block

            def window(run) -> dict:
                pos0, late0, gaps0 = int(b.ring_pos[0]), b.late[0], b.gaps_over[0]
                b.gap_max[0] = 0.0
                run()
                d = b.callback_durations()[-(int(b.ring_pos[0]) - pos0) :]
                return {
                    "d": d,
                    "late": int(b.late[0] - late0),
                    "gaps": int(b.gaps_over[0] - gaps0),
                    "gap_max": float(b.gap_max[0]),
                }

            rows.append(("twin, idle (law held)", window(lambda: worlds._run_for(seconds))))
            damping = np.asarray(setup.robot.damping_for(False), dtype=float)
            step = OuterStep(worlds, setup.rollout, setup.controller, damping)

            def outer() -> None:
                n_outer = int(seconds / setup.rollout.outer_dt)
                for _ in range(n_outer):
                    q = worlds.arm.state()["q"]
                    with torch.inference_mode():
                        _, _, J = worlds.kin.forward_and_jacobian(
                            torch.tensor(q[None], dtype=torch.float32)
                        )
                        tau_c, n_t = step.joint_law(J, torch.zeros(1, 6))
                    step(np.array([0]), tau_c, n_t)

            rows.append(("twin, outer step running", window(outer)))
        finally:
            worlds.close()
    return rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seconds", type=float, default=10.0, help="robot time per live row")
    p.add_argument("--ticks", type=int, default=20000, help="offline ticks")
    args = p.parse_args()
    ours, base = offline(args.ticks)
    print(
        "| row | ticks | p50 µs | p99 µs | max µs | late (> 900 µs) | gaps > 2 ms "
        "| longest gap ms |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, d in (
        ("offline: bare affine law (numpy, baseline)", base),
        ("offline: TorqueLoop (law, guard, safety, bookkeeping)", ours),
    ):
        print(
            f"| {name} | {len(d)} | {np.percentile(d, 50):.1f} | {np.percentile(d, 99):.1f} | "
            f"{d.max():.1f} | - | - | - |"
        )
    print(
        f"| ratio TorqueLoop / bare law (p50) | | "
        f"{np.percentile(ours, 50) / np.percentile(base, 50):.1f}x | | | | | |"
    )
    for name, r in live(args.seconds):
        d = r["d"]
        print(
            f"| {name} | {len(d)} | {np.percentile(d, 50):.1f} | {np.percentile(d, 99):.1f} | "
            f"{d.max():.1f} | {r['late']} | {r['gaps']} | {r['gap_max'] * 1e3:.2f} |"
        )


if __name__ == "__main__":
    main()
