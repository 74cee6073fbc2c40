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
        ### BEGIN SOLUTION
        if action_dim < 1:
            raise ValueError(f"action_dim must be >= 1, got {action_dim}")
        if not sigma >= 0:
            raise ValueError(f"sigma must be >= 0, got {sigma}")
        if not theta > 0:
            raise ValueError(f"theta must be > 0, got {theta}")
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt}")
        if discretisation not in ("exact", "euler"):
            raise ValueError(f"discretisation must be 'exact' or 'euler', got {discretisation!r}")
        if discretisation == "euler" and not theta * dt < 2:
            raise ValueError(f"the Euler step is unstable for theta * dt >= 2, got {theta * dt}")
        self.action_dim, self.rng = int(action_dim), rng
        self.sigma, self.theta, self.dt, self.mu = float(sigma), float(theta), float(dt), float(mu)
        self.discretisation = discretisation
        if discretisation == "exact":
            self.decay = math.exp(-theta * dt)
            self.step_std = sigma * math.sqrt((1.0 - math.exp(-2.0 * theta * dt)) / (2.0 * theta))
        else:
            self.decay = 1.0 - theta * dt
            self.step_std = sigma * math.sqrt(dt)
        self.x = np.full(self.action_dim, self.mu)
        ### END SOLUTION

    def reset(self):
        """Start a new episode: ``self.x`` back to ``mu`` in every entry. Draws nothing."""
        ### BEGIN SOLUTION
        self.x = np.full(self.action_dim, self.mu)
        ### END SOLUTION

    def sample(self):
        """Advance the process one step and return the new ``x`` (a copy: changing the returned
        array must not change the process).

        Draw contract: exactly one ``self.rng.standard_normal(action_dim)`` per call.
        """
        ### BEGIN SOLUTION
        eps = self.rng.standard_normal(self.action_dim)
        self.x = self.mu + (self.x - self.mu) * self.decay + self.step_std * eps
        return self.x.copy()
        ### END SOLUTION

    def stationary_std(self):
        """The standard deviation of ``x`` once the process has forgotten its start:
        ``sigma / sqrt(2 theta)`` (exact, for every dt) or ``sigma / sqrt(theta (2 - theta dt))``
        (Euler)."""
        ### BEGIN SOLUTION
        if self.discretisation == "exact":
            return self.sigma / math.sqrt(2.0 * self.theta)
        return self.sigma / math.sqrt(self.theta * (2.0 - self.theta * self.dt))
        ### END SOLUTION


def action_distance(a, b, form="rms"):
    """The distance between two policies' actions on the same N states (eq. 5.15).

    ``a`` and ``b`` are float tensors of shape ``(N, A)`` (row n: the actions both policies take
    in state n). With ``m_i = mean over n of (a[n, i] - b[n, i])^2`` (the E_s of eq. 5.15):

    * ``form="rms"``:    ``sqrt( (1/A) sum_i m_i )`` (Plappert et al.; on the scale of an
      action-noise sigma);
    * ``form="thesis"``: ``(1/A) sqrt( sum_i m_i )``, eq. 5.15 as printed.

    Returns a Python float; another ``form`` raises ``ValueError``.
    """
    ### BEGIN SOLUTION
    n_actions = a.shape[-1]
    mean_sq = torch.mean((a - b) ** 2, dim=0).sum()
    if form == "rms":
        return float(torch.sqrt(mean_sq / n_actions))
    if form == "thesis":
        return float(torch.sqrt(mean_sq) / n_actions)
    raise ValueError(f"form must be 'rms' or 'thesis', got {form!r}")
    ### END SOLUTION


def adapt_sigma(sigma, distance, target_distance, alpha):
    """Eq. 5.14: the next perturbation scale. ``sigma * alpha`` when ``distance <=
    target_distance`` (the perturbation does too little: grow it), else ``sigma / alpha``.
    ``alpha > 1``. Returns a float."""
    ### BEGIN SOLUTION
    if distance <= target_distance:
        return float(sigma * alpha)
    return float(sigma / alpha)
    ### END SOLUTION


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
    ### BEGIN SOLUTION
    with torch.no_grad():
        for p_src, p_tgt, noisy in zip(source.parameters(), target.parameters(), perturbable):
            p_tgt.copy_(p_src)
            if noisy:
                p_tgt.add_(torch.randn(p_src.shape, generator=generator), alpha=sigma)
        for b_src, b_tgt in zip(source.buffers(), target.buffers()):
            b_tgt.copy_(b_src)
    ### END SOLUTION
