"""Tests of agent.py: buffer, noise, learning, saving, loading, train and evaluate."""

from __future__ import annotations

import copy
import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import torch

import agent as A
import controller as C
import reacher_env
import relabel as L
import training as T
from model import Actor


def DDPG(**fields) -> A.DDPGConfig:  # noqa: N802 (reads like the class it builds)
    """The "ddpg" preset (every addition off) with ``fields``: the mechanics under test, alone."""
    return A.DDPGConfig.for_arms(1, "ddpg", **fields)


def one_batch(buffer: A.ReplayBuffer, batch_size: int, relabel=None, share: float = 0.0) -> A.Batch:
    """One batch of (B, ·) tensors: ``sample_batches`` with one batch."""
    return A.Batch(*(x[0] for x in buffer.sample_batches(1, batch_size, relabel, share)))


def fill(buffer: A.ReplayBuffer, n: int, rng: np.random.Generator, arms: int = 10) -> None:
    for _ in range(n // arms):
        buffer.add(rng.normal(size=(arms, 33)), rng.uniform(-1, 1, (arms, 4)), rng.uniform(0, 0.04, arms),
                   rng.normal(size=(arms, 33)), np.zeros(arms, dtype=bool))


# --- config -----------------------------------------------------------------------
def test_config_table_reads_back_as_the_config():
    """The Markdown table names every field once, in order, with a meaning, and its values rebuild the config."""
    import ast

    cfg = A.DDPGConfig.for_arms(20, seed=7)
    rows = [line.split(" | ") for line in cfg.to_markdown().splitlines()[2:]]
    assert [r[0].strip("| `") for r in rows] == [f.name for f in dataclasses.fields(cfg)]
    assert all(len(r[2].strip(" |")) > 10 for r in rows), "every field has a meaning"
    assert A.DDPGConfig(**{r[0].strip("| `"): ast.literal_eval(r[1]) for r in rows}) == cfg


@pytest.mark.parametrize("bad", [dict(batch_size=0), dict(gamma=1.5), dict(tau=-0.1), dict(lr_actor=0),
                                 dict(buffer_size=10, batch_size=20), dict(learn_every=1.5),
                                 dict(relabel_share=1.5), dict(relabel_share=-0.1), dict(relabel_achieved=1.5),
                                 dict(policy_delay=0), dict(target_noise=-0.1)])
def test_config_rejects_bad_values(bad):
    with pytest.raises(ValueError):
        A.DDPGConfig(**bad)


# --- replay buffer ----------------------------------------------------------------
def test_buffer_wraps_around():
    buf = A.ReplayBuffer(2, 1, capacity=5, seed=0)
    for i in range(7):
        buf.add(np.full(2, i), np.full(1, i), float(i), np.full(2, i + 1), False)
    assert len(buf) == 5 and buf.pos == 2
    assert sorted(buf.states[:, 0].tolist()) == [2, 3, 4, 5, 6]
    assert buf.states[0, 0] == 5 and buf.states[1, 0] == 6  # the oldest were overwritten


def test_buffer_batch_add_from_arms_wraps():
    buf = A.ReplayBuffer(3, 2, capacity=8, seed=0)
    buf.add(np.zeros((6, 3)), np.zeros((6, 2)), np.zeros(6), np.zeros((6, 3)), np.zeros(6))
    states = np.arange(15, dtype=np.float32).reshape(5, 3)
    buf.add(states, np.ones((5, 2)), np.arange(5), states + 1, np.array([0, 0, 1, 0, 0]))
    assert len(buf) == 8 and buf.pos == 3
    assert np.array_equal(buf.states[[6, 7, 0, 1, 2]], states)
    assert np.array_equal(buf.rewards[[6, 7, 0, 1, 2], 0], np.arange(5))
    assert buf.terminals[0, 0] == 1 and buf.terminals[7, 0] == 0


def test_buffer_sample_shapes_dtypes_and_seeding():
    rng = np.random.default_rng(0)
    bufs = [A.ReplayBuffer(33, 4, 1000, seed=7) for _ in range(2)]
    for buf in bufs:
        fill(buf, 500, np.random.default_rng(0))
    s, a, r, s2, d = one_batch(bufs[0], 64)
    assert s.shape == (64, 33) and a.shape == (64, 4) and r.shape == (64, 1)
    assert s2.shape == (64, 33) and d.shape == (64, 1)
    assert all(t.dtype == torch.float32 for t in (s, a, r, s2, d))
    again = one_batch(bufs[1], 64)
    assert all(torch.equal(x, y) for x, y in zip((s, a, r, s2, d), again, strict=True))
    other = A.ReplayBuffer(33, 4, 1000, seed=8)
    fill(other, 500, rng)
    assert not torch.equal(one_batch(other, 64)[0], s)
    with pytest.raises(ValueError, match="empty"):
        one_batch(A.ReplayBuffer(33, 4, 10, seed=0), 1)


def test_buffer_relabels_a_share_of_each_sample_and_keeps_what_it_stores():
    calls = []

    def relabel(states, next_states, rng, achieved):
        calls.append(len(states))
        states[:, 0] = -1.0
        next_states[:, 0] = -2.0
        return rng.uniform(5.0, 6.0, len(states))

    bufs = [A.ReplayBuffer(33, 4, 1000, seed=7) for _ in range(2)]
    for buf in bufs:
        fill(buf, 500, np.random.default_rng(0))
    stored = bufs[0]._table.copy()
    s, a, r, s2, d = one_batch(bufs[0], 64, relabel, share=0.25)
    assert calls == [16]
    assert torch.all(s[:16, 0] == -1) and torch.all(s2[:16, 0] == -2) and torch.all(r[:16] >= 5)
    assert not torch.any(s[16:, 0] == -1) and torch.all(r[16:] < 5)
    assert np.array_equal(bufs[0]._table, stored), "the stored transitions are untouched"
    again = one_batch(bufs[1], 64, relabel, share=0.25)
    assert all(torch.equal(x, y) for x, y in zip((s, a, r, s2, d), again, strict=True))
    one_batch(bufs[1], 64, relabel, share=0.0)
    assert calls == [16, 16], "share 0 relabels nothing"


def test_buffer_draws_a_learning_phase_in_one_go_as_single_draws_would():
    bufs = [A.ReplayBuffer(33, 4, 1000, seed=3) for _ in range(3)]
    for buf in bufs:
        fill(buf, 700, np.random.default_rng(1))
    phase = bufs[0].sample_batches(5, 32)
    singles = [one_batch(bufs[1], 32) for _ in range(5)]
    assert phase.states.shape == (5, 32, 33) and phase.terminals.shape == (5, 32, 1)
    for batch, single in zip(zip(*phase, strict=True), singles, strict=True):
        assert all(torch.equal(x, y) for x, y in zip(batch, single, strict=True))
    calls = []

    def relabel(states, next_states, rng, achieved):
        calls.append(states.shape)
        states[:, 1] = next_states[:, 1] = 99.0
        return np.full(len(states), 7.0)

    relabelled = bufs[2].sample_batches(5, 32, relabel, share=0.5)
    assert calls == [(80, 33)], "one call for the whole phase"
    with pytest.raises(ValueError, match=r"share must be in \[0, 1\]"):
        bufs[2].sample_batches(2, 32, relabel, share=1.5)
    for batch, single in zip(zip(*relabelled, strict=True), singles, strict=True):
        s, a, r, s2 = batch[:4]
        assert torch.all(s[:16, 1] == 99) and torch.all(s2[:16, 1] == 99) and torch.all(r[:16] == 7)
        assert torch.equal(s[16:], single[0][16:]) and torch.equal(r[16:], single[2][16:])
        assert torch.equal(a, single[1]) and torch.equal(s[:16, 2:], single[0][:16, 2:])


def test_agent_needs_a_relabel_function_for_a_relabel_share():
    with pytest.raises(ValueError, match="goal_relabeller"):
        A.Agent(33, 4, DDPG(relabel_share=0.5))  # the error names what to pass
    calls = []

    def relabel(states, next_states, rng, achieved_share):
        calls.append((len(states), achieved_share))
        return L.relabel_goals(states, next_states, rng, achieved_share)

    agent = A.Agent(33, 4, DDPG(relabel_share=0.5, relabel_achieved=0.25, warmup=0, batch_size=8, learn_every=1,
                                learn_updates=1), relabel=relabel)
    rng = np.random.default_rng(0)
    for _ in range(10):
        agent.step(rng.normal(size=33), rng.uniform(-1, 1, 4), 0.0, rng.normal(size=33), False)
    # From the 8th step (a full batch) each learning phase relabels half of its batch once, with the
    # config's share of goals near the hand.
    assert agent.updates == 3 and calls == [(4, 0.25)] * 3
    assert A.Agent(33, 4, DDPG(), relabel=relabel).relabel is None, "share 0: no relabelling"
    with pytest.raises(ValueError, match="relabel"):
        A.Agent(33, 4)  # the defaults need the env's relabel function


def test_default_config_learns_on_another_env_with_relabelling_off():
    """Any Gymnasium env of Box spaces in [-1, 1]: the default config, relabelling switched off."""
    env = gym.wrappers.RescaleAction(gym.make("Pendulum-v1", max_episode_steps=50), -1.0, 1.0)
    cfg = A.DDPGConfig(relabel_share=0.0, warmup=64, batch_size=32, actor_units=(16, 16), critic_units=(16, 16))
    agent = A.Agent(3, 1, cfg)
    result = T.train(env, agent, n_episodes=3, checkpoint_dir=None, progress=False)
    assert len(result.scores) == 3 and agent.updates > 0


def test_ou_noise_mean_reverts_and_is_unbiased():
    noise = A.OUNoise((4,), seed=0, mu=0.0, theta=0.15, sigma=0.2)
    xs = np.array([noise.sample() for _ in range(50_000)])
    assert np.abs(xs.mean(axis=0)).max() < 0.05  # uniform increments would drift far above 0
    # Stationary std of x += -theta x + sigma N: sigma / sqrt(1 - (1 - theta)^2).
    assert xs.std() == pytest.approx(0.2 / np.sqrt(1 - 0.85**2), rel=0.1)
    shifted = A.OUNoise((2,), seed=0, mu=0.5)
    assert np.mean([shifted.sample() for _ in range(20_000)]) == pytest.approx(0.5, abs=0.05)


def test_ou_noise_per_arm_independent_and_reset():
    noise = A.OUNoise((20, 4), seed=1)
    xs = np.array([noise.sample() for _ in range(5000)])
    assert xs.shape == (5000, 20, 4)
    corr = np.corrcoef(xs[:, 0, 0], xs[:, 1, 0])[0, 1]
    assert abs(corr) < 0.15
    noise.reset()
    assert np.all(noise.state == 0.0)


def test_noise_sigma_decays_per_episode_to_its_floor():
    agent = A.Agent(33, 4, DDPG(seed=0, ou_sigma=0.2, ou_sigma_decay=0.5, ou_sigma_min=0.03))
    sigmas = []
    for _ in range(5):
        agent.reset()
        sigmas.append(agent.noise.sigma)
    assert sigmas == pytest.approx([0.2, 0.1, 0.05, 0.03, 0.03])
    with pytest.raises(ValueError, match="ou_sigma_decay"):
        A.DDPGConfig(ou_sigma_decay=0.0)


def test_preset_for_arms():
    assert A.DDPGConfig.for_arms(1) == A.DDPGConfig()
    cfg = A.DDPGConfig.for_arms(20, seed=4)
    assert cfg.seed == 4 and cfg.buffer_size == 1_000_000
    # One arm has TD3's twin critics alone; many arms add its other two tricks and a larger buffer; every other
    # field stays one arm's.
    one = A.DDPGConfig()
    assert one.twin_critics and one.target_noise == 0 and one.policy_delay == 1
    assert (one.learn_every, one.learn_updates, one.batch_size) == (10, 15, 128)
    assert cfg.twin_critics and cfg.target_noise == 0.2 and cfg.policy_delay == 2
    assert cfg == A.DDPGConfig(seed=4, buffer_size=1_000_000, **A.MANY_ARMS_TD3)
    # The ddpg preset keeps every addition off, for any number of arms.
    assert A.DDPGConfig.for_arms(20, "ddpg") == A.DDPGConfig.for_arms(1, "ddpg", buffer_size=1_000_000)
    assert A.DDPGConfig.for_arms(20, twin_critics=False).twin_critics is False  # overrides come last
    assert A.DDPGConfig.for_arms(20, "report") == A.DDPGConfig.report()
    assert set(A.MANY_ARMS) == set(A.PRESETS)  # every preset says what many arms change
    with pytest.raises(ValueError, match="unknown preset"):
        A.DDPGConfig.for_arms(1, "fast")


def test_presets_switch_off_every_addition_and_hold_the_reports_settings():
    default, ddpg, report = A.DDPGConfig(), A.DDPGConfig.for_arms(1, "ddpg"), A.DDPGConfig.report()
    assert default.relabel_share == 0.8 and default.relabel_achieved == 0.5 and default.twin_critics
    for cfg in (ddpg, report):
        assert cfg.relabel_share == 0 and cfg.relabel_achieved == 0
        assert not cfg.twin_critics and cfg.target_noise == 0 and cfg.policy_delay == 1
    # The ddpg preset differs from the defaults only in the additions.
    changed = {f.name for f in dataclasses.fields(A.DDPGConfig) if getattr(default, f.name) != getattr(ddpg, f.name)}
    assert changed == {"relabel_share", "relabel_achieved", "twin_critics"}
    assert (report.learn_every, report.learn_updates, report.ou_sigma, report.ou_sigma_decay) == (5, 20, 0.1, 1.0)
    assert (report.batch_size, report.buffer_size, report.gamma, report.tau) == (128, 100_000, 0.99, 1e-3)
    assert report.lr_actor == report.lr_critic == 1e-4 and report.actor_units == report.critic_units == (256, 128)


# --- learning ---------------------------------------------------------------------
def test_learn_lowers_critic_loss_on_fixed_batch():
    agent = A.Agent(33, 4, DDPG(lr_critic=1e-3, seed=0))
    fill(agent.memory, 1000, np.random.default_rng(0))
    batch = one_batch(agent.memory, 128)
    first, _ = agent.update(batch)
    for _ in range(50):
        last, _ = agent.update(batch)
    assert float(last) < float(first)


class PlainTD3:
    """DDPG/TD3's update written plainly, as a reference: separate modules, stock Adam, raw observations.

    Its networks start as copies of ``agent``'s (its critics as separate :class:`model.Critic` modules); it
    shares neither the agent's stacked critics, its fused Adam nor its foreach Polyak averaging.
    """

    def __init__(self, agent: A.Agent) -> None:
        self.cfg = agent.config
        self.actor, self.actor_target = copy.deepcopy(agent.actor), copy.deepcopy(agent.actor_target)
        self.critics, self.critic_targets = agent.critics.as_critics(), agent.critic_targets.as_critics()
        self.critic_params = [p for c in self.critics for p in c.parameters()]
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=self.cfg.lr_actor)
        self.critic_opt = torch.optim.Adam(self.critic_params, lr=self.cfg.lr_critic,
                                           weight_decay=self.cfg.weight_decay)
        self.updates = 0

    def learn(self, batch) -> None:
        s, a, r, s2, term = batch
        cfg = self.cfg
        with torch.no_grad():
            a2 = self.actor_target(s2)
            q2 = torch.min(torch.cat([c(s2, a2) for c in self.critic_targets], dim=1), dim=1, keepdim=True).values
            y = r + cfg.gamma * (1 - term) * q2
        loss = sum(torch.nn.functional.mse_loss(c(s, a), y) for c in self.critics)
        self.critic_opt.zero_grad()
        loss.backward()
        if cfg.critic_grad_clip > 0:
            torch.nn.utils.clip_grad_norm_(self.critic_params, cfg.critic_grad_clip)
        self.critic_opt.step()
        self.updates += 1
        if self.updates % cfg.policy_delay:
            return
        self.actor_opt.zero_grad()
        actor = self.actor
        pre = actor.fc3(torch.relu(actor.fc2(torch.relu(actor.fc1(actor.normalise(s))))))
        (-self.critics[0](s, torch.tanh(pre)).mean()).backward()
        self.actor_opt.step()
        with torch.no_grad():
            for net, target in ((self.actor, self.actor_target), *zip(self.critics, self.critic_targets, strict=True)):
                for p, t in zip(net.parameters(), target.parameters(), strict=True):
                    t.mul_(1 - cfg.tau).add_(cfg.tau * p)


@pytest.mark.parametrize("fields", [dict(), dict(twin_critics=False, relabel_share=0.0, policy_delay=2)])
def test_update_matches_a_plain_reference_after_one_update_and_fifty(fields):
    """Agent.update (stacked critics, fused Adam, foreach Polyak) computes what a plain TD3/DDPG update does."""
    cfg = A.DDPGConfig(seed=4, critic_grad_clip=0.05, **fields)  # a clip that bites
    agent = A.Agent(33, 4, cfg, relabel=L.relabel_goals)
    agent.obs_stats.update(np.random.default_rng(1).normal(2.0, 3.0, (500, 33)))
    agent._sync_normaliser()
    ref = PlainTD3(agent)
    fill(agent.memory, 1000, np.random.default_rng(0))
    def networks(who: A.Agent | PlainTD3) -> list[torch.nn.Module]:
        critics = [who.critics, who.critic_targets]
        if isinstance(who, A.Agent):
            critics = [c.as_critics() for c in critics]
        return [who.actor, who.actor_target, *critics[0], *critics[1]]

    moved = 0.0
    for n in range(1, 51):
        batch = one_batch(agent.memory, 128)
        agent.update(batch)
        ref.learn(batch)
        if n in (1, 50):
            for ours, theirs in zip(networks(agent), networks(ref), strict=True):
                # Adam moves a weight by about lr a step whatever its gradient's size, so a near-zero
                # gradient's rounding can flip one step: the tolerance is a few steps of lr.
                torch.testing.assert_close(ours.state_dict(), theirs.state_dict(), rtol=0, atol=3 * cfg.lr_critic)
    for ours, fresh in zip(networks(agent), networks(A.Agent(33, 4, cfg, relabel=L.relabel_goals)),
                           strict=True):
        moved = max(moved, max((p - q).abs().max().item() for p, q in zip(ours.parameters(), fresh.parameters(),
                                                                            strict=True)))
    assert moved > 30 * cfg.lr_critic  # fifty updates moved the weights well past the tolerance


def constant_q(critics, values) -> None:
    """Make critic i of ``critics`` (a model.Critics) output ``values[i]`` everywhere."""
    for i, (q, net) in enumerate(zip(values, critics.as_critics(), strict=True)):
        with torch.no_grad():
            net.fc3.weight.zero_()
            net.fc3.bias.fill_(q)
        critics.load_critic(i, net)


def batch_of(n: int, state_size: int, action_size: int, rewards: float = 0.0) -> A.Batch:
    """A Batch of n non-terminal transitions at the zero state, with zero actions and ``rewards``."""
    return A.Batch(torch.zeros(n, state_size), torch.zeros(n, action_size), torch.full((n, 1), rewards),
                   torch.zeros(n, state_size), torch.zeros(n, 1))


def test_td3_options_take_the_smaller_target_smooth_it_and_delay_the_actor():
    cfg = DDPG(seed=0, gamma=0.5, twin_critics=True, policy_delay=2, actor_units=(8, 8), critic_units=(8, 8))
    agent = A.Agent(33, 4, cfg)
    constant_q(agent.critic_targets, (10.0, 4.0))
    constant_q(agent.critics, (0.0, 0.0))
    # Both critics say 0, so the summed loss is 2 y^2, with y = r + gamma * the smaller of 10 and 4.
    critic_loss, _ = agent.update(batch_of(2, 33, 4, rewards=1.0))
    assert critic_loss.item() == pytest.approx(2 * (1.0 + 0.5 * 4.0) ** 2)
    # Policy delay: the first update changes the critics only, the second the actor and all targets.
    agent = A.Agent(33, 4, cfg)
    fill(agent.memory, 200, np.random.default_rng(0))
    batch = one_batch(agent.memory, 32)
    actor0, target0 = copy.deepcopy(agent.actor.state_dict()), copy.deepcopy(agent.critic_targets.state_dict())
    critic2_0 = copy.deepcopy(agent.critics.state_dict())
    _, actor_loss = agent.update(batch)
    assert torch.isnan(actor_loss)
    assert all(torch.equal(v, agent.actor.state_dict()[k]) for k, v in actor0.items())
    assert all(torch.equal(v, agent.critic_targets.state_dict()[k]) for k, v in target0.items())
    assert not all(torch.equal(v, agent.critics.state_dict()[k]) for k, v in critic2_0.items())
    _, actor_loss = agent.update(batch)
    assert not torch.isnan(actor_loss)
    assert not all(torch.equal(v, agent.actor.state_dict()[k]) for k, v in actor0.items())
    assert not all(torch.equal(v, agent.critic_targets.state_dict()[k]) for k, v in target0.items())


def test_target_smoothing_noise_is_clipped_and_seeded():
    cfg = DDPG(seed=0, target_noise=10.0, target_noise_clip=0.3, actor_units=(8, 8), critic_units=(8, 8))
    agent = A.Agent(3, 1, cfg)
    seen = []

    def spy(who: A.Agent) -> None:  # records the actions the target critics are asked about
        head = who.critic_targets.from_standardised
        who.critic_targets.from_standardised = lambda z, a: (seen.append(a.clone()), head(z, a))[1]

    spy(agent)
    batch = batch_of(1000, 3, 1)
    clean = agent.actor_target.from_standardised(batch.next_states).detach()
    agent.update(batch)
    offsets = seen[0] - clean
    # std 10 and a clip at 0.3: nearly every draw is clipped
    assert offsets.abs().max() <= 0.3 + 1e-6 and (offsets.abs() > 0.29).float().mean() > 0.9
    again = A.Agent(3, 1, cfg)
    spy(again)
    again.update(batch)
    assert torch.equal(seen[0], seen[1])  # the same seed draws the same noise



@pytest.mark.parametrize("twin", [False, True])
def test_polyak_averaging_tau_one_copies_tau_zero_keeps_tau_half_halves(twin):
    """After an update each target is lerp(target, network, tau): the networks as that update left them."""
    batch = batch_of(8, 33, 4, rewards=1.0)
    for tau in (0.0, 0.5, 1.0):
        agent = A.Agent(33, 4, DDPG(seed=0, tau=tau, twin_critics=twin))
        with torch.no_grad():
            for p in agent.actor.parameters():
                p.add_(1.0)  # the actor and its target apart before the update
        before = [copy.deepcopy(net.state_dict()) for net in (agent.actor_target, agent.critic_targets)]
        agent.update(batch)
        for net, target, old in zip((agent.actor, agent.critics), (agent.actor_target, agent.critic_targets),
                                    before, strict=True):
            now, moved = net.state_dict(), target.state_dict()
            for k in now:
                torch.testing.assert_close(moved[k], old[k] + tau * (now[k] - old[k]))
            if tau == 0.0:
                assert all(torch.equal(moved[k], old[k]) for k in now)


def test_terminal_cuts_bootstrap_truncation_does_not():
    agent = A.Agent(3, 1, DDPG(seed=0, gamma=0.9, actor_units=(8, 8), critic_units=(8, 8)))
    constant_q(agent.critic_targets, (10.0,))  # Q' = 10 everywhere
    constant_q(agent.critics, (0.0,))
    s = torch.zeros(2, 3)
    # The critic says 0, so its loss is the mean of y^2 over the batch: y = 1 where terminal (r only),
    # 1 + 0.9 * 10 where not (e.g. truncated).
    critic_loss, _ = agent.update(A.Batch(s, torch.zeros(2, 1), torch.ones(2, 1), s, torch.tensor([[1.0], [0.0]])))
    assert critic_loss.item() == pytest.approx((1.0 ** 2 + (1.0 + 0.9 * 10.0) ** 2) / 2)
    # train() stores `terminated`, not `truncated`: the time limit never marks a terminal.
    env = gym.make(reacher_env.ENV_ID, max_episode_steps=20)
    agent = A.Agent(33, 4, tiny_config())
    T.train(env, agent, n_episodes=2, checkpoint_dir=None, progress=False)
    assert len(agent.memory) == 40 and not agent.memory.terminals.any()


def test_act_shapes_noise_and_range():
    agent = A.Agent(33, 4, DDPG(seed=0))
    s = np.random.default_rng(0).normal(size=33).astype(np.float32)
    a1, a2 = agent.act(s, add_noise=False), agent.act(s, add_noise=False)
    assert a1.shape == (4,) and a1.dtype == np.float32 and np.array_equal(a1, a2)
    assert not np.array_equal(agent.act(s, add_noise=True), a1)
    many = A.Agent(33, 4, DDPG(seed=0, ou_sigma=5.0), num_arms=20)
    out = many.act(np.zeros((20, 33), np.float32))
    assert out.shape == (20, 4) and np.abs(out).max() <= 1.0


# --- saving and loading -----------------------------------------------------------
def assert_same_networks(a: A.Agent, b: A.Agent) -> None:
    """Every network of ``a`` (actor, critics, their targets) equals ``b``'s, tensor for tensor."""
    nets = lambda agent: [agent.actor, agent.actor_target, agent.critics, agent.critic_targets]  # noqa: E731
    assert len(nets(a)) == len(nets(b))
    for x, y in zip(nets(a), nets(b), strict=True):
        sx, sy = x.state_dict(), y.state_dict()
        assert sx.keys() == sy.keys() and all(torch.equal(sx[k], sy[k]) for k in sx)


def test_save_then_load_restores_every_learning_network(tmp_path):
    """Both critics of TD3 are saved, not only the first; their targets start from them again."""
    cfg = A.DDPGConfig(seed=0, relabel_share=0.0)
    assert cfg.twin_critics
    agent = A.Agent(33, 4, cfg)
    fill(agent.memory, 1000, np.random.default_rng(0))
    agent.obs_stats.update(np.random.default_rng(1).normal(3, 2, size=(100, 33)))
    agent._sync_normaliser()
    for _ in range(5):
        agent.update(one_batch(agent.memory, 64))
    for net, target in ((agent.actor, agent.actor_target), (agent.critics, agent.critic_targets)):
        target.load_state_dict(net.state_dict())  # the targets equal their networks, as load() leaves them
    agent.save(tmp_path / "a.pth", tmp_path / "c.pth")
    fresh = A.Agent(33, 4, A.DDPGConfig(seed=1, relabel_share=0.0))
    fresh.load(tmp_path / "a.pth", tmp_path / "c.pth")
    assert_same_networks(fresh, agent)
    # The loaded weights are the ones update() steps (loading copied them into the optimised tensors).
    before = copy.deepcopy(fresh.critics.state_dict())
    fill(fresh.memory, 200, np.random.default_rng(2))
    fresh.update(one_batch(fresh.memory, 64))
    assert not torch.equal(before["1.fc2.weight"], fresh.critics.state_dict()["1.fc2.weight"])
    one = A.Agent(33, 4, A.DDPGConfig(seed=0, relabel_share=0.0, twin_critics=False))
    with pytest.raises(ValueError, match=r"(?s)c.pth.*does not fit 1 Critic\(s\).*Unexpected key"):
        one.load(tmp_path / "a.pth", tmp_path / "c.pth")


def test_save_load_same_actions(tmp_path):
    agent = A.Agent(33, 4, DDPG(seed=0))
    fill(agent.memory, 1000, np.random.default_rng(0))
    agent.obs_stats.update(np.random.default_rng(1).normal(3, 2, size=(100, 33)))
    agent._sync_normaliser()
    for _ in range(5):
        agent.update(one_batch(agent.memory, 64))
    agent.save(tmp_path / "a.pth", tmp_path / "c.pth")
    fresh = A.Agent(33, 4, DDPG(seed=1))
    fresh.load(tmp_path / "a.pth", tmp_path / "c.pth")
    s = np.random.default_rng(2).normal(size=(10, 33)).astype(np.float32)
    assert np.array_equal(fresh.act(s, add_noise=False), agent.act(s, add_noise=False))
    assert torch.equal(fresh.critics.obs_mean, agent.critics.obs_mean)
    assert not list(tmp_path.glob("*.tmp"))  # written to a temporary file, then renamed
    # step() standardises every batch with the actor's statistics: load keeps all four networks on them.
    actor_only = A.Agent(33, 4, DDPG(seed=1))
    actor_only.load(tmp_path / "a.pth")
    for net in (actor_only.actor_target, actor_only.critics, actor_only.critic_targets):
        assert torch.equal(net.obs_mean, agent.actor.obs_mean) and torch.equal(net.obs_std, agent.actor.obs_std)


def test_bad_checkpoints_raise_clear_errors(tmp_path):
    agent = A.Agent(33, 4, DDPG(seed=0))
    with pytest.raises(FileNotFoundError, match="missing.pth"):
        agent.load(tmp_path / "missing.pth")
    junk = tmp_path / "junk.pth"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="junk.pth.*not a PyTorch checkpoint"):
        agent.load(junk)
    torch.save(agent.critics.as_critics()[0].state_dict(), tmp_path / "critic.pth")
    with pytest.raises(ValueError, match="(?s)critic.pth.*does not fit Actor.*Missing key"):
        agent.load(tmp_path / "critic.pth")
    torch.save(Actor(33, 4, 0, fc1_units=64).state_dict(), tmp_path / "small.pth")
    before = copy.deepcopy(agent.actor.state_dict())
    with pytest.raises(ValueError, match=r"(?s)small.pth' does not fit Actor.*size mismatch for fc1.weight.*"
                                         r"\[64, 33\].*\[256, 33\]"):
        agent.load(tmp_path / "small.pth")
    after = agent.actor.state_dict()
    assert all(torch.equal(before[k], after[k]) for k in before)  # a misfit leaves the weights as they were


def test_failed_save_keeps_old_file(tmp_path, monkeypatch):
    path = tmp_path / "w.pth"
    A.atomic_torch_save({"x": torch.ones(2)}, path)

    def broken(obj, f):
        f.write(b"partial")
        raise OSError("disk full")

    monkeypatch.setattr(torch, "save", broken)
    with pytest.raises(OSError, match="disk full"):
        A.atomic_torch_save({"x": torch.zeros(2)}, path)
    monkeypatch.undo()
    assert torch.equal(torch.load(path, weights_only=True)["x"], torch.ones(2))
    assert not list(tmp_path.glob("*.tmp"))


# --- solved and the loops ---------------------------------------------------------
def test_trailing_means_average_the_last_window_and_fewer_at_first():
    scores = np.arange(1.0, 8.0)  # 1..7
    assert np.allclose(T.trailing_means(scores, window=3), [1, 1.5, 2, 3, 4, 5, 6])
    rng = np.random.default_rng(0)
    long = rng.uniform(0, 40, 500)
    assert np.allclose(T.trailing_means(long), [long[max(0, i - 99):i + 1].mean() for i in range(500)])


def test_solved_at_definition():
    assert T.solved_at([40.0] * 99) is None
    assert T.solved_at([40.0] * 100) == 100
    scores = [0.0] * 50 + [40.0] * 200
    # Trailing mean of episodes k-99..k is >= 30 first when 75 of the 100 are 40s: k = 125.
    assert T.solved_at(scores) == 125
    assert T.solved_at([29.0] * 300) is None


def tiny_config(**kw) -> A.DDPGConfig:
    """A small config of the plain DDPG (the "ddpg" preset: no relabelling, no TD3 tricks)."""
    base = dict(buffer_size=5000, batch_size=32, warmup=64, learn_every=10, learn_updates=2,
                actor_units=(32, 32), critic_units=(32, 32), seed=3)
    base.update(kw)
    return DDPG(**base)


@pytest.mark.slow
def test_train_short_run_writes_checkpoints_and_repeats(tmp_path):
    def run(d):
        env = gym.make(reacher_env.ENV_ID, max_episode_steps=60)
        agent = A.Agent(33, 4, tiny_config())
        return T.train(env, agent, n_episodes=12, checkpoint_dir=d, progress=False), agent

    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    r1, agent = run(tmp_path / "a")
    r2, _ = run(tmp_path / "b")
    assert len(r1.scores) == 12 and r1.scores == r2.scores
    assert r1.solved_episode is None and r1.wall_time > 0
    assert len(r1.means) == 12 and r1.means[-1] == pytest.approx(np.mean(r1.scores))
    assert len(r1.times) == 12 and np.all(np.diff(r1.times) > 0) and r1.times[-1] == r1.wall_time
    assert (tmp_path / "a" / "checkpoint_actor.pth").exists()
    assert (tmp_path / "a" / "checkpoint_critic.pth").exists()
    assert agent.updates > 0 and agent.t_step == 12 * 60
    # The files hold the weights of the checkpoint episode: the agent's when train() last saved.
    saved = []
    env = gym.make(reacher_env.ENV_ID, max_episode_steps=60)
    again = A.Agent(33, 4, tiny_config())
    save = again.save
    again.save = lambda *paths: (saved.append(copy.deepcopy(again.actor.state_dict())), save(*paths))
    r3 = T.train(env, again, n_episodes=12, checkpoint_dir=tmp_path / "b", progress=False)
    assert r3.scores == r1.scores and saved
    fresh = Actor(33, 4, 0, 32, 32)
    A.load_weights(fresh, tmp_path / "b" / "checkpoint_actor.pth")
    assert all(torch.equal(v, fresh.state_dict()[k]) for k, v in saved[-1].items())


@pytest.mark.slow
def test_train_keeps_the_best_greedy_policy_on_the_selection_env(tmp_path):
    env = gym.make(reacher_env.ENV_ID, max_episode_steps=60)
    select = reacher_env.ReacherVectorEnv(num_envs=3, max_episode_steps=60)
    agent = A.Agent(33, 4, tiny_config())
    result = T.train(env, agent, n_episodes=7, checkpoint_dir=tmp_path, progress=False, select_env=select,
                     select_every=3, select_seed=123)
    assert [e for e, _ in result.selection] == [3, 6, 7]  # every 3 episodes, and the last
    best_episode, best_score = max(result.selection, key=lambda pair: pair[1])
    assert result.checkpoint_episode == best_episode
    saved = Actor(33, 4, 0, 32, 32)
    A.load_weights(saved, tmp_path / "checkpoint_actor.pth")
    assert T.evaluate(select, saved, 3, seed=123).mean() == pytest.approx(best_score)
    with pytest.raises(ValueError, match="select_every"):
        T.train(env, agent, 1, checkpoint_dir=None, progress=False, select_env=select, select_every=0)


def test_train_on_vector_env_stores_every_arm():
    envs = reacher_env.ReacherVectorEnv(num_envs=3, max_episode_steps=40)
    agent = A.Agent(33, 4, tiny_config(), num_arms=3)
    result = T.train(envs, agent, n_episodes=3, checkpoint_dir=None, progress=False)
    assert len(result.scores) == 3
    assert len(agent.memory) == 3 * 3 * 40
    with pytest.raises(ValueError, match="3 arm"):
        T.train(envs, A.Agent(33, 4, tiny_config()), n_episodes=1, progress=False)


def test_many_arm_default_trains_saves_and_loads(tmp_path):
    """The default for many arms (relabelling and TD3's tricks) runs end to end on a vector env."""
    envs = reacher_env.ReacherVectorEnv(num_envs=3, max_episode_steps=40)
    cfg = A.DDPGConfig.for_arms(3, buffer_size=5000, batch_size=32, warmup=64, learn_updates=2,
                                actor_units=(32, 32), critic_units=(32, 32), seed=3)
    assert cfg.twin_critics and cfg.policy_delay == 2 and cfg.relabel_share > 0
    agent = A.Agent(33, 4, cfg, num_arms=3, relabel=L.relabel_goals)
    select = reacher_env.ReacherVectorEnv(num_envs=3, max_episode_steps=40)
    result = T.train(envs, agent, n_episodes=2, checkpoint_dir=tmp_path, progress=False,
                     select_env=select, select_every=1)
    assert result.checkpoint_episode in (1, 2)
    # Learning phases every 10 steps from step 30, when the buffer (3 rows a step) first holds warmup's 64.
    assert len(result.scores) == 2 and agent.updates == len(range(30, 81, 10)) * cfg.learn_updates
    # The files hold the weights that played the selection round best: loaded, they score that again.
    loaded = A.Agent(33, 4, cfg, num_arms=3, relabel=L.relabel_goals)
    loaded.load(tmp_path / "checkpoint_actor.pth", tmp_path / "checkpoint_critic.pth")
    best_episode, best_score = max(result.selection, key=lambda pair: pair[1])
    assert result.checkpoint_episode == best_episode
    assert T.evaluate(select, loaded.actor, 3, seed=20_000).mean() == pytest.approx(best_score)
    assert len(loaded.critics) == 2 and loaded.critics.state_dict().keys() == agent.critics.state_dict().keys()


@pytest.mark.slow
def test_train_stops_cleanly_on_ctrl_c(tmp_path):
    env = gym.make(reacher_env.ENV_ID, max_episode_steps=50)
    agent = A.Agent(33, 4, tiny_config())
    calls = {"n": 0}
    original = agent.step

    def interrupting_step(*args):
        calls["n"] += 1
        if calls["n"] == 50 * 12 + 7:
            raise KeyboardInterrupt
        original(*args)

    agent.step = interrupting_step
    result = T.train(env, agent, n_episodes=100, checkpoint_dir=tmp_path, progress=False)
    assert result.interrupted and len(result.scores) == 12
    assert (tmp_path / "checkpoint_actor.pth").exists()


def test_evaluate_single_and_vector_agree():
    actor = Actor(33, 4, seed=0)
    single = T.evaluate(gym.make(reacher_env.ENV_ID, max_episode_steps=50), actor, n_episodes=4, seed=20)
    vector = T.evaluate(reacher_env.ReacherVectorEnv(num_envs=4, max_episode_steps=50), actor,
                        n_episodes=4, seed=20)
    assert single.shape == (4,)
    np.testing.assert_allclose(single, vector, atol=1e-9)
    with pytest.raises(ValueError, match="multiple"):
        T.evaluate(reacher_env.ReacherVectorEnv(num_envs=4), actor, n_episodes=6)


def test_evaluate_scores_a_policy_with_a_known_result():
    """evaluate() sums each episode's rewards: the Jacobian controller's scores, episode by episode."""
    env = gym.make(reacher_env.ENV_ID, max_episode_steps=300)
    physics = env.unwrapped.physics
    controller = lambda s: C.jacobian_controller(physics)  # noqa: E731
    scores = T.evaluate(env, controller, n_episodes=3, seed=7)
    expected = []
    for i in range(3):  # the same episodes, summed by hand
        env.reset(seed=7 + i)
        total, done = 0.0, False
        while not done:
            _, reward, terminated, truncated, _ = env.step(controller(None))
            total += reward
            done = terminated or truncated
        expected.append(total)
    assert scores.shape == (3,) and np.array_equal(scores, expected)
    assert scores.mean() > 0.5 * 300 * reacher_env.MAX_STEP_REWARD  # it tracks the goal: far from zero


# --- behaviour on stub envs -----------------------------------------------------------
class PayingEnv(gym.Env):
    """One step an episode, paying ``pay``: the trailing mean is known episode by episode."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    def __init__(self, pays: list[float]) -> None:
        self.pays, self.episode = pays, -1

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.episode += 1
        return np.zeros(3, np.float32), {}

    def step(self, action):
        return np.ones(3, np.float32), float(self.pays[self.episode]), True, False, {}


STILL = DDPG(warmup=10**9, buffer_size=1_000, batch_size=8, actor_units=(8, 8), critic_units=(8, 8))
"""An agent that never learns (its warmup is never over): train's bookkeeping alone."""


def test_train_stops_at_the_solving_episode_and_keeps_its_weights(tmp_path):
    pays = [0.0] * 20 + [40.0] * 200  # the trailing mean reaches 30 when 80 of the last 100 pay 40: episode 100
    agent = A.Agent(3, 2, STILL)
    result = T.train(PayingEnv(pays), agent, n_episodes=200, checkpoint_dir=tmp_path, progress=False)
    assert result.solved_episode == 100 == len(result.scores) and result.means[-1] == pytest.approx(32.0)
    assert result.solved_time == result.wall_time and result.checkpoint_episode == 100
    assert T.solved_at(result.scores[:99]) is None and (tmp_path / "checkpoint_actor.pth").exists()
    never = T.train(PayingEnv([29.99] * 150), A.Agent(3, 2, STILL),
                    n_episodes=150, checkpoint_dir=None, progress=False)
    assert never.solved_episode is None and len(never.scores) == 150  # just short of the bar, never solved
    on = T.train(PayingEnv(pays), A.Agent(3, 2, STILL),
                 n_episodes=120, checkpoint_dir=None, progress=False, stop_when_solved=False)
    assert on.solved_episode == 100 and len(on.scores) == 120


class StaggeredArms(gym.vector.VectorEnv):
    """N arms; arm i's episode ends (truncated) after i + 1 steps, paying 1 a step; next-step autoreset."""

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, n: int) -> None:
        self.num_envs = n
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, n)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, n)
        self.t = np.zeros(n, dtype=int)

    def reset(self, *, seed=None, options=None):
        self.t[:] = 0
        return self._obs(), {}

    def _obs(self):
        return np.stack([np.arange(self.num_envs), self.t], axis=1).astype(np.float32)

    def step(self, actions):
        ended = self.t >= np.arange(1, self.num_envs + 1)  # ended last step: this step resets them
        self.t = np.where(ended, 0, self.t + 1)
        rewards = np.where(ended, 0.0, 1.0)
        truncated = ~ended & (self.t == np.arange(1, self.num_envs + 1))
        return self._obs(), rewards, np.zeros(self.num_envs, bool), truncated, {}


def test_rollout_counts_each_arm_until_its_own_end_and_passes_on_only_live_arms():
    seen = []
    totals = T.rollout(StaggeredArms(3), lambda s: np.zeros((len(s), 1)), seed=0,
                       on_step=lambda s, a, r, s2, d: seen.append((s[:, 0].tolist(), r.tolist(), s2[:, 1].tolist())))
    assert totals.tolist() == [1.0, 2.0, 3.0]  # arm i pays for its i + 1 steps, none after its end
    assert [arms for arms, _, _ in seen] == [[0, 1, 2], [1, 2], [2]]  # an arm that ended is passed on no more
    assert seen[-1][2] == [3.0]  # the last transition's next state is the arm's own, not a reset's


def test_step_gives_every_network_the_observations_running_statistics():
    rng = np.random.default_rng(0)
    cfg = DDPG(warmup=64, batch_size=32, learn_every=1, learn_updates=1, actor_units=(8, 8), critic_units=(8, 8))
    agent = A.Agent(33, 4, cfg)
    seen = []
    for _ in range(80):
        s, s2 = rng.normal(3.0, 2.0, 33), rng.normal(3.0, 2.0, 33)
        s2[5] = 7.0  # a constant feature: its std is floored, not 0
        agent.step(s, rng.uniform(-1, 1, 4), 0.0, s2, False)
        seen.append(s2)
    seen = np.array(seen)
    std = np.maximum(seen.std(axis=0), A.OBS_STD_FLOOR)
    for net in (agent.actor, agent.actor_target, agent.critics, agent.critic_targets):
        np.testing.assert_allclose(net.obs_mean.numpy(), seen.mean(axis=0), rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(net.obs_std.numpy(), std, rtol=1e-5, atol=1e-6)
    assert agent.updates == 80 - 64 + 1 and agent.actor.obs_std[5].item() == pytest.approx(A.OBS_STD_FLOOR)


def test_require_solved_passes_a_solved_run_and_says_why_another_failed():
    solved = T.TrainResult(scores=[31.0] * 100, means=[31.0] * 100, solved_episode=100, wall_time=60.0)
    solved.require_solved()
    short = T.TrainResult(scores=[1.0, 3.0], means=[1.0, 2.0], wall_time=90.0, interrupted=True, checkpoint_episode=2)
    with pytest.raises(KeyboardInterrupt, match=r"stopped after 2 episodes \(1.5 minutes\).*mean 2.00.*episode 2's"):
        short.require_solved()
    spent = T.TrainResult(scores=[20.0] * 300, means=[20.0] * 300, wall_time=600.0)
    with pytest.raises(RuntimeError, match=r"budget ran out after 300 episodes .*mean 20.00, under the bar of 30"):
        spent.require_solved()


@pytest.mark.parametrize("lever", ["batched critics", "the actor's backward alone", "one foreach Polyak",
                                   "fused Adam", "all"])
def test_each_speed_lever_switched_off_computes_the_same_update(lever):
    """speed.py's levers change the update's cost, not its maths: off, ten updates land where they do on."""
    import speed

    cfg = A.DDPGConfig(seed=4, critic_grad_clip=0.05)
    on, off = (A.Agent(33, 4, cfg, relabel=L.relabel_goals) for _ in range(2))
    speed.without(off, lever)
    fill(on.memory, 1000, np.random.default_rng(0))
    for _ in range(10):
        batch = one_batch(on.memory, 128)
        on.update(batch)
        with speed.lever_context(lever):
            off.update(batch)
    if lever in ("batched critics", "all"):
        assert isinstance(off.critics, speed.LoopCritics)  # the lever is off: K separate critics ran
    for ours, theirs in ((on.actor, off.actor), (on.actor_target, off.actor_target)):
        torch.testing.assert_close(ours.state_dict(), theirs.state_dict(), rtol=0, atol=3 * cfg.lr_critic)
    critics = [c.state_dict() for c in on.critics.as_critics()]
    members = off.critics.members if isinstance(off.critics, speed.LoopCritics) else off.critics.as_critics()
    for ours, theirs in zip(critics, [m.state_dict() for m in members], strict=True):
        torch.testing.assert_close(ours, theirs, rtol=0, atol=3 * cfg.lr_critic)
    with pytest.raises(ValueError, match="lever must be one of"):
        speed.without(A.Agent(33, 4, cfg, relabel=L.relabel_goals), "flat buffers")
