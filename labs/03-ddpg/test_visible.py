"""Tests to run while you work: ``pytest labs/03-ddpg/test_visible.py``. Each case is small enough
to check by hand; the grader (``slamnav grade 03``) compares your ddpg_update with the package's on
twin agents with real networks."""

import torch

from provided import LabBatch


def t(x):
    return torch.tensor(x, dtype=torch.float32)


def test_bootstrap_mask(sub):
    m = sub.bootstrap_mask(t([[1.0], [0.0], [0.0]]), t([[0.0], [1.0], [0.0]]))
    assert torch.equal(m, t([[0.0], [1.0], [1.0]])), f"terminated -> 0; truncated (not terminated) -> 1; got {m.tolist()}"
    m = sub.bootstrap_mask(torch.tensor([[True], [False]]), torch.tensor([[False], [False]]))
    assert m.dtype == torch.float32, f"the mask is float32 even for bool inputs, got {m.dtype}"


def test_critic_target_by_hand(sub):
    y = sub.critic_target(t([[1.0], [2.0]]), t([[1.0], [0.0]]), t([[10.0], [10.0]]), 0.9)
    assert torch.allclose(y, t([[10.0], [2.0]])), f"1 + 0.9 * 10 and (mask 0) just 2; got {y.tolist()}"


def test_soft_update_by_hand(sub):
    tgt, onl = [t([0.0, 4.0])], [t([4.0, 0.0])]
    sub.soft_update_(tgt, onl, 0.25)
    assert torch.allclose(tgt[0], t([1.0, 3.0])), f"0.25 * online + 0.75 * target = [1, 3], got {tgt[0].tolist()}"
    assert torch.equal(onl[0], t([4.0, 0.0])), "the online tensors must not change"


def test_losses_by_hand(sub):
    critic = lambda obs, action: obs + action            # Q(s, a) = s + a
    loss, q = sub.critic_loss(critic, t([[1.0], [1.0]]), t([[0.0], [1.0]]), t([[0.0], [4.0]]))
    assert torch.allclose(q, t([[1.0], [2.0]])) and abs(float(loss) - 2.5) < 1e-6, (
        f"Q = [1, 2], y = [0, 4]: mean squared error (1 + 4) / 2 = 2.5, got {float(loss)}")
    actor = lambda obs: 2.0 * obs                        # pi(s) = 2 s, so Q(s, pi(s)) = 3 s
    loss = sub.actor_loss(actor, critic, t([[1.0], [3.0]]))
    assert abs(float(loss) + 6.0) < 1e-6, f"-mean(3 s) over s = [1, 3] is -6, got {float(loss)}"


class Scalar(torch.nn.Module):
    """pi(s) = k s (actor) or Q(s, a) = u s + v a (critic): one parameter per factor, no bias."""

    def __init__(self, *values):
        super().__init__()
        self.p = torch.nn.Parameter(t(list(values)))

    def forward(self, obs, action=None):
        return self.p[0] * obs if action is None else self.p[0] * obs + self.p[1] * action


def test_ddpg_update_by_hand(sub):
    actor, critic, actor_t, critic_t = Scalar(1.0), Scalar(1.0, 1.0), Scalar(0.5), Scalar(2.0, 1.0)
    a_opt, c_opt = torch.optim.SGD(actor.parameters(), lr=0.1), torch.optim.SGD(critic.parameters(), lr=0.1)
    batch = LabBatch(t([[1.0]]), t([[1.0]]), t([[0.0]]), t([[1.0]]), t([[0.0]]), t([[0.0]]))
    out = sub.ddpg_update(actor, critic, actor_t, critic_t, a_opt, c_opt, batch, 0.5, 0.5)
    # y = 0 + 0.5 Q'(s', pi'(s')) = 0.5 (2 + 0.5) = 1.25; Q(s, a) = 2: critic loss 0.75^2 = 0.5625, q_mean 2;
    # dL/du = dL/dv = 2 * 0.75 = 1.5 -> u = v = 0.85; actor loss -Q(s, pi(s)) = -(0.85 + 0.85) = -1.7,
    # dL/dk = -0.85 -> k = 1.085; soft updates with tau 0.5: k' = 0.7925, (u', v') = (1.425, 0.925)
    for key, want in (("critic_loss", 0.5625), ("actor_loss", -1.7), ("q_mean", 2.0)):
        assert abs(float(out[key]) - want) < 1e-5, f"{key}: expected {want}, got {out[key]}"
    assert torch.allclose(critic.p.detach(), t([0.85, 0.85])), f"critic after its step: expected [0.85, 0.85], got {critic.p.tolist()}"
    assert torch.allclose(actor.p.detach(), t([1.085])), f"actor after its step (through the updated critic): expected 1.085, got {actor.p.tolist()}"
    assert torch.allclose(actor_t.p.detach(), t([0.7925])), f"target actor: expected 0.7925, got {actor_t.p.tolist()}"
    assert torch.allclose(critic_t.p.detach(), t([1.425, 0.925])), f"target critic: expected [1.425, 0.925], got {critic_t.p.tolist()}"
