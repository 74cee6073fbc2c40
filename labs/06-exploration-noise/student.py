# Your work for this lab: replace each `raise NotImplementedError(...)` below with your code.
# (Generated from labs/_solutions/06_exploration_noise.py by `python -m slamnav.labs.stubs`.)
"""Lab 6 -- Exploration noise (thesis §2.3.2.2, §5.3, §6.1; eq. 5.14-5.15; Algorithm 8).

Two ways for a deterministic policy to explore: add temporally correlated noise to its actions
(the Ornstein-Uhlenbeck process of §6.1), or perturb its weights and adapt the perturbation's
scale so that its effect in action space stays near a target (parameter-space noise, §5.3).

Use numpy, torch and ``math`` only.
"""

from __future__ import annotations

import math

import numpy as np
import torch


class OUNoise:
    """The Ornstein-Uhlenbeck process ``dx = theta (mu - x) dt + sigma dW`` with an explicit
    time step ``dt`` (dt = 1 means one control step).

    ``OUNoise(action_dim, rng, sigma=0.2, theta=0.15, dt=1.0, mu=0.0, discretisation="exact")``

    * ``discretisation="exact"``: the exact transition of the process over ``dt``::

          x_{k+1} = mu + (x_k - mu) e^{-theta dt} + sigma sqrt((1 - e^{-2 theta dt}) / (2 theta)) eps_k

    * ``discretisation="euler"``: the Euler-Maruyama step::

          x_{k+1} = x_k + theta (mu - x_k) dt + sigma sqrt(dt) eps_k

    ``eps_k`` is standard normal, shape ``(action_dim,)``. The state ``self.x`` (float64, shape
    ``(action_dim,)``) starts at ``mu`` in every entry and :meth:`reset` puts it back there.
    Dtype rule: ``self.x`` and every sample are float64 (a float32 state would round each step).

    Raises ``ValueError`` when ``action_dim < 1``, ``sigma < 0``, ``theta <= 0``, ``dt <= 0``,
    ``discretisation`` is neither "exact" nor "euler", or (Euler only) ``theta * dt >= 2``
    (the Euler step is unstable there; the exact step is stable for every ``theta * dt``). ``rng`` is a ``numpy.random.Generator``.
    """

    def __init__(self, action_dim, rng, sigma=0.2, theta=0.15, dt=1.0, mu=0.0, discretisation="exact"):
        raise NotImplementedError("OUNoise is not implemented yet")

    def reset(self):
        """Start a new episode: ``self.x`` back to ``mu`` in every entry. Draws nothing."""
        raise NotImplementedError("OUNoise.reset is not implemented yet")

    def sample(self):
        """Advance the process one step and return the new ``x`` (a copy: changing the returned
        array must not change the process).

        Draw contract: exactly one ``self.rng.standard_normal(action_dim)`` per call.
        """
        raise NotImplementedError("OUNoise.sample is not implemented yet")

    def stationary_std(self):
        """The standard deviation of ``x`` once the process has forgotten its start:
        ``sigma / sqrt(2 theta)`` (exact, for every dt) or ``sigma / sqrt(theta (2 - theta dt))``
        (Euler)."""
        raise NotImplementedError("OUNoise.stationary_std is not implemented yet")


def action_distance(a, b, form="rms"):
    """The distance between two policies' actions on the same N states (eq. 5.15).

    ``a`` and ``b`` are float tensors of shape ``(N, A)`` (row n: the actions both policies take
    in state n). With ``m_i = mean over n of (a[n, i] - b[n, i])^2`` (the E_s of eq. 5.15):

    * ``form="rms"``:    ``sqrt( (1/A) sum_i m_i )`` (Plappert et al.; on the scale of an
      action-noise sigma);
    * ``form="thesis"``: ``(1/A) sqrt( sum_i m_i )``, eq. 5.15 as printed.

    Returns a Python float; another ``form`` raises ``ValueError``.
    """
    raise NotImplementedError("action_distance is not implemented yet")


def adapt_sigma(sigma, distance, target_distance, alpha):
    """Eq. 5.14: the next perturbation scale. ``sigma * alpha`` when ``distance <=
    target_distance`` (the perturbation does too little: grow it), else ``sigma / alpha``.
    ``alpha > 1``. Returns a float."""
    raise NotImplementedError("adapt_sigma is not implemented yet")


def perturb_actor(source, target, sigma, generator, perturbable):
    """Parameter-space noise (Algorithm 8): make ``target`` a perturbed copy of ``source``.

    ``source`` and ``target`` are two ``torch.nn.Module`` s of the same architecture;
    ``perturbable`` is a list of bools, one per ``source.parameters()`` (False for layer-norm
    gains and biases). Without tracking gradients, for each parameter pair in
    ``zip(source.parameters(), target.parameters(), perturbable)``, in that order:

    * the target parameter becomes the source's value;
    * if perturbable, it then gets ``sigma * torch.randn(p.shape, generator=generator)`` added.

    Then every buffer of ``target`` (``target.buffers()``, e.g. batch-norm statistics) becomes
    the matching buffer of ``source``. ``source`` is not changed.

    Draw contract: exactly one ``torch.randn(p.shape, generator=generator)`` per *perturbable*
    parameter, in parameter order; nothing for the others.
    """
    raise NotImplementedError("perturb_actor is not implemented yet")
