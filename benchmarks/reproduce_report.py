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
Unity prefab's undamped arm (``reacher_env.DYNAMICS``). Each run lands in
results.json under ``reproduce/<variant>/seed<N>`` (``<variant>_unity`` on
the Unity arm) the moment it ends (a stop by Ctrl-C or
SIGTERM records the run so far, flagged ``stopped``).

    python benchmarks/reproduce_report.py --variant text --seeds 0 1 --episodes 300 [--threads 1] [--dynamics unity]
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
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    args = parser.parse_args()
    if args.episodes < 1 or args.threads < 1:
        parser.error("--episodes and --threads must be >= 1")
    torch.set_num_threads(args.threads)
    signal.signal(signal.SIGTERM, signal.default_int_handler)  # a kill records the run so far, as Ctrl-C does
    for seed in args.seeds:
        agent = template_agent(args.variant, seed)
        env = TimeLimitIsTerminal(gym.make(reacher_env.ENV_ID, dynamics=args.dynamics))
        result = A.train(env, agent, args.episodes, checkpoint_dir=None, progress=False)
        trailing = A.trailing_means(result.scores)
        entry = {"seed": seed, "arms": 1, "budget": args.episodes, "variant": args.variant,
                 "dynamics": args.dynamics, **result.to_entry(),
                 "config": dataclasses.asdict(agent.config), "quirks": ["uniform OU increments", "fan-out init",
                                                                        "time limit terminal"],
                 "mean_at": {str(n): round(float(trailing[n - 1]), 2) for n in (100, 200, 264) if len(trailing) >= n},
                 **results.provenance(" ".join(["python benchmarks/reproduce_report.py", *sys.argv[1:]]))}
        suffix = "" if args.dynamics == "damped" else f"_{args.dynamics}"
        key = f"reproduce/{args.variant}{suffix}/seed{seed}"
        results.save_result(args.results, key, entry)
        print(f"{key}: solved at {result.solved_episode} (ran {len(result.scores)} episodes, "
              f"{entry['wall_minutes']} min), trailing means {entry['mean_at']}", flush=True)


if __name__ == "__main__":
    main()
