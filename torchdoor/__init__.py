"""torchdoor: door opening with PI² and a Niemeyer-Slotine style controller, in PyTorch."""

__version__ = "0.1.0"


def _register_gymnasium_ids() -> None:
    """gymnasium ≥ 1.0 loads no plugins: the shipped tasks' ids are registered here, so
    ``gymnasium.make("torchdoor/Door-v0")`` works after ``import torchdoor`` (without gymnasium
    installed, nothing happens)."""
    from torchdoor.registration import register_envs

    register_envs()


_register_gymnasium_ids()
