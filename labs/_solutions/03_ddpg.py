"""Lab 3 -- DDPG (thesis §3.4, Algorithm 4, eq. 3.10-3.13).

Tensors are float32 torch tensors; a batch of B transitions has ``reward``, ``terminated`` and
``truncated`` of shape ``(B, 1)`` (1.0 = true). An actor maps ``obs (B, O)`` to actions
``(B, A)``; a critic maps ``(obs (B, O), action (B, A))`` to ``Q (B, 1)``.

Use numpy, torch and ``math`` only, and ``provided`` (``soft_tensors``).
"""

from __future__ import annotations

import math

import torch

from provided import soft_tensors


def bootstrap_mask(terminated, truncated):
    """Which next states are bootstrapped from, as a float tensor of shape ``(B, 1)``:
    ``1 - terminated``. A *terminated* transition ended in a terminal state (reached, crashed):
    its future value is 0. A *truncated* one was cut by the step limit: the state after it still
    has a future, so it is bootstrapped (``truncated`` does not change the mask).
    ``terminated`` and ``truncated`` are float or bool tensors of shape ``(B, 1)``; the mask is
    float32 whatever their dtype (convert bool inputs with ``.float()``)."""
    ### BEGIN SOLUTION
    return 1.0 - terminated.float()
    ### END SOLUTION


def critic_target(reward, mask, q_next, gamma):
    """The critic's target, eq. 3.10, shape ``(B, 1)``: ``y = r + gamma * mask * q_next`` with
    ``mask`` from :func:`bootstrap_mask` and ``q_next = Q'(s', pi'(s'))`` of the target networks."""
    ### BEGIN SOLUTION
    return reward + gamma * mask * q_next
    ### END SOLUTION


def soft_update_(target_tensors, online_tensors, tau):
    """Eq. 3.13 in place, tensor by tensor, without tracking gradients::

        theta' <- tau * theta + (1 - tau) * theta'

    ``target_tensors`` and ``online_tensors`` are equally long lists of tensors (e.g.
    ``soft_tensors(net)``); only the targets change. Returns None."""
    ### BEGIN SOLUTION
    with torch.no_grad():
        for t, o in zip(target_tensors, online_tensors):
            t.copy_(tau * o + (1.0 - tau) * t)
    ### END SOLUTION


def critic_loss(critic, obs, action, y):
    """The critic's loss ``L_Q = 1/B sum_i (y_i - Q(s_i, a_i))^2`` (mean over the batch).

    One forward pass ``q = critic(obs, action)``. ``y`` is a constant (computed without
    gradients). Returns ``(loss, q)``: the scalar loss tensor (differentiable) and ``q``, shape
    ``(B, 1)``."""
    ### BEGIN SOLUTION
    q = critic(obs, action)
    return torch.mean((y - q) ** 2), q
    ### END SOLUTION


def actor_loss(actor, critic, obs):
    """The actor's loss ``L_pi = -1/B sum_i Q(s_i, pi(s_i))``: its gradient with respect to the
    actor's parameters is the deterministic policy gradient of eq. 3.12. One forward pass of
    each: ``critic(obs, actor(obs))``. Returns the scalar loss tensor (differentiable)."""
    ### BEGIN SOLUTION
    return -critic(obs, actor(obs)).mean()
    ### END SOLUTION


def ddpg_update(actor, critic, actor_target, critic_target_net, actor_opt, critic_opt, batch, gamma, tau):
    """One DDPG training step (Algorithm 4) on ``batch`` (fields ``obs, action, reward,
    next_obs, terminated, truncated``), in this order:

    1. without gradients: ``q_next = critic_target_net(next_obs, actor_target(next_obs))``,
       ``y = critic_target(reward, bootstrap_mask(terminated, truncated), q_next, gamma)``;
    2. critic: ``loss_q, q = critic_loss(critic, obs, action, y)``; ``critic_opt.zero_grad()``,
       ``loss_q.backward()``, ``critic_opt.step()``;
    3. actor, through the critic just updated: ``loss_pi = actor_loss(actor, critic, obs)``;
       ``actor_opt.zero_grad()``, ``loss_pi.backward()``, ``actor_opt.step()``;
    4. soft updates (eq. 3.13) with ``tau``: ``soft_tensors(critic_target_net)`` towards
       ``soft_tensors(critic)``, then ``soft_tensors(actor_target)`` towards ``soft_tensors(actor)``.

    The online networks get exactly the forward passes named above (batch norm counts them).
    Returns ``{"critic_loss": float, "actor_loss": float, "q_mean": float}``: the two losses as
    computed in steps 2 and 3 and the mean of ``q`` from step 2.
    """
    ### BEGIN SOLUTION
    with torch.no_grad():
        q_next = critic_target_net(batch.next_obs, actor_target(batch.next_obs))
        y = critic_target(batch.reward, bootstrap_mask(batch.terminated, batch.truncated), q_next, gamma)
    loss_q, q = critic_loss(critic, batch.obs, batch.action, y)
    critic_opt.zero_grad()
    loss_q.backward()
    critic_opt.step()
    loss_pi = actor_loss(actor, critic, batch.obs)
    actor_opt.zero_grad()
    loss_pi.backward()
    actor_opt.step()
    soft_update_(soft_tensors(critic_target_net), soft_tensors(critic), tau)
    soft_update_(soft_tensors(actor_target), soft_tensors(actor), tau)
    return {"critic_loss": float(loss_q.item()), "actor_loss": float(loss_pi.item()),
            "q_mean": float(q.detach().mean().item())}
    ### END SOLUTION
