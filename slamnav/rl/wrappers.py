"""A discrete action set for a continuous-action env, for the "why not DQN" discussion (§3.2, §3.4).

DQN needs ``max_a Q(s, a)`` over a finite set, so to run it on the navigation task the
continuous command ``(v, omega)`` must be replaced by a few fixed commands.
:class:`DiscreteActions` wraps any env with a ``Box`` action space and exposes
``Discrete(n)``; action ``i`` sends row ``i`` of an ``(n, d)`` table of commands.

Default table for a 2-D box ``[v_lo, v_hi] x [w_lo, w_hi]`` (navigation: ``[0, 0.25] m/s x
[-1, 1] rad/s``), five commands, index order:

    0: (v_hi, w_mid)   straight ahead at full speed          (0.25,  0)
    1: (v_hi, w_hi)    full speed, arc left                   (0.25, +1)
    2: (v_hi, w_lo)    full speed, arc right                  (0.25, -1)
    3: (v_lo, w_hi)    turn left on the spot                  (0,    +1)
    4: (v_lo, w_lo)    turn right on the spot                 (0,    -1)

with ``w_mid = (w_lo + w_hi) / 2``. There is no "stop" (it never helps reach a target) and
no reverse (the thesis forbids it, §5.1). For any other box the default is five evenly
spaced values per dimension, taken together (``linspace(lo, hi, 5)`` rows), which needs
a 1-D box; pass ``actions=`` to choose freely.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

__all__ = ["DiscreteActions", "default_action_table"]


def default_action_table(space: gym.spaces.Box) -> np.ndarray:
    """The default ``(n, d)`` command table for ``space`` (see the module docstring)."""
    lo, hi = space.low.astype(np.float64), space.high.astype(np.float64)
    if space.shape == (2,):
        v_lo, w_lo = lo
        v_hi, w_hi = hi
        w_mid = (w_lo + w_hi) / 2
        return np.array([(v_hi, w_mid), (v_hi, w_hi), (v_hi, w_lo), (v_lo, w_hi), (v_lo, w_lo)])
    if space.shape == (1,):
        return np.linspace(lo, hi, 5)
    raise ValueError(f"no default action table for a Box of shape {space.shape}; pass actions=")


class DiscreteActions(gym.ActionWrapper):
    """Expose ``Discrete(n)``; action ``i`` is sent to the wrapped env as ``actions[i]``."""

    def __init__(self, env: gym.Env, actions: np.ndarray | None = None):
        super().__init__(env)
        space = env.action_space
        if not isinstance(space, gym.spaces.Box):
            raise ValueError(f"DiscreteActions needs a Box action space, got {space}")
        table = default_action_table(space) if actions is None else np.asarray(actions, dtype=np.float64)
        if table.ndim != 2 or table.shape[1:] != space.shape or len(table) < 1:
            raise ValueError(f"actions must have shape (n, {space.shape[0]}), got {table.shape}")
        if np.any(table < space.low - 1e-9) or np.any(table > space.high + 1e-9):
            raise ValueError("actions: every command must lie inside the wrapped env's action bounds")
        self.table = table.astype(space.dtype)
        self.action_space = gym.spaces.Discrete(len(table))

    def action(self, action) -> np.ndarray:
        i = int(action)
        if not (0 <= i < len(self.table)):
            raise ValueError(f"action index {i} outside 0..{len(self.table) - 1}")
        return self.table[i].copy()
