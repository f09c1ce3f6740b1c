"""Where torchdoor finds its data files: the LWR4 URDF and the configs (learn.yaml, tasks, robots).

They live at the top of the repository (``urdf/``, ``configs/``) and are shipped inside the
package: ``pyproject.toml`` maps them to ``torchdoor.urdf`` and ``torchdoor.configs``, so a
wheel installs them as ``torchdoor/urdf`` and ``torchdoor/configs`` and an editable install
reads the repository's folders. Both are found through :mod:`importlib.resources`.
``TORCHDOOR_HOME`` (a folder holding ``urdf/`` and ``configs/``) overrides both.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path


def _folder(package: str, repo_name: str, marker: str) -> Path:
    """The folder of ``package`` (found by one file it holds, ``marker``) as a Path."""
    home = os.environ.get("TORCHDOOR_HOME")
    if home:
        return Path(home) / repo_name
    try:
        # a plain folder (wheel) or a namespace over the repository folder (editable install);
        # joining a file name gives a real path in both
        path = Path(str(resources.files(package).joinpath(marker))).parent
        if (path / marker).is_file():
            return path
    except ModuleNotFoundError:
        pass
    return Path(__file__).resolve().parents[1] / repo_name  # a source checkout on sys.path


URDF_DIR = _folder("torchdoor.urdf", "urdf", "lwr4.urdf")
CONFIGS_DIR = _folder("torchdoor.configs", "configs", "learn.yaml")
TASKS_DIR = CONFIGS_DIR / "tasks"
ROBOTS_DIR = CONFIGS_DIR / "robots"
LWR4_URDF = URDF_DIR / "lwr4.urdf"
