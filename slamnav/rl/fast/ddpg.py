"""DDPG's fast update (``DDPGConfig(engine="fast")``, the default).

Must equal: :meth:`slamnav.rl.ddpg.DDPG.reference_update` (Algorithm 4 with autograd,
``torch.optim.Adam(...).step()`` and an explicit soft update) to float32 rounding;
tests/test_rl_engines.py runs both engines from one seed and compares losses and weights.

Same maths, three savings (one update at 3 x 512, batch 64, is ~8 ms on one core; see
bench/bench_ddpg.py and bench/README.md for how much slower the reference is):

* gradients of the plain thesis networks come from the explicit passes of
  :mod:`slamnav.rl.fast.backprop` (every activation and gradient in a buffer allocated once;
  only the products the update needs -- no critic weight gradients in the actor step);
  normalised networks use autograd with ``torch.no_grad`` targets, ``set_to_none`` and a
  backward pass that stops at the actor's parameters (``grad_engine`` picks);
* Adam is torch's fused CPU kernel called without its Python bookkeeping
  (:func:`slamnav.rl.fast.adam.fused_adam_step`). Its L2 term is the same as the reference's:
  ``weight_decay`` adds ``lambda theta`` to the gradient before the moments (Adam with L2,
  not AdamW's decoupled decay);
* each network's soft update is one ``torch._foreach_lerp_``, run right after that network's
  Adam step while its tensors are in cache. The critic's target is not read again in the
  same update, so this is the arithmetic of updating both at the end, as the reference and
  Algorithm 4 do -- except with a batch-normalised critic, whose running statistics move
  again during the actor step's forward pass: then the critic's soft update waits for the
  end, as in the reference.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from slamnav.rl.fast.adam import fused_adam_step
from slamnav.rl.fast.backprop import ActorPass, CriticPass
from slamnav.rl.config import ADAM_IMPLS  # noqa: F401  (re-exported)
from slamnav.rl.networks import soft_tensors

__all__ = ["FastDDPGUpdate", "build_adam"]



def build_adam(params, lr: float, weight_decay: float, impl: str) -> torch.optim.Adam:
    """The fast engine's optimiser: ``torch.optim.Adam`` with the implementation ``impl``."""
    kwargs = {"fused": True} if impl == "fused" else {"foreach": impl == "foreach"}
    return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay, **kwargs)


class FastDDPGUpdate:
    """The fast engine of one agent: its optimisers, passes and ``__call__(batch) -> info``."""

    def __init__(self, agent):
        cfg = agent.config
        self.gamma, self.tau, self.B = cfg.gamma, cfg.tau, cfg.batch_size
        self.actor, self.critic = agent.actor, agent.critic
        self.actor_target, self.critic_target = agent.actor_target, agent.critic_target
        self.actor_opt = build_adam(agent.actor.parameters(), cfg.actor_lr, 0.0, cfg.adam)
        self.critic_opt = build_adam(agent.critic.parameters(), cfg.critic_lr, cfg.critic_weight_decay, cfg.adam)
        self._actor_params = list(agent.actor.parameters())
        self._critic_pair = (soft_tensors(agent.critic_target), soft_tensors(agent.critic))
        self._actor_pair = (soft_tensors(agent.actor_target), soft_tensors(agent.actor))
        self._critic_soft_last = cfg.critic_norm == "batch"  # see the module docstring
        plain = cfg.actor_norm == "none" and cfg.critic_norm == "none"
        self.grad_engine = "manual" if (cfg.grad_engine == "manual" or (cfg.grad_engine == "auto" and plain)) \
            else "autograd"
        if self.grad_engine == "manual":
            B = cfg.batch_size
            self._pass_actor = ActorPass(agent.actor, B)
            self._pass_critic = CriticPass(agent.critic, B)
            self._pass_actor_target = ActorPass(agent.actor_target, B)
            self._pass_critic_target = CriticPass(agent.critic_target, B)
            self._actor_dq = torch.full((B, 1), -1.0 / B)  # d(-mean Q)/dq

    def __call__(self, b) -> dict:
        return self._manual(b) if self.grad_engine == "manual" else self._autograd(b)

    def _soft_update(self, pair) -> None:
        with torch.no_grad():
            torch._foreach_lerp_(pair[0], pair[1], self.tau)  # theta' + tau (theta - theta')

    def _autograd(self, b) -> dict:
        with torch.no_grad():
            q_next = self.critic_target(b.next_obs, self.actor_target(b.next_obs))
            y = b.reward + self.gamma * (1.0 - b.terminated) * q_next  # eq. 3.10
        q = self.critic(b.obs, b.action)
        critic_loss = F.mse_loss(q, y)
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        fused_adam_step(self.critic_opt)
        if not self._critic_soft_last:
            self._soft_update(self._critic_pair)  # theta_Q is final for this update

        actor_loss = -self.critic(b.obs, self.actor(b.obs)).mean()
        self.actor_opt.zero_grad(set_to_none=True)
        actor_loss.backward(inputs=self._actor_params)
        fused_adam_step(self.actor_opt)
        if self._critic_soft_last:
            self._soft_update(self._critic_pair)
        self._soft_update(self._actor_pair)
        return {"critic_loss": critic_loss.item(), "actor_loss": actor_loss.item(), "q_mean": q.detach().mean().item()}

    @torch.no_grad()
    def _manual(self, b) -> dict:
        """The same steps with the explicit passes of :mod:`slamnav.rl.fast.backprop`."""
        B = self.B
        q_next = self._pass_critic_target.forward(b.next_obs, self._pass_actor_target.forward(b.next_obs))
        y = b.reward + self.gamma * (1.0 - b.terminated) * q_next  # eq. 3.10
        q = self._pass_critic.forward(b.obs, b.action)
        q_mean = q.mean().item()
        diff = q - y
        critic_loss = diff.square().mean().item()
        self._pass_critic.backward_params(diff.mul_(2.0 / B))  # dL_Q/dq = 2 (q - y) / B
        fused_adam_step(self.critic_opt)
        self._soft_update(self._critic_pair)  # theta_Q is final for this update

        q_pi = self._pass_critic.forward(b.obs, self._pass_actor.forward(b.obs))
        actor_loss = -q_pi.mean().item()
        grad_a = self._pass_critic.backward_action(self._actor_dq)  # dL_pi/da = -(1/B) dQ/da
        self._pass_actor.backward(b.obs, grad_a)
        fused_adam_step(self.actor_opt)
        self._soft_update(self._actor_pair)
        return {"critic_loss": critic_loss, "actor_loss": actor_loss, "q_mean": q_mean}
