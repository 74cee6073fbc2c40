"""Grid SLAM with a Rao-Blackwellized particle filter — GMapping-style (thesis chapter 4,
eq. 4.2, 4.7, 4.9, 4.10; Appendix B, eq. B.3–B.6).

The SLAM posterior factorises (eq. 4.2) into a trajectory posterior, carried by N particles,
and a map posterior per particle, computed by "mapping with known poses" (eq. 4.10):

    p(x_1:t, m | z_1:t, u_1:t−1) = p(m | x_1:t, z_1:t) · p(x_1:t | z_1:t, u_1:t−1).

Each particle n holds a pose x^(n), a log-weight log w^(n) and an occupancy grid m^(n)
(:mod:`slamnav.slam.grid`). One *processed* update, given odometry u_t and a scan z_t:

1. **predict** — x̃^(n) ~ p(x_t | x_{t−1}^(n), u_t), the odometry motion model
   (:mod:`slamnav.slam.motion`);
2. **match** — hill-climb from x̃^(n) to the peak x̂^(n) of p(z_t | m^(n), x)·p(x | x_{t−1}^(n), u_t)
   in the particle's own map (:mod:`slamnav.slam.scanmatch`);
3. **improved proposal** — score K poses x_j around x̂^(n), fit N(μ^(n), Σ^(n))
   (eq. B.4–B.5) and draw x_t^(n) from it (eq. B.3), or take x_t^(n) = μ^(n) (``proposal_draw``
   off: the default on fine grids, :class:`RBPFOptions`); the weight update is eq. B.6,
   w_t^(n) = w_{t−1}^(n) · k · η^(n), η^(n) = Σ_j p(z_t | m^(n), x_j) — the general weight of
   eq. 4.7 with this proposal, under the thesis's approximation of the motion model by a
   constant k over the small region around the peak (eq. B.2; we take k = 1/K, so the
   increment is the mean likelihood of the K poses).
   Where the match *fails* (too few beams land on the map: the first scans, or a view of
   unmapped space) the particle keeps x̃^(n), as GMapping does, and is weighted by the
   observation model at that pose (the weight of eq. 4.7 with the motion model as proposal,
   as in Algorithm 6) — on the same scale as the mean likelihood above;
4. **selective resampling** — normalise the weights (log-sum-exp), compute n_eff (eq. 4.9),
   and resample (systematic, by default) only if n_eff < N/2 (§4.2.1.1);
5. **map update** — integrate z_t into every particle's map at its new pose (eq. 4.10).

A scan is processed only once the odometry has moved ``linear_update`` metres or turned
``angular_update`` radians since the last processed scan (GMapping's linearUpdate /
angularUpdate). GMapping's defaults, 1 m / 0.5 rad (what the thesis's ROS gmapping ran with,
as it lists no others), would integrate one scan every 4 s at the robot's top speed of
0.25 m/s — a couple of dozen scans for a lap of the 4 m × 6 m arena with a 2 m lidar. We
default to **0.2 m / 0.25 rad**: a scan every fourth step at full speed (5 cm per 0.2 s step),
every second step in the fastest turn (0.2 rad per step). ``bench/bench_slam_thresholds.py``
measured the choice (README, "When to process a scan"): against 0.1 m / 0.1 rad it had the
lower mean error on the scripted laps of all three layouts (though the worst point of the env2
lap was 16 cm against 11), halved the pose error the
policy sees during training (frequent crashes and relocalisations: 4.4 cm mean against
8.7 cm), and processes a scan on 2.5 times fewer training steps; 0.5 m / 0.5 rad and more
lose accuracy on the laps. Every other call only records the odometry (tens of
microseconds), and :attr:`RBPF.pose` follows it: the best particle's pose composed with the
odometry increment since the last processed scan.

The best particle is the one with the largest weight (after a resampling, the copy of the
heaviest parent); :attr:`RBPF.pose` and :meth:`RBPF.probabilities` report it, as GMapping
publishes the best particle's map. :meth:`RBPF.relocalize` moves every particle to a known
pose (the environment's reset teleports the robot between training episodes) and keeps the
maps; the next scan is matched against them from there. Give it the odometry pose read with
the known pose (``relocalize(pose, odom_pose=...)``) so that motion before the next update is
not lost.

:meth:`RBPF._process` runs the steps above as named methods — ``_predict``, ``_match``,
``_propose`` (with each particle's weight increment), the weight normalisation, ``_resample``
and ``_integrate`` — on one of two engines (:mod:`slamnav.slam.engines`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from slamnav.slam import grid as _grid
from slamnav.slam.grid import GridGeometry, SensorModel, place_parents, prepare_scan
from slamnav.slam.fast.field import endpoint_extent_kernel
from slamnav.slam.engines import ENGINES
from slamnav.slam.motion import apply_motion, odometry_increment, wrap
from slamnav.slam.options import RBPFOptions, field_factor  # noqa: F401 (RBPFOptions re-exported: the settings live there)
from slamnav.slam.resampling import effective_sample_size, normalize_log_weights
from slamnav.slam.scanmatch import BeamModel, proposal_offsets
from slamnav.validation import ConfigError, build


def sensor_model(o: RBPFOptions) -> SensorModel:
    """The inverse sensor model the options define (:class:`slamnav.slam.grid.SensorModel`)."""
    return SensorModel(o.l_occ, o.l_free, o.l_min, o.l_max, o.max_range)


def beam_model(o: RBPFOptions) -> BeamModel:
    """The observation model the options define (:class:`slamnav.slam.scanmatch.BeamModel`)."""
    return BeamModel(o.match_sigma, o.match_gain, o.match_epsilon, o.match_hit_distance)


class Match(NamedTuple):
    """What the match step found: the likelihood scorer, the objective climbed (likelihood ×
    motion prior, or the likelihood itself), the peaks (N, 3) and which matches succeeded."""

    likelihood: object
    objective: object
    peaks: np.ndarray
    ok: np.ndarray


def _finite_pose(value, what: str) -> np.ndarray:
    """``value`` as a float64 (x, y, θ) copy; a ValueError naming ``what`` unless it is three
    finite numbers."""
    try:
        pose = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a finite (x, y, θ), got {value!r}") from None
    if pose.shape != (3,) or not np.isfinite(pose).all():
        raise ValueError(f"{what} must be a finite (x, y, θ), got {value!r}")
    return pose


def _first_bad(mask: np.ndarray, values: np.ndarray) -> str:
    k = int(np.flatnonzero(mask)[0])
    return f"{float(values[k])} at beam {k} ({int(mask.sum())} such beam(s))"


def check_inputs(odom_pose, ranges, angles):
    """The inputs of :meth:`RBPF.update` as float64 arrays, or a ValueError naming the
    argument and the bad value: ``odom_pose`` three finite numbers; ``ranges`` and ``angles``
    1-D, of one length, not empty; ranges ≥ 0 or ``np.inf`` (no return), never NaN; angles
    finite."""
    return (_finite_pose(odom_pose, "RBPF.update: odom_pose"), *check_scan(ranges, angles))


def check_scan(ranges, angles):
    """The scan half of :func:`check_inputs`: (ranges, angles) as float64 arrays, or its
    ValueError."""
    try:
        r = np.asarray(ranges, dtype=np.float64)
        a = np.asarray(angles, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f"RBPF.update: ranges and angles must be arrays of numbers ({err})") from None
    for name, v in (("ranges", r), ("angles", a)):
        if v.ndim != 1:
            raise ValueError(f"RBPF.update: {name} must be a 1-D array (one value per beam), got shape {v.shape}")
    if r.shape != a.shape:
        raise ValueError(f"RBPF.update: ranges and angles must have the same length, got {r.size} and {a.size}")
    if r.size == 0:
        raise ValueError("RBPF.update: the scan is empty (ranges and angles have length 0)")
    if not r.min() >= 0:                        # one pass on the good path: a NaN is the min
        if np.isnan(r).any():
            raise ValueError(f"RBPF.update: ranges must not be NaN (np.inf = no return), "
                             f"got {_first_bad(np.isnan(r), r)}")
        raise ValueError(f"RBPF.update: ranges must be >= 0 (np.inf = no return), got {_first_bad(r < 0, r)}")
    if not np.isfinite(a).all():
        raise ValueError(f"RBPF.update: angles must be finite, got {_first_bad(~np.isfinite(a), a)}")
    return r, a


@dataclass
class UpdateInfo:
    """What the last :meth:`RBPF.update` did."""

    processed: bool = False          # was the scan matched and integrated
    matched: int = 0                 # particles whose scan match succeeded
    neff: float = 0.0                # n_eff after the weight update, before any resampling
    resampled: bool = False
    maps_copied: int = 0


class RBPF:
    """Rao-Blackwellized particle filter SLAM (module docstring).

    ``RBPF(bounds=layout.bounds, resolution=0.05, n_particles=30, seed=0, engine="fast", **options)``;
    ``options`` are the fields of :class:`RBPFOptions`. ``seed`` is an int or a
    ``numpy.random.Generator``; every random draw of the filter comes from it. ``engine``:
    ``"fast"`` (compiled kernels, :mod:`slamnav.slam.fast`) or ``"reference"`` (the plain
    numpy/scipy steps of :mod:`slamnav.slam.reference` on float64 maps, the code to read;
    ``bench/bench_slam.py`` for how much slower); from the same seed both make the same draws,
    and their steps agree within the fast engine's fixed-point rounding
    (:mod:`slamnav.slam.engines`).

    The first :meth:`update` places every particle at its odometry pose (or at the pose
    given to :meth:`relocalize` before it) and integrates the scan without matching; the map
    frame is therefore the odometry frame at start, which the simulator makes the world
    frame (the odometry starts at the true pose).
    """

    def __init__(self, bounds, resolution: float = 0.05, n_particles: int = 30, seed=0, engine: str = "fast",
                 **options):
        if not (isinstance(n_particles, int) and not isinstance(n_particles, bool) and n_particles >= 1):
            raise ConfigError.bad("n_particles", "must be an integer ≥ 1", n_particles, "RBPF")
        if engine not in ENGINES:
            raise ConfigError.bad("engine", "must be one of " + ", ".join(map(repr, ENGINES)), engine, "RBPF")
        self.engine = ENGINES[engine]
        options = build(RBPFOptions, options)            # names an unknown or bad option
        self.geometry = GridGeometry(bounds, resolution)
        self.options = options.for_grid(self.geometry.resolution)   # None fields: the grid's defaults
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.n_particles = n_particles
        o = self.options
        self.maps = self.engine.maps(self.geometry, n_particles, sensor_model(o), o.match_occupied_threshold)
        self.beam_model = beam_model(o)
        self._factor = field_factor(o.match_resolution, resolution)
        self._cap = max(3 * o.match_sigma, o.match_hit_distance) + self._factor * resolution
        self._offsets = proposal_offsets(o.proposal_points, o.proposal_step_xy, o.proposal_step_theta)

        self.particles = np.zeros((n_particles, 3))
        self.log_weights = np.full(n_particles, -math.log(n_particles))
        self._best = 0
        self._started = False
        self._relocalized = False      # relocalize() before the first update sets the start
        self._odom_ref = None          # odometry at the last processed scan (None: re-anchor)
        self._odom_last = None         # odometry at the last call
        self._process_next = False     # relocalize(): the next update processes its scan
        self._prob_cache = None
        self._inc = None               # (odometry reference, odometry, their increment)
        self._neff = None              # (a copy of the log-weights, their n_eff)
        self.n_updates = 0             # calls to update
        self.n_scans = 0               # processed (integrated) scans
        self.n_resamples = 0
        self.last = UpdateInfo()

    # -- the filter ---------------------------------------------------------------------------
    def update(self, odom_pose, ranges, angles) -> bool:
        """Feed one odometry pose (x, y, θ) and one scan (ranges with ``np.inf`` = no return,
        robot-frame beam angles). Returns True if the scan was processed (module docstring).
        Every call checks its inputs (:func:`check_inputs`): a ValueError names the argument
        and the bad value, and the filter is left as it was."""
        odom, ranges, angles = check_inputs(odom_pose, ranges, angles)
        return self._update(odom, lambda: (ranges, angles))

    def update_lazy(self, odom_pose, read_scan) -> bool:
        """:meth:`update` with the scan read only when it is processed: ``read_scan()``
        returns (ranges, angles), is called at most once, and its result is checked as
        :meth:`update` checks it. Between processed scans the robot moves less than the
        thresholds, and their scans need not be made (in training about half the steps:
        :class:`slamnav.slam_loop.SlamInTheLoop` casts the dense scan only when it is read)."""
        odom = _finite_pose(odom_pose, "RBPF.update: odom_pose")
        return self._update(odom, lambda: check_scan(*read_scan()))

    def _update(self, odom, read_scan) -> bool:
        """The update of a checked odometry pose, ``read_scan()`` giving the checked scan."""
        self.n_updates += 1
        self._odom_last = odom
        o = self.options
        if not self._started:                                    # the first scan: map only
            self._start(odom)
            self._integrate(prepare_scan(*read_scan(), self.maps.sensor, self.geometry.resolution))
            self.last = UpdateInfo(processed=True, neff=self.neff)
            return True
        anchored = self._odom_ref is not None
        if anchored and not self._process_next:
            _, trans, _ = self._increment(odom)
            turned = abs(float(wrap(odom[2] - self._odom_ref[2])))
            if abs(float(trans)) < o.linear_update and turned < o.angular_update:
                self.last = UpdateInfo(processed=False, neff=self.neff)
                return False
        self._process_next = False
        scan = prepare_scan(*read_scan(), self.maps.sensor, self.geometry.resolution)
        self._process(odom, scan, moved=anchored)
        return True

    def _start(self, odom: np.ndarray) -> None:
        """The first update: particles at the odometry pose, or at the relocalized pose (moved
        on, without noise, by the odometry since the pose given to relocalize, if any)."""
        self._started = True
        self._process_next = False
        if not self._relocalized:
            self.particles[:] = odom
        elif self._odom_ref is not None:
            self.particles = apply_motion(self.particles, *odometry_increment(self._odom_ref, odom))
        self._odom_ref = odom

    def _process(self, odom: np.ndarray, scan, moved: bool) -> None:
        """One processed update, the steps of the module docstring in order: predict, match,
        propose (and weigh each particle), normalise the weights, resample, integrate.
        ``moved`` is False when re-anchoring after :meth:`relocalize` without an odometry pose
        (no motion to sample). Random draws, in order: the motion samples (one
        standard_normal((N, 3)) when moved), the proposal's (one standard_normal((M, 3)) for
        the M matched particles, when M > 0 and ``proposal_draw``), the resampler's (when it
        resamples)."""
        prev = self.particles
        pred = self._predict(prev, odom, moved)
        match = self._match(prev, pred, odom, scan, moved)
        self.particles, log_inc = self._propose(pred, match)
        info = UpdateInfo(processed=True, matched=0 if match is None else int(match.ok.sum()))
        self.log_weights = normalize_log_weights(self.log_weights + log_inc)
        self._resample(info)
        self._odom_ref = odom
        self._integrate(scan)
        self.last = info

    def _predict(self, prev: np.ndarray, odom: np.ndarray, moved: bool) -> np.ndarray:
        """Step 1: x̃^(n) ~ p(x_t | x_{t−1}^(n), u_t) (or the poses as they are, re-anchoring)."""
        if not moved:
            return prev.copy()
        return self.engine.sample_motion(prev, self._odom_ref, odom, self.options.alphas, self.rng)

    def _match(self, prev, pred, odom, scan, moved):
        """Step 2: hill-climb every particle from x̃^(n) in its own map's likelihood field (times
        the motion prior, with ``proposal_motion_prior``). None when the scan has fewer than 3
        returns to match."""
        o = self.options
        hb = scan.hit_beams[::o.match_beam_skip]          # the matched endpoints, robot frame
        hr = scan.hit_range[::o.match_beam_skip]
        bx = (hr * np.cos(scan.angles[hb])).astype(np.float32)
        by = (hr * np.sin(scan.angles[hb])).astype(np.float32)
        if len(bx) < 3:
            return None
        e = self.engine
        field = e.field(self.maps, o.match_occupied_threshold, self._field_window(pred, bx, by), self._factor,
                        self._cap)
        prior = None
        if o.proposal_motion_prior and moved:
            prior = e.motion_prior(prev, self._odom_ref, odom, o.alphas,
                                   (0.25 * o.proposal_step_xy, 0.25 * o.proposal_step_theta))
        likelihood = e.scorer(field, bx, by, self.beam_model)
        objective = likelihood if prior is None else e.scorer(field, bx, by, self.beam_model, prior)
        peaks, _, hits = objective.climb(pred, o.match_step_xy, o.match_step_theta, o.match_iterations)
        return Match(likelihood, objective, peaks, hits >= o.match_min_fraction * len(bx))

    def _propose(self, pred, match):
        """Step 3 with each particle's weight increment: matched particles draw from the
        improved proposal around their peak (or take its mean μ, without ``proposal_draw``:
        standard normals of zero) and gain log mean_j p(z | m, x_j) (eq. B.3–B.6);
        the others keep x̃^(n) and gain log p(z | m, x̃^(n)) (Algorithm 6's weight). Returns
        the new poses (N, 3) and the log-weight increments (N,)."""
        new, log_inc = pred.copy(), np.zeros(self.n_particles)
        if match is None:
            return new, log_inc
        rows = np.flatnonzero(match.ok)
        if rows.size:
            z = self.rng.standard_normal((rows.size, 3)) if self.options.proposal_draw else np.zeros((rows.size, 3))
            new[rows], log_inc[rows] = match.objective.propose(match.peaks, rows, self._offsets, z)
        bad = np.flatnonzero(~match.ok)
        if bad.size:
            log_inc[bad] = match.likelihood(pred[bad, None, :], bad)[:, 0]
        return new, log_inc

    def _resample(self, info: UpdateInfo) -> None:
        """Step 5: n_eff (eq. 4.9) and, below ``resample_threshold``·N, resampling; the maps of
        dropped particles are overwritten in place (:func:`slamnav.slam.grid.place_parents`)."""
        o, n = self.options, self.n_particles
        best_before = int(np.argmax(self.log_weights))
        parents, info.neff = self.engine.selective_resample(self.log_weights, o.resample_threshold, self.rng,
                                                            o.resampler)
        if parents is None:
            self._best = best_before
            return
        parents = place_parents(parents)
        info.maps_copied = self.maps.resample(parents)
        self._best = int(np.argmax(self.log_weights[parents]))
        self.particles = self.particles[parents]
        self.log_weights = np.full(n, -math.log(n))
        info.resampled = True
        self.n_resamples += 1

    def _field_window(self, poses, bx, by):
        """The map-cell window (i0, i1, j0, j1) the particles' scans can reach while matching."""
        xmin, xmax, ymin, ymax = endpoint_extent_kernel(poses[:, 0], poses[:, 1], np.cos(poses[:, 2]),
                                                        np.sin(poses[:, 2]), bx, by)
        g = self.geometry
        res = g.resolution
        margin = self._cap + 3 * self.options.match_step_xy
        j0 = min(max(math.floor((xmin - margin - g.bounds[0]) / res), 0), g.nx)
        j1 = min(max(math.ceil((xmax + margin - g.bounds[0]) / res), 0), g.nx)
        i0 = min(max(math.floor((ymin - margin - g.bounds[1]) / res), 0), g.ny)
        i1 = min(max(math.ceil((ymax + margin - g.bounds[1]) / res), 0), g.ny)
        if j1 - j0 < 2:
            j0, j1 = max(0, min(j0, g.nx - 2)), min(g.nx, max(j0, 0) + 2)
        if i1 - i0 < 2:
            i0, i1 = max(0, min(i0, g.ny - 2)), min(g.ny, max(i0, 0) + 2)
        return i0, i1, j0, j1

    def _integrate(self, scan) -> None:
        """Step 6: the scan into every particle's map at its new pose (eq. 4.10)."""
        self.engine.integrate(self.maps, self.particles, scan)
        self.n_scans += 1
        self._prob_cache = None

    def relocalize(self, pose, odom_pose=None) -> None:
        """Move every particle to the known ``pose`` (x, y, θ), keeping maps and weights.

        Contract: ``odom_pose`` is the odometry reading taken at the same moment as ``pose``
        (e.g. both read right after an episode's reset). The filter anchors to it at once, so
        the motion the odometry reports between this call and the next :meth:`update` is
        applied to ``pose`` like any other motion (sampled and matched when the scan is
        processed; added to :attr:`pose` until then). Without ``odom_pose`` the next update's
        odometry is taken as ``pose``'s — right only if the robot did not move in between;
        any motion in between is lost (and written into the map). Pass it.

        Either way the next update processes its scan whatever the motion thresholds say:
        matched against the maps from ``pose`` (moved on by the odometry since, with the motion
        model's noise), and integrated."""
        pose = _finite_pose(pose, "relocalize: pose")
        odom = None if odom_pose is None else _finite_pose(odom_pose, "relocalize: odom_pose")
        pose[2] = wrap(pose[2])
        self.particles = np.tile(pose, (self.n_particles, 1))
        self._odom_ref = odom
        self._odom_last = odom
        self._process_next = True
        if not self._started:
            self._relocalized = True

    # -- checkpoints --------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Everything needed to resume the filter exactly — particles, weights, maps, odometry
        anchors, counters and the generator's state — as numpy arrays, numbers, None and
        dicts (``slamnav.state.to_saveable`` turns it into a ``weights_only`` checkpoint)."""
        return {
            "bounds": np.array(self.geometry.bounds), "resolution": self.geometry.resolution,
            "n_particles": self.n_particles,
            "particles": self.particles.copy(), "log_weights": self.log_weights.copy(),
            "log_odds": self.maps.store.copy(), "hit_offset": self.maps.hit_offset.copy(),
            "best": self._best, "started": self._started, "relocalized": self._relocalized,
            "odom_ref": None if self._odom_ref is None else self._odom_ref.copy(),
            "odom_last": None if self._odom_last is None else self._odom_last.copy(),
            "process_next": self._process_next,
            "n_updates": self.n_updates, "n_scans": self.n_scans, "n_resamples": self.n_resamples,
            "rng": _rng_state(self.rng),
        }

    def load_state_dict(self, state: dict) -> None:
        """Restore :meth:`state_dict` into a filter built with the same bounds, resolution and
        number of particles (options are the constructor's)."""
        if (not np.allclose(np.asarray(state["bounds"], dtype=np.float64), self.geometry.bounds)
                or float(state["resolution"]) != self.geometry.resolution
                or int(state["n_particles"]) != self.n_particles):
            raise ValueError(f"RBPF state is for bounds {tuple(np.asarray(state['bounds']).tolist())}, "
                             f"resolution {state['resolution']}, {state['n_particles']} particles; this filter has "
                             f"{self.geometry.bounds}, {self.geometry.resolution}, {self.n_particles}")
        if np.shape(state["log_odds"]) != self.maps.store.shape:
            raise ValueError(f"RBPF state holds maps of shape {np.shape(state['log_odds'])}; this filter's "
                             f"{self.engine.name} engine keeps {self.maps.store.shape} (a state of the other engine?)")
        self.particles = np.array(state["particles"], dtype=np.float64)
        self.log_weights = np.array(state["log_weights"], dtype=np.float64)
        self.maps.store[...] = state["log_odds"]
        self.maps.hit_offset[...] = state["hit_offset"]
        self._best = int(state["best"])
        self._started, self._relocalized = bool(state["started"]), bool(state["relocalized"])
        self._odom_ref = None if state["odom_ref"] is None else np.array(state["odom_ref"], dtype=np.float64)
        self._odom_last = None if state["odom_last"] is None else np.array(state["odom_last"], dtype=np.float64)
        self._process_next = bool(state.get("process_next", False))     # absent in older checkpoints
        self.n_updates, self.n_scans = int(state["n_updates"]), int(state["n_scans"])
        self.n_resamples = int(state["n_resamples"])
        _set_rng_state(self.rng, state["rng"])
        self._prob_cache = None
        self.last = UpdateInfo()

    # -- estimates ----------------------------------------------------------------------------
    @property
    def pose(self) -> np.ndarray:
        """Best estimate (x, y, θ): the best particle, moved on by the odometry received since
        the last processed scan."""
        p = self.particles[self._best]
        if self._odom_ref is None or self._odom_last is None:
            return p.copy()
        r1, t, r2 = self._increment(self._odom_last)
        h = p[2] + r1                      # apply_motion for one pose, without its arrays
        return np.array([p[0] + t * np.cos(h), p[1] + t * np.sin(h), wrap(h + r2)])

    def _increment(self, odom: np.ndarray):
        """odometry_increment(odometry at the last processed scan, ``odom``), kept for the
        pair last asked for: an update that does not process its scan and the :attr:`pose`
        read after it ask for the same one."""
        ref = self._odom_ref
        if self._inc is None or self._inc[0] is not ref or self._inc[1] is not odom:
            self._inc = (ref, odom, odometry_increment(ref, odom))
        return self._inc[2]

    @property
    def best(self) -> int:
        """Index of the best particle."""
        return self._best

    @property
    def weights(self) -> np.ndarray:
        """Normalised importance weights w̃ (N,)."""
        return np.exp(normalize_log_weights(self.log_weights))

    @property
    def neff(self) -> float:
        """Effective number of particles of the current weights, eq. 4.9 (N right after a
        resampling)."""
        lw, kept = self.log_weights, self._neff
        if kept is None or not np.array_equal(kept[0], lw):
            self._neff = kept = (lw.copy(), effective_sample_size(lw))
        return kept[1]

    @property
    def map_bytes(self) -> int:
        """Bytes held by the particles' maps."""
        return self.maps.nbytes

    def map_snapshot(self) -> np.ndarray:
        """The best particle's map as it is now, in the form :meth:`changed_cells` compares
        against (int16 units on the fast engine, probabilities on the reference)."""
        return self.maps.snapshot(self._best)

    def changed_cells(self, reference: np.ndarray, threshold: float) -> int:
        """Cells of the best particle's map whose probability differs by more than
        ``threshold`` from ``reference`` (a :meth:`map_snapshot`, or probabilities (ny, nx))."""
        return self.maps.count_changed(self._best, reference, threshold)

    def map_summary(self, occupied: float):
        """What :class:`slamnav.rewards.RewardMap` keeps of the best particle's map (occupied
        cells, sums of log max(p, 1 − p); :meth:`slamnav.slam.grid.OccupancyMaps.summary`), or
        None on the reference engine, whose probabilities the reward map reads itself."""
        summary = getattr(self.maps, "summary", None)
        return None if summary is None else summary(self._best, occupied)

    def probabilities(self, particle: int | None = None) -> np.ndarray:
        """Occupancy probabilities of the best particle's map (or ``particle``'s), float64
        (ny, nx), row 0 at ymin."""
        k = self._best if particle is None else int(particle)
        if particle is None and self._prob_cache is not None and self._prob_cache[0] == k:
            return self._prob_cache[1].copy()
        p = self.maps.probabilities(k)
        if particle is None:
            self._prob_cache = (k, p)
            return p.copy()
        return p

    def log_odds(self, particle: int | None = None) -> np.ndarray:
        """Log-odds of the best particle's map (or ``particle``'s), float64 (ny, nx)."""
        return self.maps.log_odds(self._best if particle is None else int(particle))

    def classes(self, particle: int | None = None) -> np.ndarray:
        """Cell classes of the best map: OCCUPIED 1 (p > occupied_threshold), FREE 0
        (p < free_threshold), UNKNOWN −1; int8 (ny, nx)."""
        o = self.options
        return _grid.classify(self.maps.units(self._best if particle is None else int(particle)),
                              o.occupied_threshold, o.free_threshold)

    def map_certainty(self) -> float:
        """Geometric mean of max(p, 1 − p) over the observed cells of the best map, in
        [0.5, 1] — the usable form of eq. 5.11's map posterior (see :func:`grid.map_certainty`)."""
        return _grid.map_certainty(self.maps.units(self._best))

    def log_map_posterior(self) -> float:
        """log ∏_i max(p_i, 1 − p_i) over all M cells of the best map — eq. 5.11 / 4.10
        literally, in log space (see :func:`grid.log_map_posterior`)."""
        return _grid.log_map_posterior(self.maps.units(self._best))

    def world_to_cell(self, x, y):
        """(row i, column j) of world point (x, y) in :meth:`probabilities`."""
        return self.geometry.world_to_cell(x, y)

    def cell_to_world(self, i, j):
        """World centre (x, y) of cell (i, j)."""
        return self.geometry.cell_to_world(i, j)


def _rng_state(rng: np.random.Generator) -> dict:
    """The generator's state with its (up to 128-bit) integers as decimal strings, so a
    checkpoint holds only types every loader accepts."""
    def enc(v):
        if isinstance(v, dict):
            return {k: enc(x) for k, x in v.items()}
        return str(v) if isinstance(v, int) and not isinstance(v, bool) else v
    return enc(rng.bit_generator.state)


def _set_rng_state(rng: np.random.Generator, state: dict) -> None:
    def dec(k, v):
        if isinstance(v, dict):
            return {kk: dec(kk, x) for kk, x in v.items()}
        return int(v) if isinstance(v, str) and k != "bit_generator" else v
    rng.bit_generator.state = dec(None, state)
