"""End to end: the RBPF along a scripted drive through env2 with noisy odometry, and the plain
particle filter (Algorithm 6) localising in the known env2 map.

Smaller than the thesis: 5 cm cells (GMapping's default) instead of 1 cm and 20 particles
instead of 30, so a lap of the arena (~470 control steps, ~100 integrated scans) takes a few
seconds; the benchmark (bench/bench_slam.py) runs 1 cm × 30.

Thresholds, and why. Over seeds 0–5 with these settings (and the filter's default update
thresholds, 0.2 m / 0.25 rad) the filter's mean error along the lap was 3.2–5.7 cm and its
final error 0.9–5.6 cm with default odometry noise, 2.7–12.1 cm with doubled noise (seed 0 is
the 12.1 cm: the lap ends on the largest excursion of its last stretch), against a
raw-odometry mean error of 0.32–1.10 m (default noise) and 0.43–1.53 m (doubled noise); map
precision 0.87–1.0 and recall 0.84–0.98 with a one-cell matching tolerance (0.1 m / 0.1 rad
gave 3.0–5.6 cm mean and 1.7–7.8 cm final error). We ask for mean < 8 cm and final < 15 cm,
the mean under a quarter and the final under a third of the odometry's, precision and
recall ≥ 0.85: loose enough for another seed or platform, tight enough that a filter that
only tracks the odometry (errors of tens of cm), a map built from drifting poses (doubled or
displaced walls fail the one-cell tolerance) or a broken matcher fails.
The tolerance of one cell accepts what range noise (1 cm σ) and a wall lying on a cell
boundary do to a correct map; see :mod:`slamnav.slam.metrics`.
"""

import numpy as np
import pytest

from slamnav.sim.env import NavEnv
from slamnav.demos import PathFollower, default_waypoints, plan_route, run_slam
from slamnav.slam import MCL, pose_errors

DEFAULT_NOISE = (0.05, 0.02, 0.05, 0.02)       # the simulator's default α1…α4
DOUBLED_NOISE = (0.1, 0.05, 0.1, 0.05)


@pytest.fixture(scope="module", params=[DEFAULT_NOISE, DOUBLED_NOISE], ids=["default-noise", "doubled-noise"])
def run(request):
    result = run_slam("env2", n_particles=20, resolution=0.05, seed=0, odom_noise=request.param)
    s = result.summary()
    print(f"\nenv2, odometry noise {request.param}: " + ", ".join(
        f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in s.items()))
    return result


def test_the_drive_completes_the_lap_without_collisions(run):
    assert run.extra["finished"]
    assert run.collisions == 0
    assert len(run.true) > 400 and run.processed.sum() > 80       # ~100 scans at 0.2 m / 0.25 rad


def test_rbpf_pose_error_is_well_below_the_odometry_drift(run):
    s = run.summary()
    assert s["odom_mean_m"] > 0.3                      # the odometry really drifts
    assert s["slam_mean_m"] < 0.08 and s["slam_final_m"] < 0.15
    assert s["slam_mean_m"] < 0.25 * s["odom_mean_m"]
    assert s["slam_final_m"] < s["odom_final_m"] / 3
    assert s["slam_mean_rad"] < 0.5 * s["odom_mean_rad"]


def test_rbpf_map_matches_the_ground_truth(run):
    q = run.map_quality
    assert q.tolerance == 1
    assert q.precision >= 0.85
    assert q.recall >= 0.85
    assert q.free_observed >= 0.85
    # the map as a whole: the border ring (the arena's walls) is mapped occupied almost everywhere
    p = run.slam.probabilities()
    ring = np.concatenate([p[0], p[-1], p[:, 0], p[:, -1]])
    assert np.mean(ring > 0.65) > 0.8


def test_plain_particle_filter_tracks_in_the_known_map():
    """Algorithm 6 with the layout's ground-truth raster as the map, 300 particles started
    around the true start pose, doubled odometry noise."""
    env = NavEnv(layout="env2", odom_noise=DOUBLED_NOISE, max_steps=5000)
    _, info = env.reset(seed=1)
    mcl = MCL(env.layout.occupancy_raster(0.05), env.layout.bounds, 0.05, n_particles=300, seed=1,
              alphas=DOUBLED_NOISE)
    mcl.reset(info["pose"], std=(0.1, 0.1, 0.1))
    follow = PathFollower(plan_route(env.layout, default_waypoints(env.layout), start=info["pose"]))
    true, odom, est = [], [], []
    while not follow.done and len(true) < 2000:
        _, _, _, _, info = env.step(follow(info["pose"]))
        r, a = env.dense_scan()
        mcl.update(info["odom_pose"], r, a)
        true.append(info["pose"]); odom.append(info["odom_pose"]); est.append(mcl.pose)
    e, _ = pose_errors(np.array(est), np.array(true))
    o, _ = pose_errors(np.array(odom), np.array(true))
    print(f"\nMCL env2: mean {e.mean():.3f} m, final {e[-1]:.3f} m; odometry mean {o.mean():.3f} m, final {o[-1]:.3f} m")
    assert e.mean() < 0.08 and e[-1] < 0.12
    assert e.mean() < 0.2 * o.mean()
    assert mcl.n_resamples > 100                       # Algorithm 6 resamples at every update


def test_rbpf_at_the_thesis_resolution_of_1_cm():
    """The same lap on the thesis's 400 × 600 grid (10 particles, to keep it to ~3 s). At 1 cm
    the 180 beams are 1° apart — 3.5 cm between endpoints at 2 m — so many surface cells are
    never hit and recall is lower; we match with a two-cell (2 cm) tolerance. With the 1 cm
    defaults (σ 3 cm, each particle at its proposal's mean: RBPFOptions) seed 0 gives a mean
    error of 2.0 cm, precision 1.00 and recall 0.95; with the 5 cm grid's (σ 5 cm, a draw)
    it gave 3.4 cm, 0.91 and 0.83, which the bounds below reject."""
    from slamnav.slam import map_quality
    run = run_slam("env2", n_particles=10, resolution=0.01, seed=0, odom_noise=DEFAULT_NOISE)
    s = run.summary()
    q = map_quality(run.slam.probabilities(), run.layout.occupancy_raster(0.01), tolerance=2)
    print(f"\nenv2 at 1 cm: slam mean {s['slam_mean_m']:.3f} m, final {s['slam_final_m']:.3f} m; odometry "
          f"mean {s['odom_mean_m']:.3f} m; precision {q.precision:.3f}, recall {q.recall:.3f} (2-cell tolerance)")
    assert run.slam.probabilities().shape == (600, 400)
    assert s["slam_mean_m"] < 0.03 and s["slam_mean_m"] < 0.25 * s["odom_mean_m"]
    assert q.precision >= 0.95 and q.recall >= 0.9
