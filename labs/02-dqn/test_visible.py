"""Tests to run while you work: ``pytest labs/02-dqn/test_visible.py``. Each case is small enough
to check by hand; the grader (``slamnav grade 02``) compares against the package's DQN on twin
networks and larger batches."""

import torch

from slamnav.rl.replay import Batch


def t(x):
    return torch.tensor(x, dtype=torch.float32)


def test_dqn_target_by_hand(sub):
    y = sub.dqn_target(t([[1.0], [2.0]]), t([[0.0], [1.0]]), t([[1.0, 3.0], [5.0, 6.0]]), 0.9)
    # row 0 bootstraps: 1 + 0.9 * max(1, 3) = 3.7; row 1 is terminal: just its reward 2
    assert torch.allclose(y, t([[3.7], [2.0]])), f"expected [[3.7], [2]], got {y.tolist()}"


def test_double_dqn_target_by_hand(sub):
    online, target = t([[0.0, 1.0], [4.0, -1.0]]), t([[10.0, 5.0], [1.0, 9.0]])
    y = sub.double_dqn_target(t([[1.0], [1.0]]), t([[0.0], [0.0]]), online, target, 0.5)
    # the online net picks (1, then 0), the target net values that action: 1 + 0.5 * 5, 1 + 0.5 * 1
    assert torch.allclose(y, t([[3.5], [1.5]])), f"expected [[3.5], [1.5]], got {y.tolist()}"


def test_huber_by_hand(sub):
    assert torch.allclose(sub.huber(t([0.5, -1.0, 3.0])), t([0.125, 0.5, 2.5])), "delta 1: x^2 / 2 inside, |x| - 1/2 outside"
    assert torch.allclose(sub.huber(t([3.0, -1.5]), delta=2.0), t([4.0, 1.125])), "delta 2: 2 (3 - 1) and 1.5^2 / 2"


def test_linear_epsilon_by_hand(sub):
    values = [sub.linear_epsilon(step, 1.0, 0.1, 10) for step in (0, 5, 10, 20)]
    assert [round(v, 12) for v in values] == [1.0, 0.55, 0.1, 0.1], f"expected [1, 0.55, 0.1, 0.1], got {values}"
    assert sub.linear_epsilon(3, 1.0, 0.2, 0) == 0.2, "duration 0: the end value at once"


class Linear(torch.nn.Module):
    """Q(s) = [w0 s, w1 s]: one observation number, two actions, no bias."""

    def __init__(self, w0, w1):
        super().__init__()
        self.w = torch.nn.Parameter(t([[w0], [w1]]))

    def forward(self, obs):
        return obs @ self.w.T


def test_dqn_update_by_hand(sub):
    q, q_target = Linear(1.0, 2.0), Linear(0.5, 3.0)
    opt = torch.optim.SGD(q.parameters(), lr=0.1)
    two = Batch(obs=t([[1.0], [1.0]]), action=t([[0.0], [0.0]]), reward=t([[1.0], [1.0]]),
                next_obs=t([[1.0], [1.0]]), terminated=t([[0.0], [0.0]]))     # the same transition twice
    out = sub.dqn_update(q, q_target, opt, two, 0.5, 1.0, False, None)
    # y = 1 + 0.5 * max(0.5, 3) = 2.5 (target net); q = Q(s)[a=0] = 1; error -1.5 is past delta = 1, so
    # the Huber loss is 1.5 - 0.5 = 1 per row, and its mean over the batch is 1; dL/dw0 = -1 -> w0 = 1.1
    assert abs(float(out["loss"]) - 1.0) < 1e-6, f"loss: expected 1.0 (mean Huber, target net), got {out['loss']}"
    assert abs(float(out["q_mean"]) - 1.0) < 1e-6, f"q_mean: expected 1.0 (Q at the action taken), got {out['q_mean']}"
    assert torch.allclose(q.w.detach(), t([[1.1], [2.0]])), f"after one SGD step: expected w = [1.1, 2], got {q.w.tolist()}"
    sub.dqn_update(q, q_target, opt, two, 0.5, 1.0, False, None)
    assert torch.allclose(q.w.detach(), t([[1.2], [2.0]])), f"a second step (fresh gradients): expected w0 = 1.2, got {q.w.tolist()}"
    assert torch.equal(q_target.w.detach(), t([[0.5], [3.0]])), "dqn_update must not change the target network"


def test_dqn_update_clips_the_gradient(sub):
    q, q_target = Linear(1.0, 2.0), Linear(0.5, 3.0)
    opt = torch.optim.SGD(q.parameters(), lr=0.1)
    one = Batch(obs=t([[1.0]]), action=t([[0.0]]), reward=t([[1.0]]), next_obs=t([[1.0]]), terminated=t([[0.0]]))
    sub.dqn_update(q, q_target, opt, one, 0.5, 1.0, False, 0.5)
    # the gradient (-1, 0) has norm 1 > 0.5: clipped to (-0.5, 0) before the step -> w0 = 1.05
    assert torch.allclose(q.w.detach(), t([[1.05], [2.0]])), f"max_grad_norm 0.5: expected w0 = 1.05, got {q.w.tolist()}"
