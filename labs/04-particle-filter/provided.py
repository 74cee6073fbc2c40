"""Lab 4 helpers (you may use these): the odometry increment, angle wrapping, the cells a scan
touches, and a small filtering scenario for the experiments."""

from __future__ import annotations

import numpy as np

__all__ = ["wrap", "odometry_increment", "scan_cells", "room_scan", "render_classes", "logit", "sigmoid", "corridor_run"]


def wrap(a):
    """An angle (or array of angles) in [-pi, pi): ``(a + pi) % (2 pi) - pi``."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def odometry_increment(odom_prev, odom_cur):
    """The odometry motion as ``(rot1, trans, rot2)`` (Probabilistic Robotics Table 5.6)::

        rot1 = atan2(y' - y, x' - x) - theta,  trans = hypot(x' - x, y' - y),  rot2 = theta' - theta - rot1

    (each rotation wrapped). A translation under 1e-9 m is a turn on the spot (rot1 = 0); a first
    rotation beyond 90 degrees is a backward move (rot1 += pi, trans = -trans). Floats."""
    from slamnav.slam import reference
    r1, t, r2 = reference.odometry_increment(odom_prev, odom_cur)
    return float(r1), float(t), float(r2)


def logit(p):
    """``log(p / (1 - p))``."""
    p = np.asarray(p, dtype=np.float64)
    return np.log(p) - np.log1p(-p)


def sigmoid(l):
    """``1 / (1 + exp(-l))``."""
    return 1.0 / (1.0 + np.exp(-np.asarray(l, dtype=np.float64)))


def scan_cells(pose, ranges, angles, max_range, shape, bounds, resolution):
    """The (row, col) cells one scan from ``pose`` ends in (``hits``, beams with a return
    below max_range) and passes through (``frees``, sampled every half cell up to the return or
    max_range), inside a grid of ``shape`` over ``bounds``; row 0 at ymin. Returns two int
    arrays ``(k, 2)`` (a cell may repeat)."""
    hits, frees = [], []
    for r, a in zip(ranges, angles):
        hit = np.isfinite(r) and r < max_range
        length = r if hit else max_range
        th = pose[2] + a
        for d in np.arange(0.0, length, resolution / 2):
            frees.append((pose[1] + d * np.sin(th), pose[0] + d * np.cos(th)))
        if hit:
            hits.append((pose[1] + r * np.sin(th), pose[0] + r * np.cos(th)))

    def cells(points):
        if not points:
            return np.zeros((0, 2), dtype=np.int64)
        p = np.array(points)
        rc = np.stack([(p[:, 0] - bounds[1]) // resolution, (p[:, 1] - bounds[0]) // resolution], axis=1)
        rc = rc.astype(np.int64)
        ok = (rc[:, 0] >= 0) & (rc[:, 0] < shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < shape[1])
        return rc[ok]
    return cells(hits), cells(frees)


def room_scan(pose, angles, half=(1.5, 1.0), noise=0.0, rng=None):
    """Ranges of beams at ``angles`` (robot frame) from ``pose`` inside a rectangular room
    ``[-hx, hx] x [-hy, hy]`` (walls only), plus optional Gaussian noise."""
    th = pose[2] + np.asarray(angles, dtype=np.float64)
    c, s = np.cos(th), np.sin(th)
    with np.errstate(divide="ignore"):
        tx = np.where(c > 0, (half[0] - pose[0]) / c, np.where(c < 0, (-half[0] - pose[0]) / c, np.inf))
        ty = np.where(s > 0, (half[1] - pose[1]) / s, np.where(s < 0, (-half[1] - pose[1]) / s, np.inf))
    r = np.minimum(tx, ty)
    return r + (rng.normal(0, noise, r.shape) if noise else 0.0)


def render_classes(classes, block=2):
    """Text picture of a class grid (1 occupied, 0 free, -1 unknown), ``block`` x ``block`` cells
    per character (``#`` if any is occupied, else ``.`` if any is free, else ``?``), top row = ymax."""
    c = np.asarray(classes)
    h, w = (c.shape[0] // block) * block, (c.shape[1] // block) * block
    b = c[:h, :w].reshape(h // block, block, w // block, block)
    occ, free = (b == 1).any(axis=(1, 3)), (b == 0).any(axis=(1, 3))
    pic = np.where(occ, "#", np.where(free, ".", "?"))
    return "\n".join("".join(row) for row in pic[::-1])


def corridor_run(student, n_particles=200, steps=40, seed=0, alphas=(0.05, 0.01, 0.05, 0.01), threshold=0.5):
    """Drive straight along +x in 5 cm steps; particles predicted with your
    ``sample_motion_odometry``, weighted by a noisy position fix every 5 steps (sigma 0.1 m),
    resampled with your ``resample_if_needed`` at ``threshold`` (0.5: when n_eff < N / 2; above 1
    every step). Returns per step
    ``(n_eff, resampled, mean position error)``."""
    rng = np.random.default_rng(seed)
    true, odom = np.zeros(3), np.zeros(3)
    particles = np.zeros((n_particles, 3))
    log_w = np.zeros(n_particles)
    out = []
    for k in range(steps):
        new_odom = odom + np.array([0.05, 0.0, 0.0])
        true = true + np.array([0.05 + rng.normal(0, 0.005), rng.normal(0, 0.002), 0.0])
        particles = student.sample_motion_odometry(particles, odom, new_odom, alphas, rng)
        odom = new_odom
        if k % 5 == 4:
            fix = true[:2] + rng.normal(0, 0.1, 2)
            log_w = log_w - np.sum((particles[:, :2] - fix) ** 2, axis=1) / (2 * 0.1 ** 2)
        idx, n_eff = student.resample_if_needed(log_w, threshold, rng)
        if idx is not None:
            particles, log_w = particles[idx], np.zeros(n_particles)
        w = np.exp(log_w - log_w.max())
        est = (w[:, None] * particles[:, :2]).sum(0) / w.sum()
        out.append((n_eff, idx is not None, float(np.hypot(*(est - true[:2])))))
    return out
