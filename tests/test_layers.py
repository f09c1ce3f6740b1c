"""Layers point down: the maths, the interface and the learner import without PyBullet, and no
library module imports a command-line module."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import torchdoor

PACKAGE = Path(torchdoor.__file__).parent
PYBULLET_FREE = [
    "torchdoor.quaternion",
    "torchdoor.rbf",
    "torchdoor.phase",
    "torchdoor.pi2",
    "torchdoor.costs",
    "torchdoor.kinematics",
    "torchdoor.controller",
    "torchdoor.config",
    "torchdoor.stats",
    "torchdoor.agent",
    "torchdoor.interface",
    "torchdoor.learner",
]
COMMANDS = {"torchdoor.learn", "torchdoor.replay", "torchdoor.report", "torchdoor.sweep"}
# applications that are not commands of their own (torchdoor.search is ``sweep --search``):
# they may use the commands' machinery, and no library module may import them either
APPLICATIONS = COMMANDS | {"torchdoor.search"}


def test_maths_interface_and_learner_import_without_pybullet() -> None:
    code = (
        "import sys\n"
        "sys.modules['pybullet'] = None  # any 'import pybullet' now raises ImportError\n"
        f"for m in {PYBULLET_FREE!r}:\n"
        "    __import__(m)\n"
        "from torchdoor.learner import Config, Learner\n"
        "Learner(Config(), 0.3, 2)\n"
        "print(sorted(m for m in sys.modules if m.startswith('torchdoor.sim')))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip() == "[]"


def _imports(path: Path) -> set[str]:
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return found


def test_library_modules_do_not_import_command_line_modules() -> None:
    offenders = {}
    for path in PACKAGE.rglob("*.py"):
        module = "torchdoor." + ".".join(path.relative_to(PACKAGE).with_suffix("").parts)
        if module in APPLICATIONS:
            continue
        bad = _imports(path) & APPLICATIONS
        if bad:
            offenders[module] = sorted(bad)
    assert offenders == {}
