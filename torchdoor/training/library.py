"""A library of learned policies, stored in the grasp frame, that a new mechanism starts from.

An entry is one run's learned force (and torque) profile, RBF weights ``(D, M)`` (D = 3 forces
in newtons, or 6 with torques in newton metres; M kernels over the canonical phase, (15)-(21)),
expressed in the **grasp frame**: the tool's orientation when it holds the handle
(:func:`torchdoor.tasks.schema.grasp_frame`: z the approach axis, x the handle's ``tool_x``
hint). That frame is what a robot knows before it moves, on any arm and in any world; nothing
about the mechanism behind the handle (its kind, its joint axis) is stored or used.

Entering the search (:class:`torchdoor.training.algorithm.Learner`, ``learner.library``): the
first ``learner.library_tries`` exploration roll-outs of an experiment that has not opened the
mechanism yet play library entries (rotated into the new grasp frame) instead of a noisy
sample; the controller corrects them as it corrects any exploration, PI² learns from them as
from any roll-out, and each counts as a roll-out. Entries are tried in :func:`rank` order:
closest grasp first (the angle between gravity seen from the two grasps), then the most typical
of the library (a greedy facility-location order on the profiles' cosine similarity).

A folder holds ``library.json`` (the index: one record per entry) and ``entries.pt`` (the
weights, tensors only). Build one with ``python -m torchdoor.library add RUN... --out DIR``.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor

from torchdoor.config import ConfigError
from torchdoor.paths import CONFIGS_DIR
from torchdoor.storage import atomic_save, atomic_write_text, load_tensors
from torchdoor.tasks.schema import TaskSpec, grasp_frame

FORMAT = "torchdoor.library/1"
GRAVITY = np.array([0.0, 0.0, -1.0])  # base frame, unit
SAME_GRASP_DEG = 15.0  # grasps whose gravity directions differ by less count as alike


@dataclass
class LibraryEntry:
    """One learned policy of the library.

    Attributes:
        name: unique within a library (``<task>-<robot>-s<seed>``, ``-2`` … on repeats).
        task: the source run's task name (provenance only: never used to choose an entry).
        robot: the arm it was learned on.
        backend: the world it was learned in.
        seed: the source run's seed.
        experiment: the experiment of the source run whose policy this is.
        gravity: gravity's direction in the source grasp frame (3,), unit.
        n_kernels, episode_length: M and T (s) of the policy's phase.
        rollouts_to_learn: the source run's roll-outs to learn, per experiment (None: not).
        source: the source run folder.
        weights: (D, M) grasp frame, N (and N m for D = 6).
        mechanism: the source run's task file (as a mapping): the library's own mechanisms,
            on which every entry is tried once when the library is built (never read to
            choose an entry for a new mechanism).
        opens: the library's mechanisms (task name -> time to open, s) this entry opened in
            that trial, as an exploration roll-out without noise (the controller acting), what
            :func:`rank` orders by.
    """

    name: str
    task: str
    robot: str
    backend: str
    seed: int
    experiment: int
    gravity: list[float]
    n_kernels: int
    episode_length: float
    rollouts_to_learn: list[int | None]
    source: str
    weights: Tensor = field(repr=False)
    mechanism: dict[str, Any] = field(default_factory=dict, repr=False)
    opens: dict[str, float] | None = None

    def record(self) -> dict[str, Any]:
        """The index record (everything but the weights)."""
        out = asdict(self)
        out.pop("weights")
        out["dims"] = int(self.weights.shape[0])
        return out


def _frame(task: TaskSpec) -> Tensor:
    return torch.as_tensor(grasp_frame(task), dtype=torch.float32)


def to_grasp_frame(weights: Tensor, task: TaskSpec) -> Tensor:
    """Base-frame weights ``(..., D, M)`` of ``task`` -> its grasp frame (forces and torques
    each rotated by the grasp's R^T)."""
    R = _frame(task)
    out = weights.clone()
    for k in range(0, weights.shape[-2], 3):
        out[..., k : k + 3, :] = torch.einsum("ji,...jm->...im", R, weights[..., k : k + 3, :])
    return out


def to_base_frame(weights: Tensor, task: TaskSpec, dims: int) -> Tensor:
    """Grasp-frame weights ``(..., D', M)`` -> ``task``'s base frame with ``dims`` rows: a
    force-only entry gets zero torques on a task that learns torques; an entry with torques
    gives its forces alone to a force-only task."""
    R = _frame(task)
    shape = (*weights.shape[:-2], dims, weights.shape[-1])
    out = torch.zeros(shape, dtype=weights.dtype)
    for k in range(0, min(dims, weights.shape[-2]), 3):
        out[..., k : k + 3, :] = torch.einsum("ij,...jm->...im", R, weights[..., k : k + 3, :])
    return out


def gravity_in_grasp(task: TaskSpec) -> np.ndarray:
    """Gravity's direction (3,) in ``task``'s grasp frame, unit."""
    return grasp_frame(task).T @ GRAVITY


class Library:
    """Entries in a fixed order (as added); :func:`rank` orders them for one task."""

    def __init__(self, entries: list[LibraryEntry] | None = None, path: Path | None = None):
        self.entries: list[LibraryEntry] = list(entries or [])
        self.path = path

    def __len__(self) -> int:
        return len(self.entries)

    @property
    def names(self) -> list[str]:
        return [e.name for e in self.entries]

    # ------------------------------------------------------------------ building
    def add_run(self, folder: Path, take: str = "opening") -> LibraryEntry:
        """The entry of one run folder (``policy.pt``): the medoid, in the grasp frame, of its
        learned experiments' profiles (the one closest to the others; of all experiments
        where none learned). ``take``: which profile of an experiment — ``opening``: the
        wrench its cheapest stored roll-out applied (policy, noise and the controller's
        share, as the learner encodes it: what opened the mechanism); ``policy``: its final
        greedy policy (after ``refine: shrink``, the gentlest that still opened it). Raises
        :class:`ConfigError` where the folder holds no run."""
        path = Path(folder) / "policy.pt"
        if not path.is_file():
            raise ConfigError("no policy.pt: not a finished torchdoor run", source=folder)
        if take not in ("opening", "policy"):
            raise ConfigError(f"take={take!r}: one of opening, policy", source=folder)
        policy = load_tensors(path)
        task = _task_of(policy, folder)
        base = policy["weights"].float()  # (E, D, M)
        if take == "opening":
            sampler = policy["sampler"]
            cost = torch.where(sampler["valid"], sampler["terminal_cost"], float("inf"))
            best = cost.argmin(-1)  # (E,) the cheapest stored roll-out of each experiment
            stored = sampler["weights"][torch.arange(len(best)), best].float()  # (E, D, M)
            base = torch.where(torch.isfinite(cost.min(-1).values).view(-1, 1, 1), stored, base)
        weights = to_grasp_frame(base, task)  # (E, D, M)
        rtl = [None if r is None else int(r) for r in policy.get("rollouts_to_learn", [])]
        learned = [e for e, r in enumerate(rtl) if r is not None] or list(range(len(weights)))
        e = learned[_medoid(weights[learned])]
        summary = _read_json(Path(folder) / "summary.json")
        config = policy.get("config", {})
        robot = str(policy.get("robot", {}).get("name", "lwr4"))
        base = f"{task.name}-{robot}-s{summary.get('seed', 0)}"
        name, k = base, 2
        while name in self.names:
            name, k = f"{base}-{k}", k + 1
        entry = LibraryEntry(
            name=name,
            task=task.name,
            robot=robot,
            backend=str(_read_yaml(Path(folder) / "config.yaml").get("backend", "pybullet")),
            seed=int(summary.get("seed", 0)),
            experiment=e,
            gravity=[float(v) for v in gravity_in_grasp(task)],
            n_kernels=int(weights.shape[-1]),
            episode_length=float(config.get("rollout", {}).get("episode_length", 0.0)),
            rollouts_to_learn=rtl,
            source=str(Path(folder).resolve()),
            weights=weights[e].clone(),
            mechanism=dict(policy["task"]),
        )
        self.entries.append(entry)
        return entry

    def mechanisms(self) -> dict[str, TaskSpec]:
        """The library's own mechanisms: task name -> the task its entries were learned on."""
        from torchdoor.config import from_mapping

        out: dict[str, TaskSpec] = {}
        for e in self.entries:
            if e.task not in out and e.mechanism:
                out[e.task] = from_mapping(TaskSpec, e.mechanism, source=e.source)
        return out

    def without_task(self, task_name: str) -> Library:
        """The library less every entry learned on ``task_name`` (leave-one-out studies)."""
        return Library([e for e in self.entries if e.task != task_name], self.path)

    # ------------------------------------------------------------------ files
    def save(self, folder: Path) -> None:
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        index = {"format": FORMAT, "entries": [e.record() for e in self.entries]}
        atomic_save({"format": FORMAT, "weights": {e.name: e.weights for e in self.entries}},
                    folder / "entries.pt")  # fmt: skip
        atomic_write_text(json.dumps(index, indent=2) + "\n", folder / "library.json")

    @classmethod
    def load(cls, folder: Path | str) -> Library:
        """A library folder, ``default`` (the shipped one of the LWR4) or ``default:<robot>``;
        a :class:`ConfigError` naming the folder where it is not one."""
        folder = resolve(folder)
        index_path = folder / "library.json"
        if not index_path.is_file():
            raise ConfigError("no library.json: not a torchdoor policy library", source=folder)
        index = json.loads(index_path.read_text())
        if index.get("format") != FORMAT:
            raise ConfigError(f"library format {index.get('format')!r}, expected {FORMAT!r}",
                              source=index_path)  # fmt: skip
        weights = load_tensors(folder / "entries.pt")["weights"]
        entries = []
        for rec in index["entries"]:
            rec = {k: v for k, v in rec.items() if k != "dims"}  # (dims: the weights' rows)
            entries.append(LibraryEntry(**rec, weights=weights[rec["name"]]))
        return cls(entries, folder)


def resolve(spec: Path | str) -> Path:
    """The folder a ``learner.library`` value names: ``default`` -> the shipped LWR4 library
    (``configs/library/lwr4``, in the wheel), ``default:<robot>`` -> that arm's, anything else
    a path."""
    text = str(spec)
    if text == "default" or text.startswith("default:"):
        robot = text.partition(":")[2] or "lwr4"
        return CONFIGS_DIR / "library" / robot
    return Path(text).expanduser()


def rank(library: Library, task: TaskSpec, order: str = "general") -> list[int]:
    """The order in which a task tries the library's entries (indices).

    Closest grasp first: the angle between gravity's direction in the entry's grasp frame and
    in ``task``'s, in bins of :data:`SAME_GRASP_DEG`. Within a bin, where the library was tried
    on its own mechanisms (``opens``; only those of entries in this library count):
    ``general`` — the entries that opened the most of them first, ties by the shorter mean
    time to open (the best estimate of the chance that an entry opens a new mechanism drawn
    like the library's); ``cover`` — a greedy set cover: each next entry the one that opens
    the most of the mechanisms the entries before it did not. Remaining ties, and a library
    never tried, in the order of typicality (a greedy facility-location order on the cosine
    similarity of the force profiles)."""
    if order not in ("general", "cover"):
        raise ValueError(f"order {order!r}: general or cover")
    if not library.entries:
        return []
    g = gravity_in_grasp(task)
    angle = [math.degrees(math.acos(float(np.clip(np.dot(g, e.gravity), -1.0, 1.0))))
             for e in library.entries]  # fmt: skip
    typical = _facility_order(torch.stack([e.weights[:3].flatten() for e in library.entries]))
    position = {i: p for p, i in enumerate(typical)}
    bins: dict[int, list[int]] = {}
    for i in range(len(library)):
        bins.setdefault(int(angle[i] // SAME_GRASP_DEG), []).append(i)
    universe = {e.task for e in library.entries}
    opens = {i: {k: v for k, v in (e.opens or {}).items() if k in universe}
             for i, e in enumerate(library.entries)}  # fmt: skip
    out: list[int] = []
    for b in sorted(bins):
        members = bins[b]
        if order == "general":

            def key(i: int) -> tuple[float, float, int]:
                times = list(opens[i].values())
                return (-len(times), sum(times) / len(times) if times else 0.0, position[i])

            out += sorted(members, key=key)
        else:
            out += _cover_order(members, opens, position)
    return out


def _cover_order(
    members: list[int], opens: dict[int, dict[str, float]], position: dict[int, int]
) -> list[int]:
    """Greedy set cover by the entries ``members`` of the mechanisms they opened."""
    left, order, covered = list(members), [], set()
    while left:
        best = max(left, key=lambda i: (len(set(opens[i]) - covered), len(opens[i]), -position[i]))
        order.append(best)
        covered |= set(opens[best])
        left.remove(best)
    return order


def prior_weights(
    library: Library, task: TaskSpec, dims: int, n_kernels: int, order: str = "general"
) -> tuple[Tensor, list[str]]:
    """The library's entries in ``task``'s base frame, in :func:`rank` order: (L, dims, M) and
    their names. A :class:`ConfigError` where an entry's kernel count differs from this run's."""
    for e in library.entries:
        if e.n_kernels != n_kernels:
            raise ConfigError(f"entry {e.name!r} has {e.n_kernels} kernels, this run "
                              f"policy.n_kernels={n_kernels}", source=library.path)  # fmt: skip
    order = rank(library, task, order)
    if not order:
        return torch.zeros(0, dims, n_kernels), []
    stacked = torch.stack([to_base_frame(library.entries[i].weights, task, dims) for i in order])
    return stacked, [library.entries[i].name for i in order]


def _facility_order(x: Tensor) -> list[int]:
    """Greedy facility-location order of the rows of ``x`` (L, F) on cosine similarity."""
    unit = x / x.norm(dim=-1, keepdim=True).clamp_min(1e-12)
    sim = (unit @ unit.T).clamp_min(0.0)  # (L, L)
    L = sim.shape[0]
    best = torch.zeros(L)
    order: list[int] = []
    for _ in range(L):
        gain = torch.clamp(sim - best.view(1, -1), min=0.0).sum(-1)  # (L,) per candidate
        if order:
            gain[order] = -1.0
        i = int(gain.argmax())
        order.append(i)
        best = torch.maximum(best, sim[i])
    return order


def _medoid(w: Tensor) -> int:
    """Index of the row of ``w`` (N, D, M) closest (summed Euclidean distance) to the others."""
    flat = w.flatten(1)
    return int(torch.cdist(flat, flat).sum(-1).argmin())


def _task_of(policy: dict[str, Any], folder: Path) -> TaskSpec:
    from torchdoor.config import from_mapping

    if "task" not in policy:
        raise ConfigError("policy.pt holds no task", source=folder)
    return from_mapping(TaskSpec, policy["task"], source=str(folder))


def _read_yaml(path: Path) -> dict[str, Any]:
    import yaml

    return (yaml.safe_load(path.read_text()) or {}) if path.is_file() else {}


def _read_json(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text()) if path.is_file() else {}
