"""Lab 2 -- Deep Q-Networks (thesis §3.2, Algorithm 3; Double DQN of van Hasselt et al. 2016).

Tensors are float32 torch tensors. A mini-batch of B transitions ``(s, a, r, s', d)`` has
``reward`` and ``terminated`` of shape ``(B, 1)``; ``terminated`` is 1.0 where ``s'`` is a
terminal state and 0.0 otherwise -- including a step cut by the time limit (a truncation), which
must still bootstrap. Q-networks map ``(B, obs_dim)`` to ``(B, n_actions)``.

Use numpy, torch and ``math`` only.
"""

from __future__ import annotations

import math

import torch


def dqn_target(reward, terminated, q_next_all, gamma):
    """The DQN target of Algorithm 3, shape ``(B, 1)``::

        y = r + gamma * (1 - terminated) * max_a' Q'(s', a')

    ``q_next_all`` is the *target* network's ``Q'(s', .)``, shape ``(B, n_actions)``.
    """
    ### BEGIN SOLUTION
    return reward + gamma * (1.0 - terminated) * q_next_all.max(dim=1, keepdim=True).values
    ### END SOLUTION


def double_dqn_target(reward, terminated, q_next_online, q_next_target, gamma):
    """The Double-DQN target, shape ``(B, 1)``: the *online* network picks the next action, the
    *target* network values it::

        a* = argmax_a' Q(s', a')      (q_next_online; ties: the lowest index, as torch.argmax)
        y  = r + gamma * (1 - terminated) * Q'(s', a*)      (q_next_target)
    """
    ### BEGIN SOLUTION
    best = q_next_online.argmax(dim=1, keepdim=True)
    return reward + gamma * (1.0 - terminated) * q_next_target.gather(1, best)
    ### END SOLUTION


def huber(x, delta=1.0):
    """The Huber function, elementwise, same shape as ``x``::

        huber(x) = x^2 / 2                  where |x| <= delta
                   delta * (|x| - delta/2)  elsewhere

    (the squared error near 0; its gradient is clipped to +-delta beyond).
    """
    ### BEGIN SOLUTION
    a = x.abs()
    return torch.where(a <= delta, 0.5 * x ** 2, delta * (a - 0.5 * delta))
    ### END SOLUTION


def linear_epsilon(t, start=1.0, end=0.05, duration=10_000):
    """The exploration rate after ``t`` environment steps: linear from ``start`` to ``end`` over
    ``duration`` steps, then constant::

        start + (end - start) * min(max(t, 0) / duration, 1)

    ``duration == 0`` means ``end`` from the start. Returns a float.
    """
    ### BEGIN SOLUTION
    if duration == 0:
        return float(end)
    frac = min(max(t, 0) / duration, 1.0)
    return float(start + (end - start) * frac)
    ### END SOLUTION


def dqn_update(q_net, q_target, optimizer, batch, gamma, huber_delta=1.0, double=False, max_grad_norm=None):
    """One gradient step of Algorithm 3 on ``batch`` (fields ``obs (B, O)``, ``action (B, 1)``
    -- action indices stored as floats --, ``reward (B, 1)``, ``next_obs (B, O)``,
    ``terminated (B, 1)``).

    1. Without gradients: the target ``y`` = :func:`dqn_target` of ``q_target(next_obs)``, or, when
       ``double``, :func:`double_dqn_target` with ``q_net(next_obs)`` and ``q_target(next_obs)``.
    2. ``q = q_net(obs)`` at the actions taken (``gather`` along dim 1), shape ``(B, 1)``.
    3. ``loss`` = the *mean* over the batch of ``huber(q - y, huber_delta)``.
    4. ``optimizer.zero_grad()``, ``loss.backward()``; if ``max_grad_norm`` is not None, clip the
       gradients' global L2 norm with ``torch.nn.utils.clip_grad_norm_(q_net.parameters(),
       max_grad_norm)``; then ``optimizer.step()``.

    The target network is not changed (the caller copies it periodically). Returns
    ``{"loss": float, "q_mean": float}``: the loss of step 3 and the mean of ``q``, both as they
    were before the optimizer step.
    """
    ### BEGIN SOLUTION
    with torch.no_grad():
        q_next = q_target(batch.next_obs)
        if double:
            y = double_dqn_target(batch.reward, batch.terminated, q_net(batch.next_obs), q_next, gamma)
        else:
            y = dqn_target(batch.reward, batch.terminated, q_next, gamma)
    q = q_net(batch.obs).gather(1, batch.action.long())
    loss = huber(q - y, huber_delta).mean()
    optimizer.zero_grad()
    loss.backward()
    if max_grad_norm is not None:
        torch.nn.utils.clip_grad_norm_(q_net.parameters(), max_grad_norm)
    optimizer.step()
    return {"loss": float(loss.item()), "q_mean": float(q.detach().mean().item())}
    ### END SOLUTION
