"""Reward functions of the navigation task (thesis §5.2).

A reward is any callable ``reward(step: RewardInput) -> float``; :class:`slamnav.sim.NavEnv`
takes one as its ``reward_fn``. This module ships the thesis's exponential-distance reward
(eq. 5.6/5.7), the default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RewardInput:
    """Everything a reward may look at after one control period."""

    distance: float           # robot–target distance after the step (eq. 5.5), metres
    prev_distance: float      # the same before the step
    pose: np.ndarray          # true pose (x, y, θ) after the step
    target: tuple             # target (x, y)
    action: np.ndarray        # the executed (v, ω)
    reached: bool
    crashed: bool
    truncated: bool           # the step limit was hit (and neither of the above)


@dataclass(frozen=True)
class ExpDistanceReward:
    """r_exp, thesis eq. 5.6/5.7::

        r = r_reached        if d < d_min (reached),
            r_crashed        if the state is an undesirable terminal one (crash; and, as eq. 5.7
                             says, the step limit when ``timeout_is_crash``),
            1 − e^{γ d}      otherwise.

    With γ > 0 the dense part is ≤ 0 and falls off exponentially with the distance d.
    The thesis gives no values for γ, r_reached, r_crashed; ours are documented defaults:
    γ = 0.3 makes the dense penalty −0.35 at 1 m and −7.7 at the arena's 7.2 m diagonal, well
    below the terminal rewards ±50.
    """

    gamma: float = 0.3
    r_reached: float = 50.0
    r_crashed: float = -50.0
    timeout_is_crash: bool = True

    def __call__(self, s: RewardInput) -> float:
        if s.reached:
            return self.r_reached
        if s.crashed or (s.truncated and self.timeout_is_crash):
            return self.r_crashed
        return 1.0 - math.exp(self.gamma * s.distance)
