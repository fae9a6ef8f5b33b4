"""The original report's DDPG as the course template ran it, quirks included, on this project's arm.

The report this project follows trained the course's DDPG template with its
own settings. This script rebuilds that agent from the template's known
behaviour, on top of ``agent.Agent`` with the ``report`` preset (20 updates
of batch 128, buffer 1e5, gamma 0.99, tau 1e-3, learning rates 1e-4, the
critic's gradient clipped at 1, raw observations, learning from the first
full batch), and puts back what the project fixed:

- OU noise with uniform increments in [0, 1) (the template's
  ``random.random()``), which push every torque one way;
- ``hidden_init`` taking a layer's output size as its fan-in;
- the time limit treated as terminal (no bootstrap at episode 1000).

Its variants are the report's two readings of its schedule and noise (its
text: every 5 steps, sigma 0.1; its table: every 4 steps, sigma 0.01).
The quirks live here, not in agent.py. ``--dynamics unity`` runs it on the
Unity prefab's undamped arm (``reacher_env.DYNAMICS``). Probes of what else
differs from the original change one thing each: ``--hand-obs segment`` gives
the hand's columns as the original did (its local position in the lower
segment, always (0, 1, 0), so they carry nothing), and ``--goal-size`` and
``--goal-speed`` change the touch radius and the goal's motion. Each run lands
in results.json under ``reproduce/<variant><suffix>/seed<N>`` (see
:func:`run_key`) the moment it ends (a stop by Ctrl-C or SIGTERM records the
run so far, flagged ``stopped``).

    python benchmarks/reproduce_report.py --variant text --seeds 0 1 --episodes 300 [--threads 1] [--dynamics unity]
        [--hand-obs segment] [--goal-size 5] [--goal-speed 1]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import signal
import sys

import gymnasium as gym
import numpy as np
import torch

import agent as A
import reacher_env
import results

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VARIANTS: dict[str, dict] = {
    "text": dict(learn_every=5, ou_sigma=0.1),
    "table": dict(learn_every=4, ou_sigma=0.01),
}
"""The report's schedule and noise: as its text gives them, and as its table does."""
HAND_OBS = ("shoulder", "segment")
"""The hand's observation columns: ours (relative to the shoulder), or the original's (constant, see below)."""


class UniformOUNoise(A.OUNoise):
    """The template's OU noise: increments ``sigma * U(0, 1)``, not Gaussian, so its mean drifts positive."""

    def sample(self) -> np.ndarray:
        x = self.state
        x += self.theta * (self.mu - x) + self.sigma * self.rng.random(x.shape)
        return x.copy()


def template_init(net: torch.nn.Module, seed: int) -> None:
    """The template's ``reset_parameters``: hidden weights in +-1/sqrt(out_features), the last in +-3e-3.

    ``hidden_init`` read ``weight.size()[0]``, a Linear layer's output size, as the fan-in. Biases keep
    PyTorch's default initialisation (the template left them alone), drawn here from the same generator.
    """
    gen = torch.Generator().manual_seed(seed)
    layers = [m for m in net.modules() if isinstance(m, torch.nn.Linear)]
    with torch.no_grad():
        for layer in layers[:-1]:
            bound = 1.0 / math.sqrt(layer.weight.shape[0])  # the output size: the template's fan-in
            layer.weight.uniform_(-bound, bound, generator=gen)
        layers[-1].weight.uniform_(-3e-3, 3e-3, generator=gen)
        for layer in layers:
            bound = 1.0 / math.sqrt(layer.weight.shape[1])  # nn.Linear's own bias bound: 1/sqrt(in_features)
            layer.bias.uniform_(-bound, bound, generator=gen)


class TimeLimitIsTerminal(gym.Wrapper):
    """Reports the time limit's cut as a termination, as the template's ``done`` taught its critic."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated or truncated, False, info


class HandInSegmentFrame(gym.ObservationWrapper):
    """The original's hand columns: the hand's local position in the lower segment, always (0, 1, 0).

    Unity's hand is a child of the lower segment, so its ``localPosition`` never changes and the original's
    agent never saw where its hand was, except through the segments' positions and rotations. Ours gives the
    hand's position relative to the shoulder; this wrapper writes the original's constant over it.
    """

    HAND = np.array([0.0, 1.0, 0.0], np.float32)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        observation = observation.copy()
        observation[..., reacher_env.OBS["hand_pos"]] = self.HAND
        return observation


def run_key(variant: str, seed: int, dynamics: str = reacher_env.DEFAULT_DYNAMICS, hand_obs: str = "shoulder",
            goal_size: float = reacher_env.GOAL_SIZE, goal_speed: float = reacher_env.GOAL_SPEED) -> str:
    """The results.json key of one run: each setting that differs from the env's default adds a suffix.

    >>> run_key("text", 0), run_key("text", 1, dynamics="unity"), run_key("table", 2, goal_size=10.0)
    ('reproduce/text/seed0', 'reproduce/text_unity/seed1', 'reproduce/table_goal_size10/seed2')
    """
    suffix = "" if dynamics == reacher_env.DEFAULT_DYNAMICS else f"_{dynamics}"
    suffix += "" if hand_obs == "shoulder" else f"_hand_{hand_obs}"
    suffix += "" if goal_size == reacher_env.GOAL_SIZE else f"_goal_size{goal_size:g}"
    suffix += "" if goal_speed == reacher_env.GOAL_SPEED else f"_goal_speed{goal_speed:g}"
    return f"reproduce/{variant}{suffix}/seed{seed}"


def template_env(dynamics: str = reacher_env.DEFAULT_DYNAMICS, hand_obs: str = "shoulder",
                 goal_size: float = reacher_env.GOAL_SIZE, goal_speed: float = reacher_env.GOAL_SPEED) -> gym.Env:
    """The arm as the template saw it: the time limit terminal, and the probes' changes (see :func:`run_key`)."""
    if hand_obs not in HAND_OBS:
        raise ValueError(f"hand_obs must be 'shoulder' (ours) or 'segment' (the original's), got {hand_obs!r}")
    env = gym.make(reacher_env.ENV_ID, dynamics=dynamics, goal_size=goal_size, goal_speed=goal_speed)
    return TimeLimitIsTerminal(HandInSegmentFrame(env) if hand_obs == "segment" else env)


def template_agent(variant: str, seed: int) -> A.Agent:
    """The report's agent: the ``report`` preset with ``variant``'s fields, and the template's quirks."""
    cfg = A.DDPGConfig.report(seed=seed, **VARIANTS[variant])
    agent = A.Agent(33, 4, cfg, "cpu")
    # The template seeded each network and its target alike, so each pair starts equal.
    for nets, net_seed in (((agent.actor, agent.actor_target), seed), ((agent.critic, agent.critic_target), seed + 1)):
        for net in nets:
            template_init(net, net_seed)
    agent.noise = UniformOUNoise((4,), seed + 3, cfg.ou_mu, cfg.ou_theta, cfg.ou_sigma)
    return agent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variant", choices=sorted(VARIANTS), required=True)
    parser.add_argument("--seeds", type=int, nargs="+", required=True)
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--dynamics", choices=sorted(reacher_env.DYNAMICS), default="damped")
    parser.add_argument("--hand-obs", choices=HAND_OBS, default="shoulder",
                        help="the hand's columns: ours (relative to the shoulder) or the original's (constant)")
    parser.add_argument("--goal-size", type=float, default=reacher_env.GOAL_SIZE, help="the goal's diameter")
    parser.add_argument("--goal-speed", type=float, default=reacher_env.GOAL_SPEED,
                        help="the goal's most degrees a tick")
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    args = parser.parse_args()
    if args.episodes < 1 or args.threads < 1:
        parser.error("--episodes and --threads must be >= 1")
    probe = dict(dynamics=args.dynamics, hand_obs=args.hand_obs, goal_size=args.goal_size,
                 goal_speed=args.goal_speed)
    try:
        template_env(**probe).close()  # bad settings fail here, before any seed runs
    except ValueError as e:
        parser.error(str(e))
    torch.set_num_threads(args.threads)
    signal.signal(signal.SIGTERM, signal.default_int_handler)  # a kill records the run so far, as Ctrl-C does
    for seed in args.seeds:
        agent = template_agent(args.variant, seed)
        env = template_env(**probe)
        result = A.train(env, agent, args.episodes, checkpoint_dir=None, progress=False)
        trailing = A.trailing_means(result.scores)
        entry = {"seed": seed, "arms": 1, "budget": args.episodes, "variant": args.variant, **probe,
                 **result.to_entry(),
                 "config": dataclasses.asdict(agent.config), "quirks": ["uniform OU increments", "fan-out init",
                                                                        "time limit terminal"],
                 "mean_at": {str(n): round(float(trailing[n - 1]), 2) for n in (100, 200, 264) if len(trailing) >= n},
                 **results.provenance(" ".join(["python benchmarks/reproduce_report.py", *sys.argv[1:]]))}
        key = run_key(args.variant, seed, **probe)
        results.save_result(args.results, key, entry)
        print(f"{key}: solved at {result.solved_episode} (ran {len(result.scores)} episodes, "
              f"{entry['wall_minutes']} min), trailing means {entry['mean_at']}", flush=True)


if __name__ == "__main__":
    main()
