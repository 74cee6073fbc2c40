"""Exploration noise (thesis §2.3.2.2, §5.3, §6.1, §7.4.1).

Action-space noise, added to the actor's output before clipping to the action bounds:

* :class:`GaussianNoise` -- uncorrelated, ``eps_t ~ N(0, sigma^2 I)``.
* :class:`OrnsteinUhlenbeckNoise` -- temporally correlated, the OU process
  ``dx = theta (mu - x) dt + sigma dW``. The thesis gives sigma = 0.2, theta = 0.15 and no
  time step; here ``dt`` is explicit. With ``discretisation="exact"`` (default) a step is
  the exact transition of the process,

      x_{k+1} = mu + (x_k - mu) e^{-theta dt} + sigma sqrt((1 - e^{-2 theta dt}) / (2 theta)) eps_k,

  whose stationary standard deviation is ``sigma / sqrt(2 theta)`` for *every* dt and
  whose autocorrelation is ``e^{-theta |t - t'|}`` -- a correlation time of ``1/theta``
  time units, i.e. ``1 / (theta dt)`` steps. ``discretisation="euler"`` is the
  Euler-Maruyama step ``x_{k+1} = x_k + theta (mu - x_k) dt + sigma sqrt(dt) eps_k`` used by
  many DDPG code bases, with stationary std ``sigma / sqrt(theta (2 - theta dt))``.

  Convention of this package: **dt = 1 means one control step**, so with the defaults the
  correlation time is 1/0.15 = 6.7 steps (about 1.3 s at a 0.2 s control period) and the
  stationary std is 0.2 / sqrt(0.3) = 0.365 in action units.

Parameter-space noise (§5.3, eq. 5.14-5.15, Algorithm 8; Plappert et al. 2018):

* :class:`AdaptiveParamNoise` perturbs a copy of the actor, ``theta~ = theta + N(0, sigma_k^2 I)``,
  leaving layer-norm gains/biases unperturbed; the exploring copy is re-perturbed at the
  start of each episode. Every ``adapt_interval`` training steps a second perturbed copy
  ``theta_bar`` is drawn, its action-space distance to the unperturbed policy on a replay
  batch is measured (eq. 5.15) and sigma is scaled by eq. 5.14:
  ``sigma_{k+1} = alpha sigma_k`` if ``d <= delta`` else ``sigma_k / alpha``.

Every component takes its own generator and can save/restore its state.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from slamnav.rl.config import ParamNoiseConfig  # noqa: F401  (re-exported)

__all__ = [
    "GaussianNoise",
    "OrnsteinUhlenbeckNoise",
    "ParamNoiseConfig",
    "AdaptiveParamNoise",
    "action_distance",
]


def _check_rng(rng) -> None:
    if not isinstance(rng, np.random.Generator):
        raise ValueError("rng must be a numpy.random.Generator")


class GaussianNoise:
    """``eps_t ~ N(0, sigma^2 I)``, independent every step (action units)."""

    def __init__(self, action_dim: int, sigma: float, rng: np.random.Generator):
        if action_dim < 1:
            raise ValueError(f"action_dim must be >= 1, got {action_dim}")
        if not sigma >= 0:
            raise ValueError(f"sigma must be >= 0, got {sigma}")
        _check_rng(rng)
        self.action_dim, self.sigma, self.rng = int(action_dim), float(sigma), rng

    def reset(self) -> None:
        """Nothing to reset: the noise has no memory."""

    def sample(self) -> np.ndarray:
        return self.sigma * self.rng.standard_normal(self.action_dim)

    def state_dict(self) -> dict:
        return {"rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict) -> None:
        self.rng.bit_generator.state = state["rng"]


class OrnsteinUhlenbeckNoise:
    """The OU process of §6.1 with an explicit time step ``dt`` (see the module docstring)."""

    def __init__(
        self,
        action_dim: int,
        rng: np.random.Generator,
        sigma: float = 0.2,
        theta: float = 0.15,
        dt: float = 1.0,
        mu: float = 0.0,
        discretisation: str = "exact",
    ):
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
            raise ValueError(f"dt: the Euler step is unstable for theta*dt >= 2 (theta={theta}, dt={dt})")
        _check_rng(rng)
        self.action_dim, self.rng = int(action_dim), rng
        self.sigma, self.theta, self.dt, self.mu = float(sigma), float(theta), float(dt), float(mu)
        self.discretisation = discretisation
        if discretisation == "exact":
            self._decay = math.exp(-theta * dt)
            self._step_std = sigma * math.sqrt((1.0 - math.exp(-2.0 * theta * dt)) / (2.0 * theta))
        else:
            self._decay = 1.0 - theta * dt
            self._step_std = sigma * math.sqrt(dt)
        self.x = np.full(self.action_dim, self.mu)

    @property
    def stationary_std(self) -> float:
        """Std of x once the process has forgotten its start."""
        if self.discretisation == "exact":
            return self.sigma / math.sqrt(2.0 * self.theta)
        return self.sigma / math.sqrt(self.theta * (2.0 - self.theta * self.dt))

    @property
    def correlation_steps(self) -> float:
        """Correlation time in steps, ``1 / (theta dt)`` (the e-folding time of the autocorrelation)."""
        return 1.0 / (self.theta * self.dt)

    def reset(self) -> None:
        """Start a new episode at the mean (Algorithm 4: "initialise random process N")."""
        self.x = np.full(self.action_dim, self.mu)

    def sample(self) -> np.ndarray:
        eps = self.rng.standard_normal(self.action_dim)
        self.x = self.mu + (self.x - self.mu) * self._decay + self._step_std * eps
        return self.x.copy()

    def state_dict(self) -> dict:
        return {"x": self.x.tolist(), "rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict) -> None:
        self.x = np.asarray(state["x"], dtype=np.float64)
        self.rng.bit_generator.state = state["rng"]


def action_distance(a: torch.Tensor, b: torch.Tensor, form: str = "rms") -> float:
    """Distance between the actions of two policies on the same states (eq. 5.15).

    ``form="rms"``: ``d = sqrt( (1/A) sum_i E_s[(a_i - b_i)^2] )``, the root-mean-square
    action difference of Plappert et al., the source the thesis follows; this is the
    default because it is on the scale of an action-noise sigma.
    ``form="thesis"``: eq. 5.15 as printed, ``(1/A) sqrt( sum_i E_s[(a_i - b_i)^2] )``,
    which equals the RMS divided by ``sqrt(A)``.
    """
    n_actions = a.shape[-1]
    mean_sq = torch.mean((a - b) ** 2, dim=0).sum()
    if form == "rms":
        return float(torch.sqrt(mean_sq / n_actions))
    if form == "thesis":
        return float(torch.sqrt(mean_sq) / n_actions)
    raise ValueError(f"form must be 'rms' or 'thesis', got {form!r}")



class AdaptiveParamNoise:
    """State and maths of Algorithm 8: the current sigma_k, perturbation, and adaptation."""

    def __init__(self, config: ParamNoiseConfig, generator: torch.Generator):
        if not isinstance(generator, torch.Generator):
            raise ValueError("generator must be a torch.Generator")
        self.config, self.generator = config, generator
        self.sigma = float(config.initial_sigma)
        self.last_distance = float("nan")

    @torch.no_grad()
    def perturb(self, source: nn.Module, target: nn.Module, perturbable: list[bool]) -> None:
        """``target <- source + N(0, sigma^2 I)`` on the perturbable parameters; everything
        else (layer-norm parameters, buffers) is copied unchanged."""
        for p_src, p_tgt, noisy in zip(source.parameters(), target.parameters(), perturbable, strict=True):
            p_tgt.copy_(p_src)
            if noisy:
                p_tgt.add_(torch.randn(p_src.shape, generator=self.generator), alpha=self.sigma)
        for b_src, b_tgt in zip(source.buffers(), target.buffers(), strict=True):
            b_tgt.copy_(b_src)

    def adapt(self, distance: float) -> float:
        """Eq. 5.14: grow sigma by alpha while the measured distance is <= delta, else shrink."""
        self.last_distance = float(distance)
        if distance <= self.config.target_distance:
            self.sigma *= self.config.alpha
        else:
            self.sigma /= self.config.alpha
        return self.sigma

    def state_dict(self) -> dict:
        return {"sigma": self.sigma, "last_distance": self.last_distance, "generator": self.generator.get_state()}

    def load_state_dict(self, state: dict) -> None:
        self.sigma = float(state["sigma"])
        self.last_distance = float(state["last_distance"])
        self.generator.set_state(state["generator"])
