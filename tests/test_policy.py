"""``slamnav.load_policy(RUN_DIR)``: a trained run's actor as a plain ``obs -> action`` function."""

import gymnasium as gym
import numpy as np
import pytest

import slamnav
from slamnav.config import load_config
from slamnav.rl.checkpoint import load_checkpoint
from slamnav.train import Trainer

TINY = ["episodes=2", "max_steps=30", "warmup_steps=20", "agent.hidden=[16, 16, 16]", "agent.batch_size=16",
        "checkpoint_every=1", "map_term=false", "pose_source=true"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("run")
    Trainer(load_config("quick", TINY), d).run(progress_bar=False)
    return d


def test_load_policy_is_the_runs_deterministic_actor(run_dir):
    policy = slamnav.load_policy(run_dir)
    assert policy.pose_source == "true" and policy.config.agent.hidden == (16, 16, 16)
    actor = load_checkpoint(run_dir / "checkpoint" / "state.pt")["agent"]["actor"]
    assert all(np.array_equal(v.numpy(), policy.agent.actor.state_dict()[k].numpy()) for k, v in actor.items())
    env = gym.make("slamnav/Nav-Env1-v0")
    obs, _ = env.reset(seed=0)
    a = policy(obs)
    assert a.shape == (2,) and 0 <= a[0] <= 0.25 and -1 <= a[1] <= 1
    assert np.array_equal(a, policy(obs)) and np.array_equal(a, policy.agent.act(obs, explore=False))
    for _ in range(5):                                        # drives the env
        obs, *_ = env.step(policy(obs))


def test_load_policy_names_what_is_missing(tmp_path):
    with pytest.raises(FileNotFoundError, match="no config.toml"):
        slamnav.load_policy(tmp_path)
    (tmp_path / "config.toml").write_text('name = "x"\n')
    with pytest.raises(FileNotFoundError, match="checkpoint/state.pt"):
        slamnav.load_policy(tmp_path)
