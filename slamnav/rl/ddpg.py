"""Deep Deterministic Policy Gradient (thesis §3.4, Algorithm 4, hyperparameters of §6.1).

Networks: actor ``pi(s; theta_pi)`` and critic ``Q(s, a; theta_Q)`` of §5.1
(:mod:`slamnav.rl.networks`), and target copies ``pi'``, ``Q'`` initialised equal to them.

One training step (:meth:`DDPG.update`) on a replay mini-batch ``(s_i, a_i, r_i, s'_i, d_i)``,
``d_i = 1`` iff ``s'_i`` is terminal (a time-limit truncation is *not* terminal):

1. critic target   ``y_i = r_i + gamma (1 - d_i) Q'(s'_i, pi'(s'_i))``            (eq. 3.10)
2. critic loss     ``L_Q = 1/B sum_i (y_i - Q(s_i, a_i))^2``, one Adam step with L2 weight
   decay (Adam ``weight_decay`` adds ``lambda theta_Q`` to the gradient)
3. actor loss      ``L_pi = -1/B sum_i Q(s_i, pi(s_i))``; its gradient is the deterministic
   policy gradient ``grad_theta pi(s) grad_a Q(s, a)|_{a = pi(s)}`` of eq. 3.12; one Adam step
   on the actor's parameters (the critic is not changed by it)
4. soft targets    ``theta' <- tau theta + (1 - tau) theta'`` for both networks      (eq. 3.13)

Acting (:meth:`DDPG.act`): ``a_t = clip(pi(s_t) + N_t, low, high)`` -- the noise is added
first and the result clipped to the actuator limits (§6.1). ``N_t`` is OU noise (default,
σ 0.2, θ 0.15, explicit dt), Gaussian noise, none, or -- with ``noise="param"`` -- the
action of an adaptively perturbed actor copy (Algorithm 8, :mod:`slamnav.rl.noise`).

Determinism: all randomness comes from ``seed`` through :mod:`slamnav.rl.seeding`
(named streams "init", "replay", "noise", "param_noise"); with a fixed torch thread count
two agents with the same seed and inputs produce identical bits, and a checkpoint
(:meth:`DDPG.save`) holds everything needed to continue bit-for-bit: networks, targets,
optimiser moments, noise state, the replay buffer and every generator's state.

Two engines compute the same update (``DDPGConfig.engine``):

* ``"reference"``: :meth:`DDPG.reference_update` below -- autograd, ``torch.optim.Adam(...).step()``
  and an explicit soft update, in the order of Algorithm 4. Read this one.
* ``"fast"`` (default): :mod:`slamnav.rl.fast` -- hand-derived passes, torch's fused Adam
  kernel without its Python bookkeeping, ``torch._foreach_lerp_`` soft updates; ~8 ms per
  update at 3 x 512, batch 64, on one core (bench/bench_ddpg.py). It must equal the
  reference to float32 rounding, and tests/test_rl_engines.py checks that it does.

Both engines apply the critic's L2 term the same way: Adam's ``weight_decay`` adds
``lambda theta_Q`` to the gradient before the moment estimates (L2-regularised Adam, as the
thesis and the DDPG paper use it; not AdamW's decoupled decay).
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from slamnav.rl.checkpoint import load_checkpoint, save_checkpoint
from slamnav.rl.config import ENGINES, NOISE_SPACES, NOISE_TYPES, DDPGConfig, ParamNoiseConfig  # noqa: F401  (re-exported)
from slamnav.rl.fast.backprop import ActorPass
from slamnav.rl.fast.ddpg import FastDDPGUpdate
from slamnav.rl.networks import Actor, Critic, soft_tensors, soft_update_
from slamnav.rl.noise import (
    AdaptiveParamNoise,
    GaussianNoise,
    OrnsteinUhlenbeckNoise,
    action_distance,
)
from slamnav.rl.replay import ReplayBuffer
from slamnav.rl.seeding import SeedStreams

__all__ = ["DDPGConfig", "DDPG", "ENGINES", "NOISE_TYPES", "critic_target", "soft_update_"]

CHECKPOINT_FORMAT = 1



def critic_target(reward: torch.Tensor, terminated: torch.Tensor, q_next: torch.Tensor, gamma: float) -> torch.Tensor:
    """``y = r + gamma (1 - terminated) Q'(s', pi'(s'))`` (eq. 3.10; terminal states do not bootstrap)."""
    return reward + gamma * (1.0 - terminated) * q_next


class DDPG:
    """The DDPG agent of Algorithm 4.

    Parameters
    ----------
    obs_dim : size of the observation vector (14 for the navigation task, eq. 5.1).
    action_low, action_high : the action box (navigation: ``(0, -1)`` and ``(0.25, 1)``).
    config : :class:`DDPGConfig`.
    seed : the one seed from which every random stream of the agent is derived.

    Use: ``a = agent.act(obs)``; ``agent.observe(obs, a, r, next_obs, terminated)``;
    ``info = agent.update()`` once per environment step after a warm-up; ``agent.reset_noise()``
    at the start of every episode.

    Denormals: with the critic's L2 term, Adam drives the weights of ReLU units that never
    activate geometrically towards zero; after a few thousand updates they reach the
    subnormal range (< 1.2e-38), where x86 arithmetic takes a slow micro-code path and an
    update at 3 x 512 slowed from ~9 ms to over 24 ms on our machine. ``flush_denormal``
    (default on) therefore calls ``torch.set_flush_denormal(True)``, which flushes
    subnormals to zero on the calling thread for the rest of the process. It changes
    results only below 1.2e-38 and keeps runs deterministic (same setting, same bits).
    """

    def __init__(self, obs_dim: int, action_low, action_high, config: DDPGConfig | None = None, seed: int = 0):
        cfg = config or DDPGConfig()
        self.config, self.seed = cfg, int(seed)
        if cfg.flush_denormal:
            torch.set_flush_denormal(True)
        self.obs_dim = int(obs_dim)
        self.action_low = np.asarray(action_low, dtype=np.float32).reshape(-1)
        self.action_high = np.asarray(action_high, dtype=np.float32).reshape(-1)
        self.action_dim = int(self.action_low.size)
        streams = SeedStreams(self.seed)

        init = streams.torch("init")
        self.actor = Actor(self.obs_dim, self.action_low, self.action_high, cfg.hidden, cfg.actor_norm,
                           cfg.output_activations, generator=init)
        self.critic = Critic(self.obs_dim, self.action_dim, cfg.hidden, cfg.critic_action_layer, cfg.critic_norm,
                             generator=init)
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_target.eval()  # batch norm (if any) uses its running statistics in targets
        self.critic_target.eval()
        if cfg.engine == "reference":
            self._fast = None
            self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.actor_lr)
            self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=cfg.critic_lr,
                                               weight_decay=cfg.critic_weight_decay)  # L2 on theta_Q
            self.grad_engine = "autograd"
        else:
            self._fast = FastDDPGUpdate(self)  # its own optimisers (fused Adam) and buffers
            self.actor_opt, self.critic_opt = self._fast.actor_opt, self._fast.critic_opt
            self.grad_engine = self._fast.grad_engine
        self._targets = soft_tensors(self.critic_target) + soft_tensors(self.actor_target)
        self._online = soft_tensors(self.critic) + soft_tensors(self.actor)
        self._uses_batch_norm = "batch" in (cfg.actor_norm, cfg.critic_norm)

        self.replay = ReplayBuffer(self.obs_dim, self.action_dim, cfg.buffer_size, cfg.batch_size,
                                   streams.numpy("replay"))
        self.noise = None
        self.param_noise = None
        if cfg.noise == "ou":
            self.noise = OrnsteinUhlenbeckNoise(self.action_dim, streams.numpy("noise"), sigma=cfg.noise_sigma,
                                                theta=cfg.ou_theta, dt=cfg.ou_dt,
                                                discretisation=cfg.ou_discretisation)
        elif cfg.noise == "gaussian":
            self.noise = GaussianNoise(self.action_dim, cfg.noise_sigma, streams.numpy("noise"))
        elif cfg.noise == "param":
            self.param_noise = AdaptiveParamNoise(cfg.param_noise, streams.torch("param_noise"))
            self.perturbed_actor = copy.deepcopy(self.actor).requires_grad_(False)  # pi~, explores
            self.adaptive_actor = copy.deepcopy(self.actor).requires_grad_(False)  # pi-bar, measures sigma
            self._perturbable = self.actor.perturbable()
        self.updates = 0  # gradient steps taken
        self.transitions = 0  # transitions observed
        self._obs_t = torch.zeros(1, self.obs_dim)
        # fast engine, plain actor: act with the explicit forward into buffers (same kernels
        # and bits as the module's forward, without nn.Module's per-layer call overhead)
        self._pass_act = ActorPass(self.actor, 1) if cfg.actor_norm == "none" and cfg.engine == "fast" else None
        self.reset_noise()

    # --- acting -------------------------------------------------------------------------
    def reset_noise(self) -> None:
        """Start of an episode: reset OU to its mean, or re-perturb the exploring actor."""
        if self.noise is not None:
            self.noise.reset()
        if self.param_noise is not None:
            self.param_noise.perturb(self.actor, self.perturbed_actor, self._perturbable)

    @torch.no_grad()
    def act(self, obs, explore: bool = True) -> np.ndarray:
        """``clip(pi(s) + N, low, high)`` when exploring, ``pi(s)`` otherwise (float32)."""
        self._obs_t[0] = torch.from_numpy(np.asarray(obs, dtype=np.float32).reshape(-1))
        net = self.perturbed_actor if (explore and self.param_noise is not None) else self.actor
        if net is self.actor and self._pass_act is not None:
            a = self._pass_act.forward(self._obs_t)[0].numpy().astype(np.float64)
        elif self._uses_batch_norm:
            was_training = net.training
            net.eval()
            a = net(self._obs_t)[0].numpy().astype(np.float64)
            net.train(was_training)
        else:
            a = net(self._obs_t)[0].numpy().astype(np.float64)
        if explore and self.noise is not None:
            a = self._add_noise(a, self.noise.sample())
        return np.clip(a, self.action_low, self.action_high).astype(np.float32)

    def _add_noise(self, a: np.ndarray, n: np.ndarray) -> np.ndarray:
        """``a`` plus the noise sample ``n`` in the space ``config.noise_space`` names."""
        space = self.config.noise_space
        if space == "action":
            return a + n
        mid = self.actor.act_mid.numpy().astype(np.float64)
        half = self.actor.act_half.numpy().astype(np.float64)
        k = self.actor.pre_scale.numpy().astype(np.float64)       # 1/2 on sigmoid dimensions
        if space == "normalised":      # sigmoid(z) + n (a moves by 2·half·n) or tanh(z) + n (half·n)
            return a + half * n / k
        u = (a - mid) / half                                     # tanh(k z) ∈ (−1, 1)
        z = np.arctanh(np.clip(u, -1 + 1e-7, 1 - 1e-7)) / k
        return mid + half * np.tanh(k * (z + n))

    def observe(self, obs, action, reward: float, next_obs, terminated: bool) -> None:
        """Store ``(s, a, r, s', terminated)``. Pass ``terminated``, not ``truncated``."""
        self.replay.add(obs, action, reward, next_obs, terminated)
        self.transitions += 1

    # --- learning -----------------------------------------------------------------------
    def update(self) -> dict:
        """One DDPG training step: sample a mini-batch from the replay buffer, then steps 1-4 of
        the module docstring with the configured engine.

        Returns ``{"critic_loss", "actor_loss", "q_mean"}`` (``q_mean``: mean of
        ``Q(s_i, a_i)`` over the batch, the thesis's "mean batch Q"), plus
        ``"param_sigma"``/``"param_distance"`` after a parameter-noise adaptation.
        """
        if len(self.replay) == 0:
            raise ValueError("update() needs at least one observed transition")
        batch = self.replay.sample()  # a random mini-batch of N transitions from R
        info = self.reference_update(batch) if self._fast is None else self._fast(batch)
        self.updates += 1
        if self.param_noise is not None and self.updates % self.config.param_noise.adapt_interval == 0:
            info.update(self.adapt_param_noise())
        return info

    def reference_update(self, batch) -> dict:
        """Steps 1-4 of the module docstring on ``batch``, as Algorithm 4 states them.

        This is the reference engine (``DDPGConfig(engine="reference")``); the fast engine,
        :class:`slamnav.rl.fast.ddpg.FastDDPGUpdate`, must give the same result.
        """
        cfg = self.config
        s, a, r, s_next, done = batch.obs, batch.action, batch.reward, batch.next_obs, batch.terminated
        # 1. y_i = r_i + gamma (1 - d_i) Q'(s'_i, pi'(s'_i)): the targets' outputs are constants (eq. 3.10)
        with torch.no_grad():
            y = critic_target(r, done, self.critic_target(s_next, self.actor_target(s_next)), cfg.gamma)
        # 2. critic: one Adam step on L_Q = 1/B sum_i (y_i - Q(s_i, a_i))^2 (+ L2 via weight_decay)
        q = self.critic(s, a)
        critic_loss = F.mse_loss(q, y)
        self.critic_opt.zero_grad()
        critic_loss.backward()
        self.critic_opt.step()
        # 3. actor: one Adam step on L_pi = -1/B sum_i Q(s_i, pi(s_i)) -- the gradient flows through
        #    the (just updated) critic into pi: the deterministic policy gradient of eq. 3.12. The
        #    critic's parameters get gradients too; critic_opt.zero_grad() clears them next time.
        actor_loss = -self.critic(s, self.actor(s)).mean()
        self.actor_opt.zero_grad()
        actor_loss.backward()
        self.actor_opt.step()
        # 4. soft target updates theta' <- tau theta + (1 - tau) theta' (eq. 3.13)
        soft_update_(soft_tensors(self.critic_target), soft_tensors(self.critic), cfg.tau)
        soft_update_(soft_tensors(self.actor_target), soft_tensors(self.actor), cfg.tau)
        return {"critic_loss": critic_loss.item(), "actor_loss": actor_loss.item(), "q_mean": q.detach().mean().item()}

    @torch.no_grad()
    def adapt_param_noise(self) -> dict:
        """Algorithm 8's adaptation: perturb pi-bar with the current sigma, measure eq. 5.15 on a
        replay batch, rescale sigma by eq. 5.14."""
        if self.param_noise is None:
            raise ValueError("adapt_param_noise() needs DDPGConfig(noise='param')")
        pn, pcfg = self.param_noise, self.config.param_noise
        pn.perturb(self.actor, self.adaptive_actor, self._perturbable)
        states = torch.from_numpy(self.replay.sample_obs(pcfg.batch_size))
        was_training = self.actor.training
        self.actor.eval()  # batch norm (if any): use, do not update, the running statistics
        self.adaptive_actor.eval()
        a, a_bar = self.actor(states), self.adaptive_actor(states)
        self.actor.train(was_training)
        if pcfg.normalize_actions:
            a, a_bar = a / self.actor.act_half, a_bar / self.actor.act_half  # the common mid cancels
        d = action_distance(a, a_bar, pcfg.distance_form)
        return {"param_sigma": pn.adapt(d), "param_distance": d}

    # --- checkpoints --------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Everything needed to continue bit-for-bit; plain tensors/containers only."""
        state = {
            "format": CHECKPOINT_FORMAT,
            "algorithm": "ddpg",
            "config": self.config.to_dict(),
            "seed": self.seed,
            "obs_dim": self.obs_dim,
            "action_low": self.action_low.tolist(),
            "action_high": self.action_high.tolist(),
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "replay": self.replay.state_dict(),
            "updates": self.updates,
            "transitions": self.transitions,
            "noise": None if self.noise is None else self.noise.state_dict(),
        }
        if self.param_noise is not None:
            state["param_noise"] = self.param_noise.state_dict()
            state["perturbed_actor"] = self.perturbed_actor.state_dict()
            state["adaptive_actor"] = self.adaptive_actor.state_dict()
        return state

    def load_state_dict(self, state: dict) -> None:
        if state.get("algorithm") != "ddpg" or state.get("format") != CHECKPOINT_FORMAT:
            raise ValueError("not a DDPG checkpoint of this format")
        # The engine, how gradients are computed and the denormal mode do not change what is
        # stored: a checkpoint of one engine continues in the other.
        ignore = ("engine", "adam", "grad_engine", "flush_denormal")
        mine = {k: v for k, v in self.config.to_dict().items() if k not in ignore}
        if {k: v for k, v in state["config"].items() if k not in ignore} != mine:
            raise ValueError("checkpoint config differs from this agent's config; use DDPG.from_checkpoint")
        if state["obs_dim"] != self.obs_dim or state["action_low"] != self.action_low.tolist() \
                or state["action_high"] != self.action_high.tolist():
            raise ValueError("checkpoint observation/action spaces differ from this agent's")
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.actor_target.load_state_dict(state["actor_target"])
        self.critic_target.load_state_dict(state["critic_target"])
        _load_optimiser(self.actor_opt, state["actor_opt"])
        _load_optimiser(self.critic_opt, state["critic_opt"])
        self.replay.load_state_dict(state["replay"])
        self.updates, self.transitions = int(state["updates"]), int(state["transitions"])
        if self.noise is not None:
            self.noise.load_state_dict(state["noise"])
        if self.param_noise is not None:
            self.param_noise.load_state_dict(state["param_noise"])
            self.perturbed_actor.load_state_dict(state["perturbed_actor"])
            self.adaptive_actor.load_state_dict(state["adaptive_actor"])

    def save(self, path: str | Path) -> Path:
        """Write :meth:`state_dict` atomically to ``path``."""
        return save_checkpoint(self.state_dict(), path)

    def load(self, path: str | Path) -> None:
        """Restore this agent from a file written by :meth:`save` (same config)."""
        self.load_state_dict(load_checkpoint(path))

    @classmethod
    def from_checkpoint(cls, path: str | Path) -> "DDPG":
        """Build an agent with the checkpoint's config and restore it."""
        state = load_checkpoint(path)
        agent = cls(state["obs_dim"], state["action_low"], state["action_high"],
                    DDPGConfig.from_dict(state["config"]), seed=state["seed"])
        agent.load_state_dict(state)
        return agent


def _load_optimiser(opt: torch.optim.Optimizer, state: dict) -> None:
    """``opt.load_state_dict(state)``, keeping ``opt``'s own implementation (torch would take the
    saved groups' ``fused``/``foreach`` flags, so that a fast checkpoint would make a
    reference agent step with the fused kernel)."""
    impl = [(g.get("fused"), g.get("foreach")) for g in opt.param_groups]
    opt.load_state_dict(state)
    for group, (fused, foreach) in zip(opt.param_groups, impl):
        group["fused"], group["foreach"] = fused, foreach
