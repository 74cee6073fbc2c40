"""Deep Q-Network (thesis §3.2, Algorithm 3).

A Q-network ``Q(s, .; theta)`` with one output per discrete action (Fig. 3.3b), trained
off-policy from an experience-replay buffer, with a target network ``Q'(.; theta')`` that
is copied from ``Q`` every ``target_update_interval`` gradient steps (or, with ``tau < 1``,
soft-updated after each step as in eq. 3.13).

One gradient step on a mini-batch ``(s_i, a_i, r_i, s'_i, d_i)`` (``d_i = 1`` iff ``s'_i`` is
terminal; time-limit truncations bootstrap):

    y_i = r_i + gamma (1 - d_i) max_a' Q'(s'_i, a')                    (Algorithm 3)
    L   = 1/B sum_i huber(Q(s_i, a_i) - y_i)                           (eq. 3.4 with a Huber loss)

The Huber loss, ``huber(x) = x^2/2`` for ``|x| <= delta`` and ``delta (|x| - delta/2)``
otherwise, is the squared TD error of eq. 3.4 near zero and clips the gradient of large
errors to +-delta, which keeps early, badly-scaled targets from blowing up the network.
Acting is epsilon-greedy (eq. 2.10) with a linearly decaying epsilon
(:class:`~slamnav.rl.schedule.LinearSchedule`, in environment steps).

Engines (``DQNConfig.engine``): "reference" steps ``torch.optim.Adam(...)`` and soft-updates with
:func:`~slamnav.rl.networks.soft_update_`; "fast" (default) builds ``Adam(fused=True)``, steps
it with :func:`slamnav.rl.fast.adam.fused_adam_step` (the kernel without torch's Python
bookkeeping) and soft-updates with one ``torch._foreach_lerp_``. Gradients come from
autograd in both. tests/test_rl_engines.py checks that they agree to float32 rounding.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from slamnav.rl.checkpoint import load_checkpoint, save_checkpoint
from slamnav.rl.fast.adam import fused_adam_step
from slamnav.rl.config import DQNConfig  # noqa: F401  (re-exported)
from slamnav.rl.networks import QNetwork, soft_update_
from slamnav.rl.replay import ReplayBuffer
from slamnav.rl.seeding import SeedStreams

__all__ = ["DQNConfig", "DQN", "dqn_target"]



def dqn_target(reward: torch.Tensor, terminated: torch.Tensor, q_next_all: torch.Tensor, gamma: float) -> torch.Tensor:
    """``y = r + gamma (1 - terminated) max_a' Q'(s', a')`` (Algorithm 3)."""
    return reward + gamma * (1.0 - terminated) * q_next_all.max(dim=1, keepdim=True).values


class DQN:
    """The DQN agent of Algorithm 3 (same ``act/observe/update/reset_noise`` interface as DDPG)."""

    def __init__(self, obs_dim: int, n_actions: int, config: DQNConfig | None = None, seed: int = 0):
        cfg = config or DQNConfig()
        self.config, self.seed = cfg, int(seed)
        self.obs_dim, self.n_actions = int(obs_dim), int(n_actions)
        streams = SeedStreams(self.seed)
        self.q = QNetwork(self.obs_dim, self.n_actions, cfg.hidden, generator=streams.torch("init"))
        self.q_target = copy.deepcopy(self.q).requires_grad_(False)
        if cfg.engine == "reference":
            self.opt = torch.optim.Adam(self.q.parameters(), lr=cfg.lr)
        else:
            self.opt = torch.optim.Adam(self.q.parameters(), lr=cfg.lr, fused=True)
        self.replay = ReplayBuffer(self.obs_dim, 1, cfg.buffer_size, cfg.batch_size, streams.numpy("replay"))
        self.rng = streams.numpy("explore")
        self.updates = 0
        self.transitions = 0
        self._obs_t = torch.zeros(1, self.obs_dim)

    @property
    def epsilon(self) -> float:
        """Current exploration rate, a function of the transitions observed so far."""
        return self.config.epsilon(self.transitions)

    def reset_noise(self) -> None:
        """Nothing to do: epsilon-greedy exploration has no per-episode state."""

    @torch.no_grad()
    def q_values(self, obs) -> np.ndarray:
        self._obs_t[0] = torch.from_numpy(np.asarray(obs, dtype=np.float32).reshape(-1))
        return self.q(self._obs_t)[0].numpy()

    def act(self, obs, explore: bool = True) -> int:
        """Eq. 2.10: a uniformly random action with probability epsilon, else ``argmax_a Q(s, a)``."""
        if explore and self.rng.random() < self.epsilon:
            return int(self.rng.integers(self.n_actions))
        return int(np.argmax(self.q_values(obs)))

    def observe(self, obs, action: int, reward: float, next_obs, terminated: bool) -> None:
        self.replay.add(obs, float(action), reward, next_obs, terminated)
        self.transitions += 1

    def update(self) -> dict:
        """One gradient step of Algorithm 3; returns ``{"loss", "q_mean", "epsilon"}``."""
        if len(self.replay) == 0:
            raise ValueError("update() needs at least one observed transition")
        cfg = self.config
        b = self.replay.sample()
        with torch.no_grad():
            q_next = self.q_target(b.next_obs)
            if cfg.double:
                best = self.q(b.next_obs).argmax(dim=1, keepdim=True)
                y = b.reward + cfg.gamma * (1.0 - b.terminated) * q_next.gather(1, best)
            else:
                y = dqn_target(b.reward, b.terminated, q_next, cfg.gamma)
        q = self.q(b.obs).gather(1, b.action.long())
        loss = F.huber_loss(q, y, delta=cfg.huber_delta)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.q.parameters(), cfg.max_grad_norm)
        reference = cfg.engine == "reference"
        if reference:
            self.opt.step()
        else:
            fused_adam_step(self.opt)
        self.updates += 1
        if cfg.tau < 1.0 and reference:
            soft_update_(list(self.q_target.parameters()), list(self.q.parameters()), cfg.tau)  # eq. 3.13
        elif cfg.tau < 1.0:
            with torch.no_grad():
                torch._foreach_lerp_(list(self.q_target.parameters()), list(self.q.parameters()), cfg.tau)
        elif self.updates % cfg.target_update_interval == 0:
            self.q_target.load_state_dict(self.q.state_dict())  # the periodic hard copy of Algorithm 3
        return {"loss": loss.item(), "q_mean": q.detach().mean().item(), "epsilon": self.epsilon}

    # --- checkpoints --------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "format": 1,
            "algorithm": "dqn",
            "config": self.config.to_dict(),
            "seed": self.seed,
            "obs_dim": self.obs_dim,
            "n_actions": self.n_actions,
            "q": self.q.state_dict(),
            "q_target": self.q_target.state_dict(),
            "opt": self.opt.state_dict(),
            "replay": self.replay.state_dict(),
            "rng": self.rng.bit_generator.state,
            "updates": self.updates,
            "transitions": self.transitions,
        }

    def load_state_dict(self, state: dict) -> None:
        mine = {k: v for k, v in self.config.to_dict().items() if k != "engine"}  # engines store the same
        if state.get("algorithm") != "dqn" or {k: v for k, v in state["config"].items() if k != "engine"} != mine:
            raise ValueError("not a DQN checkpoint with this agent's config")
        if (state["obs_dim"], state["n_actions"]) != (self.obs_dim, self.n_actions):
            raise ValueError("checkpoint observation/action sizes differ from this agent's")
        self.q.load_state_dict(state["q"])
        self.q_target.load_state_dict(state["q_target"])
        fused, foreach = self.opt.param_groups[0].get("fused"), self.opt.param_groups[0].get("foreach")
        self.opt.load_state_dict(state["opt"])
        self.opt.param_groups[0]["fused"], self.opt.param_groups[0]["foreach"] = fused, foreach  # keep our engine
        self.replay.load_state_dict(state["replay"])
        self.rng.bit_generator.state = state["rng"]
        self.updates, self.transitions = int(state["updates"]), int(state["transitions"])

    def save(self, path: str | Path) -> Path:
        return save_checkpoint(self.state_dict(), path)

    def load(self, path: str | Path) -> None:
        self.load_state_dict(load_checkpoint(path))
