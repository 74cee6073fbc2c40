"""What the environment hands a reward after each step (:class:`RewardInput`).

Defined here, beside the environment that fills it, so that the simulator does not import the
rewards (:mod:`slamnav.rewards` reads it; dependencies run env → reward).
"""

from __future__ import annotations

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
    est_pose: np.ndarray | None = None   # the pose the robot believes (its pose source); None = true
