"""Actor / critic of §5.1 and §6.1: output mapping, initialisation, structure, seeding."""

import math

import numpy as np
import pytest
import torch

from slamnav.rl import Actor, Critic, QNetwork


NAV_LOW, NAV_HIGH = (0.0, -1.0), (0.25, 1.0)


def _gen(seed=0):
    return torch.Generator().manual_seed(seed)


def _pre_activation(actor, obs):
    seen = {}
    handle = actor.out.register_forward_hook(lambda m, i, o: seen.setdefault("z", o.detach().clone()))
    a = actor(obs).detach()
    handle.remove()
    return a, seen["z"]


def test_nav_actor_is_the_thesis_sigmoid_tanh_mapping():
    """§5.1: v = 0.25 sigmoid(z_v) (no reverse), omega = 1 tanh(z_omega)."""
    actor = Actor(14, NAV_LOW, NAV_HIGH, hidden=(32, 32), generator=_gen())
    with torch.no_grad():
        actor.out.weight.mul_(3000.0)  # push z well away from 0 to exercise both ends
    assert actor.output_activations == ("sigmoid", "tanh")
    a, z = _pre_activation(actor, torch.randn(256, 14, generator=_gen(1)))
    torch.testing.assert_close(a[:, 0], 0.25 * torch.sigmoid(z[:, 0]), atol=1e-6, rtol=0)
    torch.testing.assert_close(a[:, 1], torch.tanh(z[:, 1]), atol=1e-6, rtol=0)
    assert a[:, 0].min() < 0.02 and a[:, 0].max() > 0.23  # both ends reached


def test_general_bounds_use_scaled_tanh_and_explicit_choice():
    actor = Actor(3, [-2.0], [2.0], hidden=(16,), generator=_gen())
    a, z = _pre_activation(actor, torch.randn(64, 3, generator=_gen(2)))
    torch.testing.assert_close(a[:, 0], 2.0 * torch.tanh(z[:, 0]))
    tanh_nav = Actor(14, NAV_LOW, NAV_HIGH, hidden=(16,), output_activations=("tanh", "tanh"), generator=_gen())
    a, z = _pre_activation(tanh_nav, torch.randn(64, 14, generator=_gen(3)))
    torch.testing.assert_close(a[:, 0], 0.125 + 0.125 * torch.tanh(z[:, 0]))
    with pytest.raises(ValueError, match="output_activations"):
        Actor(3, [-1.0], [1.0], output_activations=("relu",))
    with pytest.raises(ValueError, match="action_high"):
        Actor(3, [1.0], [1.0])


def test_actions_stay_inside_bounds_for_extreme_inputs():
    actor = Actor(14, NAV_LOW, NAV_HIGH, generator=_gen())
    a = actor(1e6 * torch.randn(500, 14, generator=_gen(4))).detach()
    assert torch.all(a >= torch.tensor(NAV_LOW)) and torch.all(a <= torch.tensor(NAV_HIGH))


def test_initialisation_ranges_of_section_6_1():
    actor = Actor(14, NAV_LOW, NAV_HIGH, generator=_gen())
    critic = Critic(14, 2, generator=_gen())
    for net in (actor, critic):
        for layer in net.layers:
            bound = 1.0 / math.sqrt(layer.in_features)
            for t in (layer.weight, layer.bias):
                assert t.abs().max() <= bound and t.abs().max() > 0.9 * bound
        assert net.out.weight.abs().max() <= 3e-3 and net.out.bias.abs().max() <= 3e-3
    # Near-zero initial outputs: v ~ 0.125 (sigmoid(0) * 0.25), omega ~ 0, Q ~ 0.
    obs = torch.rand(100, 14, generator=_gen(5))
    a = actor(obs).detach()
    assert torch.allclose(a[:, 0], torch.tensor(0.125), atol=0.01) and a[:, 1].abs().max() < 0.02
    assert critic(obs, a).abs().max() < 0.05


def test_critic_action_joins_at_the_second_layer_hand_computed():
    """Q(s, a) = w_out relu(W2 [relu(W1 s + b1), a] + b2) + b_out, with hand-set weights."""
    critic = Critic(obs_dim=2, action_dim=1, hidden=(2, 2), action_layer=1)
    with torch.no_grad():
        critic.layers[0].weight.copy_(torch.tensor([[1.0, 0.0], [0.0, -1.0]]))
        critic.layers[0].bias.copy_(torch.tensor([0.0, 0.5]))
        critic.layers[1].weight.copy_(torch.tensor([[1.0, 1.0, 2.0], [-1.0, 0.0, 1.0]]))
        critic.layers[1].bias.zero_()
        critic.out.weight.copy_(torch.tensor([[1.0, 3.0]]))
        critic.out.bias.fill_(-1.0)
    s, a = torch.tensor([[2.0, 1.0]]), torch.tensor([[0.5]])
    # h1 = relu([2, -0.5]) = [2, 0]; h2 = relu([2 + 0 + 1, -2 + 0.5]) = [3, 0]; Q = 3 - 1 = 2
    assert critic(s, a).item() == pytest.approx(2.0)
    assert critic.layers[0].in_features == 2 and critic.layers[1].in_features == 3
    assert Critic(14, 2, hidden=(8, 8), action_layer=0).layers[0].in_features == 16
    with pytest.raises(ValueError, match="action_layer"):
        Critic(14, 2, hidden=(8, 8), action_layer=2)


def test_layer_norm_parameters_are_not_perturbable_and_batch_norm_builds():
    actor = Actor(14, NAV_LOW, NAV_HIGH, hidden=(8, 8), norm="layer", generator=_gen())
    flags = dict(zip([n for n, _ in actor.named_parameters()], actor.perturbable()))
    assert not flags["norms.0.weight"] and not flags["norms.1.bias"]
    assert flags["layers.0.weight"] and flags["out.bias"]
    bn = Critic(14, 2, hidden=(8, 8, 8), norm="batch", generator=_gen())
    assert isinstance(bn.norms[0], torch.nn.BatchNorm1d) and isinstance(bn.norms[1], torch.nn.Identity)
    assert bn(torch.randn(4, 14), torch.randn(4, 2)).shape == (4, 1)


def test_construction_is_seeded_and_leaves_the_global_rng_alone():
    state = torch.random.get_rng_state()
    a1 = Actor(14, NAV_LOW, NAV_HIGH, generator=_gen(7))
    a2 = Actor(14, NAV_LOW, NAV_HIGH, generator=_gen(7))
    a3 = Actor(14, NAV_LOW, NAV_HIGH, generator=_gen(8))
    QNetwork(4, 2, generator=_gen(7))
    assert torch.equal(torch.random.get_rng_state(), state)
    assert all(torch.equal(p, q) for p, q in zip(a1.parameters(), a2.parameters()))
    assert not torch.equal(a1.layers[0].weight, a3.layers[0].weight)


def test_qnetwork_outputs_one_value_per_action():
    q = QNetwork(4, 3, hidden=(8,), generator=_gen())
    with torch.no_grad():
        q.layers[-1].weight.zero_()
        q.layers[-1].bias.copy_(torch.tensor([1.0, -2.0, 0.5]))
    np.testing.assert_allclose(q(torch.randn(5, 4)).detach().numpy(), np.tile([1.0, -2.0, 0.5], (5, 1)))
