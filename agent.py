"""DDPG agent (Lillicrap et al. 2015, arXiv:1509.02971) for one arm or N arms.

Works with any Gymnasium env with a Box observation (S,) and a Box action (A,)
in [-1, 1], or any Gymnasium vector env of such envs. The default config
relabels goals, which needs the env's relabel function
(``relabel.goal_relabeller(env)`` for this project's arm): without one,
``Agent`` raises an error that says what to pass, and a config with
``relabel_share=0`` (e.g. the ``ddpg`` preset) runs on any such env. Pieces:

- :class:`DDPGConfig`: every hyperparameter, printable as a Markdown table.
- :class:`ReplayBuffer`: a preallocated numpy ring buffer; it can hand a share of each
  batch to a goal-relabelling function (``DDPGConfig.relabel_share``).
- :class:`OUNoise`: Ornstein-Uhlenbeck exploration noise, one process per arm.
- :class:`Agent`: act, store and learn, save and load.

The loops that drive it (``train``, ``evaluate``) are in ``training.py``; plots, videos and the results file
in ``results.py``.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import math
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import torch
from gymnasium.wrappers.utils import RunningMeanStd
from torch.profiler import record_function

from model import Actor, Critics

OBS_STD_FLOOR = 1e-2
"""Observations are standardised by their running std, but by no less than this."""


@dataclass
class DDPGConfig:
    """Every hyperparameter of the agent and of its training loop."""

    buffer_size: int = 100_000
    """Replay buffer capacity, in transitions."""
    batch_size: int = 128
    """Transitions per gradient update."""
    gamma: float = 0.99
    """Discount factor."""
    tau: float = 1e-3
    """Soft-update rate of the target networks: target <- tau * local + (1 - tau) * target."""
    lr_actor: float = 1e-4
    """Adam learning rate of the actor."""
    lr_critic: float = 1e-4
    """Adam learning rate of the critic."""
    weight_decay: float = 0.0
    """L2 weight decay of the critic."""
    learn_every: int = 10
    """Env steps between learning phases."""
    learn_updates: int = 15
    """Gradient updates in each learning phase."""
    warmup: int = 1_000
    """Transitions stored before the first update."""
    ou_mu: float = 0.0
    """Mean the OU noise reverts to."""
    ou_theta: float = 0.15
    """Rate at which the OU noise reverts to its mean, per step."""
    ou_sigma: float = 0.1
    """Scale of the OU noise's Gaussian increments, per step, in the first episode."""
    ou_sigma_decay: float = 0.98
    """Factor applied to the OU sigma after each episode (1: constant noise)."""
    ou_sigma_min: float = 0.02
    """Floor of the decayed OU sigma."""
    critic_grad_clip: float = 1.0
    """Largest L2 norm of the critic's gradient (0 disables clipping)."""
    normalize_obs: bool = True
    """Standardise observations with a running mean and std of those seen."""
    relabel_share: float = 0.8
    """Share of each batch given fresh goals by ``relabel`` (0: none, the paper's DDPG)."""
    relabel_achieved: float = 0.5
    """Share of relabelled goals put near the hand, HER's achieved goals (0: all as at reset)."""
    twin_critics: bool = True
    """TD3's clipped double Q: two critics; the target takes the smaller target value."""
    target_noise: float = 0.0
    """TD3's target policy smoothing: std of Gaussian noise on the target action (0: none)."""
    target_noise_clip: float = 0.5
    """Bound on each target-action noise draw (TD3's c)."""
    policy_delay: int = 1
    """Critic updates per actor and target update (TD3: 2; DDPG: 1)."""
    actor_units: tuple[int, int] = (256, 128)
    """Hidden layer sizes of the actor."""
    critic_units: tuple[int, int] = (256, 128)
    """Hidden layer sizes of the critic."""
    seed: int = 0
    """Seed of the networks, the noise, the replay sampling and the env."""

    def __post_init__(self) -> None:
        positive_ints = ("buffer_size", "batch_size", "learn_every", "learn_updates", "policy_delay")
        for name in positive_ints:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {self.gamma!r}")
        if not 0.0 <= self.tau <= 1.0:
            raise ValueError(f"tau must be in [0, 1], got {self.tau!r}")
        for name in ("lr_actor", "lr_critic"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not 0.0 < self.ou_sigma_decay <= 1.0:
            raise ValueError(f"ou_sigma_decay must be in (0, 1], got {self.ou_sigma_decay!r}")
        for name in ("weight_decay", "ou_theta", "ou_sigma", "ou_sigma_min", "critic_grad_clip", "warmup",
                     "target_noise", "target_noise_clip"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        for name in ("relabel_share", "relabel_achieved"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {getattr(self, name)!r}")
        if self.batch_size > self.buffer_size:
            raise ValueError(f"batch_size ({self.batch_size}) must not exceed buffer_size "
                             f"({self.buffer_size})")

    @classmethod
    def for_arms(cls, num_arms: int, preset: str = "default", **overrides: Any) -> DDPGConfig:
        """A named preset (see :data:`PRESETS`), adapted to ``num_arms`` arms, with ``overrides``.

        N arms bring N transitions a step, so for more than one arm (the
        course's version 2 has 20) the buffer holds 1e6 transitions, 50
        episodes of 20 arms; what else each preset changes for many arms is in
        :data:`MANY_ARMS` (the default: TD3's other two tricks).

        Args:
            num_arms: Arms acting at once (1 for a single env).
            preset: A key of :data:`PRESETS`.
            **overrides: Fields set last, e.g. ``seed=3``.
        """
        if preset not in PRESETS:
            raise ValueError(f"unknown preset {preset!r}; expected one of {sorted(PRESETS)}")
        fields: dict[str, Any] = dict(PRESETS[preset])
        if num_arms > 1:
            fields.update(MANY_ARMS[preset])
        fields.update(overrides)
        return cls(**fields)

    @classmethod
    def report(cls, **overrides: Any) -> DDPGConfig:
        """The original report's settings (the ``"report"`` preset), for one arm."""
        return cls.for_arms(1, "report", **overrides)

    def to_markdown(self) -> str:
        """The config as a Markdown table: parameter, value, meaning."""
        rows = ["| parameter | value | meaning |", "|---|---|---|"]
        for f in dataclasses.fields(self):
            rows.append(f"| `{f.name}` | {getattr(self, f.name)!r} | {_FIELD_DOCS[f.name]} |")
        return "\n".join(rows)


MANY_ARMS_TD3: dict[str, Any] = dict(twin_critics=True, target_noise=0.2, policy_delay=2)
"""TD3's three tricks at its paper's values (noise clip 0.5 is the field's default): on in the default for many arms.

One arm's default has the first alone, twin critics (Report.md compares them).
"""
_ADDITIONS_OFF: dict[str, Any] = dict(relabel_share=0.0, relabel_achieved=0.0, twin_critics=False,
                                      target_noise=0.0, policy_delay=1)
PRESETS: dict[str, dict[str, Any]] = {
    "default": {},
    "ddpg": dict(_ADDITIONS_OFF),
    "report": dict(_ADDITIONS_OFF, learn_every=5, learn_updates=20, ou_sigma=0.1, ou_sigma_decay=1.0,
                   ou_sigma_min=0.0, batch_size=128, buffer_size=100_000, gamma=0.99, tau=1e-3,
                   lr_actor=1e-4, lr_critic=1e-4, normalize_obs=False, warmup=0, critic_grad_clip=1.0),
}
"""Named configs, as fields that differ from the defaults:

- ``"default"``: the defaults, which the notebook trains: DDPG with goal
  relabelling on 80% of each batch, half of those goals near the hand, and
  TD3's twin critics, learning 15 times on batches of 128 every 10 steps; for
  many arms, TD3's other two tricks too (:data:`MANY_ARMS`).
- ``"ddpg"``: the defaults with every addition to the paper's DDPG switched off
  (goal relabelling and TD3's tricks).
- ``"report"``: the original report's DDPG: 20 updates every 5 steps, constant
  OU sigma 0.1, batch 128, buffer 1e5, gamma 0.99, tau 1e-3, learning rates
  1e-4, critic gradient clipping at 1, raw observations, learning from the
  first full batch. Where its text and table disagree, the text is taken
  (every 5 steps, not 4; sigma 0.1, not the table's 0.01).
"""
MANY_ARMS: dict[str, dict[str, Any]] = {
    "default": dict(buffer_size=1_000_000, **MANY_ARMS_TD3),
    "ddpg": dict(buffer_size=1_000_000),  # every addition stays off
    "report": {},  # the report's settings as written, whatever the arms
}
"""Each preset's fields changed for more than one arm (see :meth:`DDPGConfig.for_arms`)."""


def _field_docs() -> dict[str, str]:
    """Each DDPGConfig field's one-line docstring, read from this module's source."""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(DDPGConfig))
    body = tree.body[0].body
    docs = {}
    for node, nxt in zip(body, body[1:], strict=False):
        if isinstance(node, ast.AnnAssign) and isinstance(nxt, ast.Expr):
            docs[node.target.id] = nxt.value.value
    return docs


_FIELD_DOCS = _field_docs()


def default_device() -> torch.device:
    """CUDA when available, else the CPU: chosen once by the caller and passed in."""
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def make_adam(params: list[torch.Tensor], lr: float, weight_decay: float = 0.0) -> torch.optim.Adam:
    """``torch.optim.Adam`` on ``params``, with its fused kernel where the device has one (CPU, CUDA)."""
    fused = params[0].device.type in ("cpu", "cuda")
    return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay, fused=fused)


Relabel = Callable[[np.ndarray, np.ndarray, np.random.Generator, float], np.ndarray]
"""``relabel(states, next_states, rng, achieved_share) -> rewards``: new goals written in place, their rewards
returned; ``achieved_share`` of them near what the step achieved (HER's achieved goals), the rest drawn afresh.
For this project's arm: ``relabel.goal_relabeller(env)``."""


class Batch(NamedTuple):
    """Transitions as float32 tensors: (B, ·) for one batch, (K, B, ·) for a learning phase of K batches."""

    states: torch.Tensor
    """(…, S)"""
    actions: torch.Tensor
    """(…, A)"""
    rewards: torch.Tensor
    """(…, 1)"""
    next_states: torch.Tensor
    """(…, S): the states to bootstrap from."""
    terminals: torch.Tensor
    """(…, 1): 1 where the episode really ended there, else 0."""


class ReplayBuffer:
    """A preallocated ring buffer of transitions, sampled uniformly.

    Args:
        state_size: Observation size S.
        action_size: Action size A.
        capacity: Most transitions kept; the oldest are overwritten.
        seed: Seed of the sampling generator.
        device: Where sampled tensors are put.
    """

    def __init__(self, state_size: int, action_size: int, capacity: int, seed: int,
                 device: torch.device | str = "cpu") -> None:
        self.capacity = capacity
        self.device = torch.device(device)
        # One row per transition: [state, action, reward, next_state, terminal], in Batch's order.
        # One table, so that a sample is one gather and one copy, not five.
        widths = {"states": state_size, "actions": action_size, "rewards": 1, "next_states": state_size,
                  "terminals": 1}
        self._table = np.zeros((capacity, sum(widths.values())), dtype=np.float32)
        self._columns: list[slice] = []
        start = 0
        for name, width in widths.items():
            self._columns.append(slice(start, start + width))
            setattr(self, name, self._table[:, start:start + width])  # a view, e.g. self.states (capacity, S)
            start += width
        self.rng = np.random.default_rng(seed)
        self.pos = 0  # where the next transition goes
        self.size = 0  # transitions stored

    def __len__(self) -> int:
        return self.size

    def add(self, states: np.ndarray, actions: np.ndarray, rewards: np.ndarray | float,
            next_states: np.ndarray, terminals: np.ndarray | bool) -> None:
        """Store one transition, or one from each of N arms.

        Args:
            states: (S,) or (N, S).
            actions: (A,) or (N, A).
            rewards: scalar or (N,).
            next_states: (S,) or (N, S): the state to bootstrap from.
            terminals: scalar or (N,): True only where the episode really ended
                (never for a time-limit truncation).
        """
        states = np.atleast_2d(states)
        n = len(states)
        idx = (self.pos + np.arange(n)) % self.capacity  # wraps around
        self.states[idx] = states
        self.actions[idx] = np.reshape(actions, (n, -1))
        self.rewards[idx, 0] = rewards
        self.next_states[idx] = np.reshape(next_states, (n, -1))
        self.terminals[idx, 0] = terminals
        self.pos = int((self.pos + n) % self.capacity)
        self.size = min(self.size + n, self.capacity)

    def sample_batches(self, n_batches: int, batch_size: int, relabel: Relabel | None = None,
                       share: float = 0.0, achieved: float = 0.0) -> Batch:
        """Draw ``n_batches`` batches of ``batch_size`` transitions with replacement, in one go.

        One gather, one relabelling call and one copy to the device serve a
        whole learning phase: numpy's fixed cost per call (microseconds) is
        paid once, not once per update.

        Args:
            n_batches: Batches K to draw.
            batch_size: Transitions B per batch.
            relabel: Called once as ``relabel(states, next_states, rng, achieved)``
                (:data:`Relabel`) on the first ``round(share * batch_size)`` rows of
                every batch (copies, not the stored rows), with this buffer's
                generator: it rewrites their goals in place and returns their new rewards.
            share: Share of each batch passed to ``relabel``.
            achieved: Share of those goals put near the hand (``relabel``'s fourth argument).

        Returns:
            A :class:`Batch` of (K, B, ·) tensors on the buffer's device.
        """
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        if not 0.0 <= share <= 1.0:
            raise ValueError(f"share must be in [0, 1], got {share!r}")
        idx = self.rng.integers(0, self.size, size=n_batches * batch_size)
        # (K, B, 2S + A + 2), a copy: relabelling leaves the buffer as it was.
        rows = self._table[idx].reshape(n_batches, batch_size, -1)
        k = round(share * batch_size) if relabel is not None else 0
        if k > 0:
            head = rows[:, :k].reshape(n_batches * k, -1)  # each batch's first k rows
            states, rewards, next_states = (head[:, self._columns[i]] for i in (0, 2, 3))  # views of head
            rewards[:, 0] = relabel(states, next_states, self.rng, achieved)
            rows[:, :k] = head.reshape(n_batches, k, -1)
        table = torch.from_numpy(rows).to(self.device)
        return Batch(*(table[..., c] for c in self._columns))  # views, no further copies


class OUNoise:
    """Ornstein-Uhlenbeck noise, one independent process per arm.

    Each step, ``x += theta * (mu - x) + sigma * N(0, 1)``: Gaussian increments
    (the course template drew them from U(0, 1), which pushes every action up).

    Args:
        shape: (A,) for one arm or (N, A) for N arms.
        seed: Seed of the noise generator.
        mu: Mean the process reverts to.
        theta: Reversion rate per step.
        sigma: Scale of the increments.
    """

    def __init__(self, shape: tuple[int, ...], seed: int, mu: float = 0.0, theta: float = 0.15,
                 sigma: float = 0.2) -> None:
        self.mu, self.theta, self.sigma = mu, theta, sigma
        self.rng = np.random.default_rng(seed)
        self.state = np.full(shape, mu, dtype=np.float64)

    def reset(self) -> None:
        """Restart every process at its mean (call at the start of each episode)."""
        self.state[...] = self.mu

    def sample(self) -> np.ndarray:
        """Advance every process one step and return its value, of ``shape``."""
        x = self.state
        x += self.theta * (self.mu - x) + self.sigma * self.rng.standard_normal(x.shape)
        return x.copy()


class Agent:
    """DDPG: a deterministic actor, a Q critic (two with TD3's twin critics), their targets, a buffer and OU noise.

    Args:
        state_size: Observation size S.
        action_size: Action size A (actions in [-1, 1]).
        config: Hyperparameters.
        device: Where the networks live; pick it once, e.g. with :func:`default_device`.
        num_arms: Arms acting at once (1 for a single env, N for a vector env):
            sets the shape of the OU noise.
        relabel: Gives sampled transitions fresh goals (:data:`Relabel`), on
            ``config.relabel_share`` of each batch, ``config.relabel_achieved``
            of those near the hand: ``relabel.goal_relabeller(env)`` for
            this project's arm. Needed when that share is above 0; for another
            env, give its own or set ``relabel_share=0`` (the ``ddpg`` preset).
    """

    def __init__(self, state_size: int, action_size: int, config: DDPGConfig | None = None,
                 device: torch.device | str = "cpu", num_arms: int = 1, relabel: Relabel | None = None) -> None:
        self.config = cfg = config or DDPGConfig()
        if cfg.relabel_share > 0 and relabel is None:
            raise ValueError(f"relabel_share is {cfg.relabel_share} but no relabel function was given: pass "
                             "Agent(..., relabel=relabel.goal_relabeller(env)) for this project's arm, your "
                             "env's own relabel function for another, or a config with relabel_share=0 (e.g. "
                             "DDPGConfig.for_arms(1, 'ddpg'))")
        self.relabel = relabel if cfg.relabel_share > 0 else None  # relabel(states, next_states, rng, achieved)
        self.state_size, self.action_size = state_size, action_size
        self.device = torch.device(device)
        self.num_arms = num_arms
        seed = cfg.seed

        # A target starts as a copy of its network: the same class and seed. TD3's twin critics are one
        # Critics module, the two Q functions computed together (model.Critics).
        critic_seeds = (seed + 1, seed + 4) if cfg.twin_critics else (seed + 1,)
        self.actor, self.actor_target = (Actor(state_size, action_size, seed, *cfg.actor_units).to(self.device)
                                         for _ in range(2))
        self.critics, self.critic_targets = (Critics(state_size, action_size, critic_seeds, *cfg.critic_units)
                                             .to(self.device) for _ in range(2))
        for target in (self.actor_target, self.critic_targets):
            target.requires_grad_(False)  # targets move only by the soft update
        self._actor_params = list(self.actor.parameters())
        self.pair_targets()
        self.actor_optimizer = make_adam(self._actor_params, lr=cfg.lr_actor)
        # One optimiser over both critics, their losses summed (as SB3's TD3), their gradients clipped together.
        self.critic_optimizer = make_adam(list(self.critics.parameters()), lr=cfg.lr_critic,
                                          weight_decay=cfg.weight_decay)
        self._target_gen = torch.Generator(self.device).manual_seed(seed + 5)  # target policy smoothing
        self.memory = ReplayBuffer(state_size, action_size, cfg.buffer_size, seed + 2, self.device)
        self.noise = OUNoise((num_arms, action_size) if num_arms > 1 else (action_size,), seed + 3,
                             cfg.ou_mu, cfg.ou_theta, cfg.ou_sigma)
        # Gymnasium's running statistics (Chan et al.'s parallel algorithm), counted from zero: its
        # default prior of 1e-4 observations at mean 0 would shift the first statistics a little.
        self.obs_stats = RunningMeanStd(epsilon=0.0, shape=(state_size,))
        self.label_parts = False
        """Label the update's parts for torch.profiler (``record_function``); off, they cost nothing."""
        self.t_step = 0  # env steps seen by step()
        self.episodes = 0  # episodes started with reset()
        self.updates = 0  # gradient updates done

    def pair_targets(self) -> None:
        """Pair every weight with its target's, for Polyak averaging in one foreach call (again after a swap)."""
        self._polyak = (list(self.actor_target.parameters()) + list(self.critic_targets.parameters()),
                        list(self.actor.parameters()) + list(self.critics.parameters()))

    # --- acting -------------------------------------------------------------------

    def act(self, states: np.ndarray, add_noise: bool = True) -> np.ndarray:
        """The actor's actions for ``states`` (S,) or (N, S), plus OU noise, clipped to [-1, 1].

        Returns:
            Actions (A,) or (N, A), float32.
        """
        with torch.no_grad():
            x = torch.as_tensor(states, dtype=torch.float32, device=self.device)
            actions = self.actor(x).cpu().numpy()
        if add_noise:
            actions = actions + self.noise.sample().reshape(actions.shape)
        return np.clip(actions, -1.0, 1.0).astype(np.float32)

    def reset(self) -> None:
        """Start of an episode: restart (and decay) the noise."""
        cfg = self.config
        if self.episodes > 0:
            self.noise.sigma = max(cfg.ou_sigma_min, self.noise.sigma * cfg.ou_sigma_decay)
        self.episodes += 1
        self.noise.reset()

    # --- learning -----------------------------------------------------------------
    def step(self, states: np.ndarray, actions: np.ndarray, rewards: np.ndarray | float,
             next_states: np.ndarray, terminals: np.ndarray | bool) -> None:
        """Store the transition(s) of one env step and learn on the schedule.

        Args:
            states: (S,) or (N, S).
            actions: (A,) or (N, A).
            rewards: scalar or (N,).
            next_states: (S,) or (N, S).
            terminals: scalar or (N,). Pass ``terminated``, not ``truncated``: an
                episode cut by the time limit did not end in a terminal state, so
                its last transition must still bootstrap from the next state (the
                course template multiplied by (1 - done) at the time limit and
                taught the critic that the world ends every 1000 steps).
        """
        self.memory.add(states, actions, rewards, next_states, terminals)
        cfg = self.config
        if cfg.normalize_obs:
            self.obs_stats.update(np.atleast_2d(next_states))
        self.t_step += 1
        if self.t_step % cfg.learn_every == 0 and len(self.memory) >= max(cfg.batch_size, cfg.warmup):
            if cfg.normalize_obs:
                self._sync_normaliser()
            # The phase's batches are all drawn before its first update: no transition arrives and no
            # statistic changes in between, so they are what draws before each update would be (and,
            # without relabelling, exactly those draws).
            phase = self.memory.sample_batches(cfg.learn_updates, cfg.batch_size, self.relabel,
                                               cfg.relabel_share, cfg.relabel_achieved)
            for batch in zip(*phase, strict=True):  # (K, B, ·) -> K batches of (B, ·)
                self.update(Batch(*batch))

    def _sync_normaliser(self) -> None:
        mean = torch.as_tensor(self.obs_stats.mean, dtype=torch.float32, device=self.device)
        std = np.maximum(np.sqrt(self.obs_stats.var), OBS_STD_FLOOR)  # constant features stay finite
        std = torch.as_tensor(std, dtype=torch.float32, device=self.device)
        for net in self._all_networks():
            net.set_normaliser(mean, std)

    def _all_networks(self) -> list[torch.nn.Module]:
        return [self.actor, self.actor_target, self.critics, self.critic_targets]

    def _part(self, name: str) -> contextlib.AbstractContextManager:
        return record_function(name) if self.label_parts else contextlib.nullcontext()

    def update(self, batch: Batch) -> tuple[torch.Tensor, torch.Tensor]:
        """One gradient update of the critic(s), then (every ``policy_delay``-th) the actor and the targets.

        With the TD3 fields off (``twin_critics`` False, ``target_noise`` 0,
        ``policy_delay`` 1) this is DDPG's update; TD3 is DDPG with the three on.

        Args:
            batch: A :class:`Batch` of (B, ·) tensors, as the buffer stores them.

        Returns:
            The critic's and the actor's loss, 0-dim tensors (not Python floats:
            fetching a float would wait for the device on every update). On an
            update that skips the actor (``policy_delay``), the actor's loss is NaN.
        """
        states, actions, rewards, next_states, terminals = batch
        cfg = self.config
        # Every network holds the same observation statistics, so a batch is standardised once for all.
        z, z_next = self.actor.normalise(states), self.actor.normalise(next_states)

        # The TD target y = r + gamma (1 - d) min_i Q'_i(s', mu'(s')): no bootstrap after a terminal
        # state; with twin critics the smaller estimate curbs overestimation (TD3). (self._part names
        # the update's parts for a profile: see label_parts.)
        with torch.no_grad(), self._part("target"):
            a_next = self.actor_target.from_standardised(z_next)
            if cfg.target_noise > 0:  # TD3's smoothing: a target action's neighbours should be worth as much
                noise = torch.randn(a_next.shape, generator=self._target_gen, device=a_next.device)
                noise = (noise * cfg.target_noise).clamp(-cfg.target_noise_clip, cfg.target_noise_clip)
                a_next = (a_next + noise).clamp(-1.0, 1.0)
            q_next = self.critic_targets.from_standardised(z_next, a_next).amin(dim=0)  # (B, 1)
            target = rewards + cfg.gamma * (1.0 - terminals) * q_next

        # The critics: regress each Q_i(s, a) on y; their losses summed, their gradients clipped together.
        with self._part("critics"):
            q = self.critics.from_standardised(z, actions)  # (K, B, 1)
            critic_loss = (q - target).pow(2).mean(dim=(1, 2)).sum()
            self.critic_optimizer.zero_grad(set_to_none=True)
            critic_loss.backward()
            if cfg.critic_grad_clip > 0:
                torch.nn.utils.clip_grad_norm_(self.critics.parameters(), cfg.critic_grad_clip)
            self.critic_optimizer.step()
        self.updates += 1
        if self.updates % cfg.policy_delay:
            return critic_loss.detach(), torch.tensor(math.nan)

        # The actor: ascend the first critic's Q(s, mu(s)). Only the actor's gradients are asked for, so
        # the backward pass skips the critic's weight gradients (its next step would clear them anyway).
        with self._part("actor"):
            actor_loss = -self.critics.from_standardised(z, self.actor.from_standardised(z), first=1).mean()
            self.actor_optimizer.zero_grad(set_to_none=True)
            actor_loss.backward(inputs=self._actor_params)
            self.actor_optimizer.step()

        # Polyak averaging: target <- tau * local + (1 - tau) * target, every weight in one call.
        with torch.no_grad(), self._part("polyak"):
            torch._foreach_lerp_(*self._polyak, cfg.tau)
        return critic_loss.detach(), actor_loss.detach()

    # --- saving -------------------------------------------------------------------
    def save(self, actor_path: str | os.PathLike, critic_path: str | os.PathLike) -> None:
        """Write the actor's ``state_dict`` and every critic's, atomically (normalisers included).

        The critic file holds each critic's own ``state_dict`` (keys
        ``0.fcs1.weight``, ..., ``1.fcs1.weight``, ...: one critic, or TD3's
        two; see :class:`model.Critics`), as SB3's ``ContinuousCritic`` holds its ``n_critics``.
        """
        atomic_torch_save(self.actor.state_dict(), actor_path)
        atomic_torch_save(self.critics.state_dict(), critic_path)

    def load(self, actor_path: str | os.PathLike, critic_path: str | os.PathLike | None = None) -> None:
        """Load weights saved by :meth:`save` into the networks and their targets.

        Raises:
            FileNotFoundError: a file is missing.
            ValueError: a file is not a checkpoint of these networks.
        """
        load_weights(self.actor, actor_path)
        self.actor_target.load_state_dict(self.actor.state_dict())
        if critic_path is not None:
            load_weights(self.critics, critic_path, f"{len(self.critics)} Critic(s)")
            self.critic_targets.load_state_dict(self.critics.state_dict())
        # step() standardises with the actor's statistics for all the networks.
        for net in self._all_networks():
            if net is not self.actor:
                net.set_normaliser(self.actor.obs_mean, self.actor.obs_std)


def atomic_write(path: str | os.PathLike, write: Callable[[Any], None]) -> None:
    """Call ``write(f)`` on a temporary binary file beside ``path``, then rename it over ``path``.

    A crash or an error mid-write leaves the old file intact and no temporary behind.
    """
    path = os.fspath(path)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)), suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; the result is an ordinary file
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def atomic_torch_save(obj: Any, path: str | os.PathLike) -> None:
    """``torch.save`` to a temporary file beside ``path``, then rename it over ``path``."""
    atomic_write(path, lambda f: torch.save(obj, f))


def load_weights(net: torch.nn.Module, path: str | os.PathLike, name: str | None = None) -> None:
    """Load a ``state_dict`` from ``path`` into ``net`` (``weights_only=True``), with clear errors.

    Args:
        net: The module to load into.
        path: The checkpoint file.
        name: What ``net`` is, for the errors (default: its class's name).
    """
    name = name or type(net).__name__
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"checkpoint {path!r} does not exist")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:
        raise ValueError(f"{path!r} is not a PyTorch checkpoint of weights: {err}") from err
    if not isinstance(state, dict):
        raise ValueError(f"{path!r} is not a checkpoint of {name}: it holds a {type(state).__name__}, not a state_dict")
    try:  # strict: net's keys, no others, each of net's shape; tried on a copy, so that a misfit changes nothing
        copy.deepcopy(net).load_state_dict(state, strict=True)
    except RuntimeError as err:
        raise ValueError(f"{path!r} does not fit {name}: {err}") from err
    net.load_state_dict(state)
