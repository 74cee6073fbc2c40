"""Tests to run while you work: ``pytest labs/03-ddpg/test_visible.py``. The grader
(``slamnav grade 03``) compares your ddpg_update with the package's on twin agents."""

import torch


def test_mask_terminal_is_zero(sub):
    m = sub.bootstrap_mask(torch.tensor([[1.0], [0.0]]), torch.tensor([[0.0], [0.0]]))
    assert torch.equal(m, torch.tensor([[0.0], [1.0]]))


def test_soft_update_tau_one_copies(sub):
    tgt, onl = [torch.zeros(3)], [torch.ones(3)]
    sub.soft_update_(tgt, onl, 1.0)
    assert torch.equal(tgt[0], torch.ones(3))


def test_critic_target_no_bootstrap(sub):
    y = sub.critic_target(torch.tensor([[1.0]]), torch.tensor([[0.0]]), torch.tensor([[9.0]]), 0.99)
    assert torch.allclose(y, torch.tensor([[1.0]]))
