"""Actor and Critic networks of DDPG (Lillicrap et al. 2015, arXiv:1509.02971).

Both take the raw observation and normalise it first with a per-feature mean
and standard deviation that live in the network as buffers (identity until the
agent sets them), so a saved ``state_dict`` is the whole policy: a fresh
``Actor`` that loads ``checkpoint_actor.pth`` acts exactly like the trained one.

Initialisation follows the paper: every layer but the last draws its weights
and biases from U(-1/sqrt(f), 1/sqrt(f)) with f the layer's fan-in (its number
of inputs; the course template used the number of outputs), and the last
layer draws from U(-3e-3, 3e-3), so that first actions and Q values are near 0.
"""

from __future__ import annotations

import math

import torch
from torch import nn

FINAL_INIT = 3e-3
"""Half-width of the uniform initialisation of each network's last layer."""
OBS_CLIP = 5.0
"""Standardised observations are clipped to [-5, 5] (rare states must not swamp a layer)."""


def init_layers(hidden: list[nn.Linear], final: nn.Linear, seed: int, final_init: float = FINAL_INIT) -> None:
    """Initialise layers as in the DDPG paper, from a generator seeded with ``seed``.

    Uses its own ``torch.Generator``: torch's global generator is neither
    reseeded nor advanced.

    Args:
        hidden: Layers initialised from U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
        final: Output layer, initialised from U(-final_init, final_init).
        seed: Seed of the initialisation.
        final_init: Half-width of the output layer's uniform initialisation.
    """
    gen = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for layer in hidden:
            bound = 1.0 / math.sqrt(layer.in_features)  # fan-in: inputs, weight.size(1)
            layer.weight.uniform_(-bound, bound, generator=gen)
            layer.bias.uniform_(-bound, bound, generator=gen)
        final.weight.uniform_(-final_init, final_init, generator=gen)
        final.bias.uniform_(-final_init, final_init, generator=gen)


def _linear(n_in: int, n_out: int) -> nn.Linear:
    """An uninitialised Linear layer (weights set by :func:`init_layers`)."""
    layer = nn.Linear(n_in, n_out, device="meta")
    return layer.to_empty(device="cpu")


class _Normalised(nn.Module):
    """A module whose input is an observation, standardised by buffers ``obs_mean``, ``obs_std``."""

    def __init__(self, state_size: int) -> None:
        super().__init__()
        if state_size < 1:
            raise ValueError(f"state_size must be >= 1, got {state_size}")
        self.state_size = state_size
        self.register_buffer("obs_mean", torch.zeros(state_size))
        self.register_buffer("obs_std", torch.ones(state_size))

    def set_normaliser(self, mean: torch.Tensor, std: torch.Tensor) -> None:
        """Standardise inputs as ``(state - mean) / std``; both (state_size,)."""
        self.obs_mean.copy_(mean)
        self.obs_std.copy_(std)

    def normalise(self, state: torch.Tensor) -> torch.Tensor:
        if state.shape[-1] != self.state_size:
            raise ValueError(f"expected states of size {self.state_size} in the last dimension, "
                             f"got shape {tuple(state.shape)}")
        return ((state - self.obs_mean) / self.obs_std).clamp(-OBS_CLIP, OBS_CLIP)


class Actor(_Normalised):
    """Deterministic policy mu(s): Linear-ReLU-Linear-ReLU-Linear-tanh.

    Args:
        state_size: Observation size S (33 for the Reacher).
        action_size: Action size A (4).
        seed: Seed of the weight initialisation (torch's global generator is untouched).
        fc1_units: Units of the first hidden layer.
        fc2_units: Units of the second hidden layer.
        final_init: Half-width of the last layer's uniform initialisation.
    """

    def __init__(self, state_size: int, action_size: int, seed: int,
                 fc1_units: int = 256, fc2_units: int = 128, final_init: float = FINAL_INIT) -> None:
        super().__init__(state_size)
        self.fc1 = _linear(state_size, fc1_units)
        self.fc2 = _linear(fc1_units, fc2_units)
        self.fc3 = _linear(fc2_units, action_size)
        init_layers([self.fc1, self.fc2], self.fc3, seed, final_init)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        """Map states (S,) or (B, S) to actions (A,) or (B, A) in [-1, 1]."""
        return self.from_standardised(self.normalise(state))

    def from_standardised(self, z: torch.Tensor) -> torch.Tensor:
        """:meth:`forward` on states already standardised by :meth:`normalise`: (B, S) -> (B, A).

        Lets a learner standardise a batch once for several networks.
        """
        return torch.tanh(self.preactivation(z))

    def preactivation(self, z: torch.Tensor) -> torch.Tensor:
        """The last layer's output before its tanh, on standardised states: (B, S) -> (B, A).

        A learner reads it to keep the tanh off its flat ends, where it passes almost no gradient.
        """
        x = torch.relu(self.fc1(z))
        x = torch.relu(self.fc2(x))
        return self.fc3(x)


class Critic(_Normalised):
    """Action value Q(s, a): the state through a layer, then the action joins.

    Linear-ReLU on the state, concatenate the action, Linear-ReLU, Linear to
    one value, as in the paper (actions enter at the second layer).

    Args:
        state_size: Observation size S.
        action_size: Action size A.
        seed: Seed of the weight initialisation (torch's global generator is untouched).
        fcs1_units: Units of the first (state-only) hidden layer.
        fc2_units: Units of the second hidden layer.
        final_init: Half-width of the last layer's uniform initialisation.
    """

    def __init__(self, state_size: int, action_size: int, seed: int,
                 fcs1_units: int = 256, fc2_units: int = 128, final_init: float = FINAL_INIT) -> None:
        super().__init__(state_size)
        self.action_size = action_size
        self.fcs1 = _linear(state_size, fcs1_units)
        self.fc2 = _linear(fcs1_units + action_size, fc2_units)
        self.fc3 = _linear(fc2_units, 1)
        init_layers([self.fcs1, self.fc2], self.fc3, seed, final_init)

    def forward(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Map states (S,) or (B, S) and actions (A,) or (B, A) to Q values (1,) or (B, 1)."""
        if action.shape[-1] != self.action_size or action.shape[:-1] != state.shape[:-1]:
            raise ValueError(f"actions must have shape {(*state.shape[:-1], self.action_size)} "
                             f"to match states {tuple(state.shape)}, got {tuple(action.shape)}")
        return self.from_standardised(self.normalise(state), action)

    def from_standardised(self, z: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """:meth:`forward` on states already standardised by :meth:`normalise`, unchecked: (B, S), (B, A) -> (B, 1).

        Lets a learner standardise a batch once for several networks.
        """
        xs = torch.relu(self.fcs1(z))
        x = torch.relu(self.fc2(torch.cat((xs, action), dim=-1)))
        return self.fc3(x)
