"""The settings of a learning run (``configs/learn.yaml``), their loading and validation.

:class:`Config` gathers every section — ``learner`` (:class:`LearnerConfig`), ``controller``,
``policy``, ``rollout``, ``costs``, ``physics`` — and :func:`load_config` reads it from a settings
file or a run folder's ``config.yaml`` with ``--set key=value`` overrides; settings that moved to
the robot files in an earlier release are migrated (:data:`MOVED_TO_ROBOT`). Reading a setting
needs nothing else: no learner, no backend.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from torchdoor.config import ConfigError, apply_overrides, from_mapping, load_yaml, require
from torchdoor.controller import ControllerConfig
from torchdoor.costs import CostConfig
from torchdoor.interface import PhysicsSettings, RolloutConfig
from torchdoor.paths import CONFIGS_DIR
from torchdoor.rollout.agent import PolicyConfig


@dataclass(frozen=True)
class LearnerConfig:
    """PI² and exploration settings (paper Sec. III-B and IV).

    Attributes:
        rollouts: learning cycles per experiment (paper: 20).
        sigma2: initial exploration variance (N^2; the paper's "sigma^2 = 50 (N)").
        sigma2_torque: exploration variance of the torque dimensions ((N m)^2), for tasks
            that learn torques. The torque noise follows the same schedule (``decay``,
            ``grow``) as the force noise.
        decay: alpha, the variance factor per roll-out (dimensionless; paper: 0.97).
        decay_from: when an experiment's noise starts to decay: ``start`` (the paper: from the
            first roll-out) or ``found`` (from the first roll-out after one of its roll-outs
            opened the mechanism; until then its variance does not decay).
        grow: variance factor per roll-out (dimensionless) while an experiment has not yet
            stored a roll-out that opened the mechanism: after l roll-outs its variance is
            ``sigma2 * grow**l``, at most ``sigma2 * grow_max``. From the first success on the
            variance restarts (``restart``) and decays as ``decay_from`` says. 1 = off.
        grow_max: cap of the growth, as a multiple of ``sigma2``. Both act with
            ``decay_from: found``.
        restart: the variance an experiment's decay starts from at its first success:
            ``sigma2`` or ``widened`` (the grown variance of the roll-out that succeeded).
        noise: ``weights`` (one Gaussian draw per kernel and roll-out: smooth in time) or
            ``time`` (a fresh draw each learning sample, as in Algorithm 1 lines 10–11).
        streams: where the exploration noise comes from: ``shared`` (one generator for all E
            experiments, seeded by the run's seed: experiment e's draws depend on how many run
            beside it) or ``per_experiment`` (a generator per experiment, seeded by the run's
            seed and e: experiment e of seed s draws the same noise whatever runs beside it,
            so ``--experiments 1`` reruns experiment 0 of any run; the default).
        h: PI² eliteness (dimensionless): exp(-h (S - min S) / (max S - min S)).
        update: ``per_step`` (PI² with cost-to-go) or ``episodic`` (PI^BB on total cost).
        time_weighting: PI²'s (T - k) weighting of the per-step updates.
        encode: how a roll-out's applied wrench becomes RBF weights (19). ``time``: fit it on
            the canonical time phase, as the paper does. ``aligned``: the exploration weights
            (policy + noise) plus a ridge fit of what the controller added, on the auxiliary
            phase at which each wrench was applied; kernels the roll-out never reached keep
            the exploration weights instead of being re-timed.
        ridge: regulariser of the ``aligned`` residual fit, toward no change (dimensionless,
            added to the kernels' normal equations; 0 = none). It shrinks what the controller
            added most where few samples carry it.
        prior_shrink: fraction (in [0, 1); 0 = off) by which each update pulls an
            experiment's force weights (all weights of a force-only task) back toward the
            initial zero profile while none of its stored roll-outs has succeeded: they are
            scaled by ``1 - prior_shrink``.
        prior_shrink_torque: the same pull (a fraction in [0, 1); 0 = off) for the torque
            dimensions of tasks that learn torques, set apart from ``prior_shrink``.
        phase_weights: how the stored roll-outs are weighted in the auxiliary phase (22):
            ``cost`` — by ``1 / c_t``, the paper; ``pi2`` — by their PI² (episodic)
            probabilities ``exp(-h (J - min J) / (max J - min J))``, the same eliteness that
            makes the policy.
        sampler_size: L, the number of roll-outs kept by the importance sampler.
        greedy_every: greedy evaluation after every n-th roll-out (paper: 5; 1 = every one).
        elitist: keep the policy that works. Once an experiment's greedy roll-out has
            succeeded, that policy (its weights and the phase tables it was evaluated with) is
            its incumbent: an updated policy replaces it only if its own greedy roll-out
            succeeds too; otherwise the update is undone (the roll-outs stay in the sampler)
            and the incumbent's recorded greedy roll-out stands as the evaluation. ``False`` =
            the paper's plain PI², where an update can lose a policy that worked.
        greedy_elite: where an experiment has no working policy yet, its greedy roll-out
            failed and a stored exploration roll-out succeeded, the cheapest such roll-out
            (its encoded wrench, with the sampler's phase tables) is replayed greedily as a
            second candidate; if it succeeds it becomes the policy (and, with ``elitist``, the
            incumbent). One more greedy roll-out of the batch, only in cycles where that
            happens. ``False`` = greedy evaluates the PI² policy alone.
        elite_clock: replay the elite of ``greedy_elite`` on its own clock: its phase follows,
            in time, the phase its exploring roll-out had (one table; :class:`RolloutPlan`
            ``clock``) instead of being read off the sampler's tables at the replay's travelled
            distance. Acts only where the elite replay runs; an adopted elite keeps its clock
            as the policy. ``False`` = the replay at its own distance.
        refine_with_controller: once an experiment has a policy that works (its greedy
            roll-out succeeded), its exploration still runs with the controller. ``False``:
            it explores with the policy and its noise alone (:class:`RolloutPlan`
            ``policy_only``), plain PI² around the working policy: the controller's pushes
            toward ``v_d`` are no longer encoded into it, so the profile does not keep growing
            after it works, and the costs (``costs.force_weight``) decide how hard it pushes.
            Experiments still searching are untouched.
        refine_accept: with ``elitist``, what replaces a working policy: ``works`` — any
            updated policy whose greedy roll-out succeeds; ``cheaper`` — one whose greedy
            roll-out succeeds at no higher cost (the costs with ``costs.force_weight``), so a
            refinement never trades a gentle opening for a faster, harder one.
        refine: how an experiment's greedy candidate is made once it has a policy that works
            (``elitist``): ``pi2`` — the PI² update, as before it worked; ``shrink`` — its
            working policy with the whole wrench profile scaled by ``refine_shrink`` (the
            incumbent's phase tables kept): accepted where its greedy roll-out opens the
            mechanism too (within ``refine_max_time``); the next factor is the square of one
            that worked (at least 0.5) and the square root of one that did not (twice or half
            the step in log scale). Where the policy worked first is untouched: success and
            roll-outs to learn are those of ``pi2`` (the candidate is built in the default
            path's memory layout, see :func:`_in_layout_of`, so the other experiments'
            roll-outs stay bit-identical).
        refine_shrink: the first scale factor of ``refine: shrink`` (dimensionless, in (0, 1)).
        refine_max_time: time (s) within which a shrunk candidate must open the mechanism to
            be accepted (0: within the episode).
        library: a policy library to start from (:mod:`torchdoor.training.library`): ``none`` (the
            paper's method, from zero), ``default`` (the shipped LWR4 library),
            ``default:<robot>`` or a library folder.
        library_tries: how many of an experiment's first exploration roll-outs play library
            entries (in :func:`torchdoor.training.library.rank` order) while it has not opened the
            mechanism; each counts as a roll-out.
        library_noise: a library roll-out plays its entry plus the roll-out's exploration
            noise (``true``: a try is an exploration roll-out about the entry instead of about
            the current weights) or the entry alone (``false``).
        library_order: the order of the tries (:func:`torchdoor.training.library.rank`):
            ``general`` (the entries that opened most of the library's own mechanisms first)
            or ``cover`` (a greedy cover of them).
        library_pick: which entry an experiment plays in a library try: ``first`` (the next
            in rank order: every experiment the same) or ``sample`` (drawn among the entries
            it has not tried, in proportion to how many of the library's own mechanisms each
            opened, plus one).
        library_failed: a library roll-out that did not open the mechanism is ``keep``-t in
            the importance sampler as any roll-out (with ``library_noise``: an exploration
            sample like the others, its cost weighing it) or ``discard``-ed (the search goes on
            as if it had not been tried: a useless entry costs its roll-out and teaches
            nothing).
    """

    rollouts: int = 20
    sigma2: float = 50.0
    sigma2_torque: float = 0.09
    decay: float = 0.97
    decay_from: Literal["start", "found"] = "found"
    grow: float = 1.15
    grow_max: float = 4.0
    restart: Literal["sigma2", "widened"] = "widened"
    noise: Literal["weights", "time"] = "weights"
    streams: Literal["shared", "per_experiment"] = "per_experiment"
    h: float = 10.0
    update: Literal["per_step", "episodic"] = "per_step"
    time_weighting: bool = True
    encode: Literal["time", "aligned"] = "aligned"
    ridge: float = 0.3
    prior_shrink: float = 0.5
    prior_shrink_torque: float = 0.5
    phase_weights: Literal["cost", "pi2"] = "cost"
    sampler_size: int = 10
    greedy_every: int = 1
    elitist: bool = True
    greedy_elite: bool = True
    elite_clock: bool = True
    refine_with_controller: bool = True
    refine_accept: Literal["works", "cheaper"] = "works"
    refine: Literal["pi2", "shrink"] = "shrink"
    refine_shrink: float = 0.85
    refine_max_time: float = 4.0
    library: str = "none"
    library_tries: int = 2
    library_noise: bool = True
    library_order: Literal["general", "cover"] = "general"
    library_failed: Literal["discard", "keep"] = "keep"
    library_pick: Literal["first", "sample"] = "sample"

    def __post_init__(self) -> None:
        require(self.rollouts >= 1, "rollouts", "must be >= 1")
        require(self.library_tries >= 0, "library_tries", "must be >= 0")
        require(bool(self.library.strip()), "library", "must be none, default or a folder")
        require(self.sigma2 >= 0, "sigma2", "must be >= 0")
        require(self.sigma2_torque >= 0, "sigma2_torque", "must be >= 0")
        require(0 < self.decay <= 1, "decay", "must be in (0, 1]")
        require(self.grow >= 1, "grow", "must be >= 1")
        require(self.grow_max >= 1, "grow_max", "must be >= 1")
        require(self.h > 0, "h", "must be > 0")
        require(self.ridge >= 0, "ridge", "must be >= 0")
        require(0 <= self.prior_shrink < 1, "prior_shrink", "must be in [0, 1)")
        require(0 <= self.prior_shrink_torque < 1, "prior_shrink_torque", "must be in [0, 1)")
        require(self.sampler_size >= 1, "sampler_size", "must be >= 1")
        require(self.greedy_every >= 1, "greedy_every", "must be >= 1")
        require(0 < self.refine_shrink < 1, "refine_shrink", "must be in (0, 1)")
        require(self.refine_max_time >= 0, "refine_max_time", "must be >= 0 (s)")
        require(
            self.refine == "pi2" or self.elitist,
            "refine",
            "shrink needs elitist: true (with elitist: false, set refine: pi2 too)",
        )


@dataclass(frozen=True)
class Config:
    """The complete configuration of a learning run (``configs/learn.yaml``)."""

    learner: LearnerConfig = field(default_factory=LearnerConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    rollout: RolloutConfig = field(default_factory=RolloutConfig)
    costs: CostConfig = field(default_factory=CostConfig)
    physics: PhysicsSettings = field(default_factory=PhysicsSettings)


DEFAULT_CONFIG = CONFIGS_DIR / "learn.yaml"
"""The shipped learner settings, one set for every task (``configs/learn.yaml``)."""


def is_run_file(data: Any) -> bool:
    """Whether a YAML mapping is a run folder's ``config.yaml`` (the run's task, experiments,
    seed and workers beside its full ``config``) rather than a settings file."""
    return isinstance(data, dict) and isinstance(data.get("config"), dict) and "seed" in data


MOVED_TO_ROBOT = {
    ("rollout", "joint_damping"): ("joint_damping", (2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.04)),
    ("rollout", "torque_joint_damping"): ("torque_joint_damping", (2, 2, 1, 1, 0.5, 0.3, 0.5)),
    ("rollout", "speed_guard_damping"): ("speed_guard_damping", (10, 10, 5, 5, 2.5, 1.5, 2.0)),
    ("physics", "wrist_armature"): ("armature", 0.005),
    ("physics", "wrist_armature_everywhere"): ("armature", True),
}
"""Settings that were the LWR4's inside the learner's file before robot files, with the value
the LWR4's robot file now holds: a run folder of that release resumes where it holds these."""


def config_from_mapping(data: dict[str, Any], source: str | Path) -> Config:
    """:class:`Config` from a parsed mapping; a settings key that moved to the robot files is
    dropped where it holds the LWR4's value (a run of an earlier release) and refused with
    where it went otherwise."""
    for (section, key), (robot_key, lwr4) in MOVED_TO_ROBOT.items():
        part = data.get(section)
        if not isinstance(part, dict) or key not in part:
            continue
        value = part[key]
        value = tuple(value) if isinstance(value, list) else value
        if value != lwr4:
            raise ConfigError(
                f"moved to the robot files: set '{robot_key}' in a robot YAML "
                "(configs/robots/*.yaml, docs/robot_schema.md) and pass it with --robot",
                source=source,
                key=f"{section}.{key}",
            )
        del part[key]
    return from_mapping(Config, data, source=source)


def load_config(
    path: str | Path | None = DEFAULT_CONFIG, overrides: list[str] | None = None
) -> Config:
    """Learner configuration from a YAML file plus ``key=value`` overrides.

    The file is a settings file like ``configs/learn.yaml``, or a run folder's ``config.yaml``
    (its ``config`` section is the full configuration the run used), so a run can be repeated
    with ``--config RUN/config.yaml``.
    """
    data: dict[str, Any] = load_yaml(path) if path is not None else {}
    if is_run_file(data):
        data = data["config"]
    source = str(path) if path is not None else "<defaults>"
    if overrides:
        apply_overrides(data, overrides)
        source += " + --set"
    return config_from_mapping(data, source)


def library_setting(text: str) -> str:
    """A command line's ``--library`` as the ``learner.library`` setting: ``none``, ``default``
    and ``default:<robot>`` as given, a folder made absolute (so that ``--resume`` finds it from
    any folder)."""
    if text == "none" or text == "default" or text.startswith("default:"):
        return text
    return str(Path(text).expanduser().resolve())
