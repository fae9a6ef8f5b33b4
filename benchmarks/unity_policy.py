"""A policy trained on Unity's Reacher, played through the facade: how near the port's arm is to Unity's.

Loads an actor trained on the course's Unity build (the network of a public 20-arm DDPG solution: ``fc1`` Linear
33 -> 400, ``bn1`` BatchNorm1d(400) with its running statistics, ReLU, ``fc2`` 400 -> 300, ReLU, ``fc3`` 300 -> 4,
tanh), with its weights unmodified, and plays it greedily through ``unity_env.UnityEnvironment``, which sends it
Unity's 33 numbers and takes its actions as Unity's torques. It plays ``--arms`` arms x ``--episodes`` episodes on
each dynamics, prints each one's mean score, and records each run in the results file under
``transfer/<dynamics>``. The issue's target for ``../shared/unity_policies/ddpg_20arm_actor.pth`` on the default
dynamics is 36 (its Unity training log's last ten episodes: 37.7-38.9, with noise).

``--map`` probes the map between the frames instead (``unity_env``'s docstring derives it): the actor plays the
port's env through another conversion of its numbers and actions (:data:`MAPS`), recorded under
``transfer_map/<map>/<dynamics>``. Only the facade's map should score high.

The checkpoint is not the project's (it stays in ``../shared``): this is a benchmark, not a test.

    python benchmarks/unity_policy.py --actor ../shared/unity_policies/ddpg_20arm_actor.pth [--dynamics damped unity]
        [--map facade rotation ...]
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import time
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import torch
from torch import nn

import reacher_env
import results
import unity_env

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET = 36.0
"""The issue's bar on the default dynamics for the shared DDPG actor (moonshot: 38, its Unity score)."""
TOLERATED_MISSING = frozenset({"bn1.num_batches_tracked"})
"""Keys a checkpoint may lack: it predates BatchNorm's ``num_batches_tracked``, which eval mode does not use."""


class UnityActor(nn.Module):
    """The Unity-trained actor's network: 33 -> 400 (BatchNorm, ReLU) -> 300 (ReLU) -> 4 (tanh).

    Its input is Unity's 33 numbers (``unity_env.UNITY_OBS_LAYOUT``), its output Unity's 4 actions. Use it in
    eval mode: the BatchNorm then applies the running statistics it was trained with.
    """

    def __init__(self, state_size: int = reacher_env.OBS_SIZE, action_size: int = reacher_env.ACTION_SIZE,
                 fc1_units: int = 400, fc2_units: int = 300) -> None:
        super().__init__()
        self.fc1 = nn.Linear(state_size, fc1_units)
        self.bn1 = nn.BatchNorm1d(fc1_units)
        self.fc2 = nn.Linear(fc1_units, fc2_units)
        self.fc3 = nn.Linear(fc2_units, action_size)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        """Actions in [-1, 1], (B, 4), for states (B, 33)."""
        x = torch.relu(self.bn1(self.fc1(state)))
        return torch.tanh(self.fc3(torch.relu(self.fc2(x))))


def load_actor(path: str | os.PathLike) -> UnityActor:
    """The actor whose ``state_dict`` is saved at ``path``, in eval mode, on the CPU.

    Loads with ``torch.load(path, weights_only=True)``, strictly: every key must match in name and shape, and only
    :data:`TOLERATED_MISSING` may be missing.

    Raises:
        ValueError: the file holds no ``state_dict``, or one with other keys or shapes.
    """
    state = torch.load(path, weights_only=True, map_location="cpu")
    if not isinstance(state, dict):
        raise ValueError(f"{path}: expected a state_dict of the actor, got {type(state).__name__}")
    actor = UnityActor()
    expected = actor.state_dict()
    missing = sorted(set(expected) - set(state) - TOLERATED_MISSING)
    unexpected = sorted(set(state) - set(expected))
    wrong = sorted(k for k in set(state) & set(expected) if tuple(state[k].shape) != tuple(expected[k].shape))
    if missing or unexpected or wrong:
        shapes = ", ".join(f"{k} {tuple(state[k].shape)} (expected {tuple(expected[k].shape)})" for k in wrong)
        raise ValueError(f"{path} is not the Unity actor's state_dict (fc1 33->400, bn1 400, fc2 400->300, "
                         f"fc3 300->4): missing {missing}, unexpected {unexpected}, wrong shapes [{shapes}]")
    actor.load_state_dict({**expected, **state})  # strict: the tolerated keys keep their fresh values
    return actor.eval()


def play(actor: nn.Module, dynamics: str, arms: int = 20, episodes: int = 5, seed: int = 0) -> np.ndarray:
    """Scores of ``actor`` played greedily through the facade, as the course's loop plays: (episodes, arms).

    Args:
        actor: Maps Unity's states (N, 33) to Unity's actions (N, 4); in eval mode.
        dynamics: The arm's ``dynamics`` (a key of ``reacher_env.DYNAMICS``).
        arms: Agents N in the one env.
        episodes: Episodes played one after another (later resets continue each agent's generator).
        seed: The facade's seed (agent i starts as the port's env reset with ``seed + i``).
    """
    env = unity_env.UnityEnvironment(num_agents=arms, seed=seed, dynamics=dynamics)
    brain_name = env.brain_names[0]
    scores = np.zeros((episodes, arms))
    for episode in range(episodes):
        info = env.reset(train_mode=True)[brain_name]
        while True:
            with torch.no_grad():
                actions = actor(torch.as_tensor(info.vector_observations)).numpy()
            info = env.step(actions)[brain_name]
            scores[episode] += info.rewards
            if np.any(info.local_done):
                break
    env.close()
    return scores


class FrameMap(NamedTuple):
    """A candidate map from the port's frame to Unity's, for :func:`convert` (a probe of ``unity_env``'s map)."""

    axes: tuple[tuple[float, ...], ...]
    """``M``: a port position ``p`` is ``M @ p`` in Unity's axes."""
    axial_sign: float
    """Angular velocities, quaternions' vector parts and torques map by ``axial_sign * M``."""
    speed_sign: float
    """The goal's speed (column 32) is sent times this."""
    com: bool
    """The lower segment's velocity at the build's centre of mass (True) or at its capsule's centre."""


_S = tuple(map(tuple, unity_env.UNITY_AXES.tolist()))
MAPS: dict[str, FrameMap | None] = {
    "facade": None,  # unity_env's own: the reflection S, axial quantities negated
    "reflection": FrameMap(_S, -1.0, 1.0, True),
    "no-axial-negation": FrameMap(_S, 1.0, 1.0, True),
    "rotation": FrameMap(((1, 0, 0), (0, 0, 1), (0, -1, 0)), 1.0, 1.0, True),
    "mirror-task": FrameMap(((1, 0, 0), (0, 0, 1), (0, -1, 0)), 1.0, -1.0, True),
    "capsule-centre": FrameMap(_S, -1.0, 1.0, False),
}
"""The maps ``--map`` plays: the facade's; the same written as a :class:`FrameMap` (it plays as the facade does);
the reflection without the axial sign; a proper rotation ``u = (x, z, -y)``; that rotation with the goal's speed
negated too (the mirror image of the task); the facade's map with the lower segment's velocity at its capsule's
centre."""


def convert(obs: np.ndarray, frame: FrameMap) -> np.ndarray:
    """Unity's 33 numbers from the port's observations (N, 33) under the candidate map ``frame``."""
    m, sign = np.array(frame.axes, dtype=np.float64), frame.axial_sign
    o = np.asarray(obs, dtype=np.float64)
    out = np.empty_like(o)
    rest = np.broadcast_to(unity_env.UNITY_REST_QUAT, (len(o), 4))
    for start, seg in ((0, "upper_arm"), (13, "lower_arm")):
        centre, quat = o[:, reacher_env.OBS[f"{seg}_pos"]], o[:, reacher_env.OBS[f"{seg}_quat"]]
        spin, speed = o[:, reacher_env.OBS[f"{seg}_angvel"]], o[:, reacher_env.OBS[f"{seg}_vel"]]
        if seg == "lower_arm" and frame.com:
            lever = unity_env.UNITY_LOWER_COM_SHIFT / (reacher_env.HAND_DEPTH - reacher_env.LOWER_ARM_CENTRE)
            speed = speed + np.cross(spin, lever * (o[:, reacher_env.OBS["hand_pos"]] - centre))
        out[:, start:start + 3] = centre @ m.T
        motion = np.concatenate([sign * quat[:, 1:] @ m.T, quat[:, :1]], axis=1)
        out[:, start + 3:start + 7] = unity_env._quat_mul_xyzw(motion, rest)
        out[:, start + 7:start + 10] = sign * spin @ m.T
        out[:, start + 10:start + 13] = speed @ m.T
    out[:, 26:29] = o[:, reacher_env.OBS["goal_pos"]] @ m.T
    out[:, 29:32] = unity_env.UNITY_HAND_LOCAL
    out[:, 32:33] = frame.speed_sign * o[:, reacher_env.OBS["goal_speed"]]
    return out.astype(np.float32)


def convert_actions(actions: np.ndarray, frame: FrameMap) -> np.ndarray:
    """The port's actions (N, 4) for Unity's torques about X and Z under ``frame``: ``tau_p = sign * M^T tau_u``."""
    m, a = np.array(frame.axes, dtype=np.float64), np.asarray(actions, dtype=np.float64)
    zero = np.zeros(len(a))
    torques = [frame.axial_sign * np.stack([a[:, i], zero, a[:, i + 1]], axis=1) @ m for i in (0, 2)]
    return np.concatenate([t[:, :2] for t in torques], axis=1)


def play_map(actor: nn.Module, dynamics: str, frame: FrameMap, arms: int = 20, episodes: int = 5,
             seed: int = 0) -> np.ndarray:
    """As :func:`play`, on the port's vector env seeded alike, with ``frame``'s conversions: (episodes, arms)."""
    envs = reacher_env.ReacherVectorEnv(arms, dynamics=dynamics)
    scores = np.zeros((episodes, arms))
    for episode in range(episodes):
        obs, _ = envs.reset(seed=seed if episode == 0 else None)
        while True:
            with torch.no_grad():
                actions = actor(torch.as_tensor(convert(obs, frame))).numpy()
            obs, rewards, _, truncated, _ = envs.step(convert_actions(actions, frame))
            scores[episode] += rewards
            if truncated.any():
                break
    envs.close()
    return scores


def sha256(path: str | os.PathLike) -> str:
    """The file's SHA-256, hex: which weights a record scored."""
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actor", required=True, help="the Unity-trained actor's state_dict (.pth)")
    parser.add_argument("--dynamics", nargs="+", default=sorted(reacher_env.DYNAMICS),
                        choices=sorted(reacher_env.DYNAMICS), help="the arm's dynamics to play on (default: all)")
    parser.add_argument("--arms", type=int, default=20)
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0, help="the facade's seed")
    parser.add_argument("--map", nargs="+", default=["facade"], choices=list(MAPS),
                        help="probe: the maps between the frames to play (default: the facade's; see MAPS)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--results", default=os.path.join(ROOT, "results.json"))
    args = parser.parse_args(argv)
    if args.arms < 1 or args.episodes < 1:
        parser.error("--arms and --episodes must be at least 1")
    torch.set_num_threads(args.threads)
    command = " ".join(["python benchmarks/unity_policy.py", *(sys.argv[1:] if argv is None else argv)])
    actor = load_actor(args.actor)
    digest = sha256(args.actor)
    for name, dynamics in ((name, dynamics) for name in args.map for dynamics in args.dynamics):
        t0 = time.perf_counter()
        frame = MAPS[name]
        if frame is None:
            scores, key = play(actor, dynamics, args.arms, args.episodes, args.seed), f"transfer/{dynamics}"
        else:
            scores = play_map(actor, dynamics, frame, args.arms, args.episodes, args.seed)
            key = f"transfer_map/{name}/{dynamics}"
        episode_means = scores.mean(axis=1)
        entry = {"kind": "transfer", "actor": os.path.basename(args.actor), "actor_sha256": digest,
                 "dynamics": dynamics, "map": name, "arms": args.arms, "episodes": args.episodes, "seed": args.seed,
                 "mean": round(float(episode_means.mean()), 2), "std": round(float(episode_means.std()), 2),
                 "episode_means": [round(float(s), 3) for s in episode_means],
                 "scores": [[round(float(s), 2) for s in row] for row in scores],
                 "default": dynamics == reacher_env.DEFAULT_DYNAMICS, "target": TARGET,
                 "wall_seconds": round(time.perf_counter() - t0, 1), **results.provenance(command)}
        results.save_result(args.results, key, entry)
        bar = f" (target {TARGET:g})" if dynamics == reacher_env.DEFAULT_DYNAMICS and frame is None else ""
        print(f"{key}: mean score {entry['mean']:.2f}{bar} over {args.episodes} episodes of "
              f"{args.arms} arms; episode means {', '.join(f'{s:.2f}' for s in episode_means)}", flush=True)
    print(f"machine: {results.machine_info()}")


if __name__ == "__main__":
    main()
