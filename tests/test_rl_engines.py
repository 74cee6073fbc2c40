"""The fast engines against the reference engines (``engine="fast"`` vs ``"reference"``).

Both agents start from one seed (same initial weights, same replay contents and sampling
stream) and take 20 updates; the reference is autograd + ``torch.optim.Adam(...).step()`` +
an explicit soft update (slamnav/rl/ddpg.py), the fast one hand-derived passes or autograd +
the fused Adam kernel + ``_foreach_lerp_`` (slamnav/rl/fast/). Nothing here re-derives a
formula: each engine is checked against the other.

Tolerance (float32): losses to ``rel 1e-4``, weights, targets and Adam moments to
``atol 1e-5, rtol 1e-4``. Why: the engines do the same arithmetic in different orders (the
hand-derived ``mm`` sums the batch in another order than autograd's; the fused kernel and
the single-tensor Adam round their bias corrections differently; ``lerp`` vs
``tau a + (1 - tau) b``), so each op differs by a few ulp (float32 eps 1.2e-7). An Adam step
moves a weight by at most ~lr, so 20 steps drift by a small multiple of 20 lr x (relative
gradient error ~1e-6) plus rounding: we measured <= 1e-6 on the weights and <= 1e-5 on the
losses at these sizes. The tolerance leaves ~10 x headroom, and still fails for a real
difference: ``test_the_comparison_can_fail`` shows that AdamW's decoupled weight decay in
place of Adam's L2 term is caught.
"""

import numpy as np
import pytest
import torch

from slamnav.rl import DDPG, DQN, DDPGConfig, DQNConfig

NAV_LOW, NAV_HIGH = np.array([0.0, -1.0]), np.array([0.25, 1.0])
LOSS_REL, W_ATOL, W_RTOL = 1e-4, 1e-5, 1e-4


def _fill(agent, n=300, seed=0):
    rng = np.random.default_rng(seed)
    for t in range(n):
        obs = rng.standard_normal(agent.obs_dim)
        action = rng.uniform(NAV_LOW, NAV_HIGH) if isinstance(agent, DDPG) else int(rng.integers(agent.n_actions))
        agent.observe(obs, action, rng.standard_normal(), rng.standard_normal(agent.obs_dim), t % 9 == 0)


def _ddpg_pair(**kw):
    base = dict(hidden=(64, 64, 64), batch_size=32, buffer_size=1000)
    base.update(kw)
    agents = [DDPG(14, NAV_LOW, NAV_HIGH, DDPGConfig(engine=e, **base), seed=3) for e in ("fast", "reference")]
    infos = []
    for agent in agents:
        _fill(agent)
        infos.append([agent.update() for _ in range(20)])
    return agents, infos


def _assert_same_losses(infos):
    for fast, ref in zip(*infos):
        assert fast.keys() == ref.keys()
        for k in fast:
            assert fast[k] == pytest.approx(ref[k], rel=LOSS_REL, abs=1e-8), k


def _assert_close_tensors(xs, ys):
    xs, ys = list(xs), list(ys)
    assert len(xs) == len(ys)
    for x, y in zip(xs, ys):
        torch.testing.assert_close(x, y, atol=W_ATOL, rtol=W_RTOL)


def _adam_moments(opt):
    return [s[k] for s in opt.state_dict()["state"].values() for k in ("exp_avg", "exp_avg_sq")]


@pytest.mark.parametrize("kw", [
    {},                                                    # hand-derived passes (plain networks)
    {"critic_action_layer": 0},
    {"actor_lr": 1e-3, "critic_lr": 1e-2, "tau": 0.05},    # larger steps
    {"actor_norm": "layer", "critic_norm": "layer"},       # fast = autograd + fused Adam
    {"actor_norm": "batch", "critic_norm": "batch"},       # batch-norm buffers are soft-updated too
])
def test_ddpg_fast_equals_reference(kw):
    (fast, ref), infos = _ddpg_pair(**kw)
    assert fast.grad_engine == ("manual" if "actor_norm" not in kw else "autograd")
    _assert_same_losses(infos)
    _assert_close_tensors(fast._online + fast._targets, ref._online + ref._targets)
    _assert_close_tensors(_adam_moments(fast.critic_opt), _adam_moments(ref.critic_opt))
    _assert_close_tensors(_adam_moments(fast.actor_opt), _adam_moments(ref.actor_opt))
    assert fast.updates == ref.updates == 20


def test_ddpg_fast_equals_reference_at_the_thesis_size():
    (fast, ref), infos = _ddpg_pair(hidden=(512, 512, 512), batch_size=64)
    _assert_same_losses(infos)
    _assert_close_tensors(fast._online + fast._targets, ref._online + ref._targets)


def test_the_comparison_can_fail():
    """AdamW (decoupled decay) in the reference instead of Adam's L2 term exceeds the tolerance."""
    (fast, ref), _ = _ddpg_pair(critic_weight_decay=0.1, critic_lr=1e-2)
    _assert_close_tensors(fast._online, ref._online)
    wrong = DDPG(14, NAV_LOW, NAV_HIGH, DDPGConfig(engine="reference", hidden=(64, 64, 64), batch_size=32,
                                                   buffer_size=1000, critic_weight_decay=0.1, critic_lr=1e-2), seed=3)
    wrong.critic_opt = torch.optim.AdamW(wrong.critic.parameters(), lr=1e-2, weight_decay=0.1)
    _fill(wrong)
    for _ in range(20):
        wrong.update()
    with pytest.raises(AssertionError):
        _assert_close_tensors(fast._online, wrong._online)


def test_a_checkpoint_of_one_engine_continues_in_the_other(tmp_path):
    (fast, ref), _ = _ddpg_pair()
    path = fast.save(tmp_path / "fast.pt")
    moved = DDPG(14, NAV_LOW, NAV_HIGH, DDPGConfig(engine="reference", hidden=(64, 64, 64), batch_size=32,
                                                   buffer_size=1000), seed=0)
    moved.load(path)
    assert not moved.critic_opt.param_groups[0]["fused"]  # it keeps stepping with its own Adam
    a, b = [fast.update() for _ in range(5)], [moved.update() for _ in range(5)]
    _assert_same_losses((a, b))
    _assert_close_tensors(fast._online, moved._online)


@pytest.mark.parametrize("kw", [{"tau": 1.0, "target_update_interval": 5}, {"tau": 0.1}, {"double": True}])
def test_dqn_fast_equals_reference(kw):
    agents, infos = [], []
    for engine in ("fast", "reference"):
        agent = DQN(6, 3, DQNConfig(hidden=(32, 32), batch_size=16, buffer_size=500, engine=engine, **kw), seed=2)
        _fill(agent)
        infos.append([agent.update() for _ in range(20)])
        agents.append(agent)
    _assert_same_losses(infos)
    fast, ref = agents
    _assert_close_tensors([*fast.q.parameters(), *fast.q_target.parameters()],
                          [*ref.q.parameters(), *ref.q_target.parameters()])
