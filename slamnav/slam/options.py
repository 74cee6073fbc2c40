"""Every setting of the SLAM filter, :class:`RBPFOptions`, in a module light enough for the
config loader and ``--help``: it imports the standard library and :mod:`slamnav.validation`
only (no numpy, numba, torch). :mod:`slamnav.slam.rbpf` and :mod:`slamnav.slam` re-export the
class; the filter itself is :class:`slamnav.slam.rbpf.RBPF`.

The rules shared with the rest of the package live here too (:data:`POSITIVE`,
:data:`NEGATIVE`, :data:`FINITE`, :data:`ALPHAS`), so that the options and the objects they
build (:class:`~slamnav.slam.grid.SensorModel`, :class:`~slamnav.slam.scanmatch.BeamModel`)
check a value the same way.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from slamnav.validation import Rule, between, check, ge, one_of, require

#: A finite number > 0 (the rule of most options of the filter, :mod:`slamnav.validation`).
POSITIVE = Rule(lambda v: 0 < v < math.inf, "> 0 and finite")
#: A finite number < 0.
NEGATIVE = Rule(lambda v: -math.inf < v < 0, "< 0 and finite")
#: A finite number.
FINITE = Rule(math.isfinite, "and finite")
#: The four odometry noise coefficients (α1 … α4) of :mod:`slamnav.slam.motion`.
ALPHAS = Rule(lambda v: all(0 <= a < math.inf for a in v), "each ≥ 0 and finite")
#: The resamplers :data:`slamnav.slam.resampling.RESAMPLERS` implements, by name.
RESAMPLER_NAMES = ("systematic", "stratified", "multinomial", "residual")
#: The largest |log-odds| the map stores (the fast engine keeps log-odds in int16 units of 1e-3).
LOGODDS_LIMIT = 32.0


_POSITIVE_OPTIONS = ("max_range", "linear_update", "angular_update", "match_resolution",
                     "match_gain", "match_epsilon", "match_step_xy", "match_step_theta", "match_hit_distance",
                     "proposal_step_xy", "proposal_step_theta")


@dataclass(frozen=True)
class RBPFOptions:
    """Every setting of :class:`~slamnav.slam.rbpf.RBPF` (pass any of them as keywords to ``RBPF(...)``).

    Motion model: ``alphas`` = (α1, α2, α3, α4) of :mod:`slamnav.slam.motion`; the default is
    the simulator's default odometry noise.

    Map (log-odds, :mod:`slamnav.slam.grid`): ``l_occ`` / ``l_free`` per hit / pass-through,
    clamped to [``l_min``, ``l_max``]; a cell is occupied when p > ``occupied_threshold``
    (0.65, thesis §6.1) and free when p < ``free_threshold``; ``max_range`` is the range used
    for mapping (no-return beams clear up to it).

    When to process a scan: ``linear_update`` metres / ``angular_update`` radians of odometry
    since the last processed scan (:mod:`slamnav.slam.rbpf` explains the choice).

    Scan matcher (:mod:`slamnav.slam.scanmatch`): the likelihood field is built on a grid of
    ``match_resolution`` (rounded to a whole number of map cells, never finer than the map;
    the mean hit points keep the fine map's accuracy), from the cells with
    p > ``match_occupied_threshold`` (0.5: any cell with more hits than misses in log-odds —
    a wall cell seen once and grazed once by a later beam stays matchable; GMapping's matcher
    is as permissive);
    ``match_sigma``, ``match_gain``, ``match_epsilon`` define the observation model; every
    ``match_beam_skip``-th return is used; hill climbing starts with steps ``match_step_xy`` /
    ``match_step_theta`` and stops after ``match_iterations`` halvings; a match succeeds when
    at least ``match_min_fraction`` of the used beams end within ``match_hit_distance`` of
    the map.

    Improved proposal: K = ``proposal_points``³ poses on a grid of ``proposal_step_xy`` /
    ``proposal_step_theta`` around the peak (GMapping's ±1 cm, ±0.005 rad). With
    ``proposal_motion_prior`` (default) the motion model's linearised density multiplies the
    likelihood in the matcher's objective and at each x_j of eq. B.4–B.5 (as Grisetti et al.
    2007 do); without it the motion model is the constant k of eq. B.2 there too, as
    in the thesis. The weight is eq. B.6 either way. Why the prior is on: where the scan
    constrains the pose in only some directions (one wall in view, a doorway), the likelihood
    alone lets the match slide along the wall. On the scripted laps (30 particles, 5 cm,
    default odometry noise, seeds 0–2) the mean error was 5.9 cm with the prior and 12 cm
    without in env1, 8.6 cm and 21 cm (one run off by 1.15 m) in the "tour" rooms, and about
    4 cm either way in env2.

    Resampling: when n_eff < ``resample_threshold``·N (½: §4.2.1.1) with ``resampler``
    (systematic, stratified, multinomial or residual).

    The pose a matched particle takes. With ``proposal_draw`` it is drawn from N(μ, Σ)
    (eq. B.3, as the thesis writes the filter); without it the particle takes μ, the
    likelihood-weighted mean of the K poses around its match (GMapping's code likewise sets a
    particle to its match and draws nothing there; the motion model's draw before the match
    keeps the particles apart). ``None`` (the default) chooses by the grid, below.

    Resolution and beam count. Every matcher and proposal setting is in metres, radians or
    beams, not cells, so it means the same on a 1 cm grid as on a 5 cm one: the field's cell
    (``match_resolution``, 5 cm), the beam spread σ, the climb's first steps (5 cm, 0.05 rad,
    halved five times: 1.6 mm, 1.6 mrad), the proposal grid (±1 cm, ±0.005 rad). On a finer
    map the field cell pools ``match_resolution``/resolution map cells a side and its hit
    point is the mean of theirs, which averages the lidar's range noise (σ 1 cm in the
    simulator) over a wall's few centimetres; the matcher never sees a coarser hit point than
    the map's.

    Two defaults depend on the grid (``None`` here, filled in by :meth:`for_grid`, which the
    filter calls): on a map finer than the field (a field cell pools at least 2 × 2 map
    cells: 1 cm maps) :data:`FINE_GRID`, σ = 3 cm and the proposal's mean; on a map as coarse
    as the field (5 cm) :data:`COARSE_GRID`, σ = 5 cm and the draw. The reasons, measured with
    ``bench/bench_slam_dense.py`` (30 particles, seeds 0–4, mean position error): a draw moves
    each particle by the proposal's spread, about a centimetre, and writes the scan there;
    on a 1 cm map that smears every wall by a cell or two, and a blurred wall then forgives a
    loose σ. At 1 cm with 360 beams on env2 the error is 2.76 cm with the draw and σ 5 cm,
    2.52 cm with the draw and σ 3 cm, 2.11 cm with the mean and σ 5 cm, 1.90 / **1.63** /
    1.64 cm with the mean and σ 4 / 3 / 2 cm (the "tour" rooms: 7.26 → 6.30 cm, occupied-cell
    precision 0.65 → 0.72; env1: 4.43 → 3.72 cm, 0.76 → 0.84). On 5 cm maps the same change is a mixed result: env2 3.60 →
    2.53 cm, env1 5.28 → 4.56 cm, the training loop's pose error 2.92 → 2.14 cm (mean over
    2000 warm-up steps, seeds 0–2), but the tour 7.23 → 7.84 cm; and the training campaign in
    ``results/`` ran with σ 5 cm and the draw. So 5 cm keeps them.

    Tried at 1 cm / 360 beams before that change (with the draw and σ 5 cm, seeds 0–2;
    2.8 cm with the defaults of the time), all worse or within the seeds' spread: matching
    every 1 cm cell's own hit point (a 1 cm field: 4.3 cm; with σ 3 cm 3.3 cm), a 2 cm field
    (3.9 cm), a 10 cm field (3.0 cm), a free-space sample every second cell (the sensor
    model's ``ray_step`` 2: 3.6 cm), every 4th beam (4.1 / 3.2 cm on seeds 0 / 1), every
    beam (3.1 / 3.0 cm), a proposal grid of ±5 mm (2.6 cm), scans every 0.1 m / 0.15 rad
    (2.5 cm, twice the scans). With the mean and σ 5 cm (2.11 cm): a ±5 mm proposal grid
    2.27 cm, a 3 cm field 2.56 cm, a 10 cm field 2.13 cm, every beam 2.18 cm.
    ``match_beam_skip`` 2 uses half the returns: 90 of a 180-beam scan,
    180 of a 360-beam one.

    Which resolution. The thesis maps at 1 cm; the shipped thesis config maps at 5 cm. At 1 cm
    the filter now tracks clearly better (dense-scan benchmark, seeds 0–4: env2 1.63 cm at
    1 cm with 360 beams against 3.60 cm at 5 cm with 180; the tour 6.30 against 7.23 cm), but
    maps the tour rooms less cleanly (occupied-cell precision 0.72 against 0.95 within 2 cm:
    the 1 cm walls are two or three cells of noisy hits, each grazed by later beams); inside
    training everything that is not the DDPG update takes about 24 % of the loop's time at
    1 cm against 18–19 % at 5 cm (``bench/bench_train.py``, thesis settings, 3 × 512 networks,
    seeds 0–2: bench/README.md, "SLAM in the training loop"), within the 25 % budget; the maps
    take 25 × the memory (31 MB); and every experiment of ``results/`` ran at 5 cm. So 5 cm
    stays the default; ``slam.resolution = 0.01`` gives the thesis's grid, with the fine-grid
    defaults above.
    """

    alphas: tuple[float, float, float, float] = (0.05, 0.02, 0.05, 0.02)
    l_occ: float = 0.85
    l_free: float = -0.4
    l_min: float = -2.0
    l_max: float = 3.5
    occupied_threshold: float = 0.65
    free_threshold: float = 0.5
    max_range: float = 2.0
    linear_update: float = 0.2
    angular_update: float = 0.25
    match_resolution: float = 0.05
    match_occupied_threshold: float = 0.5
    match_sigma: float | None = None
    match_gain: float = 0.2
    match_epsilon: float = 0.05
    match_beam_skip: int = 2
    match_step_xy: float = 0.05
    match_step_theta: float = 0.05
    match_iterations: int = 5
    match_hit_distance: float = 0.1
    match_min_fraction: float = 0.3
    proposal_points: int = 3
    proposal_step_xy: float = 0.01
    proposal_step_theta: float = 0.005
    proposal_motion_prior: bool = True
    proposal_draw: bool | None = None
    resample_threshold: float = 0.5
    resampler: str = "systematic"

    def __post_init__(self):
        probability = between(0, 1, lo_open=True, hi_open=True)
        check(self, alphas=ALPHAS, **{name: POSITIVE for name in _POSITIVE_OPTIONS},
              match_sigma=POSITIVE, l_occ=POSITIVE, l_free=NEGATIVE, l_min=NEGATIVE, l_max=POSITIVE,
              occupied_threshold=probability, free_threshold=probability, match_occupied_threshold=probability,
              match_min_fraction=between(0, 1), resample_threshold=between(0, 1),
              match_beam_skip=ge(1), match_iterations=ge(1),
              proposal_points=Rule(lambda v: v >= 1 and v % 2 == 1, "≥ 1 and odd (points per axis; K = points³)"),
              resampler=one_of(*RESAMPLER_NAMES))
        require(self, self.free_threshold <= self.occupied_threshold, "free_threshold",
                f"must not exceed occupied_threshold ({self.occupied_threshold})")
        big = "l_max" if abs(self.l_max) > abs(self.l_min) else "l_min"
        require(self, max(abs(self.l_min), abs(self.l_max)) <= LOGODDS_LIMIT, big,
                f"must be within ±{LOGODDS_LIMIT:g} (int16 storage)")

    def for_grid(self, resolution: float) -> "RBPFOptions":
        """These options with the grid's defaults filled in where a field is ``None``
        (:data:`FINE_GRID` on a map finer than the likelihood field, :data:`COARSE_GRID`
        otherwise: the class docstring, "Resolution"). The filter runs on the result."""
        chosen = FINE_GRID if field_factor(self.match_resolution, resolution) >= 2 else COARSE_GRID
        return dataclasses.replace(self, **{k: v for k, v in chosen.items() if getattr(self, k) is None})


def field_factor(match_resolution: float, resolution: float) -> int:
    """Map cells per likelihood-field cell along a side: ``match_resolution`` rounded to a whole
    number of map cells, at least one."""
    return max(1, int(round(match_resolution / resolution)))


#: The grid-dependent defaults on a map finer than the likelihood field (a field cell pools
#: at least 2 × 2 map cells: 1 cm maps with the 5 cm field) ...
FINE_GRID = {"match_sigma": 0.03, "proposal_draw": False}
#: ... and on one as coarse as the field (5 cm maps).
COARSE_GRID = {"match_sigma": 0.05, "proposal_draw": True}
