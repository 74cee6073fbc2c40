# Your work for this lab: replace each `raise NotImplementedError(...)` below with your code.
# (Generated from labs/_solutions/07_sim2real.py by `python -m slamnav.labs.stubs`.)
"""Lab 7 -- Sim-to-real with a difference model (thesis §6.3, Algorithm 9).

The policy drives the "real" robot; for every step the training simulator is put into the real
robot's state and given the same action, so that the two next observations differ only by the
reality gap. A network d(s, a) learns that difference, s'_real - s'_sim.

Observations are 14 floats (10 ranges, target distance and bearing, v, omega); actions 2 floats.
Use numpy, torch and ``math`` only, and ``provided``.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import torch


def collect_transitions(env, probe, policy, n, rng, noise=0.0, first_episode=0):
    """Drive ``policy`` on ``env`` for exactly ``n`` transitions and probe each one.

    ``env`` is a gymnasium-style env (``reset``, ``step``, ``action_space.low/high``); ``probe(env,
    action)`` returns the training simulator's next observation from ``env``'s current state and
    must be called *before* ``env.step(action)``; ``policy(obs)`` returns an action.

    1. ``obs, _ = env.reset(seed=int(rng.integers(2**31)))`` -- once, at the start.
    2. Per transition: ``a = policy(obs)`` as a float64 array; if ``noise > 0``,
       ``a = a + rng.normal(0.0, 1.0, a.shape) * noise * half`` with ``half = (high - low) / 2``
       per dimension (no draw when ``noise == 0``); then ``a = clip(a, low, high)``;
       ``s_sim = probe(env, a)``; ``next_obs, _, terminated, truncated, _ = env.step(a)``; record
       ``(obs, a, next_obs, s_sim, episode)``; ``obs = next_obs``.
    3. When ``terminated`` or ``truncated``: ``episode += 1`` and ``obs, _ = env.reset()`` (no seed).
       The episode counter starts at ``first_episode``; the last episode may be cut short at n.

    Returns a dict of arrays: ``obs``, ``action``, ``next_real``, ``next_sim`` (float32, ``(n, 14)``
    / ``(n, 2)``) and ``episode`` (int64, ``(n,)``). ``n`` must be a positive int and ``noise >= 0``,
    else ``ValueError``.
    """
    raise NotImplementedError("collect_transitions is not implemented yet")


def split_by_episode(episode, val_fraction, rng):
    """A 3:1 (``val_fraction = 0.25``) split of transitions by whole episodes.

    ``episode`` (N,) ints, the episode of each transition. Draw contract: one
    ``rng.permutation(np.unique(episode))``. Going through the episodes in that order, an episode
    (all its transitions, ``size`` of them) goes to validation when that brings the validation
    count closer to ``want = val_fraction * N`` (a float, not rounded: 1.5 for N = 6 at 0.25):
    when ``|taken + size - want| < |taken - want|`` (strictly), where ``taken`` counts the validation transitions so far. Returns
    ``(train_rows, val_rows)``, two sorted int64 arrays of row indices that together cover every
    row once; no episode is on both sides. ``val_fraction`` outside (0, 1) raises ``ValueError``.
    """
    raise NotImplementedError("split_by_episode is not implemented yet")


def normalisation_stats(x, y):
    """Per-column statistics for standardising inputs ``x`` (N, 16) and targets ``y`` (N, 14).

    Returns ``(x_mean, x_std, y_mean, y_std)``, float64 arrays whatever the input dtype (convert
    before summing: float32 data come in), column means and *population*
    standard deviations (divide by N, not N - 1). An input column with std < 1e-6 gets std 1
    (divide by 1: leave it as it is); a target column with std < 1e-6 is constant in the data
    and gets std 0 (the model then outputs exactly its mean).
    """
    raise NotImplementedError("normalisation_stats is not implemented yet")


def fit_difference_model(model, train, val, epochs, batch_size=64, lr=1e-3, rng=None):
    """Train the difference model (``provided.DifferenceModel``) on ``train = (x, y)`` and keep the
    epoch with the lowest validation loss on ``val = (x, y)`` (float32 arrays).

    1. Set ``model.x_mean, x_std, y_mean, y_std`` (copy into the buffers) from
       ``normalisation_stats(x_train, y_train)``.
    2. The loss of raw inputs x and targets y is the standardised mean squared error
       ``mean((model.forward_standardised(x) - model.standardise_targets(y)) ** 2)``.
    3. ``opt = torch.optim.Adam(model.net.parameters(), lr=lr)``. Start with ``best`` = the
       validation loss of the untrained model and its weights (``copy.deepcopy(model.state_dict())``).
    4. Each epoch: one ``perm = rng.permutation(N_train)`` (the draw contract: one per epoch);
       mini-batches ``perm[start:start + batch_size]`` in order, each one Adam step
       (``zero_grad``, ``backward``, ``step``); then the validation loss on the whole validation set
       (no gradients). Record ``{"epoch": k (from 1), "train_loss": mean of the epoch's batch
       losses, "val_loss": ...}``. When ``val_loss < best``: remember it and the weights.
    5. At the end load the best weights into ``model``. Returns the list of per-epoch dicts.
    """
    raise NotImplementedError("fit_difference_model is not implemented yet")
