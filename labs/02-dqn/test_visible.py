"""Tests to run while you work: ``pytest labs/02-dqn/test_visible.py``. The grader
(``slamnav grade 02``) compares against the package's DQN on twin networks."""

import torch


def test_dqn_target_terminal_row_is_the_reward(sub):
    y = sub.dqn_target(torch.tensor([[2.0]]), torch.tensor([[1.0]]), torch.tensor([[5.0, 6.0]]), 0.9)
    assert torch.allclose(y, torch.tensor([[2.0]]))


def test_huber_small_is_half_square(sub):
    assert torch.allclose(sub.huber(torch.tensor([0.5])), torch.tensor([0.125]))


def test_linear_epsilon_endpoints(sub):
    assert sub.linear_epsilon(0, 1.0, 0.1, 10) == 1.0
    assert abs(sub.linear_epsilon(10, 1.0, 0.1, 10) - 0.1) < 1e-12
