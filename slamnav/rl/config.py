"""The agents' settings as frozen dataclasses: :class:`DDPGConfig` (thesis §6.1, Table 6.1),
:class:`ParamNoiseConfig` (Algorithm 8) and :class:`DQNConfig` (§3.2).

This module imports only the standard library and :mod:`slamnav.validation`, so a training
config is read and validated (``slamnav.config.load_config``) without importing torch; the
agents themselves (:mod:`slamnav.rl.ddpg`, :mod:`slamnav.rl.dqn`) take these objects.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from slamnav.rl.schedule import LinearSchedule
from slamnav.validation import all_of, between, build, check, each, ge, gt, one_of, require, size

__all__ = ["DDPGConfig", "DQNConfig", "ParamNoiseConfig", "NOISE_TYPES", "NOISE_SPACES", "ENGINES", "NORMS",
           "ADAM_IMPLS", "learner_rules", "require_buffer_holds_a_batch"]

NOISE_TYPES = ("ou", "gaussian", "param", "none")
ENGINES = ("fast", "reference")
NOISE_SPACES = ("action", "normalised", "presquash")
#: normalisation layers of the actor and critic (:mod:`slamnav.rl.networks`)
NORMS = ("none", "layer", "batch")
#: torch Adam implementations the fast engine can step (:mod:`slamnav.rl.fast.ddpg`)
ADAM_IMPLS = ("fused", "foreach", "loop")


def learner_rules() -> dict:
    """The :func:`slamnav.validation.check` rules every value-learning config shares: ``gamma``
    in [0, 1], ``batch_size`` >= 1, ``buffer_size`` >= 1 (and >= ``batch_size``, see
    :func:`require_buffer_holds_a_batch`), ``hidden`` a non-empty tuple of positive sizes."""
    return dict(gamma=between(0, 1), batch_size=ge(1), buffer_size=ge(1), hidden=all_of(size(lo=1), each(ge(1))))


def require_buffer_holds_a_batch(cfg) -> None:
    require(cfg, cfg.buffer_size >= cfg.batch_size, "buffer_size", f"must be ≥ batch_size ({cfg.batch_size})")


@dataclass(frozen=True)
class ParamNoiseConfig:
    """Adaptive parameter-space noise (Algorithm 8; defaults of Plappert et al. for DDPG).

    initial_sigma: sigma_0 of the weight perturbation.
    target_distance: delta of eq. 5.14, in the units chosen by ``normalize_actions``.
    alpha: scaling factor (> 1) of eq. 5.14.
    adapt_interval: T_adapt, training steps between adaptations (thesis §7.4.1: 50).
    normalize_actions: measure the distance on actions mapped to [-1, 1] per dimension
        (``(a - mid) / half``), so one delta fits v in [0, 0.25] and omega in [-1, 1].
    distance_form: ``"rms"`` or ``"thesis"``, see :func:`action_distance`.
    batch_size: states drawn from the replay buffer to estimate E_s in eq. 5.15.
    """

    initial_sigma: float = 0.1
    target_distance: float = 0.2
    alpha: float = 1.01
    adapt_interval: int = 50
    normalize_actions: bool = True
    distance_form: str = "rms"
    batch_size: int = 64

    def __post_init__(self) -> None:
        check(self, initial_sigma=gt(0), target_distance=gt(0), alpha=gt(1), adapt_interval=ge(1),
              distance_form=one_of("rms", "thesis"), batch_size=ge(1))


@dataclass(frozen=True)
class DDPGConfig:
    """DDPG hyperparameters; defaults are the thesis's (§6.1, Table 6.1).

    ``actor_lr`` is 1e-4: Table 6.1 prints 1e-2, but the text of §6.1 and the DDPG paper
    it follows say 1e-4. ``critic_weight_decay`` is the critic's L2 coefficient (1e-2).
    ``noise_sigma`` is the σ of OU or Gaussian noise in action units; ``ou_dt`` is the OU
    time step in control steps (see :mod:`slamnav.rl.noise` for the correlation time).
    ``noise_space`` says where the OU/Gaussian sample is added: ``"action"`` (default, as we
    read §6.1): to ``(v, ω)`` in action units, then clipped; ``"normalised"``: to the squashed
    output before it is multiplied by the limits (``sigmoid(z)`` ∈ [0, 1], ``tanh(z)`` ∈ [−1, 1]),
    then clipped; ``"presquash"``: to the pre-activation ``z``, so the noisy action never leaves
    the box. On v ∈ [0, 0.25] the action-unit OU noise (stationary std 0.37) clips ~40 % of
    noisy actions to v = 0 (the diagnosis study, ``slamnav.studies.diagnosis``, ``results/diagnosis/``).
    ``engine`` picks how the update is computed: "fast" (default, :mod:`slamnav.rl.fast`) or
    "reference" (:meth:`DDPG.reference_update`); both give the same update to float32
    rounding. Two options tune the fast engine only (the reference takes their defaults):
    ``adam`` picks torch's Adam implementation, "fused" (one kernel), "foreach", "loop";
    ``grad_engine``: "manual" computes gradients with the explicit passes of
    :mod:`slamnav.rl.fast.backprop` (plain networks only), "autograd" with torch's autograd,
    "auto" (default) picks "manual" when neither network is normalised.
    ``flush_denormal``: call ``torch.set_flush_denormal(True)`` when the agent is built (see
    :class:`DDPG`, "Denormals").
    """

    actor_lr: float = 1e-4
    critic_lr: float = 1e-3
    critic_weight_decay: float = 1e-2
    gamma: float = 0.99
    tau: float = 1e-3
    batch_size: int = 64
    buffer_size: int = 100_000
    hidden: tuple[int, ...] = (512, 512, 512)
    critic_action_layer: int = 1
    actor_norm: str = "none"
    critic_norm: str = "none"
    output_activations: str | tuple[str, ...] = "auto"
    noise: str = "ou"
    noise_sigma: float = 0.2
    noise_space: str = "action"
    ou_theta: float = 0.15
    ou_dt: float = 1.0
    ou_discretisation: str = "exact"
    param_noise: ParamNoiseConfig = field(default_factory=ParamNoiseConfig)
    engine: str = "fast"
    adam: str = "fused"
    grad_engine: str = "auto"
    flush_denormal: bool = True

    def __post_init__(self) -> None:
        check(self, actor_lr=gt(0), critic_lr=gt(0), critic_weight_decay=ge(0), tau=between(0, 1, lo_open=True),
              **learner_rules(), critic_action_layer=ge(0), actor_norm=one_of(*NORMS), critic_norm=one_of(*NORMS),
              noise=one_of(*NOISE_TYPES), noise_space=one_of(*NOISE_SPACES), noise_sigma=ge(0), ou_theta=gt(0),
              ou_dt=gt(0),
              ou_discretisation=one_of("exact", "euler"), engine=one_of(*ENGINES), adam=one_of(*ADAM_IMPLS),
              grad_engine=one_of("auto", "manual", "autograd"))
        require_buffer_holds_a_batch(self)
        require(self, self.critic_action_layer < len(self.hidden), "critic_action_layer",
                f"must lie in [0, {len(self.hidden) - 1}] (one of the {len(self.hidden)} hidden layers)")
        acts = self.output_activations
        require(self, acts == "auto" or (isinstance(acts, tuple) and all(a in ("sigmoid", "tanh") for a in acts)),
                "output_activations", "must be 'auto' or a list of 'sigmoid'/'tanh'")
        require(self, self.grad_engine != "manual" or (self.actor_norm, self.critic_norm) == ("none", "none"),
                "grad_engine", "'manual' needs actor_norm and critic_norm 'none'; use 'autograd' or 'auto'")
        require(self, self.engine == "fast" or self.adam == "fused", "adam",
                "tunes engine='fast' only; leave it at 'fused' with engine='reference'")
        require(self, self.engine == "fast" or self.grad_engine == "auto", "grad_engine",
                "tunes engine='fast' only; leave it at 'auto' with engine='reference'")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "DDPGConfig":
        """From :meth:`to_dict`'s form (a checkpoint's, a TOML table): :func:`slamnav.validation.build`."""
        return build(cls, d)


@dataclass(frozen=True)
class DQNConfig:
    """DQN hyperparameters (not given by the thesis, which does not train a DQN).

    The defaults were tuned on ``CartPole-v1`` with one gradient step every second
    environment step (``train_gym(..., train_every=2)``): after 30 000 steps the greedy
    policy's mean return over 20 episodes was >= 195 for 8 of 10 seeds (seeds 0-9: 500, 500,
    225, 500, 500, 468, 500, 500, 133, 105). DQN's final policy on CartPole is known to swing;
    the thesis's point that DDPG suits the navigation task better does not rest on it.
    ``target_update_interval`` counts gradient steps.

    ``double=True`` uses the Double-DQN target (van Hasselt et al. 2016), which picks the
    next action with the online network and evaluates it with the target network,
    ``y = r + gamma (1 - d) Q'(s', argmax_a' Q(s', a'))``; it is not part of the thesis.
    ``max_grad_norm`` clips the gradient's global L2 norm before each Adam step.
    ``engine``: "fast" (default) or "reference" (see the module docstring).
    """

    lr: float = 2.3e-3
    gamma: float = 0.99
    batch_size: int = 64
    buffer_size: int = 100_000
    hidden: tuple[int, ...] = (128, 128)
    target_update_interval: int = 64
    tau: float = 1.0
    huber_delta: float = 1.0
    epsilon: LinearSchedule = field(default_factory=lambda: LinearSchedule(1.0, 0.04, 8_000))
    max_grad_norm: float = 10.0
    double: bool = False
    engine: str = "fast"

    def __post_init__(self) -> None:
        check(self, lr=gt(0), **learner_rules(), target_update_interval=ge(1), tau=between(0, 1, lo_open=True),
              huber_delta=gt(0), max_grad_norm=gt(0), engine=one_of("fast", "reference"))
        require_buffer_holds_a_batch(self)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "DQNConfig":
        return build(cls, d)
