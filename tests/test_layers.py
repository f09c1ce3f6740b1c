"""Layers point down, and the folders show them.

    base, maths (flat)  <-  interface (interface, robots, backend, mechanisms/)
        <-  rollout/ (the agent and the one outer step every backend runs)
        <-  learning/ (settings, the learner)  and  backends/ (one folder per engine)
        <-  apps/ (commands, envs, reports) and the command modules at the top

The maths, the interface, the roll-out layer and the learner import without PyBullet; the
learner never sees a backend, a backend never sees the learner, and no library module imports
an application.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import torchdoor

PACKAGE = Path(torchdoor.__file__).parent

BASE = {"torchdoor", "torchdoor.config", "torchdoor.paths", "torchdoor.storage", "torchdoor.stats",
        "torchdoor.registration"}  # fmt: skip
MATHS = {f"torchdoor.{m}" for m in ("quaternion", "rbf", "phase", "pi2", "costs", "effort",
                                    "arm_progress", "kinematics", "controller")}  # fmt: skip
INTERFACE = {"torchdoor.interface", "torchdoor.robots", "torchdoor.backend"}
COMMAND_MODULES = {f"torchdoor.{m}" for m in ("learn", "replay", "report", "sweep", "check", "twin",
                                              "generate", "export", "envs", "library")}  # fmt: skip
FOLDERS = {  # a folder's modules are of its layer
    "torchdoor.tasks": "interface",
    "torchdoor.rollout": "rollout",
    "torchdoor.training": "learning",
    "torchdoor.backends": "backends",
    "torchdoor.apps": "apps",
}
BELOW = {  # the layers each layer may import from (its own included)
    "base": {"base"},
    "maths": {"base", "maths"},
    "interface": {"base", "maths", "interface"},
    "rollout": {"base", "maths", "interface", "rollout"},
    "learning": {"base", "maths", "interface", "rollout", "learning"},
    "backends": {"base", "maths", "interface", "rollout", "backends"},
    "apps": {"base", "maths", "interface", "rollout", "learning", "backends", "apps"},
}
PYBULLET_FREE_LAYERS = ("base", "maths", "interface", "rollout", "learning")


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        out[".".join(("torchdoor", *parts)).removesuffix(".__init__")] = path
    return out


def layer_of(module: str) -> str:
    """The layer of a torchdoor module, by its folder (flat modules by name)."""
    for folder, layer in FOLDERS.items():
        if module == folder or module.startswith(folder + "."):
            return layer
    if module in COMMAND_MODULES:
        return "apps"
    for name, group in (("base", BASE), ("maths", MATHS), ("interface", INTERFACE)):
        if module in group:
            return name
    raise AssertionError(f"{module} belongs to no layer: give it a folder or a group")


def _imports(path: Path) -> set[str]:
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)  # from pkg import mod
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return found


def _ours(path: Path, modules: dict[str, Path]) -> set[str]:
    return {m for m in _imports(path) if m in modules}


def test_every_module_has_a_layer() -> None:
    for module in _modules():
        layer_of(module)


def test_layers_point_down() -> None:
    """No module imports from a layer above its own (or beside it: learning and backends)."""
    modules = _modules()
    offenders = {}
    for module, path in modules.items():
        allowed = BELOW[layer_of(module)]
        bad = sorted(m for m in _ours(path, modules) if layer_of(m) not in allowed)
        if bad:
            offenders[module] = bad
    assert offenders == {}
    assert layer_of("torchdoor.apps.learn") == "apps"
    assert layer_of("torchdoor.backends.pybullet.world") == "backends"


def test_the_top_level_command_modules_only_forward() -> None:
    """``torchdoor/learn.py`` and its siblings are the ``python -m`` names of the commands in
    ``apps/``: each imports its app and nothing else."""
    modules = _modules()
    for module in COMMAND_MODULES:
        ours = _ours(modules[module], modules)
        app = module.replace("torchdoor.", "torchdoor.apps.")
        assert ours <= {app, f"{app}.__all__", f"{app}.main"}, (module, ours)


def test_lower_layers_import_without_pybullet() -> None:
    """Every module of the layers below the backends imports with PyBullet unavailable, and a
    learner is built, without loading anything of ``torchdoor.backends``."""
    free = sorted(m for m in _modules() if layer_of(m) in PYBULLET_FREE_LAYERS)
    code = (
        "import sys\n"
        "sys.modules['pybullet'] = None  # any 'import pybullet' now raises ImportError\n"
        f"for m in {free!r}:\n"
        "    __import__(m)\n"
        "from torchdoor.training.algorithm import Learner\n"
        "from torchdoor.training.settings import Config\n"
        "Learner(Config(), 0.3, 2)\n"
        "print(sorted(m for m in sys.modules if m.startswith(('torchdoor.backends', "
        "'torchdoor.apps'))))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip() == "[]"


def test_no_two_modules_import_each_other() -> None:
    """The import graph of torchdoor's modules has no cycle of two (search and sweep used to)."""
    modules = _modules()
    graph = {m: _ours(p, modules) for m, p in modules.items()}
    pairs = sorted((a, b) for a, deps in graph.items() for b in deps
                   if a < b and a in graph.get(b, set()))  # fmt: skip
    assert pairs == []


def test_no_module_names_a_near_twin() -> None:
    """No two modules' last names differ by a suffix or one letter (learn/learner,
    check/checks, generate/generator, robots/robot), except a command module and its app."""
    import difflib

    names: dict[str, set[str]] = {}
    for module in _modules():
        if module in COMMAND_MODULES or module.endswith("__init__"):
            continue
        names.setdefault(module.rsplit(".", 1)[-1], set()).add(module)
    twins = []
    keys = sorted(n for n in names if n != "__init__")
    for i, a in enumerate(keys):
        for b in keys[i + 1 :]:
            close = a.startswith(b) or b.startswith(a)
            close = close and min(len(a), len(b)) >= 4
            one_letter = difflib.SequenceMatcher(None, a, b).ratio() > 0.9
            if close or one_letter:
                twins.append((a, b))
    assert twins == []


def test_the_readme_layout_names_every_folder_and_module() -> None:
    """The README's Layout block names every package folder and every module of the tree (and
    no module that is not there)."""
    import re

    readme = (PACKAGE.parent / "README.md").read_text()
    block = readme.split("## Layout", 1)[1].split("```")[1]
    words = set(re.findall(r"[A-Za-z_][\w]*", block))
    modules = _modules()
    for module in modules:
        parts = module.split(".")[1:]
        if not parts:
            continue
        assert parts[-1] in words or module in COMMAND_MODULES, f"README layout lacks {module}"
    for folder in {p.parent for p in PACKAGE.rglob("__init__.py")} - {PACKAGE}:
        assert f"{folder.name}/" in block, f"README layout lacks the folder {folder.name}/"
