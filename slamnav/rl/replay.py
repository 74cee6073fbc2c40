"""Experience replay (§3.2): a preallocated ring buffer ``D = {e_1, ..., e_N}``.

Each transition ``e_t = (s_t, a_t, r_{t+1}, s_{t+1}, terminated_{t+1})`` is written into
row ``t mod N`` of one float32 table, so when the buffer is full the oldest transition
is overwritten (the "shifted" buffer of §3.2). A mini-batch is drawn uniformly with
replacement, ``i_1..i_B ~ U{0, size-1}``, by one numpy fancy-index (``np.take``) into a
preallocated batch table that torch sees without copying.

``terminated`` is stored, not ``truncated``: a transition cut by a time limit still
bootstraps (its target keeps ``gamma Q'(s', .)``), only a true terminal state does not.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

__all__ = ["ReplayBuffer", "Batch"]


class Batch(NamedTuple):
    """Torch views of one sampled mini-batch; rows ``[B, dim]`` (reward, terminated: ``[B, 1]``)."""

    obs: torch.Tensor
    action: torch.Tensor
    reward: torch.Tensor
    next_obs: torch.Tensor
    terminated: torch.Tensor


class ReplayBuffer:
    """Ring buffer of transitions with seeded uniform sampling.

    Parameters
    ----------
    obs_dim, action_dim : sizes of one observation and one action (a discrete action is
        stored as one float column holding its index).
    capacity : N, the number of transitions kept.
    batch_size : B, rows returned by :meth:`sample`.
    rng : the ``numpy.random.Generator`` that draws the indices.

    The tensors returned by :meth:`sample` are *views of a reused batch table*: the next
    call overwrites them. Copy them if you need them later.
    """

    def __init__(self, obs_dim: int, action_dim: int, capacity: int, batch_size: int, rng: np.random.Generator):
        for name, v in (("obs_dim", obs_dim), ("action_dim", action_dim), ("capacity", capacity),
                        ("batch_size", batch_size)):
            if int(v) < 1:
                raise ValueError(f"{name} must be >= 1, got {v}")
        if not isinstance(rng, np.random.Generator):
            raise ValueError("rng must be a numpy.random.Generator")
        self.obs_dim, self.action_dim = int(obs_dim), int(action_dim)
        self.capacity, self.batch_size = int(capacity), int(batch_size)
        self.rng = rng
        o, a = self.obs_dim, self.action_dim
        # Column layout of one row: [obs | action | reward | next_obs | terminated].
        self._slices = (slice(0, o), slice(o, o + a), slice(o + a, o + a + 1),
                        slice(o + a + 1, 2 * o + a + 1), slice(2 * o + a + 1, 2 * o + a + 2))
        self.width = 2 * o + a + 2
        self.data = np.zeros((self.capacity, self.width), dtype=np.float32)
        self.ptr = 0  # next row to write
        self.size = 0  # rows filled
        self._batch = np.zeros((self.batch_size, self.width), dtype=np.float32)
        batch_t = torch.from_numpy(self._batch)
        self._views = Batch(*(batch_t[:, sl] for sl in self._slices))

    def __len__(self) -> int:
        return self.size

    def add(self, obs, action, reward: float, next_obs, terminated: bool) -> None:
        """Store one transition (overwriting the oldest when full)."""
        row = self.data[self.ptr]
        so, sa, sr, sn, sd = self._slices
        row[so] = obs
        row[sa] = action
        row[sr] = reward
        row[sn] = next_obs
        row[sd] = float(terminated)
        self.ptr = (self.ptr + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample_indices(self, batch_size: int | None = None) -> np.ndarray:
        """Uniform indices with replacement over the filled rows."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        n = self.batch_size if batch_size is None else int(batch_size)
        return self.rng.integers(0, self.size, size=n)

    def sample(self) -> Batch:
        """A mini-batch of ``batch_size`` transitions as torch views (see the class note)."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        idx = self.rng.integers(0, self.size, size=self.batch_size)
        np.take(self.data, idx, axis=0, out=self._batch)
        return self._views

    def sample_obs(self, n: int) -> np.ndarray:
        """``n`` observations drawn uniformly (a fresh array; used by parameter-noise adaptation)."""
        return self.data[self.sample_indices(n), self._slices[0]]

    # --- checkpointing ---------------------------------------------------------------
    def state_dict(self) -> dict:
        """Plain tensors/numbers/dicts only (loadable with ``torch.load(weights_only=True)``)."""
        return {
            "obs_dim": self.obs_dim,
            "action_dim": self.action_dim,
            "capacity": self.capacity,
            "batch_size": self.batch_size,
            "ptr": self.ptr,
            "size": self.size,
            "data": torch.from_numpy(self.data[: self.size].copy()),
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict) -> None:
        for key in ("obs_dim", "action_dim", "capacity", "batch_size"):
            if int(state[key]) != getattr(self, key):
                raise ValueError(f"replay buffer {key} mismatch: checkpoint {state[key]}, buffer {getattr(self, key)}")
        size = int(state["size"])
        self.data[:] = 0.0
        self.data[:size] = state["data"].numpy()
        self.size, self.ptr = size, int(state["ptr"])
        self.rng.bit_generator.state = state["rng"]
