"""The one place where randomness for the RL package is created from a seed.

Every random component of ``slamnav.rl`` (network initialisation, replay sampling,
exploration noise, epsilon-greedy choices) receives its *own* generator, derived here
from one integer seed, and never touches a global random state:

* numpy components get a ``numpy.random.Generator`` (PCG64) spawned from a
  ``numpy.random.SeedSequence(seed)``;
* torch components (weight initialisation, parameter-space noise) get an explicit
  ``torch.Generator`` seeded from the same ``SeedSequence``.

So ``torch.manual_seed`` and ``np.random.seed`` are never called by this package, and
two agents built from the same seed draw the same numbers in the same order no matter
what else the process does with the global generators.

How determinism is obtained (and what it needs)
-----------------------------------------------
On CPU, the operations used here (``addmm``/``mm``, element-wise maths, reductions,
Adam) are deterministic run to run *for a fixed number of intra-op threads*: a
different thread count splits the reductions differently and changes the last bits.
So bit-for-bit reproducibility needs

1. the same seed (everything below derives from it);
2. the same ``torch.get_num_threads()`` (tests and benchmarks call
   :func:`set_torch_threads` with 1);
3. the same torch build and CPU instruction set (MKL/oneDNN choose kernels by ISA).

``torch.use_deterministic_algorithms(True)`` is *not* needed on CPU for these
operations: its non-deterministic cases are CUDA kernels (atomic adds in
``index_add``, ``scatter``, cuBLAS workspaces) that this package does not use.
:func:`set_torch_threads` can switch it on anyway (``strict=True``) to have torch
raise if a future change introduces a non-deterministic op.
"""

from __future__ import annotations

import numpy as np
import torch

__all__ = ["SeedStreams", "make_streams", "numpy_rng", "torch_generator", "set_torch_threads"]


def _seed_sequence(seed: int | np.random.SeedSequence) -> np.random.SeedSequence:
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return np.random.SeedSequence(int(seed))


def numpy_rng(seed: int | np.random.SeedSequence) -> np.random.Generator:
    """A PCG64 ``numpy.random.Generator`` for ``seed`` (an int or a SeedSequence)."""
    return np.random.Generator(np.random.PCG64(_seed_sequence(seed)))


def torch_generator(seed: int | np.random.SeedSequence) -> torch.Generator:
    """A CPU ``torch.Generator`` whose seed is a 63-bit draw from ``seed``'s SeedSequence."""
    state = _seed_sequence(seed).generate_state(2, dtype=np.uint32)
    g = torch.Generator(device="cpu")
    g.manual_seed(int(state[0]) << 31 | int(state[1]) >> 1)
    return g


class SeedStreams:
    """Independent, named random streams derived from one seed.

    ``SeedStreams(seed).numpy("replay")`` and ``.torch("init")`` return generators whose
    streams depend only on ``seed`` and the name, so adding a new stream never shifts the
    numbers an existing one draws.
    """

    def __init__(self, seed: int):
        self.seed = int(_seed_sequence(seed).entropy)

    def _child(self, name: str) -> np.random.SeedSequence:
        # The name becomes extra entropy words: stable across runs and Python versions.
        words = [int(b) for b in name.encode("utf-8")]
        return np.random.SeedSequence(self.seed, spawn_key=tuple(words))

    def numpy(self, name: str) -> np.random.Generator:
        return numpy_rng(self._child(name))

    def torch(self, name: str) -> torch.Generator:
        return torch_generator(self._child(name))


def make_streams(seed: int) -> SeedStreams:
    """Shorthand for :class:`SeedStreams` (validates ``seed``)."""
    return SeedStreams(seed)


def set_torch_threads(n: int = 1, strict: bool = False) -> None:
    """Fix torch's intra-op thread count (part of the determinism contract above).

    ``strict=True`` also calls ``torch.use_deterministic_algorithms(True)`` so that torch
    raises on any op without a deterministic implementation. Call it once, from a test,
    a benchmark or a training entry point -- never from library code.
    """
    if n < 1:
        raise ValueError(f"n (thread count) must be >= 1, got {n}")
    torch.set_num_threads(int(n))
    if strict:
        torch.use_deterministic_algorithms(True)
