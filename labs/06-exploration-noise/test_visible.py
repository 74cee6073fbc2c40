"""Tests to run while you work: ``pytest labs/06-exploration-noise/test_visible.py``. The grader
(``slamnav grade 06``) compares against the package's noise processes bit for bit."""

import numpy as np
import torch


def test_ou_starts_at_mu(sub):
    ou = sub.OUNoise(2, np.random.default_rng(0), mu=0.5)
    assert np.allclose(ou.x, 0.5)
    assert ou.sample().shape == (2,)


def test_ou_zero_sigma_decays_to_mu(sub):
    ou = sub.OUNoise(1, np.random.default_rng(0), sigma=0.0, theta=1.0, dt=0.5, mu=0.0)
    ou.x = np.array([1.0])
    assert np.isclose(ou.sample()[0], np.exp(-0.5))


def test_action_distance_zero(sub):
    a = torch.ones(4, 2)
    assert sub.action_distance(a, a) == 0.0


def test_adapt_sigma_grows_when_close(sub):
    assert sub.adapt_sigma(0.1, 0.0, 0.2, 2.0) == 0.2
