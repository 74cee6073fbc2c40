"""The RBPF (eq. 4.2, 4.7, 4.9, B.6): n_eff and selective resampling on hand-computed weights,
our resamplers against filterpy's, option validation, update thresholds, relocalize, and a
long run with finite weights and seed-for-seed reproducibility.

Runs here use 5 cm cells and 8–12 particles instead of the thesis's 1 cm and 30: the point
is the filter's bookkeeping, not its accuracy (tests/test_slam_drive.py checks that)."""

import math
import subprocess
import sys

import numpy as np
import pytest

from slamnav.sim.env import NavEnv
from slamnav.demos import PathFollower, default_waypoints, plan_route
from slamnav.slam import RBPF
from slamnav.slam.motion import apply_motion, odometry_increment, wrap
from slamnav.slam.resampling import (RESAMPLERS, effective_sample_size, multinomial_resample, residual_resample,
                                     selective_resample, stratified_resample, systematic_resample)

BOUNDS = (-2.0, -3.0, 2.0, 3.0)


def test_neff_uniform_degenerate_and_hand_computed():
    assert effective_sample_size(np.zeros(30)) == pytest.approx(30)
    assert effective_sample_size(np.array([0.0] + [-np.inf] * 29)) == pytest.approx(1.0)
    w = np.array([0.5, 0.25, 0.25])                       # 1 / (0.25 + 0.0625 + 0.0625) = 8/3
    assert effective_sample_size(np.log(w)) == pytest.approx(8 / 3)
    assert effective_sample_size(np.log(w) - 5000.0) == pytest.approx(8 / 3)   # log space: no underflow


def test_resampling_happens_only_below_half_n():
    rng = np.random.default_rng(0)
    above = np.log([0.4, 0.2, 0.2, 0.2])                  # n_eff = 1 / 0.28 = 3.57 ≥ 2
    idx, neff = selective_resample(above, 0.5, rng)
    assert idx is None and neff == pytest.approx(1 / 0.28)
    below = np.log([0.85, 0.05, 0.05, 0.05])              # n_eff = 1 / 0.73 = 1.37 < 2
    idx, neff = selective_resample(below, 0.5, rng)
    assert idx is not None and neff == pytest.approx(1 / 0.73)
    assert np.bincount(idx, minlength=4)[0] >= 3          # systematic: ⌊4 · 0.85⌋ = 3 copies at least


@pytest.mark.parametrize("name", ["systematic", "stratified", "multinomial"])
def test_resamplers_match_filterpy_given_the_same_uniform_draws(name, monkeypatch):
    """filterpy's resamplers draw from numpy's global RNG; fed the same numbers our
    Generator-driven versions return the same indices."""
    fp = pytest.importorskip("filterpy.monte_carlo.resampling")
    rng = np.random.default_rng(7)
    for trial in range(20):
        w = rng.dirichlet(np.full(12, 0.5))
        ours_rng, theirs_rng = np.random.default_rng(trial), np.random.default_rng(trial)
        monkeypatch.setattr(fp, "random", lambda *size: theirs_rng.random(*size))
        theirs = getattr(fp, f"{name}_resample")(w)
        ours = RESAMPLERS[name](w, ours_rng)
        np.testing.assert_array_equal(ours, theirs)


def test_systematic_and_residual_draw_floor_or_ceil_copies():
    rng = np.random.default_rng(1)
    for _ in range(200):
        w = rng.dirichlet(np.ones(10))
        for fn in (systematic_resample, residual_resample):
            counts = np.bincount(fn(w, rng), minlength=10)
            assert counts.sum() == 10
            assert np.all(counts >= np.floor(10 * w))
        assert np.all(np.bincount(systematic_resample(w, rng), minlength=10) <= np.ceil(10 * w))
    for fn in (stratified_resample, multinomial_resample):
        assert len(fn(np.full(5, 0.2), rng)) == 5


def test_slam_package_imports_neither_filterpy_nor_matplotlib_nor_the_simulator():
    """Dependencies run one way (sim → SLAM → …): no module of slamnav.slam imports
    slamnav.sim, at top level or inside a function (the package ``slamnav`` itself loads the
    simulator to register the environments, so this is checked on the source), and importing
    every module loads neither matplotlib nor filterpy."""
    import ast
    from pathlib import Path

    import slamnav.slam
    for path in Path(slamnav.slam.__file__).parent.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n.startswith("slamnav.sim") and not n.startswith("slamnav.sim2") for n in names), path
    code = ("import sys, pkgutil, importlib, slamnav.slam as s\n"
            "for m in pkgutil.walk_packages(s.__path__, 'slamnav.slam.'): importlib.import_module(m.name)\n"
            "bad = [m for m in ('matplotlib', 'filterpy') if m in sys.modules]\n"
            "sys.exit(repr(bad) if bad else 0)")
    res = subprocess.run([sys.executable, "-c", code], cwd=".", capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


@pytest.mark.parametrize("option,value", [("alphas", (0.1, -0.1, 0, 0)), ("occupied_threshold", 1.5),
                                          ("linear_update", 0.0), ("match_iterations", 0),
                                          ("proposal_points", 4), ("resampler", "magic"),
                                          ("resample_threshold", 2.0), ("l_occ", -1.0), ("match_sigma", float("nan"))])
def test_bad_options_raise_naming_the_field(option, value):
    with pytest.raises(ValueError, match=option):
        RBPF(BOUNDS, 0.05, 4, 0, **{option: value})


def test_unknown_option_and_bad_particle_count():
    with pytest.raises(ValueError, match="RBPFOptions field 'lineer_update' is unknown"):
        RBPF(BOUNDS, 0.05, 4, 0, lineer_update=0.1)
    with pytest.raises(ValueError, match="n_particles"):
        RBPF(BOUNDS, 0.05, 0, 0)
    with pytest.raises(ValueError, match="resolution"):
        RBPF(BOUNDS, 0.0, 4, 0)


def wall_scan(x, angles):
    """Ranges from (x, 0, 0) to a wall at x = 1.5 (a synthetic scan)."""
    with np.errstate(divide="ignore"):
        r = (1.5 - x) / np.cos(angles)
    return np.where((np.abs(angles) < 1.2) & (r < 2.0), r, np.inf)


def test_scans_are_processed_only_after_enough_motion_and_pose_follows_odometry():
    angles = np.linspace(-math.pi / 2, math.pi / 2, 90)
    slam = RBPF(BOUNDS, 0.05, 6, 0, alphas=(0, 0, 0, 0), linear_update=0.1, angular_update=0.2)
    assert slam.update([0.0, 0.0, 0.0], wall_scan(0.0, angles), angles)       # the first scan: mapped
    before = slam.log_odds().copy()
    assert not slam.update([0.04, 0.0, 0.05], wall_scan(0.04, angles), angles)  # 4 cm, 0.05 rad: skipped
    np.testing.assert_array_equal(slam.log_odds(), before)
    assert slam.n_scans == 1 and slam.last.processed is False
    np.testing.assert_allclose(slam.pose, [0.04, 0.0, 0.05], atol=1e-12)        # dead-reckoned
    assert slam.update([0.12, 0.0, 0.0], wall_scan(0.12, angles), angles)       # 12 cm: processed
    assert slam.n_scans == 2 and slam.last.processed
    assert not np.array_equal(slam.log_odds(), before)
    assert abs(slam.pose[0] - 0.12) < 0.03


def drive(n_particles=10, steps=200, seed=0, layout="env2", slam=None, env=None, record=None, **options):
    """Drive the default route, feeding the filter; returns (slam, env, true poses, estimates)."""
    env = env or NavEnv(layout=layout, max_steps=5000)
    _, info = env.reset(seed=seed)
    slam = slam or RBPF(env.layout.bounds, 0.05, n_particles, seed, **options)
    follow = PathFollower(plan_route(env.layout, default_waypoints(env.layout), start=info["pose"]))
    true, est = [], []
    for k in range(steps + 1):
        if k:
            if follow.done:
                break
            _, _, _, _, info = env.step(follow(info["pose"]))
        r, a = env.dense_scan()
        slam.update(info["odom_pose"], r, a)
        if record is not None:
            record(slam)
        true.append(info["pose"])
        est.append(slam.pose)
    return slam, env, np.array(true), np.array(est)


def test_selective_resampling_along_a_drive():
    """Every processed update resamples exactly when n_eff fell below N/2; both cases occur."""
    seen = []

    def record(slam):
        if slam.last.processed:
            seen.append((slam.last.neff, slam.last.resampled, slam.neff))

    slam, *_ = drive(n_particles=12, steps=160, record=record)
    assert any(r for _, r, _ in seen) and any(not r for _, r, _ in seen)
    for neff, resampled, after in seen:
        assert resampled == (neff < 6.0)
        if resampled:
            assert after == pytest.approx(12.0)          # uniform weights right after resampling


def test_long_run_weights_stay_finite_and_same_seed_gives_same_estimate():
    """The whole env2 route (~470 steps, ~100 processed scans) twice with seed 3, once with
    seed 4: the log-weights are finite at every step, the runs with equal seeds agree bit for
    bit (poses and maps), and a different seed gives a different estimate."""
    def check(slam):
        assert np.all(np.isfinite(slam.log_weights))
        assert math.isfinite(slam.neff) and 1.0 <= slam.neff <= slam.n_particles + 1e-9

    a, _, true, est_a = drive(n_particles=8, steps=1000, seed=3, record=check)
    b, _, _, est_b = drive(n_particles=8, steps=1000, seed=3)
    assert len(true) > 400 and a.n_scans > 80 and a.n_resamples > 5
    np.testing.assert_array_equal(est_a, est_b)
    np.testing.assert_array_equal(a.probabilities(), b.probabilities())
    np.testing.assert_array_equal(a.particles, b.particles)
    c, _, _, est_c = drive(n_particles=8, steps=1000, seed=4)
    assert not np.array_equal(est_a[-50:], est_c[-50:])


def test_relocalize_keeps_the_maps_and_localises_from_the_known_pose():
    """Map part of env2, teleport the robot (a new episode from another start), tell the filter
    the start pose: maps untouched, every particle at the pose; the next scans are matched
    against the old maps and the estimate stays within a few centimetres."""
    slam, env, _, _ = drive(n_particles=10, steps=180, seed=0)
    maps_before = slam.maps.store.copy()
    start = np.array([0.0, -2.3, math.pi / 2])
    slam.relocalize(start)
    np.testing.assert_array_equal(slam.maps.store, maps_before)
    np.testing.assert_array_equal(slam.particles, np.tile(start, (10, 1)))
    np.testing.assert_array_equal(slam.pose, start)
    _, _, true, est = drive(slam=slam, env=env, steps=30, seed=5)      # a new episode from the start
    err = np.hypot(*(est[:, :2] - true[:, :2]).T)
    assert err.max() < 0.08, err


def test_certainty_grows_as_the_map_is_observed():
    slam = RBPF(BOUNDS, 0.05, 4, 0)
    assert slam.map_certainty() == 0.5
    assert slam.log_map_posterior() == pytest.approx(80 * 120 * math.log(0.5))
    values = []
    drive(slam=slam, steps=60, record=lambda s: values.append((s.map_certainty(), s.log_map_posterior())))
    cert, logpost = np.array(values).T
    assert 0.5 < cert[-1] <= 1.0 and cert[-1] > cert[0]
    assert logpost[-1] > logpost[0] and logpost[-1] < 0      # more cells known: the product grows
    assert math.exp(logpost[-1]) == 0.0                      # … and still underflows (eq. 5.11 literally)


def test_state_dict_round_trip_resumes_bit_for_bit(tmp_path):
    """Checkpoint mid-run (through the project's weights_only checkpoint format), restore into a
    fresh filter, and both continue identically on the same inputs."""
    import torch

    from slamnav.state import from_saveable, to_saveable

    frames = []
    env = NavEnv(layout="env2", max_steps=5000)
    _, info = env.reset(seed=2)
    follow = PathFollower(plan_route(env.layout, default_waypoints(env.layout), start=info["pose"]))
    for k in range(90):
        _, _, _, _, info = env.step(follow(info["pose"]))
        r, a = env.dense_scan()
        frames.append((info["odom_pose"], r, a))
    a_ = RBPF(BOUNDS, 0.05, 6, 11)
    for f in frames[:50]:
        a_.update(*f)
    path = tmp_path / "slam.pt"
    torch.save(to_saveable(a_.state_dict()), path)
    b_ = RBPF(BOUNDS, 0.05, 6, 999)
    b_.load_state_dict(from_saveable(torch.load(path, weights_only=True)))
    for f in frames[50:]:
        a_.update(*f)
        b_.update(*f)
        np.testing.assert_array_equal(a_.pose, b_.pose)
    np.testing.assert_array_equal(a_.maps.store, b_.maps.store)
    assert a_.n_scans == b_.n_scans and a_.n_scans > 15          # ~24 of the 90 frames processed
    with pytest.raises(ValueError, match="particles"):
        RBPF(BOUNDS, 0.05, 5, 0).load_state_dict(a_.state_dict())


def relocalize_then_turn(odom_pose: bool, turns: int, mapped: bool):
    """Start an episode (the reset teleports the robot and restarts the odometry) with a fresh
    filter or one that has mapped part of env2, relocalize at the reset pose, then turn on the
    spot for ``turns`` steps (ω = 1 rad/s: 0.2 rad a step), updating after each. Returns the
    heading errors after each update."""
    if mapped:
        slam, env, _, _ = drive(n_particles=10, steps=120, seed=0)
    else:
        slam, env = RBPF(BOUNDS, 0.05, 10, 0), NavEnv(layout="env2", max_steps=5000)
    _, info = env.reset(seed=5)
    slam.relocalize(info["pose"], odom_pose=info["odom_pose"] if odom_pose else None)
    errors = []
    for _ in range(turns):
        _, _, _, _, info = env.step(np.array([0.0, 1.0]))
        slam.update(info["odom_pose"], *env.dense_scan())
        errors.append(abs(float(wrap(slam.pose[2] - info["pose"][2]))))
    return np.array(errors)


def test_relocalize_with_the_odometry_pose_keeps_the_motion_before_the_next_update():
    """Relocalize at an episode's reset, step once with a turn, update. Without the
    odometry pose the turn is lost — the heading is off by the first step's turn (0.16 rad) and
    stays off, since the maps are then built in the turned frame; with it the heading follows
    the turn, with a fresh filter and with one whose maps the scans are matched against."""
    lost = relocalize_then_turn(odom_pose=False, turns=6, mapped=False)
    assert lost.min() > 0.1, lost          # the old behaviour: 0.16 rad, the first step's turn, and more
    for mapped in (False, True):
        kept = relocalize_then_turn(odom_pose=True, turns=6, mapped=mapped)     # 1.2 rad in all
        # what is left is the odometry's own noise (α1 = 0.05: σ ≈ 0.045 rad on a 0.2 rad turn)
        assert kept[0] < 0.03 and kept.max() < 0.1 and kept.mean() < lost.mean() / 3, (mapped, kept)


def test_relocalize_before_the_first_update_moves_the_start_by_the_odometry():
    slam = RBPF(BOUNDS, 0.05, 4, 0)
    slam.relocalize([0.5, -1.0, 0.0], odom_pose=[10.0, 10.0, 1.0])
    angles = np.linspace(-1.5, 1.5, 30)
    slam.update([10.0, 10.0, 1.2], np.full(30, np.inf), angles)          # turned 0.2 rad since
    np.testing.assert_allclose(slam.pose, [0.5, -1.0, 0.2], atol=1e-12)
    slam.update([10.0 + 0.1 * math.cos(1.2), 10.0 + 0.1 * math.sin(1.2), 1.2], np.full(30, np.inf), angles)
    np.testing.assert_allclose(slam.pose, [0.5 + 0.1 * math.cos(0.2), -1.0 + 0.1 * math.sin(0.2), 0.2], atol=1e-9)


@pytest.mark.parametrize("pose", [(0, 0), (0, float("nan"), 0), "abc"])
def test_relocalize_rejects_a_bad_pose_or_odometry_pose(pose):
    slam = RBPF(BOUNDS, 0.05, 4, 0)
    with pytest.raises(ValueError, match=r"relocalize: pose"):
        slam.relocalize(pose)
    with pytest.raises(ValueError, match=r"relocalize: odom_pose"):
        slam.relocalize((0, 0, 0), odom_pose=pose)


ANGLES = np.linspace(-1.5, 1.5, 30)


@pytest.mark.parametrize("odom,ranges,angles,message", [
    ((0, 0, 0), np.ones(30), ANGLES[:29], r"same length, got 30 and 29"),
    ((0, 0, 0), np.r_[np.ones(29), -0.5], ANGLES, r"ranges must be >= 0.*-0\.5 at beam 29"),
    ((0, 0, 0), np.r_[np.nan, np.ones(29)], ANGLES, r"ranges must not be NaN.*nan at beam 0"),
    ((0, 0, 0), np.ones(0), ANGLES[:0], r"scan is empty"),
    ((0, 0, 0), np.ones((2, 15)), ANGLES.reshape(2, 15), r"ranges must be a 1-D array.*\(2, 15\)"),
    ((0, 0, 0), np.ones(30), np.r_[ANGLES[:3], np.nan, ANGLES[4:]], r"angles must be finite.*nan at beam 3"),
    ((0, float("nan"), 0), np.ones(30), ANGLES, r"odom_pose must be a finite"),
    ((0, 0), np.ones(30), ANGLES, r"odom_pose must be a finite"),
])
def test_update_checks_its_inputs_on_every_call(odom, ranges, angles, message):
    """The checks run on every call — here on a call that would not process its scan
    (below the motion thresholds) — and leave the filter as it was."""
    slam = RBPF(BOUNDS, 0.05, 4, 0)
    slam.update((0, 0, 0), np.ones(30), ANGLES)
    before = (slam.n_updates, slam.n_scans, slam.particles.copy(), slam.maps.store.copy())
    with pytest.raises(ValueError, match=r"RBPF\.update: .*" + message):
        slam.update(odom, ranges, angles)
    assert (slam.n_updates, slam.n_scans) == before[:2]
    np.testing.assert_array_equal(slam.particles, before[2])
    np.testing.assert_array_equal(slam.maps.store, before[3])
    slam.update((0.01, 0, 0), np.r_[np.ones(29), np.inf], ANGLES)         # inf (no return) is fine


def test_the_update_after_relocalize_processes_its_scan_from_the_pose():
    """As at every episode's reset in the training loop: relocalize, then update at once with
    the same odometry — the scan is matched from the known pose and integrated although the
    robot did not move; the following update is below the thresholds again."""
    slam, env, _, _ = drive(n_particles=6, steps=60, seed=0)
    _, info = env.reset(seed=3)
    slam.relocalize(info["pose"], odom_pose=info["odom_pose"])
    scans = slam.n_scans
    assert slam.update(info["odom_pose"], *env.dense_scan()) and slam.n_scans == scans + 1
    assert np.hypot(*(slam.pose[:2] - info["pose"][:2])) < 0.02
    assert not slam.update(info["odom_pose"], *env.dense_scan())


@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_without_the_draw_a_particle_takes_the_proposal_mean(engine):
    """proposal_draw=False (the default on fine grids) puts every matched particle at its
    proposal's mean μ and draws nothing for it: with noise-free motion, particles that start
    together stay together, and the generator makes only the motion model's draw. With the
    draw (eq. B.3) the same particles spread by the proposal's Σ."""
    angles = np.linspace(-math.pi / 2, math.pi / 2, 90)
    runs = {}
    for draw in (False, True):
        slam = RBPF(BOUNDS, 0.05, 6, 0, engine=engine, alphas=(0, 0, 0, 0), linear_update=0.1,
                    proposal_draw=draw, resample_threshold=0.0)
        slam.update([0.0, 0.0, 0.0], wall_scan(0.0, angles), angles)
        twin = np.random.default_rng(0)
        assert slam.rng.bit_generator.state == twin.bit_generator.state   # the first scan draws nothing
        assert slam.update([0.12, 0.0, 0.0], wall_scan(0.12, angles), angles) and slam.last.matched == 6
        twin.standard_normal((6, 3))                                       # the motion model's draw
        assert (slam.rng.bit_generator.state == twin.bit_generator.state) == (not draw)
        runs[draw] = slam.particles.copy()
    assert np.all(runs[False] == runs[False][0]) and abs(runs[False][0, 0] - 0.12) < 0.01
    assert np.ptp(runs[True][:, 0]) > 1e-4


def test_update_lazy_reads_the_scan_only_when_it_processes_it_and_equals_update():
    env = NavEnv(layout="env2", max_steps=5000)
    _, info = env.reset(seed=0)
    eager, lazy = RBPF(env.layout.bounds, 0.05, 8, 3), RBPF(env.layout.bounds, 0.05, 8, 3)
    follow = PathFollower(plan_route(env.layout, default_waypoints(env.layout), start=info["pose"]))
    reads = []

    def read_scan():
        reads.append(1)
        return env.dense_scan()

    for k in range(120):
        if k:
            _, _, _, _, info = env.step(follow(info["pose"]))
        processed = eager.update(info["odom_pose"], *env.dense_scan())
        assert lazy.update_lazy(info["odom_pose"], read_scan) == processed
        np.testing.assert_array_equal(lazy.particles, eager.particles)
        np.testing.assert_array_equal(lazy.log_weights, eager.log_weights)
        np.testing.assert_array_equal(lazy.pose, eager.pose)
        # the pose is apply_motion of the best particle by the odometry since the last scan, exactly
        moved = apply_motion(eager.particles[eager.best], *odometry_increment(eager._odom_ref, info["odom_pose"]))
        np.testing.assert_array_equal(eager.pose, moved)
        assert lazy.neff == eager.neff == effective_sample_size(eager.log_weights)
    np.testing.assert_array_equal(lazy.log_odds(), eager.log_odds())
    assert len(reads) == lazy.n_scans == eager.n_scans and 5 < lazy.n_scans < 110
    with pytest.raises(ValueError, match="ranges"):          # the scan read is checked as update checks it
        lazy.relocalize(lazy.pose)
        lazy.update_lazy(info["odom_pose"], lambda: (np.full(180, np.nan), env.dense_scan()[1]))
