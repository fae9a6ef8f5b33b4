"""Speed, measured side by side in one process: the env, the learner's update, a whole training episode.

Each subcommand times its contenders in turns (or interleaved), so that a burst of load on a shared machine
hits every one alike, keeps each one's fastest round, prints its figures and records them in results.json:

- ``env``: steps per second of the single env (through ``gym.make``, wrappers and all, like Reacher-v5) and
  arm-steps per second of the 20-arm vector env, against Reacher-v5 (targets: 1.5x and 5x); beside them the
  single env on Unity's dynamics and on PhysX's tick, and the vector env on PhysX's tick, each against the
  damped one. Under ``speed/env``.
- ``learner``: ms a gradient update, timing whole learning phases as ``Agent.step`` runs them (a phase's
  batches drawn, relabelled and standardised in one go, then its updates): ours on the default config and
  the ``ddpg`` preset; the same two configs on the agent.py of another checkout (``--baseline PATH``, e.g. a
  git worktree of an earlier commit), imported beside ours; the course template's style on the ``ddpg``
  preset (a deque of namedtuples sampled with ``random.sample`` and stacked sample by sample, full backward
  passes, a Python loop over parameters for the soft update); and the floor, the default update's matrix
  products alone; and the default's update with each of its levers switched off (:data:`LEVERS`, :func:`without`),
  and with all of them. Then a training episode of the default with 1 and with 2 torch threads (``--episodes``),
  and a ``torch.profiler`` profile: each part of the update (target, critics, actor, Polyak; the optimisers'
  steps) and the top ops by self time. Under ``speed/learner_phases_<N>thread``.
- ``budget``: whole training episodes (env steps, acting, storing and the learning phases, as
  ``training.train`` runs them) of the default and of other schedules and sizes (:data:`VARIANTS`), one
  episode each a round, the first round untimed; each variant's seconds an episode, its ratio to the
  default and the episodes the minutes target (:data:`TARGET_MINUTES`) affords. One torch thread by
  default, as a seed of ``sweep.py`` runs, but alone on the machine. Under ``budget/<arms>arm``.

Run it alone on a quiet machine: under load the per-op times mean nothing. Each subcommand takes the flags
of the script it replaced (``bench_env.py``, ``bench_learner.py``, ``bench_budget.py``):

    python benchmarks/speed.py env [--steps 20000] [--repeats 10] [--arms 20]
    python benchmarks/speed.py learner [--baseline /tmp/base] [--threads 1] [--phases 20] [--repeats 5] [--episodes 2]
    python benchmarks/speed.py budget [--arms 1] [--rounds 3] [--threads 1]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import importlib.util
import math
import os
import platform
import random
import sys
import time
from collections import deque, namedtuple
from types import ModuleType
from typing import Any
from unittest import mock

import gymnasium as gym
import numpy as np
import torch
import torch.nn.functional as F
from records import make_env

import agent as A
import reacher_env
import relabel
import results
import training as T

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def timed_steps(env: gym.Env | gym.vector.VectorEnv, actions: np.ndarray, seed: int) -> float:
    """Env steps per second over ``actions`` (one row a step), resetting at each episode end."""
    # A single env returns Python bools: testing them with np.any would cost
    # more (about 1.5 us each) than some of the work being measured.
    done = np.any if isinstance(env, gym.vector.VectorEnv) else bool
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if done(terminated) or done(truncated):
            env.reset()
    return len(actions) / (time.perf_counter() - t0)


def env_speed(args: argparse.Namespace) -> None:
    """Env steps a second, ours against Reacher-v5, in turns (``speed/env``)."""
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, MuJoCo {reacher_env.mujoco.__version__}")
    envs = {
        "v5": (gym.make("Reacher-v5"), args.steps),
        "single": (gym.make(reacher_env.ENV_ID), args.steps),
        "single_unity": (gym.make(reacher_env.ENV_ID, dynamics="unity"), args.steps),
        "single_physx": (gym.make(reacher_env.ENV_ID, dynamics="physx"), args.steps),
        "vec": (gym.make_vec(reacher_env.ENV_ID, num_envs=args.arms, vectorization_mode="vector_entry_point"),
                max(args.steps // args.arms, 200)),
        "vec_physx": (gym.make_vec(reacher_env.ENV_ID, num_envs=args.arms, vectorization_mode="vector_entry_point",
                                   dynamics="physx"), max(args.steps // args.arms, 200)),
    }
    rng = np.random.default_rng(0)
    actions = {name: rng.uniform(-1, 1, (steps, *env.action_space.shape)).astype(np.float32)
               for name, (env, steps) in envs.items()}
    # Best of the repeats, taken in turns (v5, ours, vector, v5, ...), so that a
    # burst of load on this shared machine hits every contender alike.
    best = dict.fromkeys(envs, 0.0)
    for r in range(args.repeats):
        for name, (env, _) in envs.items():
            best[name] = max(best[name], timed_steps(env, actions[name], seed=r))
    v5, single, vec = best["v5"], best["single"], best["vec"] * args.arms
    print(f"Reacher-v5 (2 ticks/step)        {v5:10,.0f} steps/s")
    print(f"{reacher_env.ENV_ID} (4 ticks/step) {single:10,.0f} steps/s   ratio {single / v5:5.2f}x (target 1.5x)")
    print(f"{args.arms}-arm vector env             {vec:10,.0f} arm-steps/s ratio {vec / v5:5.2f}x (target 5x)")
    unity = best["single_unity"]
    print(f"one arm, Unity's dynamics        {unity:10,.0f} steps/s   ratio {unity / single:5.2f}x of the damped arm")
    physx, vec_physx = best["single_physx"], best["vec_physx"] * args.arms
    print(f"one arm, PhysX's tick            {physx:10,.0f} steps/s   ratio {physx / single:5.2f}x of the damped arm")
    print(f"{args.arms} arms, PhysX's tick           {vec_physx:10,.0f} arm-steps/s ratio {vec_physx / vec:5.2f}x "
          "of the damped arms")
    rows = [{"what": "one arm, steps/s (baseline: Reacher-v5)", "ours": round(single), "baseline": round(v5),
             "ratio": round(single / v5, 2)},
            {"what": f"{args.arms} arms, arm-steps/s (baseline: Reacher-v5)", "ours": round(vec),
             "baseline": round(v5), "ratio": round(vec / v5, 2)},
            {"what": "one arm on Unity's dynamics, steps/s (baseline: the damped arm)", "ours": round(unity),
             "baseline": round(single), "ratio": round(unity / single, 2)},
            {"what": "one arm on PhysX's tick, steps/s (baseline: the damped arm)", "ours": round(physx),
             "baseline": round(single), "ratio": round(physx / single, 2)},
            {"what": f"{args.arms} arms on PhysX's tick, arm-steps/s (baseline: the damped arms)",
             "ours": round(vec_physx), "baseline": round(vec), "ratio": round(vec_physx / vec, 2)}]
    results.save_result(args.results, "speed/env", {"kind": "env_speed", "rows": rows, "steps": args.steps,
                                                    "repeats": args.repeats, **results.provenance()})


S, ACT = 33, 4
Experience = namedtuple("Experience", ["state", "action", "reward", "next_state", "done"])


def load_agent_module(tree: str) -> ModuleType:
    """The ``agent.py`` of the checkout at ``tree``, imported as ``baseline_agent``, with that checkout's model.py.

    While it is imported, ``model`` names the checkout's model.py (as ``baseline_model``), so its agent builds the
    networks it was written for; ours stays ``model`` for everything else.
    """
    modules = {}
    for name in ("model", "agent"):
        spec = importlib.util.spec_from_file_location(f"baseline_{name}", os.path.join(tree, f"{name}.py"))
        modules[name] = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = modules[name]  # dataclasses look their module up there
    ours = sys.modules.get("model")
    sys.modules["model"] = modules["model"]
    try:
        for module in modules.values():
            module.__spec__.loader.exec_module(module)
    finally:
        if ours is None:
            del sys.modules["model"]
        else:
            sys.modules["model"] = ours
    return modules["agent"]


def filled_agent(module: ModuleType, cfg: A.DDPGConfig, data: tuple) -> object:
    """An agent of ``module`` with ``cfg``'s settings, its buffer holding ``data`` and its normaliser set.

    ``cfg`` is one of ours; ``module``'s config takes every field it shares with it, so that an older
    agent.py runs the same maths on the same schedule.
    """
    known = {f.name for f in dataclasses.fields(module.DDPGConfig)}
    cfg = module.DDPGConfig(**{k: v for k, v in dataclasses.asdict(cfg).items() if k in known})
    agent = module.Agent(S, ACT, cfg, "cpu", relabel=relabel.relabel_goals)
    agent.memory.add(*data)
    agent.obs_stats.update(data[3])
    agent._sync_normaliser()
    return agent


def run_phases(agent: object, n: int) -> None:
    """``n`` learning phases, exactly as ``Agent.step`` runs one (sampling, relabelling, updates)."""
    cfg = agent.config
    for _ in range(n):
        agent.t_step = cfg.learn_every - 1  # the next step is a learning step
        agent.step(np.zeros(S, np.float32), np.zeros(ACT, np.float32), 0.0, np.zeros(S, np.float32), False)


class LoopCritics(torch.nn.Module):
    """K separate :class:`model.Critic` modules, each run on its own: the critics without the batched product."""

    def __init__(self, critics: list[torch.nn.Module]) -> None:
        super().__init__()
        self.members = torch.nn.ModuleList(critics)

    def from_standardised(self, z: torch.Tensor, action: torch.Tensor, first: int | None = None) -> torch.Tensor:
        return torch.stack([c.from_standardised(z, action) for c in self.members[:first]])  # (K, B, 1)

    def set_normaliser(self, mean: torch.Tensor, std: torch.Tensor) -> None:
        for critic in self.members:
            critic.set_normaliser(mean, std)


LEVERS = ("batched critics", "the actor's backward alone", "one foreach Polyak", "fused Adam")
"""The levers in the default's update, each of which :func:`without` switches off (``all``: every one)."""


def without(agent: A.Agent, lever: str) -> A.Agent:
    """``agent`` (in place) with ``lever`` switched off: its update as it ran before the lever, the maths the same.

    ``batched critics``: K separate critics (:class:`LoopCritics`); ``the actor's backward alone``: the actor's loss
    backward through every weight, the critics' too; ``one foreach Polyak``: a ``lerp_`` per weight (see
    :func:`lever_context`); ``fused Adam``: PyTorch's default Adam (a loop over parameters on the CPU).
    """
    cfg = agent.config
    for off in (LEVERS if lever == "all" else (lever,)):
        if off == "batched critics":
            agent.critics = LoopCritics(agent.critics.as_critics())
            agent.critic_targets = LoopCritics(agent.critic_targets.as_critics()).requires_grad_(False)
            agent.pair_targets()
            agent.critic_optimizer = A.make_adam(list(agent.critics.parameters()), cfg.lr_critic, cfg.weight_decay)
        elif off == "the actor's backward alone":
            agent._actor_params = None  # backward(inputs=None): every leaf's gradient
        elif off == "fused Adam":
            agent.actor_optimizer = torch.optim.Adam(agent.actor.parameters(), lr=cfg.lr_actor)
            agent.critic_optimizer = torch.optim.Adam(agent.critics.parameters(), lr=cfg.lr_critic,
                                                      weight_decay=cfg.weight_decay)
        elif off != "one foreach Polyak":
            raise ValueError(f"lever must be one of {LEVERS} or 'all', got {off!r}")
    return agent


def _lerp_each(targets: list[torch.Tensor], sources: list[torch.Tensor], weight: float) -> None:
    for target, source in zip(targets, sources, strict=True):
        target.lerp_(source, weight)


def lever_context(lever: str) -> contextlib.AbstractContextManager:
    """Where ``lever`` is the foreach Polyak (or ``all``), ``torch._foreach_lerp_`` as a loop while it is open."""
    if lever not in ("one foreach Polyak", "all"):
        return contextlib.nullcontext()
    return mock.patch.object(torch, "_foreach_lerp_", _lerp_each)


class TemplateLearner:
    """The course template's replay memory and learn step, on our networks (one critic)."""

    def __init__(self, cfg: A.DDPGConfig, data: tuple) -> None:
        self.cfg = cfg
        ref = A.Agent(S, ACT, cfg, "cpu")  # same networks and initial weights as ours
        self.actor, self.actor_target = ref.actor, ref.actor_target
        self.critic, self.critic_target = ref.critics.as_critics()[0], ref.critic_targets.as_critics()[0]
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr_actor)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=cfg.lr_critic)
        self.memory: deque = deque(maxlen=cfg.buffer_size)
        for i in range(len(data[0])):
            self.memory.append(Experience(data[0][i], data[1][i], float(data[2][i]), data[3][i], bool(data[4][i])))

    def sample(self):
        experiences = random.sample(self.memory, k=self.cfg.batch_size)
        states = torch.from_numpy(np.vstack([e.state for e in experiences if e is not None])).float()
        actions = torch.from_numpy(np.vstack([e.action for e in experiences if e is not None])).float()
        rewards = torch.from_numpy(np.vstack([e.reward for e in experiences if e is not None])).float()
        next_states = torch.from_numpy(np.vstack([e.next_state for e in experiences if e is not None])).float()
        dones = torch.from_numpy(np.vstack([e.done for e in experiences if e is not None]).astype(np.uint8)).float()
        return states, actions, rewards, next_states, dones

    def learn(self, experiences) -> None:
        states, actions, rewards, next_states, dones = experiences
        q_targets = rewards + self.cfg.gamma * self.critic_target(next_states, self.actor_target(next_states)) * (
            1 - dones)
        critic_loss = F.mse_loss(self.critic(states, actions), q_targets.detach())
        self.critic_opt.zero_grad()
        critic_loss.backward()
        torch.nn.utils.clip_grad_norm_(self.critic.parameters(), 1)
        self.critic_opt.step()
        actor_loss = -self.critic(states, self.actor(states)).mean()
        self.actor_opt.zero_grad()
        actor_loss.backward()
        self.actor_opt.step()
        for local, target in ((self.critic, self.critic_target), (self.actor, self.actor_target)):
            for t, p in zip(target.parameters(), local.parameters(), strict=True):
                t.data.copy_(self.cfg.tau * p.data + (1.0 - self.cfg.tau) * t.data)

    def phases(self, n: int) -> None:
        for _ in range(n * self.cfg.learn_updates):
            self.learn(self.sample())


def gemm_floor(cfg: A.DDPGConfig, n: int) -> float:
    """Seconds per update of the update's matrix products alone, for ``cfg``'s networks and critics.

    Forward: the target actor and every target critic on s', every critic on
    (s, a), the actor on s and the first critic on (s, mu(s)). Backward: every
    critic's weight and input gradients, then the actor's through the first
    critic, as autograd computes them.
    """
    b, critics = cfg.batch_size, 2 if cfg.twin_critics else 1
    a1, a2 = cfg.actor_units
    c1, c2 = cfg.critic_units
    r = torch.randn
    x, h_a1, h_a2, h_c1, h_c2 = r(b, S), r(b, a1), r(b, a2), r(b, c1 + ACT), r(b, c2)
    wa, wc = [r(a1, S), r(a2, a1), r(ACT, a2)], [r(c1, S), r(c2, c1 + ACT), r(1, c2)]
    g_a, g_c = [r(b, a1), r(b, a2), r(b, ACT)], [r(b, c1), r(b, c2), r(b, 1)]

    def actor_fwd():
        torch.mm(x, wa[0].t()); torch.mm(h_a1, wa[1].t()); torch.mm(h_a2, wa[2].t())

    def critic_fwd():
        torch.mm(x, wc[0].t()); torch.mm(h_c1, wc[1].t()); torch.mm(h_c2, wc[2].t())

    def once():
        actor_fwd()
        for _ in range(critics):  # targets on s'
            critic_fwd()
        for _ in range(critics):  # Q(s, a) and its backward
            critic_fwd()
            torch.mm(g_c[2].t(), h_c2); torch.mm(g_c[2], wc[2])
            torch.mm(g_c[1].t(), h_c1); torch.mm(g_c[1], wc[1])
            torch.mm(g_c[0].t(), x)
        actor_fwd(); critic_fwd()  # mu(s), Q(s, mu(s))
        torch.mm(g_c[2], wc[2]); torch.mm(g_c[1], wc[1])  # dQ/da through the critic
        torch.mm(g_a[2].t(), h_a2); torch.mm(g_a[2], wa[2])  # the actor's backward
        torch.mm(g_a[1].t(), h_a1); torch.mm(g_a[1], wa[1])
        torch.mm(g_a[0].t(), x)

    for _ in range(20):
        once()
    t0 = time.perf_counter()
    for _ in range(n):
        once()
    return (time.perf_counter() - t0) / n


UPDATE_PARTS = ("target", "critics", "actor", "polyak")
"""The parts of ``Agent.update`` that it labels for the profiler (``Agent.label_parts``), in order."""


def profile_rows(agent: A.Agent, phases: int, top: int) -> tuple[list[dict], dict[str, float]]:
    """Profile ``phases`` learning phases: the top ``top`` ops by self CPU time, and each update part's time.

    Returns:
        The ops (name, shapes, calls and us per update, share), and us per update of each of
        :data:`UPDATE_PARTS` and of the two optimisers' steps (within the critics' and the actor's part).
    """
    from torch.profiler import ProfilerActivity, profile

    run_phases(agent, 2)
    agent.label_parts = True
    with profile(activities=[ProfilerActivity.CPU], record_shapes=True) as prof:
        run_phases(agent, phases)
    agent.label_parts = False
    updates = phases * agent.config.learn_updates
    events = sorted(prof.key_averages(group_by_input_shape=True), key=lambda e: e.self_cpu_time_total, reverse=True)
    total = sum(e.self_cpu_time_total for e in events)
    rows = [{"op": e.key, "shapes": str(e.input_shapes), "calls_per_update": round(e.count / updates, 2),
             "us_per_update": round(e.self_cpu_time_total / updates, 1),
             "share": round(e.self_cpu_time_total / total, 3)} for e in events[:top]]
    totals = {e.key: e.cpu_time_total / updates for e in prof.key_averages()}
    parts = {name: round(totals.get(name, 0.0), 1) for name in UPDATE_PARTS}
    parts["optimiser steps"] = round(sum(v for k, v in totals.items() if k.startswith("Optimizer.step#")), 1)
    return rows, parts


def episode_seconds(threads: tuple[int, ...], episodes: int) -> dict[int, float]:
    """Seconds a training episode of the default (one arm, seed 0) takes with each thread count, interleaved.

    One agent per thread count, each first filled past its warm-up by one episode; then their episodes
    alternate, so that every count sees the same machine load. Each count keeps its fastest episode.
    """
    runs = []
    for n in threads:
        env = gym.make(reacher_env.ENV_ID)
        learner = A.Agent(S, ACT, A.DDPGConfig(seed=0), relabel=relabel.goal_relabeller(env))
        torch.set_num_threads(n)
        T.rollout(env, learner.act, seed=0, on_step=learner.step)  # 1000 transitions: the warm-up
        runs.append((n, env, learner))
    best = dict.fromkeys(threads, float("inf"))
    for _ in range(episodes):
        for n, env, learner in runs:
            torch.set_num_threads(n)
            t0 = time.perf_counter()
            T.rollout(env, learner.act, on_step=learner.step)
            best[n] = min(best[n], time.perf_counter() - t0)
    return best


def learner_speed(args: argparse.Namespace) -> None:
    """The learner's ms an update beside its baselines, and its profile (``speed/learner_phases_<N>thread``)."""
    torch.set_num_threads(args.threads)
    random.seed(0)
    rng = np.random.default_rng(0)
    n_fill = 100_000  # a full one-arm buffer
    data = (rng.normal(size=(n_fill, S)).astype(np.float32), rng.uniform(-1, 1, (n_fill, ACT)).astype(np.float32),
            rng.uniform(0, 0.04, n_fill), rng.normal(size=(n_fill, S)).astype(np.float32), np.zeros(n_fill, bool))
    configs = {name: A.DDPGConfig.for_arms(1, name, seed=0) for name in ("default", "ddpg")}
    variants = {f"ours, {name}": filled_agent(A, cfg, data) for name, cfg in configs.items()}
    if args.baseline is not None:
        base = load_agent_module(args.baseline)
        variants |= {f"baseline, {name}": filled_agent(base, cfg, data) for name, cfg in configs.items()}
    ddpg = configs["ddpg"]
    template = TemplateLearner(ddpg, data)
    timed = {name: (lambda a=a: run_phases(a, args.phases)) for name, a in variants.items()}
    for lever in (*LEVERS, "all"):  # the default's update with one lever off, or all of them
        off = without(filled_agent(A, configs["default"], data), lever)

        def run(agent: A.Agent = off, lever: str = lever) -> None:
            with lever_context(lever):
                run_phases(agent, args.phases)
        timed[f"ours, default, without {lever}"] = run
    timed["course template, ddpg"] = lambda: template.phases(args.phases)
    ms = dict.fromkeys(timed, float("inf"))
    for fn in timed.values():  # warm-up
        fn()
    for _ in range(args.repeats):  # interleaved, so all see the same machine load
        for name, fn in timed.items():
            t0 = time.perf_counter()
            fn()
            updates = args.phases * (ddpg if name.endswith("ddpg") else configs["default"]).learn_updates
            ms[name] = min(ms[name], 1e3 * (time.perf_counter() - t0) / updates)
    default = configs["default"]
    floor = 1e3 * min(gemm_floor(default, 100) for _ in range(args.repeats))
    print(f"machine: {results.machine_info()}")
    for name, cfg in configs.items():
        print(f"{name} config: {cfg.learn_updates} updates of batch {cfg.batch_size} every {cfg.learn_every} steps, "
              f"actor {cfg.actor_units}, critic {cfg.critic_units}, twin critics {cfg.twin_critics}")
    print(f"{args.threads} thread(s), fastest of {args.repeats} rounds of {args.phases} phases")
    rows = []

    def row(what: str, ours: float, baseline: float) -> None:
        rows.append({"what": what, "ours": round(ours, 3), "baseline": round(baseline, 3),
                     "ratio": round(baseline / ours, 2)})  # ms an update; ratio: the baseline's time over ours
        print(f"  {what:75s} {ours:6.3f} vs {baseline:6.3f}: {baseline / ours:5.2f}x")

    for name in configs:
        if f"baseline, {name}" in ms:
            row(f"ms an update, {name} config (baseline: the baseline checkout)", ms[f"ours, {name}"],
                ms[f"baseline, {name}"])
    row("ms an update, ddpg config (baseline: the course template's style)", ms["ours, ddpg"],
        ms["course template, ddpg"])
    for lever in (*LEVERS, "all"):
        row(f"lever: {lever} (baseline: the default's update without it)", ms["ours, default"],
            ms[f"ours, default, without {lever}"])
    row("ms an update, default config (baseline: its matrix products alone, a floor)", ms["ours, default"], floor)
    top, parts = profile_rows(variants["ours, default"], max(5, args.phases // 2), args.top)
    print("the default's update, by part (torch.profiler, us an update, the profiler's own cost included):")
    print("  " + ", ".join(f"{k} {v:.0f}" for k, v in parts.items()))
    print("profile of the default's learning phases (torch.profiler, self CPU time; the profiler adds its own):")
    print(f"  {'op':28s} {'calls/update':>12s} {'us/update':>10s} {'share':>6s}  input shapes")
    for r in top:
        print(f"  {r['op']:28s} {r['calls_per_update']:12.2f} {r['us_per_update']:10.1f} {r['share']:6.1%}  "
              f"{r['shapes'][:70]}")
    episode = {}
    if args.episodes > 0:
        episode = episode_seconds((1, 2), args.episodes)
        print(f"a training episode of the default (one arm), fastest of {args.episodes}: "
              + ", ".join(f"{n} thread(s) {s:.2f} s" for n, s in episode.items()))
        torch.set_num_threads(args.threads)
    results.save_result(args.results, f"speed/learner_phases_{args.threads}thread", {
        "kind": "learner_phases", "rows": rows, "ms_per_update": {k: round(v, 3) for k, v in ms.items()},
        "floor_ms": round(floor, 3),
        "update_parts_us": parts, "episode_seconds": {str(n): round(s, 2) for n, s in episode.items()},
        "profile": top, "baseline": args.baseline and results.git_commit(args.baseline),
        "phases": args.phases, "repeats": args.repeats, **results.provenance()})


TARGET_MINUTES = {1: 6.0, 20: 4.0}
"""The median minutes to solve aimed at, on a 2-core machine: one arm, twenty arms."""
SMALL, TINY = dict(actor_units=(128, 64), critic_units=(128, 64)), dict(actor_units=(64, 64), critic_units=(64, 64))
VARIANTS: dict[str, dict[str, Any]] = {
    "the default": {},
    "15 updates of batch 128 every 10 steps": dict(learn_updates=15, batch_size=128),
    "5 updates of batch 256 every 10 steps": dict(learn_updates=5, batch_size=256),
    "5 updates of batch 256 every 10 steps, networks 128/64": dict(SMALL, learn_updates=5, batch_size=256),
    "15 updates of batch 128 every 10 steps, networks 128/64": dict(SMALL, learn_updates=15, batch_size=128),
    "15 updates of batch 32 every 10 steps, networks 64/64": dict(TINY, learn_updates=15, batch_size=32),
    "no learning (env, acting, storing)": dict(warmup=10**9),
}
"""Each variant's ``DDPGConfig`` fields over the arm count's default (``DDPGConfig.for_arms``): schedules
named in full, so that a change of the default leaves their meaning as it was."""


def affordable(seconds: float, minutes: float) -> int:
    """Whole episodes of ``seconds`` each that fit in ``minutes``."""
    if not seconds > 0:
        raise ValueError(f"seconds an episode must be > 0, got {seconds!r}")
    return math.floor(minutes * 60 / seconds)


def episode_budget(args: argparse.Namespace) -> None:
    """Seconds a training episode per variant, in turns, and the episodes the target affords (``budget/<arms>arm``)."""
    torch.set_num_threads(args.threads)
    minutes = TARGET_MINUTES[args.arms]
    runs: dict[str, tuple[Any, A.Agent]] = {}
    for name, fields in VARIANTS.items():
        # warmup 0: every timed episode runs its full schedule of learning phases.
        cfg = A.DDPGConfig.for_arms(args.arms, **{"warmup": 0, "seed": 0, **fields})
        env = make_env(args.arms)
        runs[name] = (env, A.Agent(33, 4, cfg, "cpu", num_arms=args.arms, relabel=relabel.goal_relabeller(env)))
    seconds: dict[str, list[float]] = {name: [] for name in VARIANTS}
    updates: dict[str, set[int]] = {name: set() for name in VARIANTS}  # counted, not computed from the schedule
    for r in range(args.rounds + 1):
        for name, (env, agent) in runs.items():
            done, t0 = agent.updates, time.perf_counter()
            T.train(env, agent, n_episodes=1, seed=r, checkpoint_dir=None, stop_when_solved=False, progress=False)
            if r > 0:
                seconds[name].append(time.perf_counter() - t0)
                updates[name].add(agent.updates - done)
    base = min(seconds["the default"])
    print(f"machine: {results.machine_info()}")
    print(f"{args.arms} arm(s), {args.threads} torch thread(s), fastest of {args.rounds} episodes; "
          f"target {minutes:g} minutes")
    rows = []
    for name in runs:
        best, (n_updates,) = min(seconds[name]), updates[name]  # every timed episode made as many updates
        rows.append({"variant": name, "overrides": {k: list(v) if isinstance(v, tuple) else v
                                                    for k, v in VARIANTS[name].items()},
                     "updates_an_episode": n_updates, "seconds": round(best, 2),
                     "seconds_all": [round(s, 2) for s in seconds[name]],
                     "ratio": round(best / base, 2), "affordable_episodes": affordable(best, minutes)})
        print(f"  {name:55s} {n_updates:5d} updates {best:6.2f} s an episode {best / base:5.2f}x the default "
              f"{affordable(best, minutes):5d} episodes in {minutes:g} min")
    default = dataclasses.asdict(A.DDPGConfig.for_arms(args.arms, seed=0))
    results.save_result(args.results, f"budget/{args.arms}arm", {
        "kind": "budget", "arms": args.arms, "rounds": args.rounds, "target_minutes": minutes,
        "default_config": default, "rows": rows, **results.provenance()})


def positive(text: str) -> int:
    """An argparse type: a whole number of at least 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("env", help=env_speed.__doc__)
    p.add_argument("--steps", type=positive, default=20000)
    p.add_argument("--repeats", type=positive, default=10)
    p.add_argument("--arms", type=positive, default=20)
    p = sub.add_parser("learner", help=learner_speed.__doc__)
    p.add_argument("--baseline", default=None, metavar="PATH",
                   help="a checkout (e.g. a git worktree) whose agent.py is timed beside ours")
    p.add_argument("--phases", type=positive, default=20, help="learning phases a round")
    p.add_argument("--repeats", type=positive, default=5)
    p.add_argument("--threads", type=positive, default=1)
    p.add_argument("--top", type=positive, default=12, help="profile rows to print")
    p.add_argument("--episodes", type=int, default=2,
                   help="training episodes timed with 1 and with 2 threads (0: skip)")
    p = sub.add_parser("budget", help=episode_budget.__doc__)
    p.add_argument("--arms", type=int, default=1, choices=sorted(TARGET_MINUTES))
    p.add_argument("--rounds", type=positive, default=3, help="timed rounds, after one untimed")
    p.add_argument("--threads", type=positive, default=1)
    for p in sub.choices.values():  # --results after the subcommand too, where recorded commands give it
        p.add_argument("--results", default=argparse.SUPPRESS)
    args = parser.parse_args()
    {"env": env_speed, "learner": learner_speed, "budget": episode_budget}[args.command](args)


if __name__ == "__main__":
    main()
