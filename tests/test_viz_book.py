"""The book's small figure helpers: the grid-world value heatmap and the meshcat iframe."""

import html
import re

import numpy as np
import pytest

from slamnav.rl.mdp import grid_world
from slamnav.viz.book_embed import scene_iframe
from slamnav.viz.gridworld import ARROW_COLOR, value_figure, value_grid
from slamnav.viz.meshcat_html import decode_page
from slamnav.viz.meshcat_scene import Scene

ROOM = ["S.#", "..G"]


def test_value_grid_puts_each_state_on_its_cell_and_nan_on_walls():
    w = grid_world(ROOM)
    v = np.arange(len(w.cells), dtype=float)
    g = value_grid(w, v)
    assert g.shape == (2, 3) and np.isnan(g[0, 2])
    for s, (r, c) in enumerate(w.cells):
        assert g[r, c] == s
    with pytest.raises(ValueError, match="one value per state"):
        value_grid(w, v[:-1])


def test_value_figure_colours_follow_the_values_and_arrows_are_drawn():
    w = grid_world(ROOM)
    v = np.zeros(len(w.cells))
    v[w.state_of[(1, 0)]] = 1.0                      # one bright cell, bottom left
    plain = value_figure(w, v)
    right = np.ones(len(w.cells), int)               # every arrow points right
    arrows = value_figure(w, v, right)
    assert plain.shape == arrows.shape and plain.dtype == np.uint8
    changed = np.any(plain != arrows, axis=2)
    assert changed.sum() > 50                        # the arrows
    assert np.mean(np.all(arrows[changed] == ARROW_COLOR, axis=1)) > 0.3   # white, less the anti-aliased rims
    h, wd, _ = plain.shape
    # viridis: the bright (1.0) cell is yellow (high red+green) in the lower left of the plot,
    # the 0.0 cells purple; compare the mean of the left-bottom and left-top quarters.
    lower, upper = plain[h // 2: int(h * 0.8), wd // 6: wd // 3], plain[int(h * 0.2): h // 2, wd // 6: wd // 3]
    assert lower[..., 1].mean() > upper[..., 1].mean() + 60


def test_scene_iframe_embeds_the_scene_page_with_the_shared_viewer():
    scene = Scene("env1").robot((0.0, -1.0, 0.5)).target((0.5, 1.0))
    tag = scene_iframe(scene, height=300)
    m = re.match(r'<iframe class="slamnav-meshcat" title="[^"]*" srcdoc="([^"]*)"', tag)
    assert m, tag[:200]
    page = html.unescape(m.group(1))
    assert '<script src="../_static/meshcat/main.min.js"></script>' in page
    assert len(decode_page(page)) == len(scene.commands)
    assert "http://" not in page and "https://" not in page
    assert "height: 300px" in tag and "onload=" in tag
    with pytest.raises(ValueError, match="height"):
        scene_iframe(scene, height=5)


def test_smooth_is_a_trailing_mean():
    from slamnav.viz.learning import smooth
    v = np.array([[1.0, 3.0, 5.0, 7.0]])
    assert np.allclose(smooth(v, 2), [[1.0, 2.0, 4.0, 6.0]])
    assert np.allclose(smooth(v, 1), v)
    with pytest.raises(ValueError, match="window"):
        smooth(v, 0)


def test_learning_curve_figure_draws_a_line_and_band_per_method():
    from slamnav.viz.learning import learning_curve_figure
    rng = np.random.default_rng(0)
    fig = learning_curve_figure({"a": rng.normal(size=(3, 50)), "b": rng.normal(1, 1, size=(3, 50))},
                                window=5, reference=1.0)
    kinds = [type(s).__name__ for s in fig.ax.series]
    assert kinds.count("Line") == 2 and kinds.count("Band") == 2 and kinds.count("RefLine") == 1
    assert fig.to_array().shape == fig.shape
    with pytest.raises(ValueError, match="curves"):
        learning_curve_figure({})


def test_paths_image_draws_each_path_in_its_colour():
    from slamnav.sim.layout import load_layout
    from slamnav.viz.paths import REAL_GREEN, SIM_RED, paths_image
    from slamnav.viz.scene import SceneTransform
    lay = load_layout("env1")
    a = np.array([[-1.5, -2.5], [-1.5, 2.5]])        # a vertical line on the left
    b = np.array([[1.6, -2.5], [1.6, 2.5]])          # and one on the right
    img = paths_image(lay, [(a, SIM_RED), (b, REAL_GREEN)], px_per_m=50)
    tf = SceneTransform(lay.bounds, 50)
    (ca, ra), (cb, rb) = tf.ipx(-1.5, 0.0), tf.ipx(1.6, 0.0)
    assert tuple(img[ra, ca]) == SIM_RED and tuple(img[rb, cb]) == REAL_GREEN
    with pytest.raises(ValueError, match="positions"):
        paths_image(lay, [(np.zeros(3), SIM_RED)])


def test_flow_diagram_draws_every_box_and_rejects_unknown_names():
    from slamnav.viz.diagram import SLAMNAV_FLOW, flow_diagram
    img = flow_diagram()
    assert img.ndim == 3 and img.shape[2] == 3
    box_fill = np.all(img == (250, 244, 235), axis=2)
    assert box_fill.mean() > 0.1
    with pytest.raises(ValueError, match="no box named 'nowhere'"):
        flow_diagram({"boxes": SLAMNAV_FLOW["boxes"], "arrows": [("env", "nowhere", "")]})


def test_equation_index_reads_the_docstrings():
    from slamnav.docindex import equation_index, thesis_references, walk_docstrings
    assert thesis_references("eqs. 5.8–5.10 and Algorithm 9; Fig. 7.16; equation (2.9)") == \
        ["Eq. 5.8", "Eq. 5.9", "Eq. 5.10", "Algorithm 9", "Fig. 7.16", "Eq. 2.9"]
    assert thesis_references("Table 5.6 of Probabilistic Robotics") == []
    items = walk_docstrings()
    index = equation_index(items)
    assert "slamnav.rl.tabular.value_iteration" in index["Algorithm 10"]
    assert any(n.startswith("slamnav.rewards") for n in index["Eq. 5.11"])
    assert not any(n.startswith("slamnav.docindex") for names in index.values() for n in names)
    assert list(index)[0].startswith("Eq. 2")             # thesis order
