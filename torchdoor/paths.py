"""Where torchdoor finds its data files: the repository's ``urdf/`` and ``configs/`` folders.

torchdoor is installed in editable mode from its repository (see the README), so the data lives
next to the package. ``TORCHDOOR_HOME`` overrides the root for other layouts.
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(os.environ.get("TORCHDOOR_HOME", Path(__file__).resolve().parents[1]))
URDF_DIR = ROOT / "urdf"
CONFIGS_DIR = ROOT / "configs"
TASKS_DIR = CONFIGS_DIR / "tasks"
LWR4_URDF = URDF_DIR / "lwr4.urdf"
