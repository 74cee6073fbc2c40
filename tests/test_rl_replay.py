"""Replay buffer (§3.2): ring overwrite, seeded uniform sampling, checkpoint round trip."""

import numpy as np
import pytest
import torch

from slamnav.rl import ReplayBuffer
from slamnav.rl.checkpoint import load_checkpoint, save_checkpoint



def _filled(capacity=5, n=7, seed=0):
    buf = ReplayBuffer(obs_dim=2, action_dim=1, capacity=capacity, batch_size=4, rng=np.random.default_rng(seed))
    for t in range(n):
        buf.add([t, -t], [0.5 * t], float(t), [t + 1, -t - 1], terminated=(t % 3 == 0))
    return buf


def test_ring_keeps_the_newest_transitions_and_their_fields():
    buf = _filled(capacity=5, n=7)
    assert len(buf) == 5 and buf.ptr == 2
    # Rows 0, 1 were overwritten by t = 5, 6; rows 2..4 still hold t = 2..4.
    obs_t = sorted(buf.data[:, 0].astype(int).tolist())
    assert obs_t == [2, 3, 4, 5, 6]
    row = buf.data[0]  # t = 5
    np.testing.assert_array_equal(row, [5, -5, 2.5, 5, 6, -6, 0])
    assert buf.data[1, -1] == 1.0  # t = 6 is "terminated" (6 % 3 == 0)


def test_sampling_is_seeded_uniform_and_returns_consistent_views():
    a, b = _filled(seed=3), _filled(seed=3)
    for _ in range(5):
        np.testing.assert_array_equal(a.sample().obs.numpy(), b.sample().obs.numpy())
    batch = a.sample()
    assert isinstance(batch.obs, torch.Tensor) and batch.obs.shape == (4, 2)
    # Every sampled row is one whole transition: next_obs = obs + (1, -1), reward = obs[0].
    torch.testing.assert_close(batch.next_obs, batch.obs + torch.tensor([1.0, -1.0]))
    torch.testing.assert_close(batch.reward[:, 0], batch.obs[:, 0])
    # Uniform over the 5 filled rows.
    counts = np.bincount(a.sample_indices(50_000), minlength=5)
    np.testing.assert_allclose(counts / 50_000, 0.2, atol=0.01)


def test_empty_buffer_and_bad_sizes_raise():
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer(2, 1, 3, 2, np.random.default_rng(0)).sample()
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(2, 1, 0, 2, np.random.default_rng(0))


def test_checkpoint_round_trip_continues_the_same_samples(tmp_path):
    a = _filled(seed=11)
    a.sample()
    path = save_checkpoint({"replay": a.state_dict()}, tmp_path / "buf.pt")
    b = ReplayBuffer(2, 1, 5, 4, np.random.default_rng(999))
    b.load_state_dict(load_checkpoint(path)["replay"])
    np.testing.assert_array_equal(a.data, b.data)
    assert (a.ptr, a.size) == (b.ptr, b.size)
    for _ in range(3):
        np.testing.assert_array_equal(a.sample().action.numpy(), b.sample().action.numpy())
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(2, 1, 6, 4, np.random.default_rng(0)).load_state_dict(a.state_dict())
