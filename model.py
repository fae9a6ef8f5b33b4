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
from typing import Any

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
        x = torch.relu(self.fc1(z))
        x = torch.relu(self.fc2(x))
        return torch.tanh(self.fc3(x))


class Critic(_Normalised):
    """Action value Q(s, a): the state through a layer, then the action joins.

    Linear-ReLU on the state, concatenate the action, Linear-ReLU, Linear to
    one value, as in the paper (actions enter at the second layer). The agent
    trains its critics as one :class:`Critics`, which computes the same Q
    faster; a ``Critic`` is one of them as a plain network, and its
    ``state_dict`` is one member's part of a :class:`Critics` checkpoint.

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
        _check_action(action, state, self.action_size)
        return self.from_standardised(self.normalise(state), action)

    def from_standardised(self, z: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """:meth:`forward` on states already standardised by :meth:`normalise`, unchecked: (B, S), (B, A) -> (B, 1)."""
        xs = torch.relu(self.fcs1(z))
        x = torch.relu(self.fc2(torch.cat((xs, action), dim=-1)))
        return self.fc3(x)


def _check_action(action: torch.Tensor, state: torch.Tensor, action_size: int) -> None:
    if action.shape[-1] != action_size or action.shape[:-1] != state.shape[:-1]:
        raise ValueError(f"actions must have shape {(*state.shape[:-1], action_size)} "
                         f"to match states {tuple(state.shape)}, got {tuple(action.shape)}")


class Critics(_Normalised):
    """K critics (:class:`Critic`) evaluated together: each layer is one batched product over the K.

    TD3's twin critics see the same batch, so their layers run as one
    ``torch.baddbmm`` on weights stacked (K, in, out), instead of K times the
    per-call overhead of small products. The second layer's weight is kept
    in two parts, the state features' (K, H1, H2) and the action's (K, A, H2),
    which add up to ``Critic``'s ``fc2`` on the concatenation, without the
    copy that concatenating costs, and let an actor's backward pass skip the
    state features' gradient that it never needs.

    A ``state_dict`` is the K critics' own, under keys ``0.fcs1.weight``,
    ..., ``1.fcs1.weight``, ... (each member's :class:`Critic` keys, as a
    ``torch.nn.ModuleList`` of them would save), so a checkpoint needs no
    knowledge of the stacking. :meth:`as_critics` gives each as a :class:`Critic`
    (copies), :meth:`load_critic` sets one.

    Args:
        state_size: Observation size S.
        action_size: Action size A.
        seeds: One initialisation seed per critic; critic i starts as ``Critic(..., seeds[i], ...)``.
        fcs1_units: Units H1 of the first (state-only) hidden layer.
        fc2_units: Units H2 of the second hidden layer.
        final_init: Half-width of the last layer's uniform initialisation.
    """

    _PARTS = ("w1", "b1", "w2s", "w2a", "b2", "w3", "b3")

    def __init__(self, state_size: int, action_size: int, seeds: tuple[int, ...] | list[int],
                 fcs1_units: int = 256, fc2_units: int = 128, final_init: float = FINAL_INIT) -> None:
        super().__init__(state_size)
        if len(seeds) < 1:
            raise ValueError("Critics needs at least one seed, one per critic")
        self.action_size, self.units = action_size, (fcs1_units, fc2_units)
        members = [Critic(state_size, action_size, s, fcs1_units, fc2_units, final_init) for s in seeds]
        for name, parts in zip(self._PARTS, zip(*map(self._split, members), strict=True), strict=True):
            self.register_parameter(name, nn.Parameter(torch.stack(parts)))
        self.register_state_dict_post_hook(Critics._to_members)
        self.register_load_state_dict_pre_hook(Critics._from_members)

    def __len__(self) -> int:
        return self.w1.shape[0]

    def forward(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Map states (B, S) and actions (B, A) to every critic's Q values, (K, B, 1)."""
        if state.dim() != 2:
            raise ValueError(f"expected states of shape (B, {self.state_size}), got {tuple(state.shape)}")
        _check_action(action, state, self.action_size)
        return self.from_standardised(self.normalise(state), action)

    def from_standardised(self, z: torch.Tensor, action: torch.Tensor, first: int | None = None) -> torch.Tensor:
        """:meth:`forward` on states standardised by :meth:`normalise`, unchecked: (B, S), (B, A) -> (K, B, 1).

        Args:
            z: Standardised states (B, S), the same for every critic.
            action: Actions (B, A).
            first: Evaluate only the first ``first`` critics (default: all K), e.g. 1 for the actor's loss.
        """
        k = len(self) if first is None else first
        batch = (k, *z.shape)
        x = torch.relu(torch.baddbmm(self.b1[:k], z.expand(batch), self.w1[:k]))
        a = action.expand(k, *action.shape)
        x = torch.relu(torch.baddbmm(torch.baddbmm(self.b2[:k], a, self.w2a[:k]), x, self.w2s[:k]))
        return torch.baddbmm(self.b3[:k], x, self.w3[:k])

    # --- members, and the checkpoint's per-critic layout -----------------------------
    @staticmethod
    def _split(critic: Critic) -> tuple[torch.Tensor, ...]:
        """A Critic's weights in the stacked layout (in, out), in ``_PARTS`` order."""
        h1 = critic.fcs1.out_features
        w2 = critic.fc2.weight.detach().t()
        return (critic.fcs1.weight.detach().t(), critic.fcs1.bias.detach()[None], w2[:h1], w2[h1:],
                critic.fc2.bias.detach()[None], critic.fc3.weight.detach().t(), critic.fc3.bias.detach()[None])

    def _member_state(self, i: int) -> dict[str, torch.Tensor]:
        """Critic i's ``state_dict`` (a Critic's keys, detached copies)."""
        w1, b1, w2s, w2a, b2, w3, b3 = (getattr(self, name)[i].detach() for name in self._PARTS)
        return {"obs_mean": self.obs_mean.clone(), "obs_std": self.obs_std.clone(),
                "fcs1.weight": w1.t().contiguous(), "fcs1.bias": b1[0].clone(),
                "fc2.weight": torch.cat((w2s, w2a)).t().contiguous(), "fc2.bias": b2[0].clone(),
                "fc3.weight": w3.t().contiguous(), "fc3.bias": b3[0].clone()}

    def as_critics(self) -> list[Critic]:
        """Each critic as a separate :class:`Critic`: copies, which the agent's training does not see."""
        critics = [Critic(self.state_size, self.action_size, 0, *self.units) for _ in range(len(self))]
        for i, critic in enumerate(critics):
            critic.load_state_dict(self._member_state(i))
        return [critic.to(self.w1.device) for critic in critics]

    def load_critic(self, i: int, critic: Critic) -> None:
        """Copy ``critic``'s weights into critic i (its normaliser stays this module's)."""
        with torch.no_grad():
            for name, part in zip(self._PARTS, self._split(critic), strict=True):
                getattr(self, name)[i].copy_(part)

    __iter__ = None  # not iterable: a loop over copies would hide that writes to them go nowhere

    @staticmethod
    def _to_members(module: Critics, state: dict[str, Any], prefix: str, _metadata: Any) -> None:
        for name in (*Critics._PARTS, "obs_mean", "obs_std"):
            del state[prefix + name]
        for i in range(len(module)):
            state.update({f"{prefix}{i}.{key}": value for key, value in module._member_state(i).items()})

    @staticmethod
    def _from_members(module: Critics, state: dict[str, Any], prefix: str, _metadata: Any, _strict: bool,
                      _missing: list[str], _unexpected: list[str], error_msgs: list[str]) -> None:
        """Turn the K critics' keys (``0.fcs1.weight``, ...) into the stacked parameters, in place."""
        keys = [k for k in state if k.startswith(prefix)]
        members = sorted({k[len(prefix):].split(".", 1)[0] for k in keys})
        expected = [str(i) for i in range(len(module))]
        if members != expected:
            error_msgs.append(f"expected the state_dicts of {len(module)} critic(s), under keys "
                              f"{', '.join(f'{i}.*' for i in expected)}; got keys {sorted(keys)[:4]}...")
            return
        stacked: dict[str, list[torch.Tensor]] = {name: [] for name in Critics._PARTS}
        for i in expected:
            member = {k[len(prefix) + len(i) + 1:]: state.pop(k) for k in keys if k.startswith(f"{prefix}{i}.")}
            critic = Critic(module.state_size, module.action_size, 0, *module.units)
            try:
                critic.load_state_dict(member, strict=True)
            except RuntimeError as err:
                error_msgs.append(f"critic {i}: {err}")
                return
            for name, part in zip(Critics._PARTS, Critics._split(critic), strict=True):
                stacked[name].append(part)
            state[prefix + "obs_mean"], state[prefix + "obs_std"] = critic.obs_mean, critic.obs_std
        state.update({prefix + name: torch.stack(parts) for name, parts in stacked.items()})
