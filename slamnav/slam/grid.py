"""Occupancy grids in log-odds: "mapping with known poses" (thesis §4.2.2, eq. 4.10).

The map posterior factorises over cells (eq. 4.10),

    p(m | z_1:t, x_1:t) = ∏_i p(m_i | z_1:t, x_1:t),

so each cell keeps one number, its log-odds ``l_i = log p(m_i) / (1 − p(m_i))``, and a scan
adds the inverse sensor model to every cell it observes (Thrun et al., *Probabilistic
Robotics*, Table 9.1, with a prior of 0.5 so ``l_0 = 0``):

    l_i ← clamp(l_i + l_occ,  l_min, l_max)   for the cell holding a beam's endpoint (a hit),
    l_i ← clamp(l_i + l_free, l_min, l_max)   for every cell the beam passes before it.

A beam with **no return** (``np.inf``: nothing within the maximum range, or a dropout) clears
the cells up to the maximum range and adds no hit. Within one scan a cell is updated at most
once, and a hit wins: a cell that one beam ends in and another passes through gets
``l_occ`` only (OctoMap's rule; the textbook's per-cell inverse model gives the same answer
for the nearest beam). Each hit also moves the cell's mean hit point h_i (its offset from
the cell centre) towards the endpoint e: h_i ← e if l_i ≤ 0 before the hit (no standing
evidence of an obstacle), else h_i ← h_i + ¼(e − h_i).

Probabilities are ``p = 1 / (1 + e^{−l})``; a cell is *occupied* when p > 0.65 (thesis
§6.1), *free* when p < 0.5 and *unknown* otherwise (never observed, or too little evidence
either way).

Cell convention (the same as :meth:`slamnav.sim.Layout.occupancy_raster`): row ``i`` is y,
column ``j`` is x, row 0 at ``ymin``; cell (i, j) has centre
``(xmin + (j + ½)·res, ymin + (i + ½)·res)``.

Storage — why it looks like this
--------------------------------
A Rao-Blackwellized filter carries one map per particle. At the thesis's 1 cm resolution the
4 m × 6 m arena has 400 × 600 = 240 000 cells, × 30 particles = 7.2 M cells. We store them as
**dense arrays, one slab per particle**: int16 fixed-point log-odds (unit 0.001, so the
±3.5 clamp is ±3500) and, for the scan matcher, the cell's mean hit point as two int8
sub-cell offsets (GMapping keeps the same per cell; see :mod:`slamnav.slam.scanmatch`). This
is the fast engine's storage; the reference engine keeps the same maps as plain float64
arrays without padding (:class:`slamnav.slam.reference.Maps`), the form to read:

* 4 bytes a cell (and ¼ byte for the block masks of :class:`OccupancyMaps`) → 31 MB for
  30 particles at 1 cm (float32 log-odds and float32 hit
  points would take 86 MB, float64 173 MB), 1.3 MB at 5 cm; allocated once, never grown.
* Integer accumulation is exact and order-independent, so a hand-computed case is exact and
  two runs with the same seed agree bit for bit. The 0.001 quantum is 400× finer than the
  smallest increment, and 1/254 of a cell is far below the lidar's noise.
* One array indexed by (particle, row, col) lets a scan update *all* particles in a single
  numpy gather/scatter, and lets the scan matcher read all particles' windows at once.
* **Copy-on-resample, in place**: after resampling, a slot whose particle survives keeps its
  map untouched; only the ``N − |unique(parents)|`` slots of dropped particles are
  overwritten with copies of duplicated parents (1 MB each at 1 cm; :func:`place_parents`).
  No second buffer is allocated, and a resampling that keeps every particle copies nothing.

Why not GMapping's copy-on-write patches (maps shared between particles through reference-
counted tiles, copied when first written)? They pay off when a map is large and each scan
touches a small part of it (GMapping maps whole buildings). Here a 2 m scan touches a
quarter to a half of the arena, every particle writes its own copy of those tiles at every
integrated scan, and duplicated particles diverge at their next motion sample — so sharing
would save little memory after a few scans, while every read would pay a tile indirection.
Dense per-particle maps are the simpler and, at this arena size, the cheaper choice.

Each map is padded with a one-cell ring that is never reported: ray samples that leave the
arena are clipped onto it instead of being filtered out, which keeps the update free of
boolean compaction. A *hit* within one cell outside the arena (a wall on the boundary plus
range noise) is kept in the border cell, so the arena's own walls appear in the map as the
border ring, as in the layout's ground-truth raster.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from slamnav.slam.fast import mapstats as _stats
from slamnav.slam.fast import mapupdate as _kernels
from slamnav.slam.fast.args import BlockArgs, MapsArgs
from slamnav.slam.options import FINITE, NEGATIVE, POSITIVE  # noqa: F401 (the shared rules; re-exported)
from slamnav.validation import Rule, between, check, require

#: Log-odds represented by one int16 unit of the stored maps.
LOGODDS_UNIT = 1e-3
#: Sub-cell hit offsets are int8 in units of 1/OFFSET_SCALE of a cell (±127 → ±0.5 cell).
OFFSET_SCALE = 254
#: Weight of a new hit in a cell's running mean hit point (an exponential moving average).
HIT_MEAN_RATE = 0.25

UNKNOWN, FREE, OCCUPIED = -1, 0, 1


@functools.lru_cache(maxsize=1)
def _probability_table() -> np.ndarray:
    """σ(u · LOGODDS_UNIT) for every int16 u, indexed by u's bits read as uint16 (read-only)."""
    table = sigmoid(np.arange(65536, dtype=np.uint16).view(np.int16) * LOGODDS_UNIT)
    table.flags.writeable = False
    return table


@functools.lru_cache(maxsize=1)
def _summary_tables() -> tuple[np.ndarray, np.ndarray]:
    """σ(u · LOGODDS_UNIT) and log max(σ, 1 − σ) for every int16 u, indexed by u + 32768 (the
    values of :func:`_probability_table`, reordered; read-only)."""
    p = _probability_table()[np.arange(-32768, 32768).astype(np.int16).view(np.uint16)]
    log_sure = np.log(np.maximum(p, 1.0 - p))
    for t in (p, log_sure):
        t.flags.writeable = False
    return p, log_sure


def logit(p):
    """Log-odds ``log p / (1 − p)`` of a probability."""
    p = np.asarray(p, dtype=np.float64)
    return np.log(p) - np.log1p(-p)


def sigmoid(l):
    """Probability ``1 / (1 + e^{−l})`` of a log-odds value."""
    return 1.0 / (1.0 + np.exp(-np.asarray(l, dtype=np.float64)))


def to_units(l: float) -> int:
    """A log-odds value in int16 storage units (rounded)."""
    return int(round(l / LOGODDS_UNIT))




@dataclass(frozen=True)
class GridGeometry:
    """A regular grid over ``bounds = (xmin, ymin, xmax, ymax)`` with square cells of side
    ``resolution`` metres; ``nx × ny`` cells as in the layout's rasters."""

    bounds: tuple[float, float, float, float]
    resolution: float

    def __post_init__(self):
        if isinstance(self.bounds, np.ndarray):         # an array is as good as a tuple here
            object.__setattr__(self, "bounds", tuple(self.bounds.reshape(-1).tolist()))
        check(self, bounds=Rule(lambda b: all(map(math.isfinite, b)) and b[0] < b[2] and b[1] < b[3],
                                "(xmin, ymin, xmax, ymax), finite, with xmin < xmax and ymin < ymax"),
              resolution=POSITIVE)
        require(self, self.nx >= 1 and self.ny >= 1, "resolution", f"must not exceed the bounds {self.bounds}")

    @property
    def nx(self) -> int:
        return int(round((self.bounds[2] - self.bounds[0]) / self.resolution))

    @property
    def ny(self) -> int:
        return int(round((self.bounds[3] - self.bounds[1]) / self.resolution))

    @property
    def shape(self) -> tuple[int, int]:
        """(ny, nx): rows are y."""
        return (self.ny, self.nx)

    def world_to_cell(self, x, y):
        """Cell (row i, column j) holding world point (x, y): ``i = ⌊(y − ymin)/res⌋``,
        ``j = ⌊(x − xmin)/res⌋``. Ints for scalars, int arrays for arrays. Points outside the
        bounds give indices outside ``[0, ny) × [0, nx)``; test with :meth:`contains`."""
        xmin, ymin = self.bounds[:2]
        i = np.floor((np.asarray(y, dtype=np.float64) - ymin) / self.resolution).astype(np.int64)
        j = np.floor((np.asarray(x, dtype=np.float64) - xmin) / self.resolution).astype(np.int64)
        if i.ndim == 0:
            return int(i), int(j)
        return i, j

    def cell_to_world(self, i, j):
        """Centre (x, y) of cell (i, j)."""
        xmin, ymin = self.bounds[:2]
        x = xmin + (np.asarray(j, dtype=np.float64) + 0.5) * self.resolution
        y = ymin + (np.asarray(i, dtype=np.float64) + 0.5) * self.resolution
        if x.ndim == 0:
            return float(x), float(y)
        return x, y

    def contains(self, i, j):
        """True where (i, j) is a cell of the grid."""
        i, j = np.asarray(i), np.asarray(j)
        return (i >= 0) & (i < self.ny) & (j >= 0) & (j < self.nx)


@dataclass(frozen=True)
class SensorModel:
    """Inverse sensor model in log-odds (see the module docstring). ``max_range`` is the range
    used for mapping: returns beyond it, and beams with no return, clear free space up to it
    and add no hit. ``ray_step`` is the spacing of the free-space samples along a beam, in
    cells (1 = one sample per cell length). Validated (:mod:`slamnav.validation`): a bad value
    raises a ConfigError (a ValueError) naming the field."""

    l_occ: float = 0.85          # logit(0.7)
    l_free: float = -0.4         # logit(0.4)
    l_min: float = -2.0          # p ≈ 0.12
    l_max: float = 3.5           # p ≈ 0.97
    max_range: float = 2.0
    ray_step: float = 1.0

    def __post_init__(self):
        check(self, l_occ=POSITIVE, l_free=NEGATIVE, l_min=NEGATIVE, l_max=POSITIVE,
              max_range=POSITIVE, ray_step=between(0.1, 2.0))
        big = "l_max" if abs(self.l_max) > abs(self.l_min) else "l_min"
        require(self, max(abs(self.l_min), abs(self.l_max)) / LOGODDS_UNIT <= 32000, big,
                "must be within ±32 (int16 storage)")


@dataclass
class PreparedScan:
    """One scan, split into what the map update and the matcher need; independent of pose.

    ``hit_beams``: indices of beams with a return within ``max_range``; ``hit_range`` their
    ranges. ``ray_cells``: the free-space samples of all beams, flattened, as their distances
    from the sensor in map cells; ``ray_step`` their spacing along a beam (metres);
    ``ray_group_beam``, ``ray_starts`` and ``ray_ends``: for each beam with samples, which
    beam it is and where its samples begin and end in them (the compiled update walks them beam
    by beam). :attr:`ray_beam` and :attr:`ray_dist` give each sample's beam and its distance
    in metres (the readable engine's form; the compiled update needs neither).
    """

    angles: np.ndarray
    hit_beams: np.ndarray
    hit_range: np.ndarray
    ray_step: float
    ray_group_beam: np.ndarray
    ray_starts: np.ndarray
    ray_ends: np.ndarray
    ray_cells: np.ndarray

    @property
    def ray_beam(self) -> np.ndarray:
        """The beam of every free-space sample (S,)."""
        return np.repeat(self.ray_group_beam, self.ray_ends - self.ray_starts)

    @property
    def ray_dist(self) -> np.ndarray:
        """Every free-space sample's distance from the sensor in metres, (k + ½)·ray_step for
        the k-th sample of its beam (S,)."""
        n = self.ray_ends - self.ray_starts
        return (np.arange(self.ray_cells.size) - np.repeat(self.ray_starts, n) + 0.5) * self.ray_step


def prepare_scan(ranges, angles, sensor: SensorModel, resolution: float) -> PreparedScan:
    """Split a scan into hits and free-space samples. A beam of free length ℓ (its range, or
    ``max_range`` without a return; a return beyond ``max_range`` is no hit) gets samples at
    s_k = (k + ½)·step for all s_k < ℓ (one compiled pass:
    :func:`slamnav.slam.fast.mapupdate.scan_samples_kernel`)."""
    ranges = np.asarray(ranges, dtype=np.float64).reshape(-1)
    angles = np.asarray(angles, dtype=np.float64).reshape(-1)
    if ranges.shape != angles.shape:
        raise ValueError(f"ranges and angles must have the same length, got {ranges.shape} and {angles.shape}")
    if np.isnan(ranges).any():
        raise ValueError("ranges contain NaN; use np.inf for 'no return'")
    step = sensor.ray_step * resolution
    hit_beams, hit_range, ray_cells, group_beam, starts, ends = _kernels.scan_samples_kernel(
        ranges, float(sensor.max_range), float(step), float(resolution))
    return PreparedScan(angles=angles, hit_beams=hit_beams, hit_range=hit_range, ray_step=float(step),
                        ray_group_beam=group_beam, ray_starts=starts, ray_ends=ends, ray_cells=ray_cells)


def units_summary(units: np.ndarray, occupied: float):
    """What :class:`slamnav.rewards.RewardMap` keeps of a map given in int16 units (ny, nx),
    in one compiled pass: the (row, column) of every cell with p > ``occupied`` in raster
    order, Σ log max(p, 1 − p) over every cell, the same sum over the observed cells
    (log-odds ≠ 0) and their number — the numbers ``RewardMap.refresh`` computes from the
    probabilities."""
    units = np.asarray(units, dtype=np.int16)
    cells = np.empty((units.size, 2), dtype=np.int64)
    p, log_sure = _summary_tables()
    n, total, seen, n_seen = _stats.summary_kernel(units, p, log_sure, float(occupied), cells)
    return cells[:n].copy(), float(total), float(seen), int(n_seen)


class OccupancyMaps:
    """``n_maps`` occupancy grids over one :class:`GridGeometry`, in int16 log-odds (see the
    module docstring for the storage choice). ``n_maps = 1`` is a plain occupancy grid.

    Beside the cells the maps keep, per block of 8 × 8 cells, a 64-bit mask of the cells at
    l_min and one of the cells above ``counted_units`` (the matcher's occupied threshold, in
    units; default 0, p > ½), and per group of 4 × 4 blocks how many blocks are all at l_min.
    The free-space update skips the samples whose cell is at l_min (nothing would change
    there) without reading the map, and jumps over whole blocks and groups at l_min; the
    likelihood field reads only the occupied cells; both
    give the same maps and fields as visiting every cell (tested). The masks and counts follow
    every write of :meth:`integrate` and :meth:`resample`; reading :attr:`store` (which hands out
    the array, so the caller may write it) marks them stale, and they are recounted before
    they are next used."""

    def __init__(self, geometry: GridGeometry, n_maps: int = 1, sensor: SensorModel | None = None,
                 counted_units: int = 0):
        if not (isinstance(n_maps, int) and n_maps >= 1):
            raise ValueError(f"occupancy maps field 'n_maps' must be a positive integer, got {n_maps!r}")
        self.geometry = geometry
        self.sensor = sensor if sensor is not None else SensorModel()
        self.n_maps = n_maps
        self._pw = geometry.nx + 2                  # padded width / height
        self._ph = geometry.ny + 2
        self._stride = self._pw * self._ph
        self._store = np.zeros((n_maps, self._ph, self._pw), dtype=np.int16)
        # mean hit point of each cell relative to its centre, (dx, dy) in 1/OFFSET_SCALE cells
        self.hit_offset = np.zeros((n_maps, self._ph, self._pw, 2), dtype=np.int8)
        s = self.sensor
        self._occ, self._free = to_units(s.l_occ), to_units(s.l_free)
        self._lo, self._hi = to_units(s.l_min), to_units(s.l_max)
        bh, bw = -(-self._ph // 8), -(-self._pw // 8)
        rows = np.minimum(8, self._ph - 8 * np.arange(bh))
        cols = np.minimum(8, self._pw - 8 * np.arange(bw))
        # the bits of the cells a block holds: bit 8·r + c for its rows r and columns c
        bits = [[sum(1 << (8 * r + c) for r in range(nr) for c in range(nc)) for nc in cols] for nr in rows]
        gh, gw = -(-bh // 4), -(-bw // 4)
        group_rows = np.minimum(4, bh - 4 * np.arange(gh))
        group_cols = np.minimum(4, bw - 4 * np.arange(gw))
        self._blocks = BlockArgs(np.zeros(n_maps * bh * bw, dtype=np.uint64), np.zeros(n_maps * bh * bw, dtype=np.uint64),
                                 np.array(bits, dtype=np.uint64).reshape(-1), int(bw), int(counted_units),
                                 int(self._stride), int(self._pw), np.zeros(n_maps * gh * gw, dtype=np.uint8),
                                 np.ascontiguousarray((group_rows[:, None] * group_cols[None, :]).reshape(-1),
                                                      dtype=np.uint8), int(gw))
        self._stale = True
        self._scratch = (np.empty(0, dtype=np.intp),) * 4      # the free update's, grown as needed

    @property
    def store(self) -> np.ndarray:
        """The padded int16 log-odds of every map, (N, ny + 2, nx + 2) (the array itself: a
        caller may write it, so the block masks are remade before their next use)."""
        self._stale = True
        return self._store

    def blocks(self) -> BlockArgs:
        """The per-block masks and counts (:class:`~slamnav.slam.fast.args.BlockArgs`), remade
        from the cells first if :attr:`store` was handed out since they were last made."""
        if self._stale:
            _kernels.count_blocks_kernel(self._store, int(self._lo), self._blocks)
            self._stale = False
        return self._blocks

    def padded(self) -> np.ndarray:
        """:attr:`store` as a read-only view, for readers (it leaves the counts as they are)."""
        view = self._store.view()
        view.flags.writeable = False
        return view

    # -- views -------------------------------------------------------------------------------
    @property
    def nbytes(self) -> int:
        """Bytes held by the maps (padded int16 log-odds and int8 hit offsets)."""
        b = self._blocks
        return self._store.nbytes + self.hit_offset.nbytes + b.lo_mask.nbytes + b.occ_mask.nbytes + b.full.nbytes

    def log_odds(self, k: int = 0) -> np.ndarray:
        """Map ``k`` as float64 log-odds, shape (ny, nx), row 0 at ymin (a copy)."""
        return self._store[k, 1:-1, 1:-1] * LOGODDS_UNIT

    def units(self, k: int | None = None) -> np.ndarray:
        """The raw int16 log-odds of map ``k`` (or all maps, (N, ny, nx)) as a view."""
        if k is None:
            return self._store[:, 1:-1, 1:-1]
        return self._store[k, 1:-1, 1:-1]

    def offsets(self, k: int | None = None) -> np.ndarray:
        """The int8 mean-hit offsets (…, ny, nx, 2) of map ``k`` (or all maps) as a view."""
        if k is None:
            return self.hit_offset[:, 1:-1, 1:-1]
        return self.hit_offset[k, 1:-1, 1:-1]

    def probabilities(self, k: int = 0) -> np.ndarray:
        """Occupancy probabilities of map ``k``, float64 (ny, nx), row 0 at ymin: σ(units ·
        0.001) read from a table over every int16 value (the same numbers as computing the
        sigmoid, in one gather: the training loop reads the best map after every processed
        scan)."""
        return _probability_table()[self.units(k).view(np.uint16)]

    def snapshot(self, k: int) -> np.ndarray:
        """Map ``k``'s cells as they are now (int16 units, a copy), for :meth:`count_changed`."""
        return self.units(k).copy()

    def count_changed(self, k: int, reference: np.ndarray, threshold: float) -> int:
        """Cells of map ``k`` whose probability differs by more than ``threshold`` from
        ``reference``: a :meth:`snapshot` (int16 units: one compiled pass; skipping the blocks
        at l_min in both measured slower than this one raster pass) or probabilities (ny, nx)
        — ``np.count_nonzero(abs(probabilities(k) − p_ref) > threshold)``."""
        reference = np.asarray(reference)
        if reference.shape != self.geometry.shape:
            raise ValueError(f"count_changed: reference shape {reference.shape}, maps {self.geometry.shape}")
        if reference.dtype != np.int16:              # probabilities (an older checkpoint's reference)
            return int(np.count_nonzero(np.abs(self.probabilities(k) - reference) > threshold))
        return int(_stats.count_changed_units_kernel(self.units(k), _summary_tables()[0], reference,
                                                     float(threshold)))

    def summary(self, k: int, occupied: float):
        """:func:`units_summary` of map ``k``."""
        return units_summary(self.units(k), occupied)

    # -- the inverse sensor model -----------------------------------------------------------
    def integrate(self, poses, scan: PreparedScan, maps=None) -> None:
        """Add one scan seen from ``poses`` (N, 3) to maps ``maps`` (default: all, in order;
        ``len(poses)`` must match). Three compiled (numba) passes over all maps and beams
        (:mod:`slamnav.slam.fast.mapupdate`): the hits' cells are read, the free samples
        lowered, then the hits written — :func:`slamnav.slam.reference.integrate_scan` in
        fixed point."""
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        maps = np.arange(self.n_maps) if maps is None else np.asarray(maps, dtype=np.int64).reshape(-1)
        if len(maps) != len(poses):
            raise ValueError(f"integrate: {len(poses)} poses for {len(maps)} maps")
        g = self.geometry
        res = g.resolution
        flat = self._store.reshape(-1)
        blocks = self.blocks()
        # padded continuous cell coordinates of the sensor: column u, row v
        u0 = ((poses[:, 0] - g.bounds[0]) / res + 1.0)[:, None]
        v0 = ((poses[:, 1] - g.bounds[1]) / res + 1.0)[:, None]
        heading = poses[:, 2:3] + scan.angles[None, :]
        c, s = np.cos(heading), np.sin(heading)
        where = MapsArgs(flat, np.ascontiguousarray(maps * self._stride, dtype=np.intp), int(self._pw), int(self._ph))

        # hits: their current values, taken before the free update (a hit wins)
        nh = len(maps) * scan.hit_beams.size
        idx = np.empty(nh, dtype=np.int64)
        val = np.empty(nh, dtype=np.int16)
        obs = np.empty((nh, 2), dtype=np.int16)
        n_hits = 0
        if scan.hit_beams.size:
            n_hits = _kernels.hits_gather_kernel(where, c, s, np.ascontiguousarray(scan.hit_beams, dtype=np.int64),
                                                 scan.hit_range / res, u0[:, 0], v0[:, 0], float(OFFSET_SCALE),
                                                 idx, val, obs)

        if scan.ray_cells.size:
            S = scan.ray_cells.size
            if self._scratch[0].size < S:
                self._scratch = (np.empty(S, dtype=np.intp), np.empty(S, dtype=np.int16),
                                 np.empty(S, dtype=np.intp), np.empty(S, dtype=np.intp))
            # the samples' spacing along a beam is in cells (the kernel's jump must not overshoot it)
            _kernels.free_update_kernel(where, c, s, u0[:, 0], v0[:, 0], scan.ray_group_beam,
                                        scan.ray_starts, scan.ray_ends, scan.ray_cells, scan.ray_step / res,
                                        int(self._free), int(self._lo),
                                        *self._scratch, blocks)

        if n_hits:
            # running mean hit point (GMapping keeps the same per cell)
            _kernels.hits_scatter_kernel(flat, self.hit_offset.reshape(-1, 2), idx, val, obs, n_hits,
                                         int(self._occ), int(self._hi), HIT_MEAN_RATE, int(self._lo), blocks)

    # -- resampling --------------------------------------------------------------------------
    def resample(self, parents) -> int:
        """Make map k a copy of map ``parents[k]`` for every k, in place. ``parents`` must be
        arranged by :func:`place_parents` (every drawn parent in its own slot), so only the
        slots of dropped particles are written and no source is overwritten before it is
        read. Returns the number of maps copied."""
        parents = np.asarray(parents, dtype=np.int64).reshape(-1)
        if len(parents) != self.n_maps:
            raise ValueError(f"resample: {len(parents)} parents for {self.n_maps} maps")
        targets = np.flatnonzero(parents != np.arange(self.n_maps))
        if np.any(parents[parents] != parents):
            raise ValueError("resample: parents must be arranged with place_parents first")
        for k in targets:
            self._store[k] = self._store[parents[k]]
            self.hit_offset[k] = self.hit_offset[parents[k]]
        if len(targets) and not self._stale:
            for a in (self._blocks.lo_mask, self._blocks.occ_mask, self._blocks.full):
                per_map = a.reshape(self.n_maps, -1)
                per_map[targets] = per_map[parents[targets]]
        return int(len(targets))


def place_parents(parents) -> np.ndarray:
    """Reorder resampled parent indices so that every drawn parent keeps its own slot.

    After resampling the particles are exchangeable, so their order is ours to choose. With
    slot p given to parent p whenever p was drawn, and the extra copies of duplicated parents
    put in the slots of particles that were not drawn, a resampling writes exactly
    ``N − |unique(parents)|`` maps — the fewest possible — and reads only slots that are never
    written. Example: ``[0, 0, 0, 1] → [0, 1, 0, 0]`` (slots 0 and 1 kept, slots 2 and 3
    overwritten with copies of map 0: two copies).
    """
    parents = np.asarray(parents, dtype=np.int64).reshape(-1)
    n = len(parents)
    counts = np.bincount(parents, minlength=n)
    out = np.arange(n)
    drawn = counts > 0
    extra = np.repeat(np.arange(n), np.maximum(counts - 1, 0))     # duplicates beyond the first
    free_slots = np.flatnonzero(~drawn)
    out[free_slots] = extra
    return out


def classify(units: np.ndarray, occupied_threshold: float = 0.65, free_threshold: float = 0.5) -> np.ndarray:
    """Cell classes (int8): OCCUPIED (1) where p > occupied_threshold, FREE (0) where
    p < free_threshold, UNKNOWN (−1) otherwise. ``units`` are int16 log-odds units."""
    occ = units > to_units(float(logit(occupied_threshold)))
    free = units < to_units(float(logit(free_threshold)))
    out = np.full(units.shape, UNKNOWN, dtype=np.int8)
    out[free] = FREE
    out[occ] = OCCUPIED
    return out


def map_certainty(units: np.ndarray) -> float:
    """Usable map certainty (the book's "How slamnav is built", "Choices the thesis leaves open",
    on eq. 5.11): the geometric mean of ``max(p_i, 1 − p_i)`` over the *observed* cells (l_i ≠ 0),

        c = exp( (1/|O|) Σ_{i∈O} log max(p_i, 1 − p_i) )  ∈ [0.5, 1],

    i.e. the per-cell confidence that eq. 5.11's product would give if every observed cell
    counted equally. 0.5 for an empty map (no observed cell)."""
    l = units[units != 0].astype(np.float64) * LOGODDS_UNIT
    if l.size == 0:
        return 0.5
    # log max(p, 1 − p) = −log(1 + e^{−|l|})
    return float(np.exp(-np.mean(np.log1p(np.exp(-np.abs(l))))))


def log_map_posterior(units: np.ndarray) -> float:
    """The literal eq. 5.11 / 4.10 product of the cells' posteriors, in log space:

        log ∏_{i=1}^{M} max(p_i, 1 − p_i) = Σ_i log max(p_i, 1 − p_i),

    over all M cells (unknown cells contribute log 0.5). Exponentiating it underflows to 0
    for any real map (240 000 cells at 1 cm); it is here for the book's discussion."""
    l = units.astype(np.float64) * LOGODDS_UNIT
    return float(-np.sum(np.log1p(np.exp(-np.abs(l)))))
