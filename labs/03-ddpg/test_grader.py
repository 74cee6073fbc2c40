"""Grader of lab 3 (DDPG). Run: ``slamnav grade 03 [FILE]``.

Compares your functions with slamnav.rl.ddpg / slamnav.rl.networks, and your ddpg_update with
the package's reference update (DDPG(engine="reference").reference_update) on twin agents: all
four networks re-randomised (so targets differ from online networks), plain SGD (Adam's first
steps hide loss-scale bugs), batches with truncated-but-not-terminal rows, several steps.
"""

import copy

import numpy as np
import torch

from slamnav.labs.checks import close
from slamnav.rl.ddpg import DDPG, DDPGConfig
from slamnav.rl.ddpg import critic_target as ref_critic_target
from slamnav.rl.networks import soft_tensors
from slamnav.rl.networks import soft_update_ as ref_soft_update_
from slamnav.rl.replay import Batch

OBS, LOW, HIGH, B = 5, [0.0, -1.0], [0.25, 1.0], 16


def t(x):
    return torch.tensor(x, dtype=torch.float32)


def batches(seed):
    from provided import LabBatch
    g = torch.Generator().manual_seed(seed)
    term = (torch.rand(B, 1, generator=g) < 0.3).float()
    trunc = ((torch.rand(B, 1, generator=g) < 0.4).float() * (1 - term))
    term[0], trunc[0], trunc[1], term[1] = 1.0, 0.0, 1.0, 0.0
    obs, nxt = torch.randn(B, OBS, generator=g), torch.randn(B, OBS, generator=g)
    act = torch.rand(B, 2, generator=g) * t([0.25, 2.0]) + t([0.0, -1.0])
    rew = torch.randn(B, 1, generator=g) * 2
    return Batch(obs, act, rew, nxt, term), LabBatch(obs, act, rew, nxt, term, trunc)


# --- bootstrap_mask, critic_target -----------------------------------------------------------
def test_bootstrap_mask_truncation_bootstraps(sub):
    m = sub.bootstrap_mask(t([[1.0], [0.0], [0.0], [1.0]]), t([[0.0], [1.0], [0.0], [1.0]]))
    close(m, [[0.0], [1.0], [1.0], [0.0]], "bootstrap_mask(terminated=[1,0,0,1], truncated=[0,1,0,1]) "
          "(a truncated, non-terminal step is still bootstrapped)")
    m = sub.bootstrap_mask(torch.tensor([[True], [False]]), torch.tensor([[False], [True]]))
    assert m.dtype == torch.float32, (f"bootstrap_mask returned {m.dtype} for bool inputs: the mask is float32 "
                                      "whatever the input dtype (the lab's dtype rule: convert with .float())")
    close(m, [[0.0], [1.0]], "bootstrap_mask with bool tensors")


def test_critic_target_hand_case(sub):
    y = sub.critic_target(t([[1.0], [2.0]]), t([[1.0], [0.0]]), t([[10.0], [10.0]]), 0.9)
    close(y, [[10.0], [2.0]], "critic_target(r=[1, 2], mask=[1, 0], q_next=[10, 10], gamma=0.9)", rtol=1e-6)


def test_critic_target_matches_reference(sub):
    g = torch.Generator().manual_seed(0)
    r, q, d = torch.randn(B, 1, generator=g), torch.randn(B, 1, generator=g), (torch.rand(B, 1, generator=g) < .5).float()
    close(sub.critic_target(r, 1 - d, q, 0.99), ref_critic_target(r, d, q, 0.99), "critic_target on a batch", rtol=1e-6)


# --- soft_update_ --------------------------------------------------------------------------------
def test_soft_update_hand_case(sub):
    tgt, onl = [t([0.0, 4.0])], [t([4.0, 0.0])]
    sub.soft_update_(tgt, onl, 0.25)
    close(tgt[0], [1.0, 3.0], "soft_update_ with tau = 0.25: target [0, 4], online [4, 0] "
          "(theta' <- tau theta + (1 - tau) theta')", rtol=1e-6)
    close(onl[0], [4.0, 0.0], "the online tensor after soft_update_ (must not change)")


def test_soft_update_matches_reference(sub):
    g = torch.Generator().manual_seed(1)
    shapes = [(3, 4), (4,), (2, 2, 2)]
    tgt = [torch.randn(s, generator=g) for s in shapes]
    onl = [torch.randn(s, generator=g) for s in shapes]
    mine, theirs = [x.clone() for x in tgt], [x.clone() for x in tgt]
    for tau in (0.01, 0.5, 1.0):
        sub.soft_update_(mine, onl, tau)
        ref_soft_update_(theirs, onl, tau)
        for k, (a, b) in enumerate(zip(mine, theirs)):
            close(a, b, f"soft_update_ tensor {k} after tau = {tau}", rtol=1e-6, atol=1e-7)


# --- losses --------------------------------------------------------------------------------------------
def test_critic_loss_hand_case(sub):
    def run(student):                      # runs beside your code: the loss and its graph stay there
        w = torch.tensor(1.0, requires_grad=True)
        critic = lambda obs, action: w * (obs.sum(dim=1, keepdim=True) + action.sum(dim=1, keepdim=True))
        loss, q = student.critic_loss(critic, t([[1.0], [1.0]]), t([[0.0], [1.0]]), t([[0.0], [4.0]]))
        loss.backward()
        return loss.detach(), q.detach(), w.grad
    loss, q, grad = sub.run(run)
    close(q, [[1.0], [2.0]], "the q returned by critic_loss (critic(obs, action))")
    close(loss, 2.5, "critic_loss with Q = [1, 2], y = [0, 4]: mean of squared errors (1 + 4) / 2", rtol=1e-6)
    assert grad is not None, "critic_loss's loss does not depend on the critic's parameters (no gradient reached w)"
    close(grad, (2 * 1 * 1 + 2 * (2 - 4) * 2) / 2, "the gradient of critic_loss (mean, not sum)", rtol=1e-6)


def _actor_case():
    from provided import make_networks
    actor, critic, _, _ = make_networks(OBS, LOW, HIGH, (16, 16), seed=3)
    return actor, critic, torch.randn(B, OBS, generator=torch.Generator().manual_seed(4))


def test_actor_loss_is_minus_mean_q(sub):
    def run(student):                      # runs beside your code: the gradients come back as data
        actor, critic, obs = _actor_case()
        loss = student.actor_loss(actor, critic, obs)
        grads = torch.autograd.grad(loss, list(actor.parameters()), allow_unused=True)
        return loss.detach(), list(grads)
    loss, g_mine = sub.run(run)
    actor, critic, obs = _actor_case()
    want = -critic(obs, actor(obs)).mean()
    close(loss, want.detach(), "actor_loss = -mean Q(s, pi(s))", rtol=1e-5)
    g_want = torch.autograd.grad(want, list(actor.parameters()))
    for k, (a, b) in enumerate(zip(g_mine, g_want)):
        assert a is not None, f"actor_loss does not depend on actor parameter {k} (no gradient reached it)"
        close(a, b, f"gradient of actor_loss with respect to actor parameter {k}", rtol=1e-5, atol=1e-7)


# --- ddpg_update -------------------------------------------------------------------------------------------
def twins(seed, norm="none", tau=0.1, gamma=0.9):
    cfg = DDPGConfig(engine="reference", hidden=(32, 32), actor_norm=norm, critic_norm=norm, tau=tau, gamma=gamma,
                     noise="none", batch_size=B, flush_denormal=False)
    agent = DDPG(OBS, LOW, HIGH, cfg, seed=seed)
    g = torch.Generator().manual_seed(seed + 100)
    with torch.no_grad():                           # re-randomise all four networks: targets != online
        for net in (agent.actor, agent.critic, agent.actor_target, agent.critic_target):
            for p in net.parameters():
                p.add_(torch.randn(p.shape, generator=g) * 0.3)
            for name, b in net.named_buffers():
                if "running_mean" in name:
                    b.add_(torch.randn(b.shape, generator=g) * 0.3)
                elif "running_var" in name:
                    b.mul_(1 + torch.rand(b.shape, generator=g))
    assert not torch.equal(agent.actor.out.weight, agent.actor_target.out.weight), "grader precondition: pi != pi'"
    assert not torch.equal(agent.critic.out.weight, agent.critic_target.out.weight), "grader precondition: Q != Q'"
    nets = [copy.deepcopy(n) for n in (agent.actor, agent.critic, agent.actor_target, agent.critic_target)]
    agent.actor_opt = torch.optim.SGD(agent.actor.parameters(), lr=0.05)
    agent.critic_opt = torch.optim.SGD(agent.critic.parameters(), lr=0.05, weight_decay=1e-2)
    opts = (torch.optim.SGD(nets[0].parameters(), lr=0.05), torch.optim.SGD(nets[1].parameters(), lr=0.05, weight_decay=1e-2))
    return agent, nets, opts


def run_twins(sub, seed, steps, what, norm="none"):
    agent, nets, opts = twins(seed, norm)
    names = ("actor", "critic", "actor_target", "critic_target")
    for k in range(steps):
        ref_batch, lab_batch = batches(seed * 10 + k)
        want = agent.reference_update(ref_batch)
        got = sub.ddpg_update(*nets, *opts, lab_batch, agent.config.gamma, agent.config.tau)
        for key in ("critic_loss", "actor_loss", "q_mean"):
            close(got[key], want[key], f"{what}: {key} returned by update {k + 1}", rtol=1e-5, atol=1e-6)
        for name, mine, theirs in zip(names, nets, (agent.actor, agent.critic, agent.actor_target, agent.critic_target)):
            for (pn, p), q in zip(mine.named_parameters(), theirs.parameters()):
                close(p.detach(), q.detach(), f"{what}: {name} parameter {pn} after update {k + 1}", rtol=1e-4, atol=1e-6)
            for (bn, b), c in zip(mine.named_buffers(), theirs.buffers()):
                close(b, c, f"{what}: {name} buffer {bn} after update {k + 1}", rtol=1e-4, atol=1e-6)


def test_ddpg_update_matches_reference(sub):
    run_twins(sub, 0, 3, "ddpg_update (SGD, 3 steps)")


def test_ddpg_update_with_batch_norm(sub):
    run_twins(sub, 1, 2, "ddpg_update with batch-normalised networks", norm="batch")
