"""Checkpoint-safe state: numpy arrays become torch tensors (and back), so every checkpoint
is plain tensors, containers and numbers that ``torch.load(..., weights_only=True)`` accepts."""

from __future__ import annotations

import numpy as np
import torch

_NP = "__ndarray__"


def to_saveable(obj):
    """Recursively replace numpy arrays (and numpy scalars) by tensors tagged for the way back."""
    if isinstance(obj, np.ndarray):
        return {_NP: torch.from_numpy(np.ascontiguousarray(obj).copy())}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {k: to_saveable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(to_saveable(v) for v in obj)
    return obj


def from_saveable(obj):
    """Inverse of :func:`to_saveable`."""
    if isinstance(obj, dict):
        if set(obj) == {_NP}:
            return obj[_NP].numpy()
        return {k: from_saveable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(from_saveable(v) for v in obj)
    return obj
