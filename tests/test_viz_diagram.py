"""The book's system diagrams (slamnav/viz/diagram.py): drawn for the 688-px text column,
nothing cut off at an edge, labels at least 12 px high, and each shows what its caption says."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from slamnav.viz import diagram
from slamnav.viz.plot_draw import text_size

COLUMN_PX = 688


@pytest.mark.parametrize("name", sorted(diagram.SYSTEM_DIAGRAMS))
def test_diagram_fits_the_column_and_nothing_touches_its_edge(name):
    img = diagram.SYSTEM_DIAGRAMS[name]()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.shape[1] <= COLUMN_PX, f"{name}: {img.shape[1]} px wide, shown in a {COLUMN_PX}-px column"
    assert 150 < img.shape[0] < 500
    assert not diagram.touches_edge(img), f"{name}: something drawn reaches the image's edge"
    ink = (img.min(axis=2) < 200).mean()
    assert 0.03 < ink < 0.5, f"{name}: {ink:.1%} of the pixels drawn"


def test_label_sizes_are_legible():
    assert text_size("Hg", diagram.SMALL)[1] >= 12 and text_size("Hg", diagram.LABEL)[1] >= 12


def test_touches_edge_sees_a_cut_label():
    img = np.full((100, 200, 3), 255, np.uint8)
    assert not diagram.touches_edge(img)
    cv2.putText(img, "cut off", (150, 50), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    assert diagram.touches_edge(img)


def _boxes(img, edge_bgr):
    """Bounding boxes of the outlines drawn in ``edge_bgr`` (the diagram's box kinds)."""
    mask = np.all(np.abs(img.astype(int) - np.array(edge_bgr)) < 20, axis=2).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((9, 9), np.uint8))     # arrows cross outlines
    n, _, stats, _ = cv2.connectedComponentsWithStats(mask)
    return [tuple(stats[i, :4]) for i in range(1, n) if 60 < stats[i, 2] < 300 and 40 < stats[i, 3] < 120]


def test_actor_critic_has_five_stages_each_and_the_action_joins_the_critics_second_layer():
    img = diagram.actor_critic_architecture()
    actor = _boxes(img, diagram.EDGES["agent"])               # 3 hidden layers + the action
    critic = _boxes(img, diagram.EDGES["reward"])             # 3 hidden layers + Q
    state = _boxes(img, diagram.EDGES["env"])                 # the state, once per network
    assert (len(actor), len(critic), len(state)) == (4, 4, 2)
    second = sorted(critic)[1]                                # the critic's second layer, by x
    x0, y0, w, _ = second
    colour = np.array(diagram.JOIN)
    above = img[y0 - 12:y0 - 2, x0:x0 + w].astype(int)        # the action's arrow comes in from above
    assert np.any(np.all(np.abs(above - colour) < 40, axis=2))
    first = sorted(critic)[0]
    above_first = img[first[1] - 12:first[1] - 2, first[0]:first[0] + first[2]].astype(int)
    assert not np.any(np.all(np.abs(above_first - colour) < 40, axis=2))


def test_pipeline_and_loop_have_their_boxes():
    assert len(_boxes(diagram.slam_training_pipeline(), diagram.EDGES["reward"])) == 2   # map term, reward
    assert len(_boxes(diagram.slam_training_pipeline(), diagram.EDGES["slam"])) == 1     # the RBPF
    loop = diagram.agent_environment_loop()
    assert len(_boxes(loop, diagram.EDGES["agent"])) == 1 and len(_boxes(loop, diagram.EDGES["env"])) == 1
    s2r = diagram.sim_to_real_iteration()
    assert len(_boxes(s2r, diagram.EDGES["env"])) + len(_boxes(s2r, diagram.EDGES["agent"])) \
        + len(_boxes(s2r, diagram.EDGES["reward"])) == 5
