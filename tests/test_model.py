"""Tests of model.py: shapes, ranges, initialisation, seeding, normaliser."""

from __future__ import annotations

import math

import pytest
import torch

import model
from model import FINAL_INIT, Actor, Critic


def test_actor_standardises_and_clips_its_input():
    """The actor acts on (s - mean) / std clipped to +-OBS_CLIP: its normaliser is part of the policy."""
    actor = Actor(33, 4, seed=0)
    gen = torch.Generator().manual_seed(0)
    mean, std = torch.randn(33, generator=gen), torch.rand(33, generator=gen) + 0.5
    s = 3 * torch.randn(64, 33, generator=gen)
    before = actor(s)
    actor.set_normaliser(mean, std)
    assert actor(s).shape == (64, 4) and actor(s[0]).shape == (4,)
    assert not torch.allclose(actor(s), before)
    z = ((s - mean) / std).clamp(-model.OBS_CLIP, model.OBS_CLIP)
    assert torch.allclose(actor(s), actor.from_standardised(z))
    far, edge = mean + 100 * std, mean + model.OBS_CLIP * std  # beyond the clip acts as at the clip
    assert torch.allclose(actor(far), actor(edge), atol=1e-6)


def test_critic_shapes():
    critic = Critic(33, 4, seed=0)
    assert critic(torch.randn(33), torch.randn(4)).shape == (1,)
    assert critic(torch.randn(8, 33), torch.randn(8, 4)).shape == (8, 1)
    assert critic.fc2.in_features == 256 + 4  # the action joins at the second layer


def test_default_sizes_are_the_configs():
    """model.py's default sizes and DDPGConfig's agree, so a bare Actor(33, 4, 0) loads the default's checkpoint."""
    import agent

    cfg = agent.DDPGConfig()
    actor, critic = Actor(33, 4, 0), Critic(33, 4, 0)
    assert (actor.fc1.out_features, actor.fc2.out_features) == cfg.actor_units
    assert (critic.fcs1.out_features, critic.fc2.out_features) == cfg.critic_units


@pytest.mark.parametrize("net", [Actor(33, 4, 3), Critic(33, 4, 3)])
def test_initialisation_bounds_use_fan_in(net):
    layers = [m for m in net.modules() if isinstance(m, torch.nn.Linear)]
    *hidden, last = layers
    for layer in hidden:
        bound = 1 / math.sqrt(layer.in_features)
        w = layer.weight.abs().max().item()
        assert w <= bound
        assert w > 0.9 * bound  # it fills the range: fan-in, not fan-out
    assert last.weight.abs().max() <= FINAL_INIT and last.bias.abs().max() <= FINAL_INIT
    # With fan-out the first layer of the actor (33 -> 256) would be bounded by 1/16.
    first = hidden[0]
    assert first.weight.abs().max() > 1 / math.sqrt(first.out_features)


def test_seeding_is_repeatable_and_leaves_global_rng_alone():
    state = torch.get_rng_state()
    a, b, c = Actor(33, 4, seed=1), Actor(33, 4, seed=1), Actor(33, 4, seed=2)
    Critic(33, 4, seed=5)
    assert torch.equal(torch.get_rng_state(), state)
    assert torch.equal(a.fc1.weight, b.fc1.weight)
    assert not torch.equal(a.fc1.weight, c.fc1.weight)


def test_normaliser_standardises_and_is_saved():
    actor = Actor(3, 2, seed=0)
    mean, std = torch.tensor([1.0, 2.0, 3.0]), torch.tensor([2.0, 2.0, 4.0])
    actor.set_normaliser(mean, std)
    x = torch.randn(5, 3)
    assert torch.allclose(actor.normalise(x), (x - mean) / std)
    fresh = Actor(3, 2, seed=9)
    fresh.load_state_dict(actor.state_dict())
    assert torch.equal(fresh(x), actor(x))


def test_bad_shapes_raise():
    actor, critic = Actor(33, 4, 0), Critic(33, 4, 0)
    with pytest.raises(ValueError, match="size 33"):
        actor(torch.randn(5, 32))
    with pytest.raises(ValueError, match=r"\(5, 4\)"):
        critic(torch.randn(5, 33), torch.randn(5, 3))


def test_critics_compute_each_members_q_and_save_each_members_weights():
    """Critics(seeds) is Critic(seed) for each seed, computed together; its checkpoint is theirs, key for key."""
    critics, members = model.Critics(33, 4, (1, 4)), [Critic(33, 4, 1), Critic(33, 4, 4)]
    mean, std = torch.randn(33), torch.rand(33) + 0.5
    for net in (critics, *members):
        net.set_normaliser(mean, std)
    s, a = 3 * torch.randn(16, 33), torch.rand(16, 4) * 2 - 1
    q = critics(s, a)
    assert q.shape == (2, 16, 1)
    for i, member in enumerate(members):
        torch.testing.assert_close(q[i], member(s, a))
        torch.testing.assert_close(critics.from_standardised(critics.normalise(s), a, first=1)[0], members[0](s, a))
    saved, theirs = critics.state_dict(), torch.nn.ModuleList(members).state_dict()
    assert saved.keys() == theirs.keys() and all(torch.equal(saved[k], theirs[k]) for k in theirs)
    fresh = model.Critics(33, 4, (7, 8))
    fresh.load_state_dict(saved)
    torch.testing.assert_close(fresh(s, a), q, rtol=0, atol=0)
    copies = fresh.as_critics()
    assert torch.equal(copies[1].fc2.weight, members[1].fc2.weight)
    with torch.no_grad():
        copies[1].fc3.bias.fill_(5.0)
    fresh.load_critic(1, copies[1])
    assert torch.equal(fresh.b3[1], torch.full((1, 1), 5.0)) and torch.equal(fresh.b3[0], critics.b3[0])


def test_critics_refuse_a_checkpoint_of_another_count_or_size_and_are_not_iterable():
    twin = model.Critics(33, 4, (0, 1)).state_dict()
    with pytest.raises(RuntimeError, match=r"expected the state_dicts of 1 critic\(s\), under keys 0\.\*"):
        model.Critics(33, 4, (0,)).load_state_dict(twin)
    with pytest.raises(RuntimeError, match=r"(?s)critic 0: .*size mismatch for fcs1.weight"):
        model.Critics(33, 4, (0, 1), fcs1_units=64).load_state_dict(twin)
    with pytest.raises(TypeError, match="not iterable"):
        list(model.Critics(33, 4, (0,)))
    with pytest.raises(ValueError, match=r"actions must have shape \(16, 4\)"):
        model.Critics(33, 4, (0,))(torch.zeros(16, 33), torch.zeros(16, 3))


def test_the_committed_critic_checkpoint_loads_into_twin_critics():
    """checkpoint_critic.pth was saved by TD3's two critics before they were stacked: its format still loads."""
    import os

    path = os.path.join(os.path.dirname(os.path.dirname(__file__)), "checkpoint_critic.pth")
    state = torch.load(path, weights_only=True)
    critics = model.Critics(33, 4, (0, 0))
    critics.load_state_dict(state)
    saved = critics.state_dict()
    assert saved.keys() == state.keys() and all(torch.equal(saved[k], state[k]) for k in state)
