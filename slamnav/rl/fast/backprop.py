"""Hand-derived forward and backward passes of the plain actor and critic (no normalisation).

Must equal: autograd through :class:`slamnav.rl.networks.Actor` / ``Critic`` as the reference
update :meth:`slamnav.rl.ddpg.DDPG.reference_update` uses it (tests/test_rl_engines.py
compares the two engines; tests/test_rl_ddpg.py compares these passes with autograd).

DDPG's update at the thesis size (3 x 512, batch 64) is 36 matrix products; everything
else is bookkeeping. Autograd allocates a fresh tensor for every activation and gradient
and walks a graph of ~60 nodes per update, which costs about as much as a third of the
products themselves on one CPU core. :class:`DDPG` therefore uses these explicit passes,
which write every activation and gradient into buffers allocated once, whenever neither
network is normalised (the thesis networks); normalised networks use autograd.

The maths, for a hidden layer ``h = relu(u W^T + b)`` with input rows ``u`` (batch ``B``)
and the gradient ``dh = dL/dh`` coming from above:

    dpre = dh * 1[h > 0]         (ReLU passes gradient only where it was active)
    dW   = dpre^T u              (B-summed outer products)
    db   = sum_rows(dpre)
    du   = dpre W                (gradient for the layer below)

Critic (§5.1): ``u_k = [h_{k-1}, a]`` at the layer ``k`` where the action joins, so
``du_k`` splits into the gradient for ``h_{k-1}`` (left columns) and ``dQ/da`` (right
columns, the ``grad_a Q`` of eq. 3.12); ``q = h_L w_out^T + b_out`` (eq. 5.2).
Actor (§5.1): ``a = mid + half tanh(k z)`` (see :mod:`slamnav.rl.networks`), so
``dz = da * half * k * (1 - tanh(k z)^2)``.

Losses: critic ``L_Q = mean((q - y)^2)`` gives ``dq = 2 (q - y) / B``; actor
``L_pi = -mean(Q(s, pi(s)))`` gives ``dq = -1 / B``. Only the products a gradient needs are
formed: the actor update asks the critic for ``dQ/da`` alone (no critic weight gradients,
no gradient below the action's layer), and no pass forms the gradient w.r.t. the
observations.

Gradients are written into tensors attached as the parameters' ``.grad``, so any
``torch.optim`` optimiser can step on them. All work must run under ``torch.no_grad()``.
A pass keeps references (and transposed views) of the network's parameter tensors: they stay
valid through optimiser steps and ``load_state_dict`` (both update in place), not through
replacing a parameter object or moving the network to another dtype or device.
"""

from __future__ import annotations

import torch

from slamnav.rl.networks import Actor, Critic

__all__ = ["ActorPass", "CriticPass"]

_threshold_backward = torch.ops.aten.threshold_backward.grad_input


def _relu_grad_(d: torch.Tensor, h: torch.Tensor) -> torch.Tensor:
    """In place: ``d <- d * 1[h > 0]`` (``h`` is the ReLU's output)."""
    return _threshold_backward(d, h, 0.0, grad_input=d)


def _attach_grads(params: list[torch.Tensor]) -> list[torch.Tensor]:
    grads = []
    for p in params:
        if p.grad is None or p.grad.shape != p.shape:
            p.grad = torch.zeros_like(p)
        grads.append(p.grad)
    return grads


class ActorPass:
    """Forward pass into buffers and the parameter gradient for a given ``dL/da``."""

    def __init__(self, actor: Actor, batch_size: int):
        if actor.norm != "none":
            raise ValueError("ActorPass handles un-normalised actors only (norm='none')")
        self.actor, self.B = actor, int(batch_size)
        layers = [*actor.layers, actor.out]
        # Parameter tensors are cached: load_state_dict and optimisers update them in place.
        self.W = [layer.weight for layer in layers]
        self.b = [layer.bias for layer in layers]
        self.Wt = [W.t() for W in self.W]  # views: they follow in-place updates of W
        self.params = [t for pair in zip(self.W, self.b) for t in pair]
        self.pre_scale, self.mid, self.half = actor.pre_scale, actor.act_mid, actor.act_half
        self.h = [torch.empty(self.B, layer.out_features) for layer in actor.layers]
        self.z = torch.empty(self.B, actor.action_dim)
        self.tanh = torch.empty(self.B, actor.action_dim)
        self.a = torch.empty(self.B, actor.action_dim)
        self.dz = torch.empty(self.B, actor.action_dim)
        self.dh = [torch.empty(self.B, layer.out_features) for layer in actor.layers]

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """``a = pi(obs)`` into the pass's buffer (overwritten by the next call)."""
        x = obs
        for Wt, b, h in zip(self.Wt, self.b, self.h):
            torch.addmm(b, x, Wt, out=h).relu_()
            x = h
        torch.addmm(self.b[-1], x, self.Wt[-1], out=self.z)
        torch.mul(self.z, self.pre_scale, out=self.tanh).tanh_()
        return torch.addcmul(self.mid, self.half, self.tanh, out=self.a)

    def backward(self, obs: torch.Tensor, grad_a: torch.Tensor) -> None:
        """Write ``dL/dtheta_pi`` for ``dL/da = grad_a`` into the parameters' ``.grad``."""
        grads = _attach_grads(self.params)
        # dz = grad_a * half * k * (1 - tanh^2)
        torch.mul(self.tanh, self.tanh, out=self.dz)
        self.dz.neg_().add_(1.0).mul_(grad_a).mul_(self.half).mul_(self.pre_scale)
        d = self.dz
        inputs = [obs, *self.h]
        last = len(self.W) - 1
        for i in range(last, -1, -1):
            if i < last:
                _relu_grad_(d, self.h[i])
            torch.mm(d.t(), inputs[i], out=grads[2 * i])
            torch.sum(d, dim=0, out=grads[2 * i + 1])
            if i > 0:
                d = torch.mm(d, self.W[i], out=self.dh[i - 1])


class CriticPass:
    """Forward pass into buffers; parameter gradients, or ``dQ/da`` alone, for a given ``dL/dq``."""

    def __init__(self, critic: Critic, batch_size: int):
        if critic.norm != "none":
            raise ValueError("CriticPass handles un-normalised critics only (norm='none')")
        self.critic, self.B, self.k = critic, int(batch_size), critic.action_layer
        layers = [*critic.layers, critic.out]
        self.W = [layer.weight for layer in layers]
        self.b = [layer.bias for layer in layers]
        self.Wt = [W.t() for W in self.W]  # views: they follow in-place updates of W
        self.params = [t for pair in zip(self.W, self.b) for t in pair]
        sizes = [layer.out_features for layer in critic.layers]
        in_k = critic.layers[self.k].in_features  # width of [h_{k-1}, a] (or [obs, a] when k = 0)
        self.cat = torch.empty(self.B, in_k)  # u_k = [x, a], filled in place
        self.n_left = in_k - critic.action_dim
        # Hidden outputs; the one feeding layer k lives inside the left block of `cat`.
        self.h = [self.cat[:, : self.n_left] if i == self.k - 1 else torch.empty(self.B, n)
                  for i, n in enumerate(sizes)]
        self.q = torch.empty(self.B, 1)
        self.dh = [torch.empty(self.B, n) for n in sizes]
        self.da = torch.empty(self.B, critic.action_dim)
        W_k = self.W[self.k]
        self.W_k_state, self.W_k_action = W_k[:, : self.n_left], W_k[:, self.n_left:]  # column blocks
        self._obs = None

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """``q = Q(obs, action)`` into the pass's buffer (overwritten by the next call)."""
        self._obs = obs
        x = obs
        for i, h in enumerate(self.h):
            if i == self.k:
                if self.k == 0:
                    self.cat[:, : self.n_left] = obs
                self.cat[:, self.n_left:] = action
                x = self.cat
            torch.addmm(self.b[i], x, self.Wt[i], out=h).relu_()
            x = h
        return torch.addmm(self.b[-1], x, self.Wt[-1], out=self.q)

    def _inputs(self) -> list[torch.Tensor]:
        return [self.cat if i == self.k else (self._obs if i == 0 else self.h[i - 1]) for i in range(len(self.h))]

    def backward_params(self, grad_q: torch.Tensor) -> None:
        """Write ``dL/dtheta_Q`` for ``dL/dq = grad_q`` into the parameters' ``.grad``."""
        grads = _attach_grads(self.params)
        inputs = self._inputs() + [self.h[-1]]
        d = grad_q
        last = len(self.W) - 1
        for i in range(last, -1, -1):
            if i < last:
                _relu_grad_(d, self.h[i])
            torch.mm(d.t(), inputs[i], out=grads[2 * i])
            torch.sum(d, dim=0, out=grads[2 * i + 1])
            if i == 0:
                break
            w = self.W_k_state if i == self.k else self.W[i]  # skip the action columns
            d = torch.mm(d, w, out=self.dh[i - 1])

    def backward_action(self, grad_q: torch.Tensor) -> torch.Tensor:
        """``dL/da`` for ``dL/dq = grad_q`` (eq. 3.12's ``grad_a Q``), without parameter gradients."""
        d = grad_q
        last = len(self.W) - 1
        for i in range(last, self.k - 1, -1):
            if i < last:
                _relu_grad_(d, self.h[i])
            if i == self.k:
                return torch.mm(d, self.W_k_action, out=self.da)
            d = torch.mm(d, self.W[i], out=self.dh[i - 1])
        raise AssertionError("unreachable")
