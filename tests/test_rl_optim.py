"""slamnav.rl.fast.adam.fused_adam_step against torch's own Adam(fused=True).step()."""

import pytest
import torch

from slamnav.rl.fast.adam import fused_adam_step



def _problem(seed):
    g = torch.Generator().manual_seed(seed)
    params = [torch.nn.Parameter(torch.randn(7, 5, generator=g)), torch.nn.Parameter(torch.randn(5, generator=g))]
    grads = [[torch.randn(p.shape, generator=g) for p in params] for _ in range(6)]
    return params, grads


@pytest.mark.parametrize("kwargs", [dict(fused=True, lr=1e-3, weight_decay=1e-2),
                                    dict(fused=True, lr=0.1, betas=(0.5, 0.9), eps=1e-6),
                                    dict(foreach=True, lr=1e-3)])
def test_same_bits_and_state_as_torch_adam(kwargs):
    (pa, grads), (pb, _) = _problem(0), _problem(0)
    oa, ob = torch.optim.Adam(pa, **kwargs), torch.optim.Adam(pb, **kwargs)
    for step_grads in grads:
        for p, q, g in zip(pa, pb, step_grads):
            p.grad, q.grad = g.clone(), g.clone()
        oa.step()
        fused_adam_step(ob)
        for p, q in zip(pa, pb):
            assert torch.equal(p, q)
    sa, sb = oa.state_dict(), ob.state_dict()
    assert sa["param_groups"] == sb["param_groups"]
    for k in sa["state"]:
        for name in ("step", "exp_avg", "exp_avg_sq"):
            assert torch.equal(sa["state"][k][name], sb["state"][k][name])
    # The state written by fused_adam_step loads into a plain Adam, which continues identically.
    oc = torch.optim.Adam(pb, **kwargs)
    oc.load_state_dict(sb)
    for p in pb:
        p.grad = torch.ones_like(p)
    fused_adam_step(oc)
    for p in pa:
        p.grad = torch.ones_like(p)
    oa.step()
    assert all(torch.equal(p, q) for p, q in zip(pa, pb))
