"""The exploration variance schedule: widening while nothing was found, decay after (issue 9)."""

from __future__ import annotations

import math

import pytest
import torch

from torchdoor.config import ConfigError
from torchdoor.training.algorithm import Learner
from torchdoor.training.settings import load_config


def _learner(*overrides: str, E: int = 3) -> Learner:
    return Learner(load_config(overrides=list(overrides)), target=0.3, n_experiments=E, seed=0)


def test_variance_widens_until_found_then_restarts_and_decays() -> None:
    lr = _learner(
        "learner.sigma2=50",
        "learner.grow=1.15",
        "learner.grow_max=4",
        "learner.decay=0.97",
        "learner.restart=sigma2",
    )
    lr.found_at = torch.tensor([-1, 3, -1])  # experiment 1 stored its first success at roll-out 3
    for i in range(25):
        lr.rollout_index = i
        got = lr.experiment_sigma2()
        widened = 50 * min(1.15**i, 4.0)
        decayed = 50 * 0.97 ** max(i - 3, 0)
        assert got[0].item() == pytest.approx(widened, rel=1e-6)
        assert got[2].item() == pytest.approx(widened, rel=1e-6)
        assert got[1].item() == pytest.approx(decayed, rel=1e-6)
    assert lr.experiment_sigma2()[0].item() == pytest.approx(200.0)  # capped at 4 sigma2


def test_restart_widened_decays_from_the_width_that_found_the_opening() -> None:
    """``restart: widened``: from its first success an experiment's variance decays from the
    grown variance of the roll-out that succeeded, not from sigma2."""
    lr = _learner("learner.restart=widened", "learner.grow=1.15", "learner.grow_max=4")
    # experiment 0 succeeded in roll-out 4 (found_at 5), experiment 1 in roll-out 14 (capped)
    lr.found_at = torch.tensor([5, 15, -1])
    for i in range(15, 25):
        lr.rollout_index = i
        got = lr.experiment_sigma2()
        assert got[0].item() == pytest.approx(50 * 1.15**4 * 0.97 ** (i - 5), rel=1e-6)
        assert got[1].item() == pytest.approx(200 * 0.97 ** (i - 15), rel=1e-6)
        assert got[2].item() == pytest.approx(200.0, rel=1e-6)  # still searching
    with pytest.raises(ConfigError, match="restart"):
        load_config(overrides=["learner.restart=grown"])


def test_growth_off_is_the_previous_schedule() -> None:
    lr = _learner("learner.grow=1.0")
    lr.found_at = torch.tensor([-1, 2, -1])
    lr.rollout_index = 10
    assert torch.allclose(
        lr.experiment_sigma2(), torch.tensor([50.0, 50 * 0.97**8, 50.0]), rtol=1e-6
    )


def test_plan_noise_has_the_experiments_own_scale() -> None:
    """The drawn weight noise of each experiment has the standard deviation of its variance."""
    lr = _learner("learner.grow=1.15", "policy.n_kernels=400", E=2)
    lr.found_at = torch.tensor([-1, 0])
    lr.rollout_index = 9  # experiment 0: 50 * 1.15**9 = 175.9; experiment 1: 50 * 0.97**9
    noise = lr.plan().weight_noise  # (E, D, M)
    std = noise.flatten(1).std(dim=1)
    assert std[0].item() == pytest.approx(math.sqrt(50 * 1.15**9), rel=0.06)
    assert std[1].item() == pytest.approx(math.sqrt(50 * 0.97**9), rel=0.06)


@pytest.mark.parametrize("key", ["learner.grow=0.9", "learner.grow_max=0.5"])
def test_growth_settings_are_validated(key: str) -> None:
    with pytest.raises(ConfigError, match=key.split("=")[0].split(".")[1]):
        load_config(overrides=[key])


def test_torque_noise_has_its_own_scale() -> None:
    """A 6-D (force + torque) policy explores torques with sigma2_torque, on the same schedule;
    the force rows are the draws a 3-D policy would make."""
    cfg = load_config(overrides=["policy.n_kernels=400", "learner.sigma2_torque=0.09"])
    six = Learner(cfg, 0.3, 2, n_dims=6, seed=4)
    three = Learner(cfg, 0.3, 2, n_dims=3, seed=4)
    six.rollout_index = three.rollout_index = 5  # nothing found yet: both widened alike
    n6, n3 = six.plan().weight_noise, three.plan().weight_noise
    widened = 50 * 1.15**5
    assert n6[:, :3].std().item() == pytest.approx(math.sqrt(widened), rel=0.05)
    assert n6[:, 3:].std().item() == pytest.approx(math.sqrt(0.09 / 50 * widened), rel=0.05)
    assert n3.std().item() == pytest.approx(math.sqrt(widened), rel=0.05)


def test_safe_torque_bounds_every_joint_speed() -> None:
    """|M| <= 0.9 min_j D_j qdot_max,j: with tau_j = (J_w^T M)_j <= |M| and qdot_j = tau_j / D_j
    in steady state, no joint exceeds 0.9 of its limit, whatever the direction of M."""
    import numpy as np

    from torchdoor.rollout.outer_step import safe_torque

    damping = np.array([2.0, 2.0, 1.0, 1.0, 0.5, 0.3, 0.5])
    limits = np.array([1.92, 1.92, 2.234, 2.234, 3.56, 3.211, 3.211])
    cap = safe_torque(damping, limits)
    assert cap == pytest.approx(0.9 * 0.3 * 3.211)
    rng = np.random.default_rng(0)
    for _ in range(200):
        axes = rng.normal(size=(7, 3))
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)  # unit joint axes (rows of J_w^T)
        m = rng.normal(size=3)
        m *= cap / np.linalg.norm(m)
        assert np.all(np.abs(axes @ m) / damping <= 0.9 * limits + 1e-12)


def _agent_and_obs(
    yield_to_motion: bool, greedy: bool = False, moving: bool = True, hold: str = "none"
):
    """One world whose learned profile is the constant force (-6, 2, 1) N, moving along +x."""
    from torchdoor.rollout.agent import Agent, PolicyConfig, RolloutPlan

    M, T, L = 10, 60, 3
    plan = RolloutPlan(
        weights=torch.tensor([-6.0, 2.0, 1.0]).view(1, 3, 1).expand(1, 3, M).clone(),
        time_noise=torch.zeros(1, 3, T),
        weight_noise=torch.zeros(1, 3, M),
        nu_table=torch.zeros(1, L, T),
        s_table=torch.ones(1, L, T),
        terminal_cost=torch.ones(1, L),
        valid=torch.zeros(1, L, dtype=torch.bool),
        greedy=greedy,
    )
    policy = PolicyConfig(yield_to_motion=yield_to_motion, hold=hold, hold_min_travel=0.01)
    agent = Agent(plan, policy, 6.0, 0.1, max_force=40.0, max_torque=5.0)
    ctrl = torch.tensor([[5.0, 0.0, 0.0, 0.0, 0.0, 0.0]])  # the controller pushes along +x
    obs = {
        "speed": torch.tensor([0.05]),
        "ang_speed": torch.tensor([0.0]),
        "moving": torch.tensor([moving]),
        "wrench": ctrl,
        "direction": torch.tensor([[1.0, 0.0, 0.0]]),
        "ang_direction": torch.zeros(1, 3),
        "integral": torch.zeros(1, 6),
    }
    return agent, obs


def test_yield_to_motion_drops_only_the_push_against_a_driven_motion() -> None:
    agent, obs = _agent_and_obs(True)
    wrench, _, used = agent.act(0.0, obs, 0.05)
    assert bool(used[0])
    # the policy's -6 N along the motion is gone; across it (2, 1) N stays; + the controller
    torch.testing.assert_close(wrench[0, :3], torch.tensor([5.0, 2.0, 1.0]))
    torch.testing.assert_close(agent.policy_wrench[0, :3], torch.tensor([0.0, 2.0, 1.0]))
    # off: the policy's push against the motion is applied as it is (the paper)
    agent, obs = _agent_and_obs(False)
    wrench, _, _ = agent.act(0.0, obs, 0.05)
    torch.testing.assert_close(wrench[0, :3], torch.tensor([-1.0, 2.0, 1.0]))


def test_the_force_yields_only_to_a_translation() -> None:
    """controller.force_on_translation: a motion that is a rotation alone (a knob turned in
    place: ``moving`` but not ``translating``) leaves the policy's force as it is."""
    agent, obs = _agent_and_obs(True)
    obs["translating"] = torch.tensor([False])
    wrench, _, used = agent.act(0.0, obs, 0.05)
    assert bool(used[0])
    torch.testing.assert_close(agent.policy_wrench[0, :3], torch.tensor([-6.0, 2.0, 1.0]))
    torch.testing.assert_close(wrench[0, :3], torch.tensor([-1.0, 2.0, 1.0]))
    obs["translating"] = torch.tensor([True])
    agent, _ = _agent_and_obs(True)
    agent.act(0.0, obs, 0.05)
    torch.testing.assert_close(agent.policy_wrench[0, :3], torch.tensor([0.0, 2.0, 1.0]))


@pytest.mark.parametrize("greedy, moving", [(True, True), (False, False)])
def test_yield_to_motion_leaves_greedy_and_still_roll_outs_alone(
    greedy: bool, moving: bool
) -> None:
    agent, obs = _agent_and_obs(True, greedy=greedy, moving=moving)
    wrench, _, _ = agent.act(0.0, obs, 0.05)
    torch.testing.assert_close(wrench[0, :3], torch.tensor([-6.0, 2.0, 1.0]))


def test_a_stopped_motion_holds_the_proportional_push_not_the_integral() -> None:
    """controller.ki: the catch-up built while moving is driven, but not left behind."""
    agent, obs = _agent_and_obs(False, hold="accumulate")
    obs["wrench"] = torch.tensor([[9.0, 0.0, 0.0, 0.0, 0.0, 0.0]])  # 5 N (6) + 4 N integral
    obs["integral"] = torch.tensor([[4.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    obs["speed"] = torch.tensor([0.1])
    for k in range(3):  # 3 x 0.05 s at 0.1 m/s: 15 mm of driven travel
        wrench, _, _ = agent.act(0.05 * k, obs, 0.05)
        torch.testing.assert_close(wrench[0, :3], torch.tensor([3.0, 2.0, 1.0]))  # -6 + 9
    obs["moving"] = torch.tensor([False])
    obs["speed"] = torch.tensor([0.0])
    wrench, _, used = agent.act(0.15, obs, 0.05)
    assert not bool(used[0])
    torch.testing.assert_close(agent.held[0, :3], torch.tensor([5.0, 0.0, 0.0]))
    torch.testing.assert_close(wrench[0, :3], torch.tensor([-1.0, 2.0, 1.0]))  # -6 + 5 held


def test_a_refining_world_explores_with_its_policy_alone() -> None:
    """RolloutPlan.policy_only (an experiment refining a working policy,
    learner.refine_with_controller=false): that world's exploring wrench is its learned profile
    and noise, no controller, no yield, no hold; a world beside it is unchanged."""
    import dataclasses

    from torchdoor.rollout.agent import Agent

    agent, obs = _agent_and_obs(True)
    two = {k: v.expand(2, *v.shape[1:]).clone() for k, v in obs.items()}
    plan = agent.plan
    plan2 = dataclasses.replace(
        plan,
        **{
            f: getattr(plan, f).expand(2, *getattr(plan, f).shape[1:]).clone()
            for f in plan.TENSOR_FIELDS
        },
        policy_only=torch.tensor([True, False]),
    )
    both = Agent(plan2, agent.cfg, 6.0, 0.1, max_force=40.0, max_torque=5.0)
    wrench, _, used = both.act(0.0, two, 0.05)
    torch.testing.assert_close(wrench[0, :3], torch.tensor([-6.0, 2.0, 1.0]))
    torch.testing.assert_close(both.policy_wrench[0, :3], torch.tensor([-6.0, 2.0, 1.0]))
    assert used.tolist() == [False, True]
    alone, _, _ = agent.act(0.0, obs, 0.05)  # the neighbour: as without policy_only
    assert torch.equal(wrench[1], alone[0])
    assert torch.equal(both.policy_wrench[1], agent.policy_wrench[0])


def test_plan_tensor_fields_are_every_tensor_field() -> None:
    """RolloutPlan.select and the learner's per-world choice copy TENSOR_FIELDS: all of them
    (``clock`` and ``policy_only``, None unless set, copy on their own: their tests are the
    elite-clock and refinement ones)."""
    import dataclasses

    from torchdoor.rollout.agent import RolloutPlan

    optional = {"greedy", "rollout_index", "clock", "policy_only"}
    names = {f.name for f in dataclasses.fields(RolloutPlan)} - optional
    assert set(RolloutPlan.TENSOR_FIELDS) == names


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_hold_face_leaves_no_push_into_the_face(sign: float) -> None:
    """policy.hold_face: a lever lifted to its stop moves up and 0.4 rad into the face (sign
    +1); what the stopped motion leaves behind keeps the lift and drops the press into the
    face (``across``, ``no_push_in``). A pull away from the face (sign -1: a released flap
    coming toward the robot) is kept by ``no_push_in`` only."""
    from torchdoor.rollout.agent import Agent, PolicyConfig, across

    last = torch.tensor([[sign * math.sin(0.4), 0.0, math.cos(0.4)]])  # the motion's direction
    face = torch.tensor([[1.0, 0.0, 0.0]])  # approach axis: into the face is +x
    held = {}
    for mode in ("whole", "across", "no_push_in"):
        agent, obs = _agent_and_obs(False, hold="accumulate")
        agent = Agent(
            agent.plan,
            PolicyConfig(yield_to_motion=False, hold="accumulate", hold_face=mode),
            6.0,
            0.1,
            max_force=40.0,
            max_torque=5.0,
            face_normal=face,
        )
        obs["wrench"] = torch.cat([10.0 * last, torch.zeros(1, 3)], dim=-1)
        obs["direction"] = last
        obs["speed"] = torch.tensor([0.1])
        for k in range(3):  # 15 mm of driven travel
            agent.act(0.05 * k, obs, 0.05)
        obs["moving"] = torch.tensor([False])
        obs["speed"] = torch.tensor([0.0])
        agent.act(0.15, obs, 0.05)
        held[mode] = agent.held[0, :3].clone()
    lift = torch.tensor([0.0, 0.0, 10.0 * math.cos(0.4)])
    torch.testing.assert_close(held["whole"], 10.0 * last[0])  # 3.9 N along the face normal
    torch.testing.assert_close(held["across"], lift)
    torch.testing.assert_close(held["no_push_in"], lift if sign > 0 else 10.0 * last[0])
    # the projection itself: torques untouched, the force loses its normal component only
    w = torch.tensor([[3.0, -2.0, 1.0, 0.1, 0.2, 0.3]])
    n = torch.tensor([[0.6, 0.8, 0.0]])
    out = across(w, n)
    assert float((out[0, :3] * n[0]).sum()) == pytest.approx(0.0, abs=1e-6)
    torch.testing.assert_close(out[0, 3:], w[0, 3:])
    torch.testing.assert_close(out[0, :3] + (w[0, :3] * n[0]).sum() * n[0], w[0, :3])
    # keep_pull: a component along +normal goes (w . n = 0.2 N), one along -normal stays
    torch.testing.assert_close(across(w, n, keep_pull=True), out)
    pull = torch.cat([-w[:, :3], w[:, 3:]], dim=-1)
    torch.testing.assert_close(across(pull, n, keep_pull=True), pull)


def test_a_world_on_its_own_clock_follows_its_table_in_time() -> None:
    """``RolloutPlan.clock``: a world on the clock credits ``time_speed`` alone to nu, so its
    phase is its one table's phase at that time, however fast its tool moves; a world beside it
    without the clock reads the same table at its travelled distance (ahead in phase)."""
    from torchdoor.rollout.agent import Agent, PolicyConfig, RolloutPlan

    M, T, L = 10, 60, 2
    policy = PolicyConfig()
    t_end = (torch.arange(T) + 1.0) * 0.1
    table = torch.exp(-policy.alpha_s * t_end / 6.0)  # the canonical phase, as a stored table
    nu = torch.zeros(2, L, T)
    nu[:, 0] = policy.time_speed * t_end
    s = torch.ones(2, L, T)
    s[:, 0] = table
    plan = RolloutPlan(
        weights=torch.zeros(2, 3, M),
        time_noise=torch.zeros(2, 3, T),
        weight_noise=torch.zeros(2, 3, M),
        nu_table=nu,
        s_table=s,
        terminal_cost=torch.ones(2, L),
        valid=torch.tensor([[True, False], [True, False]]),
        greedy=True,
        clock=torch.tensor([True, False]),
    )
    agent = Agent(plan, policy, 6.0, 0.1, max_force=40.0, max_torque=5.0)
    dt = 0.05
    for k in range(20):  # 1 s with the tool at 0.1 m/s in both worlds
        phase = agent.phase(k * dt, torch.tensor([0.1, 0.1]), torch.zeros(2), dt)
    assert float(agent.nu[0]) == pytest.approx(policy.time_speed * 1.0)
    assert float(agent.nu[1]) == pytest.approx((0.1 + policy.time_speed) * 1.0)
    assert float(phase[0]) == pytest.approx(math.exp(-policy.alpha_s * 1.0 / 6.0), rel=1e-5)
    assert float(phase[1]) < float(phase[0])  # read off at 0.11 m: ahead (capped by the lead)
    # the clock survives the selection of a worker's share
    assert plan.select([1, 0]).clock.tolist() == [False, True]
