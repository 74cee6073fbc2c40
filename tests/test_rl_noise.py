"""Exploration noise (§5.3, §6.1): OU statistics for the dt convention, Gaussian noise,
parameter-space noise perturbation and adaptation (eq. 5.14-5.15, Algorithm 8)."""

import math

import numpy as np
import pytest
import torch

from slamnav.rl import (
    DDPG,
    Actor,
    AdaptiveParamNoise,
    DDPGConfig,
    GaussianNoise,
    OrnsteinUhlenbeckNoise,
    ParamNoiseConfig,
    action_distance,
)


N_PARALLEL = 20_000  # independent OU dimensions simulated side by side


@pytest.mark.parametrize("dt", [1.0, 0.1])
def test_ou_exact_stationary_std_is_sigma_over_sqrt_two_theta(dt):
    ou = OrnsteinUhlenbeckNoise(N_PARALLEL, np.random.default_rng(0), sigma=0.2, theta=0.15, dt=dt)
    # After one step from the mean: var = sigma^2 (1 - e^{-2 theta dt}) / (2 theta).
    x1 = ou.sample()
    one_step = 0.2 * math.sqrt((1 - math.exp(-2 * 0.15 * dt)) / 0.3)
    assert x1.std() == pytest.approx(one_step, rel=0.02)
    steps = int(round(10 / (0.15 * dt)))  # e^{-2 theta t} = e^{-20}: stationary
    for _ in range(steps):
        x = ou.sample()
    assert ou.stationary_std == pytest.approx(0.2 / math.sqrt(0.3))
    assert x.std() == pytest.approx(0.2 / math.sqrt(0.3), rel=0.02)
    assert abs(x.mean()) < 0.01
    # Lag-1 autocorrelation e^{-theta dt}: the correlation time is 1/(theta dt) steps.
    x_next = ou.sample()
    assert np.corrcoef(x, x_next)[0, 1] == pytest.approx(math.exp(-0.15 * dt), abs=0.01)
    assert ou.correlation_steps == pytest.approx(1 / (0.15 * dt))


def test_ou_euler_stationary_std_and_reset():
    ou = OrnsteinUhlenbeckNoise(N_PARALLEL, np.random.default_rng(1), discretisation="euler", dt=1.0)
    for _ in range(400):
        x = ou.sample()
    expected = 0.2 / math.sqrt(0.15 * (2 - 0.15))
    assert ou.stationary_std == pytest.approx(expected)
    assert x.std() == pytest.approx(expected, rel=0.02)
    ou.reset()
    np.testing.assert_array_equal(ou.x, 0.0)
    with pytest.raises(ValueError, match="dt"):
        OrnsteinUhlenbeckNoise(1, np.random.default_rng(0), theta=0.15, dt=20.0, discretisation="euler")


def test_noise_state_round_trip_continues_identically():
    a = OrnsteinUhlenbeckNoise(2, np.random.default_rng(5))
    for _ in range(7):
        a.sample()
    b = OrnsteinUhlenbeckNoise(2, np.random.default_rng(123))
    b.load_state_dict(a.state_dict())
    np.testing.assert_array_equal([a.sample() for _ in range(5)], [b.sample() for _ in range(5)])
    g = GaussianNoise(N_PARALLEL, 0.3, np.random.default_rng(2))
    assert g.sample().std() == pytest.approx(0.3, rel=0.02)


def test_action_distance_hand_computed():
    a = torch.zeros(2, 2)
    b = torch.tensor([[3.0, 4.0], [0.0, 0.0]])
    # E_s[(a - b)^2] per action: 4.5 and 8; sum 12.5.
    assert action_distance(a, b, "rms") == pytest.approx(math.sqrt(12.5 / 2))
    assert action_distance(a, b, "thesis") == pytest.approx(math.sqrt(12.5) / 2)


def test_adapt_follows_eq_5_14():
    pn = AdaptiveParamNoise(ParamNoiseConfig(initial_sigma=0.1, target_distance=0.2, alpha=1.01), torch.Generator())
    assert pn.adapt(0.1) == pytest.approx(0.101)  # too little effect: grow
    assert pn.adapt(0.2) == pytest.approx(0.101 * 1.01)  # d <= delta still grows
    assert pn.adapt(0.5) == pytest.approx(0.101)  # too much: shrink


def test_perturb_leaves_layer_norm_parameters_and_the_source_alone():
    actor = Actor(14, (0.0, -1.0), (0.25, 1.0), hidden=(256, 256), norm="layer",
                  generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        actor.norms[0].weight.fill_(1.7)
    before = [p.clone() for p in actor.parameters()]
    noisy = Actor(14, (0.0, -1.0), (0.25, 1.0), hidden=(256, 256), norm="layer")
    pn = AdaptiveParamNoise(ParamNoiseConfig(initial_sigma=0.05), torch.Generator().manual_seed(1))
    pn.perturb(actor, noisy, actor.perturbable())
    for (name, p), q, flag, p0 in zip(actor.named_parameters(), noisy.parameters(), actor.perturbable(), before):
        assert torch.equal(p, p0)
        if flag:
            assert (q - p).std().item() == pytest.approx(0.05, rel=0.1 if p.numel() > 1000 else 0.6), name
        else:
            assert torch.equal(q, p), name


def _param_agent(initial_sigma, alpha=1.05):
    cfg = DDPGConfig(hidden=(64, 64), actor_norm="layer", noise="param", batch_size=32, buffer_size=1000,
                     param_noise=ParamNoiseConfig(initial_sigma=initial_sigma, target_distance=0.2, alpha=alpha))
    agent = DDPG(6, (0.0, -1.0), (0.25, 1.0), cfg, seed=0)
    rng = np.random.default_rng(0)
    for _ in range(500):
        agent.observe(rng.standard_normal(6), rng.uniform(0, 0.25, 2), 0.0, rng.standard_normal(6), False)
    return agent


@pytest.mark.parametrize("initial_sigma", [0.002, 2.0])
def test_adaptation_drives_the_action_distance_to_the_target(initial_sigma):
    """Algorithm 8 on a fixed actor: sigma moves monotonically while the measured distance is
    on one side of delta, then hovers where the distance is about delta."""
    agent = _param_agent(initial_sigma)
    sigmas, dists = [], []
    for _ in range(250):
        info = agent.adapt_param_noise()
        sigmas.append(info["param_sigma"])
        dists.append(info["param_distance"])
    sigmas, dists = np.array(sigmas), np.array(dists)
    if initial_sigma < 0.01:
        assert dists[0] < 0.2 and sigmas[10] > sigmas[0]
    else:
        assert dists[0] > 0.2 and sigmas[10] < sigmas[0]
    assert 0.1 < np.median(dists[-50:]) < 0.4
    assert np.mean(dists[-50:] <= 0.2) == pytest.approx(0.5, abs=0.3)


def test_parameter_noise_reperturbs_each_episode_and_is_state_dependent():
    agent = _param_agent(0.3)
    obs = np.ones(6)
    a1 = agent.act(obs)
    assert np.array_equal(agent.act(obs), a1)  # same state, same perturbation: same action
    agent.reset_noise()
    assert not np.array_equal(agent.act(obs), a1)  # new episode, new perturbation
    assert not np.array_equal(agent.act(obs), agent.act(obs, explore=False))
