"""Figures on the arena: reward manifolds (Figs. 6.3–6.5), evaluation targets reached or failed
(7.10, 7.12), trajectories of two approaches to the same targets (7.11), the waypoint tour
(7.13) and simulated vs "real" trajectories (7.16, 7.18).

Arena panels put the top-down scene of :func:`slamnav.viz.scene.draw_scene` into an axes as
an image whose extent is the scene's world rectangle (:func:`scene_axes`), so the axes' ticks
are metres and ``ax.to_px(x, y)`` finds the pixel of any world point; targets, trajectories
and markers are then ordinary scatter and line series on top.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from slamnav.rewards import ExpDistanceReward, MapTerm, RewardInput, RewardMap
from slamnav.viz import figures_data as D
from slamnav.viz.figures_training import label_colors
from slamnav.viz.plot import Figure, to_bgr
from slamnav.viz.scene import SceneTransform, draw_scene

THESIS_TARGET = (-1.6, 0.65)        # the example target of Figs. 6.3-6.5, env1/env2 frame
REACHED = to_bgr("#009E73")         # Okabe-Ito bluish green (the thesis draws reached in green)
FAILED = to_bgr("#D55E00")          # vermillion (failed in red)
TARGET = (0, 0, 0)                  # the thesis's black target circle
OUTLINE = (60, 60, 60)


def _layout(layout):
    from slamnav.sim import load_layout
    return load_layout(layout)


def scene_axes(ax, layout, px_per_m: float = 60.0, **scene):
    """Draw ``layout`` top-down (``draw_scene(layout, **scene)``) into ``ax`` as an image
    filling its world rectangle, with equal aspect and metre ticks; returns the layout and
    that rectangle ``(x0, x1, y0, y1)``."""
    lay = _layout(layout)
    img = draw_scene(lay, px_per_m=px_per_m, **scene)
    tf = SceneTransform(lay.bounds, px_per_m)
    xmin, _, _, ymax = lay.bounds
    m = tf.margin / px_per_m
    extent = (xmin - m, xmin - m + tf.width / px_per_m, ymax + m - tf.height / px_per_m, ymax + m)
    ax.image(img, extent=extent, origin="upper")
    ax.set_aspect("equal").grid(False).set_xlim(extent[0], extent[1]).set_ylim(extent[2], extent[3])
    ax.set_xlabel("x [m]").set_ylabel("y [m]")
    return lay, extent


def place_legend(ax, points, extent) -> None:
    """Put the legend in the corner of ``extent = (x0, x1, y0, y1)`` that holds the fewest of
    ``points`` (n, 2) within its outer 45 % × 30 % (the scene image under the series makes
    every corner look equally busy to the automatic 'best')."""
    x0, x1, y0, y1 = extent
    p = np.asarray(points, float).reshape(-1, 2)
    wx, wy = 0.45 * (x1 - x0), 0.30 * (y1 - y0)
    corners = {"upper right": (x1 - wx, x1, y1 - wy, y1), "upper left": (x0, x0 + wx, y1 - wy, y1),
               "lower right": (x1 - wx, x1, y0, y0 + wy), "lower left": (x0, x0 + wx, y0, y0 + wy)}
    count = {loc: int(((p[:, 0] >= a) & (p[:, 0] <= b) & (p[:, 1] >= c) & (p[:, 1] <= d)).sum())
             for loc, (a, b, c, d) in corners.items()}
    ax.legend(min(count, key=count.get))


def _panel_size(n: int, layout) -> tuple[int, int]:
    w, h = _layout(layout).size
    per = int(np.clip(420 * w / h + 40, 360, 520))
    return max(per * n, 320), 560


# --- reward manifolds, Figs. 6.3-6.5 --------------------------------------------------------


def probabilities_from_layout(layout, resolution: float = 0.05, certainty: float = 0.9) -> np.ndarray:
    """A probability grid from the layout's ground truth (row 0 at ymin): ``certainty`` where
    a cell is occupied (:meth:`Layout.occupancy_raster`), ``1 − certainty`` elsewhere."""
    if not 0.5 <= certainty < 1:
        raise ValueError(f"certainty: must be in [0.5, 1), got {certainty}")
    occ = _layout(layout).occupancy_raster(resolution)
    return np.where(occ, certainty, 1.0 - certainty)


def revealed_probabilities(layout, resolution: float = 0.05, stages: int = 4, origin=None) -> list[np.ndarray]:
    """Maps of growing certainty, for the evolution of Fig. 6.4: stage k = 1..n (f = k / n)
    knows the cells within f·R of ``origin`` (default: the start pose; R = the farthest cell)
    with certainty c_f = 0.7 + 0.2 f (p = c_f if occupied, 1 − c_f if free) and nothing of
    the rest (p = 0.5), as if the robot had mapped outwards and grown surer as it went."""
    if stages < 1:
        raise ValueError(f"stages: must be >= 1, got {stages}")
    lay = _layout(layout)
    ox, oy = (lay.start_poses[0][:2] if origin is None else origin)
    xs, ys = lay.cell_centers(resolution)
    dist = np.hypot(*np.meshgrid(xs - ox, ys - oy))
    occ = lay.occupancy_raster(resolution)
    out = []
    for k in range(1, stages + 1):
        f = k / stages
        c = 0.7 + 0.2 * f
        out.append(np.where(dist <= f * dist.max() + 1e-9, np.where(occ, c, 1 - c), 0.5))
    return out


def reward_manifold(layout, target=THESIS_TARGET, reward=None, map_term: MapTerm | None = None,
                    probabilities=None, resolution: float = 0.05, step: float = 0.05,
                    mask_obstacles: bool = True):
    """The dense reward at every robot position of a grid (spacing ``step``, row 0 at ymin)::

        R(x, y) = reward(d)                                     (eq. 5.6: 1 − e^{γ d})
                  + map_term((x, y, 0), RewardMap(probabilities)) (eq. 5.11, if given)

    with d the distance to ``target``; the non-terminal value everywhere (the sparse ±50 would
    swamp the scale). The map term's field of view is centred on the heading, so a manifold
    over positions needs one heading: give ``map_term`` a 360° ``fov`` (as the figures do) and
    the term is the same for every heading. Positions inside obstacles are NaN with
    ``mask_obstacles``. Returns ``(values, extent)``, extent = the layout's (x0, x1, y0, y1).
    """
    lay = _layout(layout)
    reward = ExpDistanceReward() if reward is None else reward
    rmap = None
    if map_term is not None:
        if probabilities is None:
            raise ValueError("probabilities: a map term needs a probability grid")
        rmap = RewardMap(lay.bounds, resolution)
        rmap.refresh(probabilities)
    xs, ys = lay.cell_centers(step)
    tx, ty = float(target[0]), float(target[1])
    values = np.empty((len(ys), len(xs)))
    no_action = np.zeros(2)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            pose = np.array([x, y, 0.0])
            d = math.hypot(x - tx, y - ty)
            r = reward(RewardInput(d, d, pose, (tx, ty), no_action, False, False, False))
            if rmap is not None:
                r += map_term(pose, rmap)
            values[i, j] = r
    if mask_obstacles:
        gx, gy = np.meshgrid(xs, ys)
        values[lay.clearance(np.stack([gx, gy], axis=-1)) < 0] = np.nan
    xmin, ymin, xmax, ymax = lay.bounds
    return values, (xmin, xmax, ymin, ymax)


def manifold_map_term(cfg=None) -> MapTerm:
    """The map term of a run's config (weight, lidar range, certainty) with a 360° view."""
    if cfg is None:
        return MapTerm(fov=360.0)
    return MapTerm(cfg.reward.map_weight, 360.0, cfg.env.lidar_max_range, cfg.reward.certainty)


def _outline(ax, lay, target):
    for b in lay.boxes:
        c = np.vstack([b.corners(), b.corners()[:1]])
        ax.line(c[:, 0], c[:, 1], color=OUTLINE, width=1)
    t = np.linspace(0, 2 * math.pi, 49)
    for cyl in lay.cylinders:
        ax.line(cyl.center[0] + cyl.radius * np.cos(t), cyl.center[1] + cyl.radius * np.sin(t),
                color=OUTLINE, width=1)
    ax.scatter([target[0]], [target[1]], color=(255, 255, 255), marker="o", size=11)
    ax.scatter([target[0]], [target[1]], color=TARGET, marker="x", size=9)


def _manifold_panels(lay, target, panels, rows: int, title, size=None):
    """Heatmaps of ``panels`` = [(values, extent, title, scale group), ...] in ``rows`` rows;
    the panels of one scale group share vmin and vmax. ``size`` = (width, height) in pixels
    (default: sized from the layout, wide for many panels)."""
    scales = {}
    for values, _, _, group in panels:
        v = values[np.isfinite(values)]
        lo, hi = scales.get(group, (np.inf, -np.inf))
        scales[group] = (min(lo, float(v.min(initial=np.inf))), max(hi, float(v.max(initial=-np.inf))))
    cols = math.ceil(len(panels) / rows)
    if size is None:
        w, h = _panel_size(cols, lay)
        size = (w + 90 * cols, h * rows)
    fig = Figure(int(size[0]), int(size[1]), rows, cols, title=title)
    for ax, (values, extent, t, group) in zip(fig.axes, panels):
        vmin, vmax = scales[group]
        if not vmin < vmax:
            vmin, vmax = (vmin - 1, vmax + 1) if np.isfinite(vmin) else (0.0, 1.0)
        ax.heatmap(values, extent=extent, colormap="viridis", vmin=vmin, vmax=vmax, colorbar_label=group)
        _outline(ax, lay, target)
        ax.set_aspect("equal").grid(False).set_title(t).set_xlabel("x [m]").set_ylabel("y [m]")
    fig.notes = []
    fig.values = [p[0] for p in panels]
    return fig


def reward_manifold_figure(layout="env1", target=THESIS_TARGET, reward=None, map_term: MapTerm | None = None,
                           probabilities=None, resolution: float = 0.05, step: float = 0.05,
                           title: str | None = None, panels=("plain", "map", "shaped"),
                           size=None, rows: int = 1) -> Figure:
    """The reward manifold without and with the map term (Fig. 6.3 for env1, Fig. 6.5 for
    env2): three panels, ``r_exp`` alone, the map term alone, and ``r_exp + r_map``, over a
    map that is the layout's ground truth at certainty 0.9 unless ``probabilities`` (e.g. a
    SLAM map, row 0 at ymin, ``resolution`` m cells) are given. The first and last panels share
    a colour scale; the map term, an order of magnitude smaller, has its own.
    ``panels`` picks and orders them ("plain", "map", "shaped"), in ``rows`` rows of a figure
    of ``size`` = (width, height) pixels (default: sized from the layout).
    ``fig.values`` holds the arrays of the panels shown."""
    lay = _layout(layout)
    map_term = MapTerm(fov=360.0) if map_term is None else map_term
    p = probabilities_from_layout(lay, resolution) if probabilities is None else np.asarray(probabilities, float)
    plain, extent = reward_manifold(lay, target, reward, None, None, resolution, step)
    shaped, _ = reward_manifold(lay, target, reward, map_term, p, resolution, step)
    known = {"plain": (plain, extent, "r_exp (eq. 5.6)", "reward"),
             "map": (shaped - plain, extent, "map term (eq. 5.11)", "map term"),
             "shaped": (shaped, extent, "r_exp + map term", "reward")}
    bad = [p for p in panels if p not in known]
    if bad or not panels:
        raise ValueError(f"panels: expected some of {tuple(known)}, got {tuple(panels)!r}")
    return _manifold_panels(lay, target, [known[p] for p in panels], rows, title, size)


def reward_evolution_figure(layout="env1", target=THESIS_TARGET, grids=None, reward=None,
                            map_term: MapTerm | None = None, resolution: float = 0.05, step: float = 0.05,
                            title: str | None = None, size=None) -> Figure:
    """The reward manifold with the map term as the map grows, Fig. 6.4: one column per grid of
    ``grids`` (probability maps, e.g. SLAM snapshots; default :func:`revealed_probabilities`),
    titled with the map's certainty (the geometric mean of max(p, 1 − p) over observed cells,
    :class:`slamnav.rewards.RewardMap`); the top row is ``r_exp + r_map``, the bottom row the
    map term alone, each row on one colour scale. ``fig.values`` holds the arrays, row-major.
    ``size`` = (width, height) in pixels (default: sized from the layout)."""
    lay = _layout(layout)
    map_term = MapTerm(fov=360.0) if map_term is None else map_term
    grids = revealed_probabilities(lay, resolution) if grids is None else [np.asarray(g, float) for g in grids]
    if not grids:
        raise ValueError("grids: need at least one probability grid")
    plain, extent = reward_manifold(lay, target, reward, None, None, resolution, step)
    top, bottom = [], []
    for g in grids:
        rm = RewardMap(lay.bounds, resolution)
        rm.refresh(g)
        shaped, _ = reward_manifold(lay, target, reward, map_term, g, resolution, step)
        c = rm.certainty(map_term.certainty)
        top.append((shaped, extent, f"map certainty {c:.2f}", "reward"))
        bottom.append((shaped - plain, extent, f"map term, certainty {c:.2f}", "map term"))
    return _manifold_panels(lay, target, top + bottom, 2, title, size)


def surface_figure(surface, layout, size=(680, 600), title: str | None = None,
                   label: str = "reward") -> Figure:
    """A reward surface (:class:`slamnav.viz.meshcat_surface.RewardSurface`, row 0 at ymin)
    seen from above: a heatmap in metres with a colour bar, the layout's obstacles outlined and
    the target marked; the flat companion of the 3-D mesh."""
    lay = _layout(layout)
    xs, ys = np.asarray(surface.xs), np.asarray(surface.ys)
    hx = (xs[1] - xs[0]) / 2 if len(xs) > 1 else 0.05
    hy = (ys[1] - ys[0]) / 2 if len(ys) > 1 else 0.05
    fig = Figure(int(size[0]), int(size[1]), title=title)
    ax = fig.ax
    ax.heatmap(surface.values, extent=(xs[0] - hx, xs[-1] + hx, ys[0] - hy, ys[-1] + hy),
               colormap="viridis", colorbar_label=label)
    _outline(ax, lay, surface.target)
    ax.set_aspect("equal").grid(False).set_xlabel("x [m]").set_ylabel("y [m]")
    fig.values = surface.values
    fig.notes = []
    return fig


# --- evaluation targets and trajectories, Figs. 7.10-7.12 ------------------------------------


def evaluation_targets_figure(runs: Mapping, layout: str | None = None, title: str | None = None) -> Figure:
    """The evaluation targets on the map, reached in green and failed (crashed or timed out) in
    red, one panel per run (Figs. 7.10, 7.12). ``runs`` maps a label to one run directory;
    ``layout`` picks the transfer evaluation ``evaluation_LAYOUT.json`` (default: the run's own)."""
    evs = {}
    for label, d in runs.items():
        evs[label] = D.read_evaluation(d, layout)
    lay0 = next(iter(evs.values()))["layout"]
    w, h = _panel_size(len(evs), lay0)
    fig = Figure(w, h, 1, len(evs), title=title)
    for ax, (label, ev) in zip(fig.axes, evs.items()):
        _, extent = scene_axes(ax, ev["layout"])
        ok = ev["outcomes"] == "reached"
        t = ev["targets"]
        ax.scatter(t[ok, 0], t[ok, 1], color=REACHED, size=9, label=f"reached ({int(ok.sum())})")
        ax.scatter(t[~ok, 0], t[~ok, 1], color=FAILED, size=9, label=f"failed ({int((~ok).sum())})")
        ax.set_title(f"{label}: {ok.mean() if len(ok) else 0:.0%} of {len(ok)}")
        place_legend(ax, t, extent)
    fig.notes = []
    return fig


def _pick_targets(sets: list[list[dict]], n: int) -> list[int]:
    """Indices of n targets, first those that every approach reached."""
    count = min(len(s) for s in sets)
    all_reached = [k for k in range(count) if all(s[k]["outcome"] == "reached" for s in sets)]
    rest = [k for k in range(count) if k not in all_reached]
    return (all_reached + rest)[:n]


def trajectories_figure(runs: Mapping, layout: str | None = None, n_targets: int = 4,
                        colors: Mapping | None = None, title: str | None = None) -> Figure:
    """Trajectories of several approaches to the same evaluation targets, Fig. 7.11: one panel
    per target (first those every approach reached), each approach's path in its colour with
    its length in the legend, the target in black. ``runs`` maps a label to one run directory."""
    if n_targets < 1:
        raise ValueError(f"n_targets: must be >= 1, got {n_targets}")
    sets = {label: D.read_evaluation_trajectories(d, layout) for label, d in runs.items()}
    lay_name = D.read_evaluation(next(iter(runs.values())), layout)["layout"]
    first = next(iter(sets.values()))
    for label, s in sets.items():
        m = min(len(s), len(first))
        if m and not np.allclose([e["target"] for e in s[:m]], [e["target"] for e in first[:m]]):
            raise D.FigureDataError(f"{label}: evaluated on other targets than {next(iter(sets))}; "
                                    "trajectories are compared on the same targets only")
    picks = _pick_targets(list(sets.values()), n_targets)
    if not picks:
        raise D.MissingData("the evaluation trajectories are empty")
    cols = label_colors(sets, colors)
    w, h = _panel_size(len(picks), lay_name)
    fig = Figure(w, h, 1, len(picks), title=title)
    for ax, k in zip(fig.axes, picks):
        _, extent = scene_axes(ax, lay_name)
        for label, s in sets.items():
            tr = np.asarray(s[k]["trajectory"], float)
            length = float(np.linalg.norm(np.diff(tr, axis=0), axis=1).sum())
            ax.line(tr[:, 0], tr[:, 1], color=cols[label], label=f"{label} {length:.2f} m ({s[k]['outcome']})")
        tx, ty = np.asarray(first[k]["target"], float)
        ax.scatter([tx], [ty], color=TARGET, size=12)
        place_legend(ax, np.vstack([np.asarray(s[k]["trajectory"], float) for s in sets.values()]
                                   + [[tx, ty]]), extent)
        ax.set_title(f"target {k + 1} ({tx:.2f}, {ty:.2f})")
    fig.notes = []
    return fig


def tour_figure(runs: Mapping, colors: Mapping | None = None, title: str | None = None) -> Figure:
    """The waypoint tour, Fig. 7.13: per run the tour layout with its numbered waypoints, the
    path driven, and, where the tour failed, a black cross where the robot stopped."""
    tours = {label: D.read_tour(d) for label, d in runs.items()}
    lay0 = next(iter(tours.values()))["layout"]
    cols = label_colors(tours, colors)
    w, h = _panel_size(len(tours), lay0)
    fig = Figure(w, h + 40, 1, len(tours), title=title)
    for ax, (label, tour) in zip(fig.axes, tours.items()):
        lay = _layout(tour["layout"])
        _, extent = scene_axes(ax, lay, waypoints=lay.waypoints or None)
        tr = tour["trajectory"]
        ax.line(tr[:, 0], tr[:, 1], color=cols[label], label=f"driven {tour.get('distance', math.nan):.2f} m")
        if tour.get("completed"):
            ax.set_title(f"{label}: completed, {tour.get('distance', math.nan):.2f} m")
        else:
            ax.scatter(tr[-1:, 0], tr[-1:, 1], color=TARGET, marker="x", size=14,
                       label=f"stopped ({tour.get('failure', 'failed')})")
            ax.set_title(f"{label}: failed at waypoint {tour.get('failed_at', '?')}")
        place_legend(ax, np.vstack([tr, np.asarray(lay.waypoints, float).reshape(-1, 2)]), extent)
    fig.notes = []
    return fig


def sim_vs_real_figure(run_dir, iteration="first", n_targets: int = 4, title: str | None = None) -> Figure:
    """Simulated vs "real" trajectories to the same targets, Figs. 7.16 (``iteration="first"``:
    the policy before any difference model, in both simulators) and 7.18 (``"last"``: the real
    robot after the last iteration against the path learned in simulation), from the files of
    :func:`figures_data.read_sim2real_trajectories`; one panel per target (the first
    ``n_targets``), the arena under the paths when its layout is known, the target in black."""
    d = D.read_sim2real_trajectories(run_dir, iteration)
    n = min(n_targets, len(d["targets"]))
    if n == 0:
        raise D.MissingData(f"the sim-to-real files have no trajectories for iteration {iteration!r}")
    lay = d["layout"]
    if lay is not None:
        try:
            lay = _layout(lay)
        except ValueError:
            lay = None                                 # an arena we cannot load: plain axes
    fig = Figure(*(_panel_size(n, lay) if lay else (300 * n, 420)), 1, n, title=title)
    for k, ax in enumerate(fig.axes):
        if lay:
            _, extent = scene_axes(ax, lay)
        else:
            ax.set_aspect("equal").set_xlabel("x [m]").set_ylabel("y [m]")
        sim, real = d["sim"][k], d["real"][k]
        ax.line(sim[:, 0], sim[:, 1], label=d["sim_label"])
        ax.line(real[:, 0], real[:, 1], label="real")
        ax.scatter(d["targets"][k, :1], d["targets"][k, 1:], color=TARGET, size=12)
        ax.set_title(f"target {k + 1}" + ("" if d["iteration"] is None else f", iteration {d['iteration']}"))
        if lay:
            place_legend(ax, np.vstack([sim, real, d["targets"][k:k + 1]]), extent)
    fig.notes = []
    return fig


__all__ = ["THESIS_TARGET", "REACHED", "FAILED", "scene_axes", "place_legend", "probabilities_from_layout",
           "revealed_probabilities", "reward_manifold", "manifold_map_term", "reward_manifold_figure",
           "reward_evolution_figure", "surface_figure", "evaluation_targets_figure", "trajectories_figure", "tour_figure",
           "sim_vs_real_figure"]
