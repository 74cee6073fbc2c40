"""Grader of lab 2 (DQN). Run: ``slamnav grade 02 [FILE]``.

Compares your targets, Huber loss and schedule with slamnav.rl.dqn / slamnav.rl.schedule and
torch's huber_loss, and your dqn_update with the package's DQN update (engine="reference")
on twin networks: same weights, a target network that differs from the online one, plain SGD
(Adam's first steps hide loss-scale bugs), the same batch, several steps in a row.
"""

import copy

import numpy as np
import torch
import torch.nn.functional as F

from slamnav.labs.checks import close
from slamnav.rl.dqn import DQN, DQNConfig, dqn_target
from slamnav.rl.replay import Batch
from slamnav.rl.schedule import LinearSchedule

OBS, N_ACT, B = 6, 4, 32


def t(x):
    return torch.tensor(x, dtype=torch.float32)


def make_batch(seed, scale=3.0):
    g = torch.Generator().manual_seed(seed)
    term = (torch.rand(B, 1, generator=g) < 0.3).float()
    term[0], term[1] = 1.0, 0.0
    return Batch(obs=torch.randn(B, OBS, generator=g), action=torch.randint(0, N_ACT, (B, 1), generator=g).float(),
                 reward=torch.randn(B, 1, generator=g) * scale, next_obs=torch.randn(B, OBS, generator=g),
                 terminated=term)


# --- targets ------------------------------------------------------------------------------
def test_dqn_target_hand_case(sub):
    y = sub.dqn_target(t([[1.0], [2.0]]), t([[0.0], [1.0]]), t([[1.0, 3.0], [5.0, 0.0]]), 0.9)
    close(y, [[1.0 + 0.9 * 3.0], [2.0]], "dqn_target: r = [1, 2], terminated = [0, 1], Q' = [[1, 3], [5, 0]], gamma 0.9",
          rtol=1e-6)


def test_dqn_target_matches_reference(sub):
    b = make_batch(0)
    q_next = torch.randn(B, N_ACT, generator=torch.Generator().manual_seed(1))
    close(sub.dqn_target(b.reward, b.terminated, q_next, 0.97), dqn_target(b.reward, b.terminated, q_next, 0.97),
          "dqn_target on a batch of 32 (some terminal)", rtol=1e-6)


def test_double_dqn_target_hand_case(sub):
    online = t([[0.0, 1.0], [2.0, 2.0], [4.0, -1.0]])      # picks 1; a tie -> 0; picks 0
    target = t([[10.0, 5.0], [3.0, 7.0], [1.0, 9.0]])
    y = sub.double_dqn_target(t([[1.0], [1.0], [0.5]]), t([[0.0], [0.0], [1.0]]), online, target, 0.5)
    close(y, [[1.0 + 0.5 * 5.0], [1.0 + 0.5 * 3.0], [0.5]],
          "double_dqn_target: the online net picks the action (ties: lowest index), the target net values it",
          rtol=1e-6)


def test_double_dqn_target_matches_reference(sub):
    b = make_batch(2)
    g = torch.Generator().manual_seed(3)
    on, tg = torch.randn(B, N_ACT, generator=g), torch.randn(B, N_ACT, generator=g)
    want = b.reward + 0.9 * (1.0 - b.terminated) * tg.gather(1, on.argmax(dim=1, keepdim=True))
    close(sub.double_dqn_target(b.reward, b.terminated, on, tg, 0.9), want, "double_dqn_target on a batch of 32",
          rtol=1e-6)


# --- huber ------------------------------------------------------------------------------------
def test_huber_hand_case(sub):
    x = t([-3.0, -1.0, -0.5, 0.0, 0.5, 1.0, 3.0])
    close(sub.huber(x), [2.5, 0.5, 0.125, 0.0, 0.125, 0.5, 2.5], "huber(x) with delta = 1", rtol=1e-6)
    close(sub.huber(t([3.0, -1.5])), [2.5, 1.0], "huber([3, -1.5])", rtol=1e-6)
    close(sub.huber(t([3.0, -1.5]), delta=2.0), [4.0, 1.125], "huber([3, -1.5], delta = 2)", rtol=1e-6)


def test_huber_matches_torch(sub):
    x = torch.randn(5, 7, generator=torch.Generator().manual_seed(4)) * 3
    for delta in (0.5, 1.0, 2.5):
        close(sub.huber(x, delta), F.huber_loss(x, torch.zeros_like(x), reduction="none", delta=delta),
              f"huber of a (5, 7) tensor with delta = {delta}", rtol=1e-6, atol=1e-6)


# --- linear_epsilon -------------------------------------------------------------------------------
def test_linear_epsilon_matches_schedule(sub):
    for start, end, duration in ((1.0, 0.05, 100), (0.5, 0.1, 7), (1.0, 0.04, 8000)):
        sched = LinearSchedule(start, end, duration)
        for step in (-5, 0, 1, duration // 2, duration - 1, duration, duration + 1, 10 * duration):
            close(sub.linear_epsilon(step, start, end, duration), sched(step),
                  f"linear_epsilon(t={step}, start={start}, end={end}, duration={duration})")
    close(sub.linear_epsilon(5, 1.0, 0.2, 0), 0.2, "linear_epsilon with duration = 0 (constant end)")


# --- dqn_update -------------------------------------------------------------------------------------
def twins(seed, double=False, delta=1.0, clip=1e9, lr=0.05):
    cfg = DQNConfig(engine="reference", hidden=(32, 32), double=double, huber_delta=delta, max_grad_norm=clip,
                    target_update_interval=10 ** 6, batch_size=B)
    agent = DQN(OBS, N_ACT, cfg, seed=seed)
    g = torch.Generator().manual_seed(seed + 100)
    with torch.no_grad():                                  # a target network that is not the online one
        for p in agent.q_target.parameters():
            p.add_(torch.randn(p.shape, generator=g) * 0.3)
    agent.observe(np.zeros(OBS), 0, 0.0, np.zeros(OBS), False)
    q, q_target = copy.deepcopy(agent.q), copy.deepcopy(agent.q_target)
    agent.opt = torch.optim.SGD(agent.q.parameters(), lr=lr)
    return agent, q, q_target, torch.optim.SGD(q.parameters(), lr=lr)


def run_twins(sub, seed, steps=3, what="dqn_update", **kw):
    agent, q, q_target, opt = twins(seed, **kw)
    target_before = copy.deepcopy(q_target.state_dict())
    for k in range(steps):
        batch = make_batch(seed * 10 + k)
        agent.replay.sample = lambda batch=batch: batch
        want = agent.update()
        got = sub.dqn_update(q, q_target, opt, batch, agent.config.gamma, kw.get("delta", 1.0), kw.get("double", False),
                             kw.get("clip", 1e9))
        close(got["loss"], want["loss"], f"{what}: the loss returned by update {k + 1}", rtol=1e-5)
        close(got["q_mean"], want["q_mean"], f"{what}: q_mean returned by update {k + 1}", rtol=1e-5, atol=1e-6)
        for (name, p), p_ref in zip(q.named_parameters(), agent.q.parameters()):
            close(p.detach(), p_ref.detach(), f"{what}: online parameter {name} after update {k + 1}",
                  rtol=1e-4, atol=1e-6)
    for k, v in q_target.state_dict().items():
        assert torch.equal(v, target_before[k]), f"{what} changed the target network ({k}); only the caller copies it"
    return agent


def test_dqn_update_matches_reference(sub):
    run_twins(sub, 0, what="dqn_update (plain DQN, SGD, 3 steps)")


def test_dqn_update_huber_branches(sub):
    agent, *_ = twins(1, delta=0.7)
    b = make_batch(10)
    with torch.no_grad():
        err = agent.q(b.obs).gather(1, b.action.long()) - dqn_target(b.reward, b.terminated, agent.q_target(b.next_obs),
                                                                      agent.config.gamma)
    assert (err.abs() > 0.7).any() and (err.abs() < 0.7).any(), "grader precondition: TD errors on both Huber branches"
    run_twins(sub, 1, delta=0.7, what="dqn_update with huber_delta = 0.7")


def test_dqn_update_double(sub):
    run_twins(sub, 2, double=True, what="dqn_update with double = True")


def test_dqn_update_clips_the_gradient(sub):
    agent, *_ = twins(3)
    b = make_batch(30)
    q = agent.q(b.obs).gather(1, b.action.long())
    with torch.no_grad():
        y = dqn_target(b.reward, b.terminated, agent.q_target(b.next_obs), agent.config.gamma)
    grads = torch.autograd.grad(F.huber_loss(q, y), list(agent.q.parameters()))
    norm = torch.linalg.vector_norm(torch.stack([torch.linalg.vector_norm(g) for g in grads]))
    assert norm > 0.2, f"grader precondition: the gradient norm ({float(norm):.3f}) exceeds the clip 0.2"
    run_twins(sub, 3, clip=0.2, what="dqn_update with max_grad_norm = 0.2")
