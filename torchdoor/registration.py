"""The gymnasium ids of the shipped tasks, registered on ``import torchdoor`` (gymnasium ≥ 1.0
loads no plugin entry points, so a package must register its ids when it is imported).

Light on purpose: it imports gymnasium and nothing of torchdoor's simulation, so ``import
torchdoor`` stays cheap; the environment class (:class:`torchdoor.apps.envs.DoorEnv`) is imported
by gymnasium's ``make`` from its entry point string."""

from __future__ import annotations

ENV_IDS: dict[str, str] = {
    "door": "torchdoor/Door-v0",
    "sliding_door": "torchdoor/SlidingDoor-v0",
    "cabinet_door": "torchdoor/CabinetDoor-v0",
    "drawer": "torchdoor/Drawer-v0",
    "flap": "torchdoor/Flap-v0",
    "knob_door": "torchdoor/KnobDoor-v0",
    "drawer_knob": "torchdoor/DrawerKnob-v0",
}
MAX_EPISODE_STEPS = 120
"""Outer steps of one episode: ``RolloutConfig``'s 6 s at 50 ms (the env truncates there itself,
too; a test checks the two agree)."""


def register_envs() -> list[str]:
    """Register the shipped tasks with gymnasium (idempotent); returns the ids, or an empty
    list where gymnasium is not installed."""
    try:
        import gymnasium as gym
    except ImportError:
        return []
    for name, env_id in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="torchdoor.apps.envs:DoorEnv",
                kwargs={"task": name},
                max_episode_steps=MAX_EPISODE_STEPS,
                disable_env_checker=False,
            )
    return list(ENV_IDS.values())
