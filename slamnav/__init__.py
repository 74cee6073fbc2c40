"""slamnav — continuous-control robot navigation with DDPG and RBPF-SLAM reward shaping.

Importing the package registers the gymnasium environments ``slamnav/Nav-Env1-v0``,
``slamnav/Nav-Env2-v0`` and ``slamnav/Nav-Tour-v0`` (and their ``-Real-v0`` reality-gap twins)
without importing the simulator or torch: ``slamnav --help`` stays fast. ``slamnav.load_policy(RUN_DIR)`` gives a
trained run's policy as a function ``obs -> action`` (:mod:`slamnav.policy`).
"""

__version__ = "0.1.0"

from slamnav.run_profile import profile, sized  # noqa: E402,F401  (the notebooks' quick/full switch)

from slamnav.sim.registration import register_envs as _register_envs

_register_envs()


def load_policy(run_dir, warn=None):
    """A trained run's deterministic policy, ``obs -> action`` (see :mod:`slamnav.policy`)."""
    from slamnav.policy import load_policy as _load
    return _load(run_dir, warn)
