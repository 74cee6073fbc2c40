"""The named tuples the kernels take (numba compiles them as typed tuples)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class FieldArgs(NamedTuple):
    """A likelihood field for the kernels (:class:`slamnav.slam.scanmatch.LikelihoodField`):
    ``labels`` flat (maps·rows_per_map·W,) int32 nearest-occupied labels, ``hx``/``hy``
    float32 hit points per label (index 0: none, inf), the window origin ``x0``/``y0`` and
    ``inv`` = 1/cell (float32), ``wmax``/``hmax`` = W − 1 / H − 1 (float32), ``rpm`` rows per
    map, ``W`` columns, ``cap2`` the squared distance cap (float32)."""

    labels: np.ndarray
    hx: np.ndarray
    hy: np.ndarray
    x0: np.float32
    y0: np.float32
    inv: np.float32
    wmax: np.float32
    hmax: np.float32
    rpm: int
    W: int
    cap2: np.float32


class BeamArgs(NamedTuple):
    """The observation model for the kernels: the beam-term ``table`` over d² with
    ``tscale`` entries per m² (:func:`slamnav.slam.scanmatch.beam_term_table`), the ``gain``
    and ``hit2`` = hit_distance² (float32)."""

    table: np.ndarray
    tscale: float
    gain: float
    hit2: np.float32


class PriorArgs(NamedTuple):
    """The motion prior per particle: ``has_prior``; ``mean`` (N, 3), precision ``prec``
    (N, 3, 3) and ``norm`` (N,) = −½(log det Σ + 3 log 2π). Dummies of one row without it."""

    has_prior: bool
    mean: np.ndarray
    prec: np.ndarray
    norm: np.ndarray


class MapsArgs(NamedTuple):
    """Where the padded maps live: ``flat`` the int16 store of all maps, flattened; ``base``
    (N,) each map's offset into it; ``pw``/``ph`` the padded width and height."""

    flat: np.ndarray
    base: np.ndarray
    pw: int
    ph: int


class BlockArgs(NamedTuple):
    """What the padded maps keep per block of 8 × 8 cells (:meth:`slamnav.slam.grid.OccupancyMaps.blocks`):
    ``lo_mask`` (N·bh·bw,) uint64, bit 8·(row mod 8) + (column mod 8) set where the cell is at
    l_min, map after map; ``whole`` (bh·bw,) uint64 the bits of the cells each block holds
    (fewer on the right and top edges); ``occ_mask`` (N·bh·bw,) uint64 the same bits for the
    cells above ``thr`` (units); ``bw`` blocks a row; ``stride`` cells a map, ``pw`` the padded width. Groups of
    4 × 4 blocks: ``full`` (N·gh·gw,) uint8 the blocks of each group all at l_min,
    ``group_blocks`` (gh·gw,) uint8 the blocks each group holds, ``gw`` groups a row."""

    lo_mask: np.ndarray
    occ_mask: np.ndarray
    whole: np.ndarray
    bw: int
    thr: int
    stride: int
    pw: int
    full: np.ndarray
    group_blocks: np.ndarray
    gw: int


NO_PRIOR = PriorArgs(False, np.zeros((1, 3)), np.zeros((1, 3, 3)), np.zeros(1))
