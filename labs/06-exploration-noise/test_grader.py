"""Grader of lab 6 (exploration noise). Run: ``slamnav grade 06 [FILE]``.

Compares your OUNoise with slamnav.rl.noise.OrnsteinUhlenbeckNoise from the same generator
state (at dt != 1: at dt = 1 a missing sqrt(dt) is exactly right), your action_distance,
adapt_sigma and perturb_actor with slamnav.rl.noise's action_distance and AdaptiveParamNoise.
"""

import math

import numpy as np
import torch

from slamnav.labs.checks import close, raises, same_draws
from slamnav.rl import noise as ref
from slamnav.rl.networks import Actor



def _compare_ou(sub, seed, n=60, **kw):
    r1, r2 = np.random.default_rng(seed), np.random.default_rng(seed)
    mine = sub.OUNoise(3, r1, **kw)
    theirs = ref.OrnsteinUhlenbeckNoise(3, r2, **kw)
    for k in range(n):
        close(mine.sample(), theirs.sample(), f"OUNoise({kw}) sample {k + 1}", rtol=1e-9, atol=1e-12)
    same_draws(r1, r2, f"OUNoise({kw}).sample")


# --- OUNoise -----------------------------------------------------------------------------
def test_ou_exact_at_small_dt(sub):
    _compare_ou(sub, 0, sigma=0.3, theta=0.5, dt=0.2, mu=0.1)
    _compare_ou(sub, 1, sigma=0.2, theta=0.15, dt=0.05)


def test_ou_exact_at_large_dt(sub):
    _compare_ou(sub, 2, sigma=0.2, theta=0.15, dt=4.0, mu=-0.2)


def test_ou_euler_at_dt_not_one(sub):
    _compare_ou(sub, 3, sigma=0.3, theta=0.5, dt=0.1, mu=0.2, discretisation="euler")
    _compare_ou(sub, 4, sigma=0.2, theta=0.15, dt=2.5, discretisation="euler")


def test_ou_one_step_by_hand(sub):
    eps = np.random.default_rng(5).standard_normal(3)
    ou = sub.OUNoise(3, np.random.default_rng(5), sigma=0.4, theta=0.5, dt=0.25, mu=1.0, discretisation="euler")
    close(ou.sample(), 1.0 + 0.4 * math.sqrt(0.25) * eps,
          "the first Euler sample from x = mu (sigma 0.4, dt 0.25): mu + sigma sqrt(dt) eps")
    ou = sub.OUNoise(3, np.random.default_rng(5), sigma=0.4, theta=0.5, dt=0.25, mu=1.0)
    close(ou.sample(), 1.0 + 0.4 * math.sqrt((1 - math.exp(-0.25)) / 1.0) * eps,
          "the first exact sample from x = mu (sigma 0.4, theta 0.5, dt 0.25)")


def test_ou_starts_at_mu_and_resets(sub):
    r1, r2 = np.random.default_rng(6), np.random.default_rng(6)
    ou, theirs = sub.OUNoise(2, r1, mu=0.7, dt=0.5), ref.OrnsteinUhlenbeckNoise(2, r2, mu=0.7, dt=0.5)
    close(ou.x, [0.7, 0.7], "OUNoise.x right after construction (it starts at mu)")
    for _ in range(5):
        ou.sample(), theirs.sample()
    state = r1.bit_generator.state
    ou.reset()
    theirs.reset()
    close(ou.x, [0.7, 0.7], "OUNoise.x after reset()")
    assert r1.bit_generator.state == state, "OUNoise.reset() must not draw from the generator"
    close(ou.sample(), theirs.sample(), "the first sample after reset() (from mu again)")


def test_ou_sample_returns_a_copy(sub):
    def run(student):                      # beside your code: the caller overwrites the array sample() returned
        mine = student.OUNoise(2, np.random.default_rng(7), dt=0.3)
        out = mine.sample()
        out[:] = 100.0
        return mine.sample()
    theirs = ref.OrnsteinUhlenbeckNoise(2, np.random.default_rng(7), dt=0.3)
    theirs.sample()
    close(sub.run(run), theirs.sample(), "the sample after the caller overwrote the previous sample "
          "(sample() must return a copy, not the process's own state)")


def test_ou_rejects_bad_parameters(sub):
    rng = np.random.default_rng(0)
    for kw in ({"dt": 0.0}, {"dt": -1.0}, {"theta": 0.0}, {"sigma": -0.1}, {"discretisation": "rk4"},
               {"discretisation": "euler", "theta": 0.5, "dt": 4.0}):
        raises(ValueError, lambda: sub.OUNoise(2, rng, **kw), f"OUNoise(2, rng, **{kw})")
    raises(ValueError, lambda: sub.OUNoise(0, rng), "OUNoise(0, rng) (action_dim < 1)")
    try:                                   # sigma = 0 is allowed (only sigma < 0 raises): a noise-free process
        x = np.asarray(sub.OUNoise(2, rng, sigma=0.0, mu=0.3).sample())
    except ValueError as e:
        raise AssertionError(f"OUNoise(2, rng, sigma=0.0) must be accepted (only sigma < 0 raises), got ValueError: {e}")
    close(x, [0.3, 0.3], "a sample of OUNoise(sigma=0.0, mu=0.3), started at mu", atol=1e-12)


def test_ou_exact_step_has_no_stability_limit(sub):
    # the theta * dt < 2 check is for the Euler step only: the exact transition is stable for every dt
    for theta, dt in ((0.5, 4.0), (1.0, 2.0), (2.0, 5.0)):
        r1, r2 = np.random.default_rng(8), np.random.default_rng(8)
        try:
            mine = sub.OUNoise(2, r1, theta=theta, dt=dt)
        except ValueError as e:
            raise AssertionError(f"OUNoise(theta={theta}, dt={dt}) with the exact step must be accepted "
                                 f"(theta * dt = {theta * dt:g} >= 2 is a limit of the Euler step only), got ValueError: {e}")
        theirs = ref.OrnsteinUhlenbeckNoise(2, r2, theta=theta, dt=dt)
        close(mine.sample(), theirs.sample(), f"the first exact sample with theta = {theta}, dt = {dt}")


def test_ou_state_is_float64(sub):
    ou = sub.OUNoise(3, np.random.default_rng(0), mu=0.1, dt=0.5)
    for what, value in (("OUNoise.x", ou.x), ("OUNoise.sample()", ou.sample()), ("OUNoise.x after sample()", ou.x)):
        got = np.asarray(value).dtype
        assert got == np.float64, (f"{what} is {got}: the OU state and its samples are float64 (the docstring's "
                                   "dtype rule; a float32 state loses the match with the reference at the 8th digit)")


def test_ou_stationary_std(sub):
    rng = np.random.default_rng(0)
    for dt in (0.1, 1.0, 3.0):
        close(sub.OUNoise(2, rng, sigma=0.2, theta=0.15, dt=dt).stationary_std(), 0.2 / math.sqrt(0.3),
              f"exact OU stationary std at dt = {dt} (the same for every dt)")
    close(sub.OUNoise(2, rng, sigma=0.2, theta=0.5, dt=0.4, discretisation="euler").stationary_std(),
          0.2 / math.sqrt(0.5 * (2 - 0.2)), "Euler OU stationary std (sigma 0.2, theta 0.5, dt 0.4)")


# --- action_distance ---------------------------------------------------------------------------
def test_action_distance_hand_case(sub):
    a, b = torch.zeros(2, 2), torch.tensor([[1.0, 0.0], [1.0, 2.0]])       # m = [1, 2]
    close(sub.action_distance(a, b), math.sqrt(1.5), "action_distance rms of the 2x2 example (sqrt((1 + 2) / 2))",
          rtol=1e-6)
    close(sub.action_distance(a, b, "thesis"), math.sqrt(3.0) / 2, "action_distance 'thesis' of the 2x2 example "
          "(sqrt(1 + 2) / 2)", rtol=1e-6)
    raises(ValueError, lambda: sub.action_distance(a, b, "l1"), "action_distance(form='l1')")


def test_action_distance_matches_reference(sub):
    g = torch.Generator().manual_seed(0)
    for n, dim in ((64, 2), (7, 3), (1, 1)):
        a, b = torch.randn(n, dim, generator=g), torch.randn(n, dim, generator=g) * 0.3
        for form in ("rms", "thesis"):
            got = sub.action_distance(a, b, form)
            assert isinstance(got, float), f"action_distance should return a Python float, got {type(got).__name__}"
            close(got, ref.action_distance(a, b, form), f"action_distance of a ({n}, {dim}) batch, form {form!r}",
                  rtol=1e-6)


# --- adapt_sigma -----------------------------------------------------------------------------------
def test_adapt_sigma_eq_5_14(sub):
    close(sub.adapt_sigma(0.1, 0.1, 0.2, 1.01), 0.101, "adapt_sigma when distance < target (grow by alpha)")
    close(sub.adapt_sigma(0.1, 0.3, 0.2, 1.01), 0.1 / 1.01, "adapt_sigma when distance > target (shrink by alpha)")
    close(sub.adapt_sigma(0.1, 0.2, 0.2, 1.5), 0.15, "adapt_sigma when distance == target (eq. 5.14: <= grows)")


def test_adapt_sigma_follows_reference_sequence(sub):
    cfg = ref.ParamNoiseConfig(initial_sigma=0.05, target_distance=0.2, alpha=1.1)
    theirs = ref.AdaptiveParamNoise(cfg, torch.Generator())
    sigma = 0.05
    for d in (0.1, 0.3, 0.2, 0.25, 0.0, 0.19, 0.21, 0.5):
        sigma, want = sub.adapt_sigma(sigma, d, 0.2, 1.1), theirs.adapt(d)
        close(sigma, want, f"sigma after adapting to distance {d} (a sequence of eq. 5.14 steps)")


# --- perturb_actor -------------------------------------------------------------------------------------
def _actors(norm, seed):
    g = torch.Generator().manual_seed(seed)
    make = lambda: Actor(6, [0.0, -1.0], [0.25, 1.0], hidden=(16, 8), norm=norm, generator=g)
    src, tgt_a, tgt_b = make(), make(), make()
    with torch.no_grad():                       # non-default layer-norm / batch-norm parameters
        for p in src.parameters():
            p.add_(torch.randn(p.shape, generator=g) * 0.1)
    tgt_b.load_state_dict(tgt_a.state_dict())
    assert not torch.equal(src.layers[0].weight, tgt_a.layers[0].weight), "grader precondition: source != target"
    return src, tgt_a, tgt_b


def test_perturb_actor_matches_reference(sub):
    src, mine, theirs = _actors("layer", 0)
    before = {k: v.clone() for k, v in src.state_dict().items()}
    g1, g2 = torch.Generator().manual_seed(11), torch.Generator().manual_seed(11)
    sub.perturb_actor(src, mine, 0.3, g1, src.perturbable())
    noise = ref.AdaptiveParamNoise(ref.ParamNoiseConfig(initial_sigma=0.3), g2)
    noise.perturb(src, theirs, src.perturbable())
    for (name, p), q in zip(mine.named_parameters(), theirs.parameters()):
        close(p.detach(), q.detach(), f"perturbed parameter {name} (sigma 0.3, same generator seed)", rtol=1e-6, atol=1e-7)
    assert torch.equal(g1.get_state(), g2.get_state()), (
        "perturb_actor drew a different amount of noise than the draw contract says "
        "(one torch.randn(p.shape, generator=...) per perturbable parameter, none for the others)")
    for k, v in src.state_dict().items():
        assert torch.equal(v, before[k]), f"perturb_actor changed the source network's {k}"


def test_perturb_actor_leaves_layer_norm_unperturbed(sub):
    src, mine, _ = _actors("layer", 1)
    flags = src.perturbable()
    assert not all(flags), "grader precondition: a layer-norm actor has unperturbable parameters"
    sub.perturb_actor(src, mine, 0.5, torch.Generator().manual_seed(0), flags)
    for (name, p), q, noisy in zip(mine.named_parameters(), src.parameters(), flags):
        if noisy:
            assert not torch.equal(p, q), f"perturbable parameter {name} was not perturbed (sigma 0.5)"
        else:
            assert torch.equal(p, q), f"layer-norm parameter {name} must be copied from the source unperturbed"


def test_perturb_actor_copies_buffers(sub):
    src, mine, _ = _actors("batch", 2)
    src.train()
    with torch.no_grad():
        src(torch.randn(32, 6, generator=torch.Generator().manual_seed(3)) * 2 + 1)   # moves running stats
    sub.perturb_actor(src, mine, 0.1, torch.Generator().manual_seed(0), src.perturbable())
    for (name, b), c in zip(mine.named_buffers(), src.buffers()):
        assert torch.equal(b, c), f"buffer {name} of the target must be copied from the source"
