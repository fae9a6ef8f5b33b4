"""Why a seed never learns: a training run with per-episode figures of the learner, recorded in results.json.

A :class:`Probe` watches an :class:`agent.Agent` as :func:`training.train` drives it, and after each episode logs
(:data:`FIGURES`):

- each critic's mean Q on a fixed batch, of the stored actions and of the actor's;
- the share of the actor's actions (before noise) and of the actions played at the bounds (abs > 0.99);
- the hand's mean height, and whether any step paid a reward (the share of episodes with any reward is
  the mean of that flag over a window);
- the share of the relabelled rows that paid a reward, over the episode's learning phases;
- the L2 norm of the actor's and of the critics' gradient on the fixed batch (the critics' before clipping).

The probe only reads: it draws with its own generators and never steps an optimiser, so a run with it gives
the scores the same run gives without it (a test checks). Each run lands under ``diagnose/<arms>arm<label>/
seed<N>`` the moment it ends, with the figures under ``diagnostics``.

    python benchmarks/diagnose.py --seeds 105 108 100 106 --episodes 200 [--threads 1] [--set FIELD=VALUE ...]
    python benchmarks/diagnose.py --seeds 105 108 100 106 --summary-only   # the recorded runs' table
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import signal
import sys
from collections.abc import Callable

import numpy as np
import torch
from records import EVAL_SEED, make_env

import agent as A
import reacher_env
import relabel
import results
import training as T

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIXED_BATCH = 1024
"""Rows of the fixed batch, drawn once from the buffer when it first holds :data:`FIXED_AFTER` rows."""
FIXED_AFTER = 2_000
"""Transitions stored before the fixed batch is drawn (two one-arm episodes)."""
BOUND = 0.99
"""An action entry beyond this in absolute value counts as at the bound."""
FIGURES = ("q1_stored", "q2_stored", "q1_policy", "q2_policy", "actor_at_bounds", "played_at_bounds",
           "hand_height", "reward_steps", "any_reward", "relabel_reward_rate", "grad_actor", "grad_critic")
"""The per-episode figures, in the order the entry lists them (NaN where a figure is not yet defined)."""
_HAND_Z = 31  # the hand's z (up) in the observation (reacher_env.observation_table())


class Probe:
    """Per-episode figures of ``agent``'s learning, gathered by wrapping its ``act``, ``step``, ``reset`` and relabel.

    Args:
        agent: The agent to watch, before training starts.
        seed: Seed of the probe's own generator (the fixed batch and its relabelled goals).
    """

    def __init__(self, agent: A.Agent, seed: int) -> None:
        self.agent = agent
        self.rng = np.random.default_rng(seed)
        self.figures: dict[str, list[float]] = {name: [] for name in FIGURES}
        self.fixed: A.Batch | None = None
        self._episode_open = False
        self._reset_counts()
        self._act, self._step, self._reset = agent.act, agent.step, agent.reset
        agent.act, agent.step, agent.reset = self.act, self.step, self.reset
        if agent.relabel is not None:
            relabel = agent.relabel

            def counted(states: np.ndarray, next_states: np.ndarray, rng: np.random.Generator,
                        achieved: float) -> np.ndarray:
                rewards = relabel(states, next_states, rng, achieved)
                self._relabelled += len(rewards)
                self._relabel_paid += int(np.count_nonzero(rewards > 0))
                return rewards

            agent.relabel = counted

    def _reset_counts(self) -> None:
        self._actor_bound = self._played_bound = self._entries = 0
        self._height = 0.0
        self._steps = self._paid_steps = 0
        self._relabelled = self._relabel_paid = 0

    def act(self, states: np.ndarray, add_noise: bool = True) -> np.ndarray:
        played = self._act(states, add_noise)
        with torch.no_grad():  # the actor's own action, before noise (no generator is drawn from)
            x = torch.as_tensor(states, dtype=torch.float32, device=self.agent.device)
            own = self.agent.actor(x).cpu().numpy()
        self._actor_bound += int(np.count_nonzero(np.abs(own) > BOUND))
        self._played_bound += int(np.count_nonzero(np.abs(played) > BOUND))
        self._entries += own.size
        return played

    def step(self, states: np.ndarray, actions: np.ndarray, rewards: np.ndarray | float,
             next_states: np.ndarray, terminals: np.ndarray | bool) -> None:
        r = np.atleast_1d(rewards)
        self._steps += len(r)
        self._paid_steps += int(np.count_nonzero(r > 0))
        self._height += float(np.sum(np.atleast_2d(states)[:, _HAND_Z]))
        self._step(states, actions, rewards, next_states, terminals)

    def reset(self) -> None:
        if self._episode_open:
            self.close_episode()
        self._reset()
        self._episode_open = True

    def close_episode(self) -> None:
        """Log the episode that just ended (:func:`training.train` calls ``reset`` at each start; call this after)."""
        f = self.figures
        f["actor_at_bounds"].append(self._actor_bound / max(self._entries, 1))
        f["played_at_bounds"].append(self._played_bound / max(self._entries, 1))
        f["hand_height"].append(self._height / max(self._steps, 1))
        f["reward_steps"].append(self._paid_steps / max(self._steps, 1))
        f["any_reward"].append(float(self._paid_steps > 0))
        f["relabel_reward_rate"].append(self._relabel_paid / self._relabelled if self._relabelled else float("nan"))
        for name, value in self._fixed_batch_figures().items():
            f[name].append(value)
        self._reset_counts()
        self._episode_open = False

    def _draw_fixed(self) -> A.Batch:
        """FIXED_BATCH stored rows, the agent's share of them relabelled as training does, with the probe's rng."""
        memory, cfg = self.agent.memory, self.agent.config
        idx = self.rng.integers(0, len(memory), FIXED_BATCH)
        states, next_states = memory.states[idx].copy(), memory.next_states[idx].copy()
        rewards = memory.rewards[idx, 0].copy()
        k = round(cfg.relabel_share * FIXED_BATCH) if self.agent.relabel is not None else 0
        if k:
            rewards[:k] = relabel.relabel_goals(states[:k], next_states[:k], self.rng, cfg.relabel_achieved)
        as_tensor = torch.as_tensor
        return A.Batch(as_tensor(states), as_tensor(memory.actions[idx]), as_tensor(rewards[:, None]),
                       as_tensor(next_states), as_tensor(memory.terminals[idx]))

    def _fixed_batch_figures(self) -> dict[str, float]:
        names = ("q1_stored", "q2_stored", "q1_policy", "q2_policy", "grad_actor", "grad_critic")
        agent = self.agent
        if self.fixed is None:
            if len(agent.memory) < FIXED_AFTER:
                return dict.fromkeys(names, float("nan"))
            self.fixed = self._draw_fixed()
        # The agent's current statistics standardise the fixed raw rows, as its own batches are.
        states, actions, rewards, next_states, terminals = self.fixed
        z, z_next = agent.actor.normalise(states), agent.actor.normalise(next_states)
        critics = agent.critics
        with torch.no_grad():
            own = agent.actor.from_standardised(z)
            stored = critics.from_standardised(z, actions).mean(dim=(1, 2)).tolist()
            policy = critics.from_standardised(z, own).mean(dim=(1, 2)).tolist()
            # The TD target without TD3's target smoothing: the probe must not draw from the agent's generator.
            a_next = agent.actor_target.from_standardised(z_next)
            q_next = agent.critic_targets.from_standardised(z_next, a_next).amin(0)
            target = rewards + agent.config.gamma * (1.0 - terminals) * q_next
        critic_loss = (critics.from_standardised(z, actions) - target).pow(2).mean(dim=(1, 2)).sum()
        grad_critic = _norm(torch.autograd.grad(critic_loss, list(agent.critics.parameters())))
        actor_loss = -critics.from_standardised(z, agent.actor.from_standardised(z), first=1).mean()
        grad_actor = _norm(torch.autograd.grad(actor_loss, list(agent.actor.parameters())))
        second = stored[1] if len(stored) > 1 else float("nan")
        second_policy = policy[1] if len(policy) > 1 else float("nan")
        return dict(q1_stored=stored[0], q2_stored=second, q1_policy=policy[0], q2_policy=second_policy,
                    grad_actor=grad_actor, grad_critic=grad_critic)

    def entry(self, digits: int = 4) -> dict[str, list[float | None]]:
        """The figures as JSON lists, one value an episode (None for NaN)."""
        return {name: [None if not np.isfinite(v) else round(float(v), digits) for v in values]
                for name, values in self.figures.items()}


def _norm(grads: tuple[torch.Tensor, ...]) -> float:
    return float(torch.linalg.vector_norm(torch.cat([g.reshape(-1) for g in grads])))


def diagnosed_train(env, agent: A.Agent, n_episodes: int, probe_seed: int = 12_345,
                    **train_kwargs) -> tuple[T.TrainResult, Probe]:
    """:func:`training.train` with a :class:`Probe` on ``agent``; returns the result and the probe."""
    probe = Probe(agent, probe_seed)
    result = T.train(env, agent, n_episodes, **train_kwargs)
    if probe._episode_open:
        probe.close_episode()
    return result, probe


def window_shares(flags: list[float], window: int = 10) -> list[float]:
    """The share of the last ``window`` episodes (fewer at the start) whose flag is 1, after each episode."""
    return [float(np.mean(flags[max(0, i + 1 - window):i + 1])) for i in range(len(flags))]


WINDOWS = ((1, 10), (11, 25), (26, 50), (51, 100), (101, 150), (151, 200))
"""The episode windows over which :func:`summary_table` averages each figure."""
SUMMARY = {"score": "score", "q1_policy": "Q(s, mu(s))", "actor_at_bounds": "actor at bounds",
           "played_at_bounds": "played at bounds", "hand_height": "hand height", "any_reward": "episodes paid",
           "reward_steps": "steps paid", "relabel_reward_rate": "relabelled rows paid", "grad_actor": "actor grad",
           "grad_critic": "critic grad"}
"""The figures :func:`summary_table` shows, with their column names."""


def summary_table(entries: list[dict], windows: tuple[tuple[int, int], ...] = WINDOWS) -> str:
    """A Markdown table: for each run and episode window, the mean of each figure of :data:`SUMMARY`.

    Args:
        entries: Runs recorded by this script (with ``diagnostics``), each a row group.
        windows: (first, last) episodes, 1-based and inclusive; a window past a run's end is left out.
    """
    lines = ["| seed (solved at) | episodes | " + " | ".join(SUMMARY.values()) + " |",
             "|---" * (len(SUMMARY) + 2) + "|"]
    for e in sorted(entries, key=lambda e: e["seed"]):
        series = {"score": e["scores"], **e["diagnostics"]}
        for first, last in windows:
            if first > len(e["scores"]):
                break
            cells = []
            for name in SUMMARY:
                values = [v for v in series[name][first - 1:last] if v is not None]
                mean = float(np.mean(values)) if values else float("nan")
                share = name in ("actor_at_bounds", "played_at_bounds", "any_reward", "reward_steps",
                                 "relabel_reward_rate")
                small = name in ("q1_policy", "grad_actor", "grad_critic")  # ranges of 1e-4 to 1: 3 digits
                cells.append("-" if not values else f"{mean:.0%}" if share else f"{mean:.3g}" if small
                             else f"{mean:.2f}")
            solved = e["solved_episode"] if e["solved_episode"] is not None else "not"
            lines.append(f"| {e['seed']} ({solved}) | {first}-{min(last, len(e['scores']))} | {' | '.join(cells)} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None, make: Callable = make_env) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", required=True)
    parser.add_argument("--arms", type=int, default=1)
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--preset", default="default", choices=sorted(A.PRESETS))
    parser.add_argument("--dynamics", default=reacher_env.DEFAULT_DYNAMICS)
    parser.add_argument("--label", default="")
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--progress", action="store_true")
    parser.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE")
    parser.add_argument("--summary-only", action="store_true", help="print the recorded runs' table; run nothing")
    args = parser.parse_args(argv)
    keys = [f"diagnose/{args.arms}arm{args.label}/seed{seed}" for seed in args.seeds]
    if args.summary_only:
        with open(args.results) as f:
            data = json.load(f)
        print(summary_table([data[k] for k in keys if k in data]))
        return
    overrides = {}
    for item in args.set:
        name, value = item.split("=", 1)
        overrides[name] = type(getattr(A.DDPGConfig(), name))(ast.literal_eval(value))
    if args.threads is not None:
        torch.set_num_threads(args.threads)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    command = " ".join(["python benchmarks/diagnose.py", *(sys.argv[1:] if argv is None else argv)])
    for seed in args.seeds:
        cfg = A.DDPGConfig.for_arms(args.arms, args.preset, seed=seed, **overrides)
        env = make(args.arms, args.dynamics)
        agent = A.Agent(33, 4, cfg, "cpu", num_arms=args.arms, relabel=relabel.goal_relabeller(env))
        result, probe = diagnosed_train(env, agent, args.episodes, checkpoint_dir=None, progress=args.progress)
        evaluation = T.evaluate(make(20, args.dynamics), agent, n_episodes=100, seed=EVAL_SEED)
        entry = results.run_entry(result, cfg, seed=seed, arms=args.arms, budget=args.episodes,
                                  dynamics=args.dynamics, command=command, evaluation=evaluation,
                                  eval_weights="final", eval_seed=EVAL_SEED, preset=args.preset,
                                  overrides=overrides, diagnostics=probe.entry(),
                                  diagnostics_fixed=dict(rows=FIXED_BATCH, after=FIXED_AFTER, bound=BOUND))
        key = f"diagnose/{args.arms}arm{args.label}/seed{seed}"
        results.save_result(args.results, key, entry)
        print(f"{key}: solved at {result.solved_episode} (ran {len(result.scores)} episodes, "
              f"{entry['wall_minutes']} min), best mean100 {entry['best_mean100']}", flush=True)


if __name__ == "__main__":
    main()
