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
text: every 5 steps, sigma 0.1; its table: every 4 steps, sigma 0.01), and
the course's own recipes (:data:`COURSE_RECIPES`): ``template``, the
template's ``ddpg_agent.py`` and ``model.py`` as written on one arm (networks
400-300, learning rates 1e-4 and 1e-3, one update a step, no clipping, OU
sigma 0.2); ``benchmark``, the course's "Benchmark Implementation" page on 20
arms (the template plus one shared buffer, 10 updates after every 20 steps and
the critic's gradient norm clipped at 1), with the fix most course solutions
made to its noise (Gaussian increments, one process per arm); and
``benchmark_template_noise``, the same with the template's noise as written
(uniform increments, one draw of the action's size added to every arm alike).
The quirks live here, not in agent.py. ``--dynamics unity`` runs it on the
Unity prefab's undamped arm (``reacher_env.DYNAMICS``). Probes of what else
differs from the original change one thing each: ``--numbers unity`` gives the
learner the build's 33 numbers and takes the build's actions (20 arms, as through
``unity_env.UnityEnvironment``); ``--hand-obs segment`` gives
the hand's columns as the original did (its local position in the lower
segment, always (0, 1, 0), so they carry nothing), and ``--goal-size`` and
``--goal-speed`` change the touch radius and the goal's motion. Each run lands
in results.json under ``reproduce/<variant><suffix>/seed<N>`` (see
:func:`run_key`) the moment it ends (a stop by Ctrl-C or SIGTERM records the
run so far, flagged ``stopped``).

    python benchmarks/reproduce_report.py --variant text --seeds 0 1 --episodes 300 [--threads 1] [--dynamics unity]
        [--hand-obs segment] [--goal-size 5] [--goal-speed 1]
    python benchmarks/reproduce_report.py --variant benchmark --seeds 0 1 2 --episodes 200 [--dynamics unity]
    python benchmarks/reproduce_report.py --variant benchmark_per_arm --numbers unity --seeds 0 --episodes 60 \
        --dynamics physx

The course recipes' runs land under ``reproduce/<variant>/<dynamics>/seed<N>``.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys

import gymnasium as gym
import numpy as np
import torch
from course import COURSE_RECIPES, HAND_OBS, NUMBERS, VARIANTS, UniformOUNoise, run_key
from dynamics_spec import make_dynamics

import agent as A
import reacher_env
import results
import training as T
import unity_env

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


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


class OneDrawForAllArms:
    """The template's noise on N arms: its process has the action's shape (4,), so ``act`` adds one draw to all.

    Args:
        noise: The process, of shape (A,).
        num_arms: N: each sample is that one draw repeated for N arms, (N, A).
    """

    def __init__(self, noise: A.OUNoise, num_arms: int) -> None:
        self.noise, self.num_arms = noise, num_arms

    @property
    def sigma(self) -> float:
        return self.noise.sigma

    @sigma.setter
    def sigma(self, value: float) -> None:
        self.noise.sigma = value

    def reset(self) -> None:
        self.noise.reset()

    def sample(self) -> np.ndarray:
        return np.tile(self.noise.sample(), (self.num_arms, 1))


class TimeLimitIsTerminal(gym.Wrapper):
    """Reports the time limit's cut as a termination, as the template's ``done`` taught its critic."""

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated or truncated, False, info


class VectorTimeLimitIsTerminal(gym.vector.VectorWrapper):
    """:class:`TimeLimitIsTerminal` for a vector env: each arm's truncation reported as its termination."""

    def step(self, actions):
        obs, rewards, terminated, truncated, info = self.env.step(actions)
        return obs, rewards, terminated | truncated, np.zeros_like(truncated), info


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


class VectorUnityNumbers(gym.vector.VectorWrapper):
    """The build's numbers on the port's arms: what ``unity_env.UnityEnvironment`` sends and takes, as a vector env.

    Observations through ``unity_env.unity_observation`` (Unity's axes and layout, the hand's constant columns),
    actions through ``unity_env.port_actions`` (torques about Unity's X and Z), so a learner meets the arm as the
    course's code meets it through the facade, inside ``training.train``'s loop.
    """

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return unity_env.unity_observation(obs), info

    def step(self, actions):
        obs, rewards, terminated, truncated, info = self.env.step(unity_env.port_actions(actions))
        return unity_env.unity_observation(obs), rewards, terminated, truncated, info


def template_env(dynamics: str = reacher_env.DEFAULT_DYNAMICS, hand_obs: str = "shoulder",
                 goal_size: float = reacher_env.GOAL_SIZE, goal_speed: float = reacher_env.GOAL_SPEED,
                 arms: int = 1, numbers: str = "port") -> gym.Env | gym.vector.VectorEnv:
    """The arm as the template saw it: the time limit terminal, and the probes' changes (see :func:`run_key`).

    With ``arms`` above 1, a vector env of that many arms (the course's version 2 has 20). With ``numbers="unity"``
    (20 arms only), the learner sees the build's observation and gives the build's actions.
    """
    if hand_obs not in HAND_OBS:
        raise ValueError(f"hand_obs must be 'shoulder' (ours) or 'segment' (the original's), got {hand_obs!r}")
    if numbers not in NUMBERS:
        raise ValueError(f"numbers must be 'port' or 'unity' (the build's, through unity_env), got {numbers!r}")
    settings = dict(dynamics=make_dynamics(dynamics), goal_size=goal_size, goal_speed=goal_speed)
    if arms > 1:
        envs = gym.make_vec(reacher_env.ENV_ID, num_envs=arms, vectorization_mode="vector_entry_point", **settings)
        if hand_obs == "segment":
            raise ValueError("hand_obs='segment' is a probe of one arm; the course recipes run with ours")
        return VectorTimeLimitIsTerminal(VectorUnityNumbers(envs) if numbers == "unity" else envs)
    if numbers == "unity":
        raise ValueError("numbers='unity' runs 20 arms, as the facade does; give a recipe of 20 arms")
    env = gym.make(reacher_env.ENV_ID, **settings)
    return TimeLimitIsTerminal(HandInSegmentFrame(env) if hand_obs == "segment" else env)


def template_agent(variant: str, seed: int) -> A.Agent:
    """The agent of ``variant``: a course recipe, or the ``report`` preset with a reading's fields; quirks included.

    The quirks: the template's initialisation (:func:`template_init`) and its uniform OU noise (for ``benchmark``,
    the per-arm Gaussian noise of :class:`agent.OUNoise` instead).
    """
    recipe = COURSE_RECIPES.get(variant)
    if recipe is not None:
        cfg, arms = A.DDPGConfig(**recipe.fields, seed=seed), recipe.arms
    elif variant in VARIANTS:
        cfg, arms = A.DDPGConfig.report(seed=seed, **VARIANTS[variant]), 1
    else:
        raise ValueError(f"unknown variant {variant!r}; expected one of {sorted([*VARIANTS, *COURSE_RECIPES])}")
    agent = A.Agent(33, 4, cfg, "cpu", num_arms=arms)
    # The template seeded each network and its target alike, so each pair starts equal.
    for net in (agent.actor, agent.actor_target):
        template_init(net, seed)
    for critics in (agent.critics, agent.critic_targets):  # one critic: the template's has no twin
        critic = critics.as_critics()[0]
        template_init(critic, seed + 1)
        critics.load_critic(0, critic)
    if recipe is None or recipe.template_noise:
        noise = UniformOUNoise((4,), seed + 3, cfg.ou_mu, cfg.ou_theta, cfg.ou_sigma)
        agent.noise = noise if arms == 1 else OneDrawForAllArms(noise, arms)
    return agent


def quirks(variant: str) -> list[str]:
    """What ``variant`` keeps of the template that this project fixed, for its record."""
    recipe = COURSE_RECIPES.get(variant)
    noise = "Gaussian OU increments, one process per arm" if recipe and not recipe.template_noise \
        else "uniform OU increments" + (", one draw for every arm" if recipe and recipe.arms > 1 else "")
    return [noise, "fan-out init", "time limit terminal"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variant", choices=sorted([*VARIANTS, *COURSE_RECIPES]), required=True)
    parser.add_argument("--seeds", type=int, nargs="+", required=True)
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--dynamics", default=reacher_env.DEFAULT_DYNAMICS,
                        help="a key of reacher_env.DYNAMICS, or a probe between them ('damped:joint_damping=40')")
    parser.add_argument("--hand-obs", choices=HAND_OBS, default="shoulder",
                        help="the hand's columns: ours (relative to the shoulder) or the original's (constant)")
    parser.add_argument("--numbers", choices=NUMBERS, default="port",
                        help="whose observation and actions the learner sees: the port's, or the Unity build's")
    parser.add_argument("--goal-size", type=float, default=reacher_env.GOAL_SIZE, help="the goal's diameter")
    parser.add_argument("--goal-speed", type=float, default=reacher_env.GOAL_SPEED,
                        help="the goal's most degrees a tick")
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    parser.add_argument("--progress", action="store_true", help="a progress bar on stderr, episode by episode")
    args = parser.parse_args()
    if args.episodes < 1 or args.threads < 1:
        parser.error("--episodes and --threads must be >= 1")
    probe = dict(dynamics=args.dynamics, hand_obs=args.hand_obs, goal_size=args.goal_size,
                 goal_speed=args.goal_speed, numbers=args.numbers)
    recipe = COURSE_RECIPES.get(args.variant)
    arms = recipe.arms if recipe else 1
    try:
        template_env(**probe, arms=arms).close()  # bad settings fail here, before any seed runs
    except ValueError as e:
        parser.error(str(e))
    torch.set_num_threads(args.threads)
    signal.signal(signal.SIGTERM, signal.default_int_handler)  # a kill records the run so far, as Ctrl-C does
    for seed in args.seeds:
        agent = template_agent(args.variant, seed)
        env = template_env(**probe, arms=arms)
        result = T.train(env, agent, args.episodes, checkpoint_dir=None, progress=args.progress)
        env.close()
        trailing = T.trailing_means(result.scores)
        entry = results.run_entry(
            result, agent.config, seed=seed, arms=arms, budget=args.episodes, dynamics=args.dynamics,
            command=" ".join(["python benchmarks/reproduce_report.py", *sys.argv[1:]]),
            variant=args.variant, hand_obs=args.hand_obs, numbers=args.numbers, goal_size=args.goal_size,
            goal_speed=args.goal_speed,
            quirks=quirks(args.variant),
            mean_at={str(n): round(float(trailing[n - 1]), 2) for n in (100, 200, 264) if len(trailing) >= n})
        key = run_key(args.variant, seed, **probe)
        results.save_result(args.results, key, entry)
        print(f"{key}: solved at {result.solved_episode} (ran {len(result.scores)} episodes, "
              f"{entry['wall_minutes']} min), trailing means {entry['mean_at']}", flush=True)


if __name__ == "__main__":
    main()
