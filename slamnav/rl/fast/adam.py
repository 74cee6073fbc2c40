"""A lean ``step()`` for ``torch.optim.Adam(fused=True)`` on CPU.

Must equal: ``torch.optim.Adam(fused=True).step()`` bit for bit (tests/test_rl_optim.py), and
the reference engine's ``torch.optim.Adam(...).step()`` (the single-tensor loop) to float32
rounding (tests/test_rl_engines.py).

Adam (Kingma & Ba; the optimiser of §6.1), for each parameter ``theta`` with gradient ``g``,
L2 coefficient ``lambda`` and step count ``t``:

    g     <- g + lambda theta                      (L2 regularisation, "weight_decay": the
                                                    fused kernel's ORIGINAL mode, the same
                                                    form as the single-tensor Adam; not AdamW)
    m     <- beta1 m + (1 - beta1) g
    v     <- beta2 v + (1 - beta2) g^2
    theta <- theta - lr (m / (1 - beta1^t)) / (sqrt(v / (1 - beta2^t)) + eps)

``Adam(fused=True).step()`` runs this in one kernel per call, but first spends about as long
as the kernel itself on Python bookkeeping (grouping tensors by device and dtype, checks,
profiler hooks) -- a few tenths of a millisecond per call, which matters when one DDPG update
at the thesis size takes ~8 ms and calls it twice. :func:`fused_adam_step` calls the same
kernel (``torch._fused_adam_``) directly on the optimiser's own state, so the arithmetic,
the state tensors and ``state_dict()`` are exactly those of ``opt.step()`` (a test checks
the bits). It falls back to ``opt.step()`` for anything it does not cover.
"""

from __future__ import annotations

import torch

__all__ = ["fused_adam_step"]

_HAS_KERNEL = hasattr(torch, "_fused_adam_")


def _plain_fused(group: dict) -> bool:
    return (group.get("fused") and not group.get("amsgrad") and not group.get("maximize")
            and not group.get("capturable") and not group.get("differentiable")
            and not group.get("decoupled_weight_decay") and not torch.is_tensor(group["lr"]))


@torch.no_grad()
def fused_adam_step(opt: torch.optim.Optimizer) -> None:
    """One Adam step of ``opt`` (a fused, CPU ``torch.optim.Adam``); every parameter must have a gradient."""
    if not (_HAS_KERNEL and isinstance(opt, torch.optim.Adam) and all(_plain_fused(g) for g in opt.param_groups)):
        opt.step()
        return
    for group in opt.param_groups:
        params = group["params"]
        grads, exp_avgs, exp_avg_sqs, steps = [], [], [], []
        for p in params:
            if p.grad is None or p.device.type != "cpu":
                opt.step()  # let torch handle the unusual case
                return
            state = opt.state[p]
            if not state:  # the same initial state Adam(fused=True) creates
                state["step"] = torch.zeros((), dtype=torch.float32)
                state["exp_avg"] = torch.zeros_like(p, memory_format=torch.preserve_format)
                state["exp_avg_sq"] = torch.zeros_like(p, memory_format=torch.preserve_format)
            grads.append(p.grad)
            exp_avgs.append(state["exp_avg"])
            exp_avg_sqs.append(state["exp_avg_sq"])
            steps.append(state["step"])
        beta1, beta2 = group["betas"]
        torch._foreach_add_(steps, 1)
        torch._fused_adam_(params, grads, exp_avgs, exp_avg_sqs, [], steps, amsgrad=False, lr=group["lr"],
                           beta1=beta1, beta2=beta2, weight_decay=group["weight_decay"], eps=group["eps"],
                           maximize=False, grad_scale=None, found_inf=None)
