"""Reinforcement learning for slamnav (thesis ch. 2, 3, §5.1, §5.3, §6.1, Appendix A).

Layout, one idea per module:

* :mod:`~slamnav.rl.mdp`       finite MDPs (eq. 2.1) and a grid-world builder
* :mod:`~slamnav.rl.tabular`   value / policy iteration (Alg. 10, 11), MC control, SARSA (Alg. 1),
  Q-learning (Alg. 2), epsilon-greedy (eq. 2.10)
* :mod:`~slamnav.rl.schedule`  linear epsilon schedule
* :mod:`~slamnav.rl.replay`    preallocated replay ring buffer (§3.2)
* :mod:`~slamnav.rl.networks`  actor, critic (§5.1, §6.1) and DQN's Q-network
* :mod:`~slamnav.rl.fast`      the fast engine: hand-derived gradients of the plain actor/critic,
  torch's fused Adam kernel without its bookkeeping; each must equal the reference it names
* :mod:`~slamnav.rl.noise`     Gaussian, Ornstein-Uhlenbeck, adaptive parameter noise (§5.3, Alg. 8)
* :mod:`~slamnav.rl.dqn`       DQN (§3.2, Alg. 3)
* :mod:`~slamnav.rl.ddpg`      DDPG (§3.4, Alg. 4); its ``reference_update`` is the readable one
* :mod:`~slamnav.rl.wrappers`  a discrete action set for continuous-action envs
* :mod:`~slamnav.rl.loop`      a generic gymnasium train/evaluate loop
* :mod:`~slamnav.rl.checkpoint` atomic ``torch.save`` / ``weights_only`` load
* :mod:`~slamnav.rl.seeding`   the one place where seeds become generators
* :mod:`~slamnav.rl.config`    the agents' settings (standard library only: a training config
  is validated without importing torch)

The names below are imported on first use (a module ``__getattr__``), so importing
:mod:`slamnav.rl.config` does not import torch.
"""

import importlib

_HOME = {
    "slamnav.rl.config": ("DDPGConfig", "DQNConfig", "NOISE_TYPES", "ParamNoiseConfig"),
    "slamnav.rl.ddpg": ("DDPG", "critic_target", "soft_update_"),
    "slamnav.rl.dqn": ("DQN", "dqn_target"),
    "slamnav.rl.loop": ("TrainLog", "evaluate_gym", "train_gym"),
    "slamnav.rl.mdp": ("ACTION_NAMES", "ACTIONS", "FiniteMDP", "GridWorld", "GridWorldConfig", "grid_world"),
    "slamnav.rl.networks": ("Actor", "Critic", "QNetwork"),
    "slamnav.rl.noise": ("AdaptiveParamNoise", "GaussianNoise", "OrnsteinUhlenbeckNoise", "action_distance"),
    "slamnav.rl.replay": ("Batch", "ReplayBuffer"),
    "slamnav.rl.schedule": ("LinearSchedule",),
    "slamnav.rl.seeding": ("SeedStreams", "make_streams", "numpy_rng", "set_torch_threads", "torch_generator"),
    "slamnav.rl.tabular": ("TabularResult", "epsilon_greedy", "greedy_policy", "mc_control", "policy_evaluation",
                           "policy_iteration", "q_learning", "rollout", "sarsa", "value_iteration"),
    "slamnav.rl.wrappers": ("DiscreteActions", "default_action_table"),
}
_MODULE_OF = {name: module for module, names in _HOME.items() for name in names}

__all__ = [
    "ACTIONS", "ACTION_NAMES", "Actor", "AdaptiveParamNoise", "Batch", "Critic", "DDPG", "DDPGConfig",
    "DQN", "DQNConfig", "DiscreteActions", "FiniteMDP", "GaussianNoise", "GridWorld", "GridWorldConfig",
    "LinearSchedule", "NOISE_TYPES", "OrnsteinUhlenbeckNoise", "ParamNoiseConfig", "QNetwork", "ReplayBuffer",
    "SeedStreams", "TabularResult", "TrainLog", "action_distance", "critic_target", "default_action_table",
    "dqn_target", "epsilon_greedy", "evaluate_gym", "greedy_policy", "grid_world", "make_streams",
    "mc_control", "numpy_rng", "policy_evaluation", "policy_iteration", "q_learning", "rollout", "sarsa",
    "set_torch_threads", "soft_update_", "torch_generator", "train_gym", "value_iteration",
]


def __getattr__(name):
    if name in _MODULE_OF:
        return getattr(importlib.import_module(_MODULE_OF[name]), name)
    raise AttributeError(f"module 'slamnav.rl' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
