"""The course's own code as this project rebuilds it, and the course's published figures.

What ``reproduce_report.py`` runs, ``probe_dynamics.py`` plays and the report reads: the recipes' configs
(the original report's two readings of the template, the template as written, the "Benchmark
Implementation"), the template's OU noise, the results keys of their runs, and the random scores that
public notebooks of the course print.
"""

from __future__ import annotations

import dataclasses

import numpy as np

import agent as A
import reacher_env

VARIANTS: dict[str, dict] = {
    "text": dict(learn_every=5, ou_sigma=0.1),
    "table": dict(learn_every=4, ou_sigma=0.01),
}
"""The report's schedule and noise: as its text gives them, and as its table does."""
TEMPLATE: dict = dict(
    relabel_share=0.0, relabel_achieved=0.0, twin_critics=False, target_noise=0.0, policy_delay=1,
    actor_units=(400, 300), critic_units=(400, 300), lr_actor=1e-4, lr_critic=1e-3, weight_decay=0.0,
    batch_size=128, buffer_size=100_000, gamma=0.99, tau=1e-3, ou_mu=0.0, ou_theta=0.15, ou_sigma=0.2,
    ou_sigma_decay=1.0, ou_sigma_min=0.0, normalize_obs=False, critic_grad_clip=0.0,
    learn_every=1, learn_updates=1,
    warmup=129,  # the template learns once the buffer holds more than a batch: len(memory) > 128
)
"""The course template's ``ddpg_agent.py`` and ``model.py`` as ``DDPGConfig`` fields."""
BENCHMARK: dict = dict(TEMPLATE, learn_every=20, learn_updates=10, critic_grad_clip=1.0)
"""The "Benchmark Implementation" page's amendments to the template: 10 updates after every 20 steps, the
critic's gradient norm clipped at 1 (its third amendment, 20 arms into one buffer, is the recipe's ``arms``)."""
BENCHMARK_PER_ARM: dict = dict(BENCHMARK, learn_updates=200)
"""The page read per arm, as course solutions commonly run it: the template's ``step`` called once for each of the
20 arms, each call making 10 updates every 20 steps, so 200 updates a phase. Here the 200 follow the phase's 20
samples; there each arm's 10 followed its own sample."""


@dataclasses.dataclass(frozen=True)
class Recipe:
    """One of the course's own recipes: the template's fields, how many arms, and which noise."""

    fields: dict
    """``DDPGConfig`` fields, all of them given (the template's defaults are not this project's)."""
    arms: int
    """Arms into one shared buffer (1, or the course's version 2's 20)."""
    template_noise: bool
    """The template's OU noise as written (uniform increments, one draw for all arms), else Gaussian per arm."""


COURSE_RECIPES: dict[str, Recipe] = {
    "template": Recipe(TEMPLATE, 1, True),
    "benchmark": Recipe(BENCHMARK, 20, False),
    "benchmark_template_noise": Recipe(BENCHMARK, 20, True),
    "benchmark_per_arm": Recipe(BENCHMARK_PER_ARM, 20, False),
}
"""The course's recipes, by ``--variant`` (see the module's docstring)."""
HAND_OBS = ("shoulder", "segment")
"""The hand's observation columns: ours (relative to the shoulder), or the original's (constant, see below)."""
NUMBERS = ("port", "unity")
"""Whose numbers the learner sees: the port's observation and actions, or the build's (``unity_env``'s map)."""


class UniformOUNoise(A.OUNoise):
    """The template's OU noise: increments ``sigma * U(0, 1)``, not Gaussian, so its mean drifts positive."""

    def sample(self) -> np.ndarray:
        x = self.state
        x += self.theta * (self.mu - x) + self.sigma * self.rng.random(x.shape)
        return x.copy()


def run_key(variant: str, seed: int, dynamics: str = reacher_env.DEFAULT_DYNAMICS, hand_obs: str = "shoulder",
            goal_size: float = reacher_env.GOAL_SIZE, goal_speed: float = reacher_env.GOAL_SPEED,
            numbers: str = "port") -> str:
    """The results.json key of one run: each probe setting that differs from the env's default adds a suffix.

    The course's recipes (:data:`COURSE_RECIPES`) name the dynamics as a level of their own; the report's
    readings, recorded before them, as a suffix.

    >>> run_key("text", 0), run_key("text", 1, dynamics="unity"), run_key("table", 2, goal_size=10.0)
    ('reproduce/text/seed0', 'reproduce/text_unity/seed1', 'reproduce/table_goal_size10/seed2')
    >>> run_key("benchmark", 0), run_key("template", 1, dynamics="unity")
    ('reproduce/benchmark/damped/seed0', 'reproduce/template/unity/seed1')
    >>> run_key("benchmark_per_arm", 0, dynamics="physx", numbers="unity")
    'reproduce/benchmark_per_arm_unity_numbers/physx/seed0'
    """
    suffix = "" if numbers == "port" else f"_{numbers}_numbers"
    suffix += "" if hand_obs == "shoulder" else f"_hand_{hand_obs}"
    suffix += "" if goal_size == reacher_env.GOAL_SIZE else f"_goal_size{goal_size:g}"
    suffix += "" if goal_speed == reacher_env.GOAL_SPEED else f"_goal_speed{goal_speed:g}"
    if variant in COURSE_RECIPES:
        return f"reproduce/{variant}{suffix}/{dynamics}/seed{seed}"
    dyn = "" if dynamics == reacher_env.DEFAULT_DYNAMICS else f"_{dynamics}"
    return f"reproduce/{variant}{dyn}{suffix}/seed{seed}"


PUBLIC_RANDOM = (0.0, 0.077, 0.098, 0.13, 0.13, 0.15, 0.30, 0.35, 0.42, 0.50)
"""A random episode's score as ten public notebooks of the course print it, on the Unity build
(``../shared/reference.md``: the mean over the arms where the notebook ran the 20-arm build)."""
FIT_LEVEL = 0.05
"""A dynamics fits when the public ten are at least this likely to be as low, and as high, as they are."""
