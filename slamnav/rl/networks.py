"""Actor, critic and Q-networks (thesis §3.1, §3.2, §5.1, §6.1).

Actor ``pi(s; theta_pi)`` (§5.1, Fig. 5.2a): ``len(hidden)`` fully connected ReLU layers
(thesis: 3 x 512), then a linear layer whose outputs ``z`` are squashed into the action
box ``[low, high]``. The thesis squashes the linear velocity with a sigmoid and the
angular velocity with a tanh, then multiplies by the limits: ``v = 0.25 sigmoid(z_v)``,
``omega = 1 tanh(z_omega)``. This module generalises it per action dimension:

* ``"sigmoid"``: ``a = low + (high - low) sigmoid(z)``  (thesis v when low = 0, high = 0.25);
* ``"tanh"``:    ``a = mid + half tanh(z)`` with ``mid = (high + low)/2``,
  ``half = (high - low)/2``  (thesis omega when low = -1, high = 1; Pendulum: [-2, 2]).

``output_activations="auto"`` (default) picks ``"sigmoid"`` for a dimension whose lower
bound is exactly 0 (a one-sided range like "no reversing") and ``"tanh"`` otherwise, so
the navigation bounds ``low=(0, -1), high=(0.25, 1)`` give exactly the thesis's
``("sigmoid", "tanh")``; a tuple such as ``("sigmoid", "tanh")`` chooses explicitly. Both
are computed with one tanh, using ``sigmoid(z) = (1 + tanh(z/2)) / 2``, i.e.
``low + (high-low) sigmoid(z) = mid + half tanh(z/2)``. Both cover the whole box; they
differ in where ``z = 0`` lands (sigmoid: the middle of [0, high] = 0.125 m/s for v).

Critic ``Q(s, a; theta_Q)`` (§5.1, Fig. 5.2b, eq. 5.2): ReLU layers of the same sizes, the
action concatenated to the input of hidden layer ``action_layer`` (1 = the second layer,
as in the thesis and the DDPG paper: the first layer sees the state alone), and a linear
output ``y = w x + b``.

Initialisation (§6.1): hidden weights and biases ``~ U(-1/sqrt(f), 1/sqrt(f))`` with ``f``
the layer's fan-in; output weights and biases ``~ U(-3e-3, 3e-3)`` so initial actions
and Q-values are near zero. All draws come from an explicit ``torch.Generator``.

Normalisation, per network: ``"none"``; ``"layer"`` (eq. 5.12-5.13, layer norm after every
hidden linear layer, before the ReLU -- needed by parameter-space noise, §5.3);
``"batch"`` (Algorithm 7, §5.1.1, batch norm after the hidden linear layers; in the
critic only on the layers before the action joins, as in the DDPG paper).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import torch
from torch import nn

from slamnav.rl.config import NORMS, learner_rules, require_buffer_holds_a_batch  # noqa: F401  (re-exported)

__all__ = ["Actor", "Critic", "QNetwork", "init_fan_in_", "init_uniform_", "NORMS", "soft_tensors", "soft_update_",
           "learner_rules", "require_buffer_holds_a_batch"]



def init_uniform_(layer: nn.Linear, bound: float, generator: torch.Generator | None) -> None:
    """Weights and bias of ``layer`` ~ U(-bound, bound)."""
    with torch.no_grad():
        layer.weight.uniform_(-bound, bound, generator=generator)
        layer.bias.uniform_(-bound, bound, generator=generator)


def init_fan_in_(layer: nn.Linear, generator: torch.Generator | None) -> None:
    """§6.1 hidden-layer init: U(-1/sqrt(f), 1/sqrt(f)), f = fan-in."""
    init_uniform_(layer, 1.0 / math.sqrt(layer.in_features), generator)


def _linear(n_in: int, n_out: int) -> nn.Linear:
    """An uninitialised ``nn.Linear`` (built on the meta device so that torch's default
    init does not draw from -- and advance -- the global generator); callers initialise it."""
    return nn.Linear(n_in, n_out, device="meta").to_empty(device="cpu")


def _check_hidden(hidden: Sequence[int]) -> tuple[int, ...]:
    hidden = tuple(int(h) for h in hidden)
    if len(hidden) == 0 or any(h < 1 for h in hidden):
        raise ValueError(f"hidden must be a non-empty tuple of positive sizes, got {hidden}")
    return hidden


def _norm_layer(kind: str, width: int) -> nn.Module:
    if kind == "layer":
        return nn.LayerNorm(width)
    if kind == "batch":
        return nn.BatchNorm1d(width)
    return nn.Identity()


class Actor(nn.Module):
    """Deterministic policy ``a = pi(s)`` with outputs squashed into ``[low, high]`` (§5.1)."""

    def __init__(
        self,
        obs_dim: int,
        action_low: Sequence[float],
        action_high: Sequence[float],
        hidden: Sequence[int] = (512, 512, 512),
        norm: str = "none",
        output_activations: str | Sequence[str] = "auto",
        generator: torch.Generator | None = None,
        output_init: float = 3e-3,
    ):
        super().__init__()
        low = np.asarray(action_low, dtype=np.float64).reshape(-1)
        high = np.asarray(action_high, dtype=np.float64).reshape(-1)
        if low.shape != high.shape or low.size == 0 or not np.all(np.isfinite(low) & np.isfinite(high)):
            raise ValueError("action_low/action_high must be finite arrays of the same shape")
        if np.any(high <= low):
            raise ValueError("action_high must be > action_low in every dimension")
        if obs_dim < 1:
            raise ValueError(f"obs_dim must be >= 1, got {obs_dim}")
        if norm not in NORMS:
            raise ValueError(f"norm must be one of {NORMS}, got {norm!r}")
        hidden = _check_hidden(hidden)
        if output_activations == "auto":
            acts = tuple("sigmoid" if lo == 0.0 else "tanh" for lo in low)
        else:
            acts = tuple(output_activations)
            if len(acts) != low.size or any(a not in ("sigmoid", "tanh") for a in acts):
                raise ValueError(f"output_activations must be 'auto' or {low.size} of 'sigmoid'/'tanh', got {acts}")
        self.obs_dim, self.action_dim = int(obs_dim), int(low.size)
        self.hidden_sizes, self.norm, self.output_activations = hidden, norm, acts
        widths = (self.obs_dim,) + hidden
        self.layers = nn.ModuleList(_linear(widths[i], widths[i + 1]) for i in range(len(hidden)))
        self.norms = nn.ModuleList(_norm_layer(norm, h) for h in hidden)
        self.out = _linear(hidden[-1], self.action_dim)
        for layer in self.layers:
            init_fan_in_(layer, generator)
        init_uniform_(self.out, output_init, generator)
        # a = mid + half * tanh(k z), k = 1/2 for sigmoid dimensions (see module docstring).
        k = np.array([0.5 if a == "sigmoid" else 1.0 for a in acts])
        self.register_buffer("act_low", torch.tensor(low, dtype=torch.float32))
        self.register_buffer("act_high", torch.tensor(high, dtype=torch.float32))
        self.register_buffer("act_mid", torch.tensor((high + low) / 2, dtype=torch.float32))
        self.register_buffer("act_half", torch.tensor((high - low) / 2, dtype=torch.float32))
        self.register_buffer("pre_scale", torch.tensor(k, dtype=torch.float32))
        self._any_sigmoid = bool(np.any(k != 1.0))
        self._use_norm = norm != "none"

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        x = obs
        for i, layer in enumerate(self.layers):
            x = layer(x)
            if self._use_norm:
                x = self.norms[i](x)
            x = torch.relu_(x)
        z = self.out(x)
        if self._any_sigmoid:
            z = z * self.pre_scale
        return torch.addcmul(self.act_mid, self.act_half, torch.tanh(z))

    def perturbable(self) -> list[bool]:
        """For each of ``self.parameters()``: may parameter-space noise perturb it?

        Layer-norm gains and biases are excluded (§5.3: layer norm keeps every layer's
        output at zero mean / unit variance so one perturbation scale fits all layers).
        """
        skip = {id(p) for m in self.modules() if isinstance(m, nn.LayerNorm) for p in m.parameters()}
        return [id(p) not in skip for p in self.parameters()]


class Critic(nn.Module):
    """Action-value ``Q(s, a)``; the action joins at hidden layer ``action_layer`` (§5.1)."""

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        hidden: Sequence[int] = (512, 512, 512),
        action_layer: int = 1,
        norm: str = "none",
        generator: torch.Generator | None = None,
        output_init: float = 3e-3,
    ):
        super().__init__()
        hidden = _check_hidden(hidden)
        if obs_dim < 1 or action_dim < 1:
            raise ValueError("obs_dim and action_dim must be >= 1")
        if not (0 <= action_layer < len(hidden)):
            raise ValueError(f"action_layer must lie in [0, {len(hidden) - 1}], got {action_layer}")
        if norm not in NORMS:
            raise ValueError(f"norm must be one of {NORMS}, got {norm!r}")
        self.obs_dim, self.action_dim, self.action_layer = int(obs_dim), int(action_dim), int(action_layer)
        self.hidden_sizes, self.norm = hidden, norm
        widths = (self.obs_dim,) + hidden
        self.layers = nn.ModuleList(
            _linear(widths[i] + (self.action_dim if i == action_layer else 0), widths[i + 1])
            for i in range(len(hidden))
        )
        # Batch norm only before the action joins (DDPG paper); layer norm everywhere.
        self.norms = nn.ModuleList(
            _norm_layer(norm if (norm != "batch" or i < action_layer) else "none", h) for i, h in enumerate(hidden)
        )
        self.out = _linear(hidden[-1], 1)
        for layer in self.layers:
            init_fan_in_(layer, generator)
        init_uniform_(self.out, output_init, generator)
        self._use_norm = norm != "none"

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        x = obs
        for i, layer in enumerate(self.layers):
            if i == self.action_layer:
                x = torch.cat((x, action), dim=1)
            x = layer(x)
            if self._use_norm:
                x = self.norms[i](x)
            x = torch.relu_(x)
        return self.out(x)


class QNetwork(nn.Module):
    """DQN's ``Q(s, .; theta)`` (§3.2, Fig. 3.3b): state in, one Q-value per discrete action out.

    ReLU hidden layers; every layer initialised U(+-1/sqrt(fan_in)).
    """

    def __init__(self, obs_dim: int, n_actions: int, hidden: Sequence[int] = (128, 128),
                 generator: torch.Generator | None = None):
        super().__init__()
        hidden = _check_hidden(hidden)
        if obs_dim < 1 or n_actions < 1:
            raise ValueError("obs_dim and n_actions must be >= 1")
        widths = (int(obs_dim),) + hidden + (int(n_actions),)
        self.layers = nn.ModuleList(_linear(widths[i], widths[i + 1]) for i in range(len(widths) - 1))
        for layer in self.layers:
            init_fan_in_(layer, generator)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        x = obs
        for layer in self.layers[:-1]:
            x = torch.relu(layer(x))
        return self.layers[-1](x)


def soft_tensors(net: nn.Module) -> list[torch.Tensor]:
    """What a soft target update moves: the parameters and the floating-point buffers
    (batch norm's running statistics; the actor's constant action-box buffers stay equal)."""
    return [*net.parameters(), *(b for b in net.buffers() if b.is_floating_point())]


@torch.no_grad()
def soft_update_(target: Sequence[torch.Tensor], online: Sequence[torch.Tensor], tau: float) -> None:
    """Eq. 3.13 in place, tensor by tensor: ``theta' <- tau theta + (1 - tau) theta'``.

    The reference form; the fast engines compute ``theta' + tau (theta - theta')`` with one
    ``torch._foreach_lerp_`` (equal up to float32 rounding)."""
    for t, o in zip(target, online, strict=True):
        t.copy_(tau * o + (1.0 - tau) * t)


