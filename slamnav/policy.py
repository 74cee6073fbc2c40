"""A trained run's policy as a plain function: ``policy = slamnav.load_policy("runs/demo")``,
then ``action = policy(obs)`` — the deterministic actor (exploration noise off) of the run's
newest readable checkpoint, mapping NavEnv's 14-D observation (eq. 5.1) to (v, ω).

The observation must come from an env with the run's ``pose_source``: a policy trained on the
SLAM pose expects the target's polar coordinates from the filter (``slamnav.train.build`` gives
the run's own env, SLAM in the loop included); on the true pose it drives as well only as far
as the filter was accurate.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


class Policy:
    """``obs -> action`` of a trained DDPG actor. ``config`` is the run's
    :class:`~slamnav.config.TrainConfig`, ``agent`` the loaded :class:`~slamnav.rl.ddpg.DDPG`."""

    def __init__(self, agent, config, run_dir: Path):
        self.agent, self.config, self.run_dir = agent, config, run_dir

    @property
    def pose_source(self) -> str:
        return self.config.pose_source

    def __call__(self, obs) -> np.ndarray:
        return self.agent.act(np.asarray(obs, dtype=np.float32), explore=False)

    def __repr__(self) -> str:
        return f"Policy({str(self.run_dir)!r}, pose_source={self.pose_source!r})"


def load_policy(run_dir: str | Path, warn=None) -> Policy:
    """The policy of a run directory written by ``slamnav train`` (``config.toml`` and
    ``checkpoint/state.pt``, falling back to ``checkpoint/previous.pt`` if that is unreadable).
    Raises ``FileNotFoundError`` naming what is missing."""
    from slamnav.config import load_config
    from slamnav.rl.ddpg import DDPG
    from slamnav.checkpoints import load_latest
    run_dir = Path(run_dir)
    if not (run_dir / "config.toml").exists():
        raise FileNotFoundError(f"{run_dir} is not a run directory (no config.toml); train one with `slamnav train`")
    cfg = load_config(run_dir / "config.toml")
    nav = cfg.env  # the observation size and action box of the env the run trained in
    agent = DDPG(nav.lidar_beams + 4, np.array([0.0, -nav.w_max], np.float32),
                 np.array([nav.v_max, nav.w_max], np.float32), cfg.agent, seed=cfg.seed)
    agent.load_state_dict(load_latest(run_dir, warn=warn)["agent"])
    return Policy(agent, cfg, run_dir)
