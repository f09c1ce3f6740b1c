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
    "torchdoor.effort",
    "torchdoor.kinematics",
    "torchdoor.controller",
    "torchdoor.config",
    "torchdoor.stats",
    "torchdoor.agent",
    "torchdoor.interface",
    "torchdoor.robots",
    "torchdoor.learner",
]
COMMANDS = {"torchdoor.learn", "torchdoor.replay", "torchdoor.report", "torchdoor.sweep",
            "torchdoor.check", "torchdoor.generate"}  # fmt: skip
# applications that are not commands of their own (torchdoor.search is ``sweep --search``,
# torchdoor.trials the sweep's, report's and search's shared machinery): no library module may
# import them either
APPLICATIONS = COMMANDS | {"torchdoor.search", "torchdoor.trials"}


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


# each library module's layer and the layers it may import from (applications may import any)
BASE = {"torchdoor", "torchdoor.config", "torchdoor.paths", "torchdoor.storage", "torchdoor.stats"}
MATHS = {f"torchdoor.{m}" for m in ("quaternion", "rbf", "phase", "pi2", "costs", "effort",
                                    "kinematics", "controller")}  # fmt: skip
INTERFACE = {"torchdoor.interface", "torchdoor.robots"}  # what crosses: plans, results, arms
LEARNER = {"torchdoor.agent", "torchdoor.learner"}
MAY_IMPORT = {
    "base": BASE,
    "maths": BASE | MATHS,
    "interface": BASE | MATHS | INTERFACE,
    "learner": BASE | MATHS | INTERFACE | LEARNER,
    "sim": BASE | MATHS | INTERFACE | {"torchdoor.agent"},  # + torchdoor.sim.*
}


def _layer(module: str) -> str | None:
    if module.startswith("torchdoor.sim"):
        return "sim"
    for name, group in (("base", BASE), ("maths", MATHS), ("interface", INTERFACE),
                        ("learner", LEARNER)):  # fmt: skip
        if module in group:
            return name
    return None  # an application (learn, replay, report, sweep, search, envs, monitor)


def test_layers_point_down() -> None:
    """maths <- interface <- agent/learner and sim <- applications; the learner never sees sim."""
    offenders = {}
    for path in PACKAGE.rglob("*.py"):
        module = "torchdoor." + ".".join(path.relative_to(PACKAGE).with_suffix("").parts)
        module = module.removesuffix(".__init__")
        layer = _layer(module)
        if layer is None:
            continue
        ours = {m for m in _imports(path) if m == "torchdoor" or m.startswith("torchdoor.")}
        allowed = MAY_IMPORT[layer]
        bad = {m for m in ours if m not in allowed and not (layer == "sim" and m.startswith(
            "torchdoor.sim"))}  # fmt: skip
        if bad:
            offenders[module] = sorted(bad)
    assert offenders == {}
    assert _layer("torchdoor.learn") is None and _layer("torchdoor.sim.world") == "sim"


def test_no_two_modules_import_each_other() -> None:
    """The import graph of torchdoor's modules has no cycle of two (search and sweep used to)."""
    graph = {}
    for path in PACKAGE.rglob("*.py"):
        module = "torchdoor." + ".".join(path.relative_to(PACKAGE).with_suffix("").parts)
        graph[module.removesuffix(".__init__")] = {
            m for m in _imports(path) if m.startswith("torchdoor.")
        }
    pairs = sorted((a, b) for a, deps in graph.items() for b in deps
                   if a < b and a in graph.get(b, set()))  # fmt: skip
    assert pairs == []
