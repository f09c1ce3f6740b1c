"""The gymnasium environments (:mod:`torchdoor.apps.envs`) under their documented name:
``gymnasium.make("torchdoor.envs:torchdoor/Door-v0")`` imports this module, which registers them."""

from torchdoor.apps.envs import *  # noqa: F403
from torchdoor.apps.envs import __all__  # noqa: F401
