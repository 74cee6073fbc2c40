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
"""

from slamnav.rl.ddpg import DDPG, NOISE_TYPES, DDPGConfig, critic_target, soft_update_
from slamnav.rl.dqn import DQN, DQNConfig, dqn_target
from slamnav.rl.loop import TrainLog, evaluate_gym, train_gym
from slamnav.rl.mdp import ACTION_NAMES, ACTIONS, FiniteMDP, GridWorld, GridWorldConfig, grid_world
from slamnav.rl.networks import Actor, Critic, QNetwork
from slamnav.rl.noise import (
    AdaptiveParamNoise,
    GaussianNoise,
    OrnsteinUhlenbeckNoise,
    ParamNoiseConfig,
    action_distance,
)
from slamnav.rl.replay import Batch, ReplayBuffer
from slamnav.rl.schedule import LinearSchedule
from slamnav.rl.seeding import SeedStreams, make_streams, numpy_rng, set_torch_threads, torch_generator
from slamnav.rl.tabular import (
    TabularResult,
    epsilon_greedy,
    greedy_policy,
    mc_control,
    policy_evaluation,
    policy_iteration,
    q_learning,
    rollout,
    sarsa,
    value_iteration,
)
from slamnav.rl.wrappers import DiscreteActions, default_action_table

__all__ = [
    "ACTIONS", "ACTION_NAMES", "Actor", "AdaptiveParamNoise", "Batch", "Critic", "DDPG", "DDPGConfig",
    "DQN", "DQNConfig", "DiscreteActions", "FiniteMDP", "GaussianNoise", "GridWorld", "GridWorldConfig",
    "LinearSchedule", "NOISE_TYPES", "OrnsteinUhlenbeckNoise", "ParamNoiseConfig", "QNetwork", "ReplayBuffer",
    "SeedStreams", "TabularResult", "TrainLog", "action_distance", "critic_target", "default_action_table",
    "dqn_target", "epsilon_greedy", "evaluate_gym", "greedy_policy", "grid_world", "make_streams",
    "mc_control", "numpy_rng", "policy_evaluation", "policy_iteration", "q_learning", "rollout", "sarsa",
    "set_torch_threads", "soft_update_", "torch_generator", "train_gym", "value_iteration",
]
