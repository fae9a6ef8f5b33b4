"""The loops that drive a DDPG :class:`agent.Agent`: train it to the course's bar, and score a policy.

- :func:`train`: episodes until the mean score over 100 consecutive episodes reaches 30, with checkpoints.
- :func:`evaluate`: a policy's scores over fresh episodes, greedily (no noise) for an actor or agent.
- :func:`rollout`: one episode of a single env or a vector env, the step both build on.
- :func:`solved_at` and :func:`trailing_means`: the bar, on a list of scores.

Works with any Gymnasium env or vector env of Box spaces with actions in [-1, 1].
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from tqdm import tqdm  # the text bar: its record survives in a saved notebook

from agent import Agent
from model import Actor

SOLVED_SCORE = 30.0
"""The course's bar: a mean score of 30 ..."""
SOLVED_WINDOW = 100
"""... over 100 consecutive episodes."""


@dataclass
class TrainResult:
    """What :func:`train` returns."""

    scores: list[float] = field(default_factory=list)
    """Score of each episode (the mean over the arms for a vector env)."""
    means: list[float] = field(default_factory=list)
    """Mean of the last (up to) 100 scores, after each episode."""
    times: list[float] = field(default_factory=list)
    """Seconds of training at the end of each episode."""
    solved_episode: int | None = None
    """First episode whose trailing 100-episode mean is at least 30, or None."""
    selection: list[tuple[int, float]] = field(default_factory=list)
    """(episode, greedy score on the selection episodes), each time it was measured."""
    checkpoint_episode: int | None = None
    """The episode whose weights the checkpoint files hold, or None."""
    wall_time: float = 0.0
    """Seconds of training, from the first reset to the last episode's end."""
    solved_time: float | None = None
    """Seconds of training when it was solved, or None."""
    interrupted: bool = False
    """True if Ctrl-C (or a SIGTERM turned into it) stopped the training."""

    def require_solved(self) -> None:
        """Return if the run reached the bar; else raise an error that says why it did not.

        The notebook calls it right after training, so that a run that did not solve fails there, in the
        cell that trained (the tests run the notebook, and a cell after a timeout only counts as expected to fail).

        Raises:
            KeyboardInterrupt: training was stopped early (Ctrl-C, or a test's cell timeout); the checkpoint
                files hold the weights chosen so far.
            RuntimeError: the episode budget ran out before the trailing mean reached the bar.
        """
        if self.solved_episode is not None:
            return
        run = f"after {len(self.scores)} episodes ({self.wall_time / 60:.1f} minutes)"
        best = f"best trailing {SOLVED_WINDOW}-episode mean {max(self.means):.2f}" if self.means else "no episode ended"
        if self.interrupted:
            raise KeyboardInterrupt(f"training was stopped {run}, before it solved ({best}); the checkpoint files "
                                    f"hold episode {self.checkpoint_episode}'s weights")
        raise RuntimeError(f"not solved: the budget ran out {run} with the {best}, under the bar of "
                           f"{SOLVED_SCORE:g}")

    def to_entry(self) -> dict[str, Any]:
        """The training's figures as plain JSON values, for a results-file entry (rounded as stored)."""
        return {
            "episodes_run": len(self.scores), "solved_episode": self.solved_episode,
            "solved_minutes": round(self.solved_time / 60, 2) if self.solved_time is not None else None,
            "wall_minutes": round(self.wall_time / 60, 2),
            "best_mean100": round(max(self.means), 2) if self.means else None,
            "scores": [round(s, 2) for s in self.scores], "minutes": [round(t / 60, 3) for t in self.times],
            "checkpoint_episode": self.checkpoint_episode,
            "selection": [[e, round(g, 2)] for e, g in self.selection], "stopped": self.interrupted,
        }


def trailing_means(scores: list[float] | np.ndarray, window: int = SOLVED_WINDOW) -> np.ndarray:
    """The mean of the last ``window`` scores after each episode (of fewer, before the ``window``-th): (episodes,)."""
    s = np.asarray(scores, dtype=np.float64)
    totals = np.concatenate([[0.0], np.cumsum(s)])
    ends = np.arange(1, len(s) + 1)
    starts = np.maximum(ends - window, 0)
    return (totals[ends] - totals[starts]) / (ends - starts)


def solved_at(scores: list[float] | np.ndarray, bar: float = SOLVED_SCORE,
              window: int = SOLVED_WINDOW) -> int | None:
    """The first episode N (1-based) whose trailing ``window``-episode mean is at least ``bar``.

    Episodes before the ``window``-th cannot solve: their window is not full.
    """
    full = trailing_means(scores, window)[window - 1:]  # full[j] ends at episode j + window
    hits = np.flatnonzero(full >= bar - 1e-9)
    return int(hits[0] + window) if len(hits) else None


def _num_arms(env: gym.Env | gym.vector.VectorEnv) -> int | None:
    """N for a vector env, None for a single env."""
    return int(env.num_envs) if isinstance(env.unwrapped, gym.vector.VectorEnv) else None


def rollout(env: gym.Env | gym.vector.VectorEnv, policy: Callable[[np.ndarray], np.ndarray],
            seed: int | None = None,
            on_step: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], None]
            | None = None) -> np.ndarray:
    """Run one episode; return each arm's summed reward, (N,) (N = 1 for a single env).

    For a vector env the episode lasts until every arm has finished once; an
    arm's transitions after its own end (an autoreset) are neither counted nor
    passed on.

    Args:
        env: A Gymnasium env or vector env.
        policy: Maps observations (S,) or (N, S) to actions (A,) or (N, A).
        seed: Reset seed (None continues the env's generator).
        on_step: Called as ``on_step(states, actions, rewards, next_states, terminals)``
            with the arms still in their episode, e.g. ``agent.step``.
    """
    n = _num_arms(env)
    obs, _ = env.reset(seed=seed)
    if n is None:
        total, done = 0.0, False
        while not done:
            action = policy(obs)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            if on_step is not None:
                on_step(obs, action, reward, next_obs, terminated)
            total += reward
            obs, done = next_obs, terminated or truncated
        return np.array([total])
    totals, live = np.zeros(n), np.ones(n, dtype=bool)
    while live.any():
        actions = policy(obs)
        next_obs, rewards, terminated, truncated, info = env.step(actions)
        ended = terminated | truncated
        final = next_obs
        if "final_obs" in info:  # same-step autoreset: the true last observations are here
            final = next_obs.copy()
            for i in np.flatnonzero(info.get("_final_obs", ended)):
                final[i] = info["final_obs"][i]
        if on_step is not None:
            if live.all():
                on_step(obs, actions, rewards, final, terminated)
            else:
                on_step(obs[live], actions[live], rewards[live], final[live], terminated[live])
        totals[live] += rewards[live]
        live &= ~ended
        obs = next_obs
    return totals


def train(env: gym.Env | gym.vector.VectorEnv, agent: Agent, n_episodes: int = 300,
          seed: int | None = None, checkpoint_dir: str | os.PathLike | None = ".",
          stop_when_solved: bool = True, progress: bool = True,
          select_env: gym.Env | gym.vector.VectorEnv | None = None, select_every: int = 10,
          select_seed: int = 20_000) -> TrainResult:
    """Train ``agent`` on ``env`` until solved or ``n_episodes`` have run.

    Solved means a mean score of at least 30 over the last 100 episodes. The
    weights go to ``checkpoint_actor.pth`` and ``checkpoint_critic.pth`` in
    ``checkpoint_dir``, chosen in one of two ways:

    - with ``select_env``: every ``select_every`` episodes, at the solving
      episode and at the last, the greedy policy (no noise) plays one round of
      ``select_env`` (N episodes for N arms, seeds ``select_seed`` + i), and the
      checkpoint keeps the weights that scored best there. DDPG's policy can
      dip while its noisy training scores still hold the trailing mean up, so
      this picks the policy a user would want, as SB3's ``EvalCallback`` does;
    - without: the weights at each new best trailing mean (of at least 10
      episodes), which at the solving episode are the solving weights.

    Ctrl-C stops training cleanly: the result so far is returned with
    ``interrupted=True`` and the saved files are intact.

    Args:
        env: A single env or a vector env (an episode's score is then the mean
            over its arms, as in the course's version 2).
        agent: The agent; its ``num_arms`` must match the env.
        n_episodes: Most episodes to run.
        seed: Seed of the first reset (later episodes continue the env's
            generator); defaults to ``agent.config.seed``.
        checkpoint_dir: Where checkpoints go; None saves nothing.
        stop_when_solved: Stop at the first solving episode.
        progress: Show a tqdm progress bar.
        select_env: Env on which to score the greedy policy for the checkpoint;
            use seeds apart from training's and from the final evaluation's.
        select_every: Episodes between two selection rounds.
        select_seed: Seed of the first selection episode (the same every round).
    """
    n = _num_arms(env) or 1
    if n != agent.num_arms:
        raise ValueError(f"the env has {n} arm(s) but the agent was built for {agent.num_arms}")
    if isinstance(select_every, bool) or not isinstance(select_every, int) or select_every < 1:
        raise ValueError(f"select_every must be an integer >= 1, got {select_every!r}")
    result = TrainResult()
    best = -math.inf  # best trailing mean, or best selection score with select_env

    def save(episode: int) -> None:
        if checkpoint_dir is not None:
            agent.save(os.path.join(checkpoint_dir, "checkpoint_actor.pth"),
                       os.path.join(checkpoint_dir, "checkpoint_critic.pth"))
            result.checkpoint_episode = episode

    bar = tqdm(total=n_episodes, disable=not progress, unit="ep", dynamic_ncols=True)
    start = time.perf_counter()
    try:
        for episode in range(1, n_episodes + 1):
            agent.reset()
            first_seed = (agent.config.seed if seed is None else seed) if episode == 1 else None
            score = float(rollout(env, agent.act, first_seed, on_step=agent.step).mean())
            result.scores.append(score)
            mean = float(trailing_means(result.scores)[-1])
            result.means.append(mean)
            just_solved = result.solved_episode is None and solved_at(result.scores) == episode
            if select_env is not None:
                if episode % select_every == 0 or just_solved or episode == n_episodes:
                    rounds = _num_arms(select_env) or 1
                    greedy = float(evaluate(select_env, agent.actor, rounds, select_seed).mean())
                    result.selection.append((episode, greedy))
                    if greedy > best:
                        best = greedy
                        save(episode)
            elif mean > best and len(result.scores) >= 10:
                best = mean
                save(episode)
            elif just_solved:
                save(episode)
            result.wall_time = time.perf_counter() - start
            result.times.append(result.wall_time)
            if just_solved:
                result.solved_episode, result.solved_time = episode, result.wall_time
            bar.update(1)
            bar.set_postfix_str(f"score {score:5.2f}  mean100 {mean:5.2f}  "
                                f"{result.wall_time / 60:4.1f} min")
            if just_solved and stop_when_solved:
                break
    except KeyboardInterrupt:
        result.interrupted = True
        result.wall_time = time.perf_counter() - start
    finally:
        bar.close()
    return result


def evaluate(env: gym.Env | gym.vector.VectorEnv,
             policy: Actor | Agent | Callable[[np.ndarray], np.ndarray], n_episodes: int = 100,
             seed: int = 10_000) -> np.ndarray:
    """Scores of a policy over ``n_episodes`` episodes; an actor or agent acts greedily (no noise).

    Episode i is reset with seed ``seed + i``. A vector env of N arms plays N
    episodes at once (arm i is seeded ``seed + i``, exactly like a single env),
    so ``n_episodes`` must then be a multiple of N.

    Args:
        env: A single env or a vector env.
        policy: An :class:`Actor`, an :class:`Agent` (its actor is used), or a
            function from observations to actions.
        n_episodes: Episodes to score.
        seed: Seed of the first episode.

    Returns:
        The scores, (n_episodes,).
    """
    if isinstance(policy, Agent):
        policy = policy.actor
    if isinstance(policy, Actor):
        policy = greedy_policy(policy)
    n = _num_arms(env) or 1
    if n_episodes % n:
        raise ValueError(f"n_episodes ({n_episodes}) must be a multiple of the env's {n} arms")
    return np.concatenate([rollout(env, policy, first) for first in range(seed, seed + n_episodes, n)])


def greedy_policy(actor: Actor) -> Callable[[np.ndarray], np.ndarray]:
    """The actor as a numpy policy, without noise: states (S,) or (N, S) -> actions."""
    device = next(actor.parameters()).device

    def policy(states: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return actor(torch.as_tensor(states, dtype=torch.float32, device=device)).cpu().numpy()

    return policy
