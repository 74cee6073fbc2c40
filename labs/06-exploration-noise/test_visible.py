"""Tests to run while you work: ``pytest labs/06-exploration-noise/test_visible.py``. Each case is
small enough to check by hand; the grader (``slamnav grade 06``) compares with slamnav.rl.noise from
the same generator state over long runs."""

import math

import numpy as np
import pytest
import torch


def test_ou_first_two_samples_by_hand(sub):
    eps = np.random.default_rng(5).standard_normal((2, 3))            # the draws the process will make
    for disc, decay, std in (("euler", 1 - 0.5 * 0.25, 0.4 * math.sqrt(0.25)),
                             ("exact", math.exp(-0.5 * 0.25), 0.4 * math.sqrt((1 - math.exp(-0.25)) / 1.0))):
        ou = sub.OUNoise(3, np.random.default_rng(5), sigma=0.4, theta=0.5, dt=0.25, mu=1.0, discretisation=disc)
        x1 = 1.0 + std * eps[0]                                          # from x = mu the decay does not matter
        x2 = 1.0 + (x1 - 1.0) * decay + std * eps[1]                     # pulled back towards mu
        assert np.allclose(ou.sample(), x1, atol=1e-12), f"{disc}: the first sample is mu + std eps_1"
        assert np.allclose(ou.sample(), x2, atol=1e-12), f"{disc}: the second is mu + (x_1 - mu) decay + std eps_2"


def test_ou_state_reset_and_copy(sub):
    ou = sub.OUNoise(2, np.random.default_rng(0), mu=0.7, dt=0.5)
    assert np.allclose(ou.x, [0.7, 0.7]) and np.asarray(ou.x).dtype == np.float64, "x starts at mu, float64"
    ou.sample()
    ou.reset()
    assert np.allclose(ou.x, [0.7, 0.7]), "reset() puts x back to mu"

    def overwrite(student):                # sub.run(f) calls f(student): here the caller overwrites a sample
        ou = student.OUNoise(2, np.random.default_rng(0), mu=0.7, dt=0.5)
        out = ou.sample()
        out[:] = 100.0
        return ou.x
    assert np.all(np.asarray(sub.run(overwrite)) < 50), "sample() must return a copy of the state, not the state itself"


def test_ou_parameter_checks(sub):
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError):
        sub.OUNoise(2, rng, theta=0.5, dt=4.0, discretisation="euler")   # theta dt = 2: the Euler step is unstable
    sub.OUNoise(2, rng, theta=0.5, dt=4.0)                               # the exact step is fine there
    sub.OUNoise(2, rng, sigma=0.0)                                       # sigma = 0 is allowed
    for kw in ({"dt": 0.0}, {"theta": 0.0}, {"sigma": -0.1}, {"discretisation": "rk4"}):
        with pytest.raises(ValueError):
            sub.OUNoise(2, rng, **kw)


def test_ou_stationary_std_by_hand(sub):
    rng = np.random.default_rng(0)
    assert abs(sub.OUNoise(2, rng, sigma=0.2, theta=0.15, dt=3.0).stationary_std() - 0.2 / math.sqrt(0.3)) < 1e-12
    got = sub.OUNoise(2, rng, sigma=0.2, theta=0.5, dt=0.4, discretisation="euler").stationary_std()
    assert abs(got - 0.2 / math.sqrt(0.5 * 1.8)) < 1e-12, f"Euler: sigma / sqrt(theta (2 - theta dt)), got {got}"


def test_action_distance_by_hand(sub):
    a, b = torch.zeros(2, 2), torch.tensor([[1.0, 0.0], [1.0, 2.0]])     # per-dimension mean squares m = [1, 2]
    got = sub.action_distance(a, b)
    assert isinstance(got, float) and abs(got - math.sqrt(1.5)) < 1e-6, f"rms: sqrt((1 + 2) / 2), got {got!r}"
    assert abs(sub.action_distance(a, b, "thesis") - math.sqrt(3.0) / 2) < 1e-6, "thesis: sqrt(1 + 2) / 2"


def test_adapt_sigma_by_hand(sub):
    assert abs(sub.adapt_sigma(0.1, 0.1, 0.2, 1.01) - 0.101) < 1e-12, "distance < target: grow by alpha"
    assert abs(sub.adapt_sigma(0.1, 0.3, 0.2, 1.01) - 0.1 / 1.01) < 1e-12, "distance > target: shrink by alpha"
    assert abs(sub.adapt_sigma(0.1, 0.2, 0.2, 1.5) - 0.15) < 1e-12, "distance == target: grow (eq. 5.14's <=)"


def test_perturb_actor_by_hand(sub):
    make = lambda: torch.nn.Sequential(torch.nn.Linear(2, 2), torch.nn.BatchNorm1d(2))
    torch.manual_seed(0)
    src, tgt = make(), make()
    with torch.no_grad():
        src[1].running_mean.fill_(0.5)
    flags = [True, True, False, False]                 # Linear weight and bias perturbed; batch-norm ones copied
    sub.perturb_actor(src, tgt, 0.5, torch.Generator().manual_seed(1), flags)
    g = torch.Generator().manual_seed(1)
    for (name, p), q, noisy in zip(tgt.named_parameters(), src.parameters(), flags):
        want = q + 0.5 * torch.randn(q.shape, generator=g) if noisy else q
        assert torch.allclose(p, want), f"{name}: expected source + sigma * randn (one draw per perturbable parameter) or a copy"
    assert torch.equal(tgt[1].running_mean, src[1].running_mean), "buffers are copied from the source"
