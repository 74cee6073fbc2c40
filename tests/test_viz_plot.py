"""Pixel-level tests of the OpenCV figure module (slamnav.viz.plot).

Every check reads decoded pixels or numbers, never PNG bytes, and never the pixels of text
(OpenCV 4 and 5 draw text differently). Positions come from the axes' own transform
(``to_px``, ``plot_rect``, ``colorbar_rect``, ``legend_rect``), so the tests check that
series land where the axes say they are.
"""

import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from slamnav.viz import plot
from slamnav.viz.plot import (
    DEFAULT_STYLE,
    OKABE_ITO,
    Figure,
    Style,
    apply_colormap,
    auto_limits,
    blend,
    colormap_lut,
    hstack,
    nice_ticks,
    palette_color,
    panels,
    save_png,
    show,
    tick_labels,
    vstack,
)

REPO = Path(__file__).resolve().parents[1]
WHITE = (255, 255, 255)


def has_color(img, px, py, color, radius=1, tol=0):
    """Whether a pixel within ``radius`` of (px, py) has ``color`` (each channel within tol)."""
    c, r = int(round(px)), int(round(py))
    patch = img[max(r - radius, 0) : r + radius + 1, max(c - radius, 0) : c + radius + 1].astype(int)
    return bool(np.any(np.all(np.abs(patch - np.asarray(color)) <= tol, axis=-1)))


def count_color(region, color, tol=0):
    return int(np.all(np.abs(region.astype(int) - np.asarray(color)) <= tol, axis=-1).sum())


# --- nice ticks, labels, limits (hand-computed) -----------------------------------------------


@pytest.mark.parametrize(
    "lo, hi, intervals, expected",
    [
        (0, 1, 5, [0, 0.2, 0.4, 0.6, 0.8, 1.0]),  # raw step 0.2 is nice
        (0, 2300, 5, [0, 500, 1000, 1500, 2000]),  # raw 460 rounds up to 500
        (0, 0.9, 4, [0, 0.25, 0.5, 0.75]),  # raw 0.225 -> 0.25
        (3, 97, 5, [20, 40, 60, 80]),  # raw 18.8 -> 20; ticks only inside the limits
        (-1, 1, 4, [-1, -0.5, 0, 0.5, 1]),  # raw 0.5
        (-0.05, 1.05, 5, [0, 0.25, 0.5, 0.75, 1.0]),  # raw 0.22 -> 0.25
        (0, 1e6, 5, [0, 2e5, 4e5, 6e5, 8e5, 1e6]),
        (10, 10.001, 5, [10.0, 10.0002, 10.0004, 10.0006, 10.0008, 10.001]),
    ],
)
def test_nice_ticks_hand_computed(lo, hi, intervals, expected):
    np.testing.assert_allclose(nice_ticks(lo, hi, intervals), expected, rtol=0, atol=1e-12)


def test_tick_labels_share_one_format():
    assert tick_labels(nice_ticks(0, 1)) == ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]
    assert tick_labels(nice_ticks(0, 2300)) == ["0", "500", "1000", "1500", "2000"]
    assert tick_labels([0, 0.25, 0.5, 0.75]) == ["0.00", "0.25", "0.50", "0.75"]
    assert tick_labels([0, 10000, 20000, 30000]) == ["0", "10k", "20k", "30k"]
    assert tick_labels([0, 2e5, 4e5, 6e5, 8e5, 1e6]) == ["0", "0.2M", "0.4M", "0.6M", "0.8M", "1.0M"]
    assert tick_labels([-0.2, 0.0, 0.2]) == ["-0.2", "0.0", "0.2"]  # no "-0.0"


def test_auto_limits_pad_but_stop_at_sticky_values():
    assert auto_limits(0, 10) == pytest.approx((-0.5, 10.5))
    assert auto_limits(0, 10, sticky=(0.0,)) == pytest.approx((0.0, 10.5))  # bars stand on y=0
    assert auto_limits(-1, 4, sticky=(-1, 4)) == pytest.approx((-1, 4))  # heatmap edges
    assert auto_limits(3, 3) == pytest.approx((2.5, 3.5))  # degenerate range


def test_axes_ticks_follow_limits():
    ax = Figure(600, 400).ax
    ax.line([0, 2300], [0, 1])
    ax.set_xlim(0, 2300).set_ylim(0, 1)
    assert list(ax.get_xticks()) == [0, 500, 1000, 1500, 2000]
    yt = ax.get_yticks()
    assert yt[0] == 0 and yt[-1] == 1.0 and np.all(np.diff(yt) > 0)


# --- lines land where the axes say ----------------------------------------------------------


@pytest.mark.parametrize("scale", [1, 2])
def test_line_lands_where_axes_say(scale):
    fig = Figure(500, 350, scale=scale)
    ax = fig.ax.grid(False)
    color = OKABE_ITO[0]
    ax.line([0, 10], [0, 5], color=color, width=2)
    ax.set_xlim(0, 10).set_ylim(0, 5)
    left, top, right, bottom = ax.plot_rect()
    # the transform maps the limits onto the frame corners and is linear in between
    assert ax.to_px(0, 0) == pytest.approx((left, bottom))
    assert ax.to_px(10, 5) == pytest.approx((right, top))
    assert ax.to_px(5, 2.5) == pytest.approx(((left + right) / 2, (top + bottom) / 2))

    img = fig.to_array()
    assert img.shape == (350 * scale, 500 * scale, 3) and img.dtype == np.uint8
    (px0, py0), (px1, py1) = ax.to_px(0, 0), ax.to_px(10, 5)
    normal = np.array([py1 - py0, -(px1 - px0)]) / np.hypot(px1 - px0, py1 - py0)
    for t in np.linspace(0.05, 0.95, 19):
        px, py = ax.to_px(10 * t, 5 * t)
        assert has_color(img, px, py, color, radius=1), f"line missing at t={t:.2f}"
        for side in (-1, 1):  # 15 px either side of the segment: no series colour
            qx, qy = np.array([px, py]) + side * 15 * scale * normal
            assert not has_color(img, qx, qy, color, radius=2, tol=60)
    # nothing of the line's colour outside the plot frame (series are clipped to it)
    outside = img.copy()
    outside[top : bottom + 1, left : right + 1] = 255
    assert count_color(outside, color, tol=40) == 0


def test_auto_limits_contain_the_data_and_nan_breaks_a_line():
    fig = Figure(500, 350)
    ax = fig.ax.grid(False)
    y = np.array([1.0, 2.0, np.nan, 2.0, 1.0])
    ax.line(np.arange(5), y)
    xlo, xhi = ax.get_xlim()
    ylo, yhi = ax.get_ylim()
    assert xlo < 0 and xhi > 4 and ylo < 1 and yhi > 2  # 5 % margins
    img = fig.to_array()
    c = ax.series[0].color
    assert has_color(img, *ax.to_px(0.5, 1.5), c)
    # the gap: around x = 2 no segment is drawn
    assert not has_color(img, *ax.to_px(2.0, 2.0), c, radius=3, tol=60)


# --- palette ---------------------------------------------------------------------------------


def test_no_two_series_share_a_colour():
    assert len(set(OKABE_ITO)) == 8
    assert len({palette_color(i) for i in range(24)}) == 24  # shaded cycles stay distinct
    fig = Figure(600, 400)
    ax = fig.ax.grid(False)
    ax.legend(None)
    lines = [ax.line([0, 10], [i, i], width=3) for i in range(8)]
    assert [ln.color for ln in lines] == list(OKABE_ITO)
    img = fig.to_array()
    seen = []
    for i, ln in enumerate(lines):
        px, py = ax.to_px(5, i)
        pixel = tuple(int(v) for v in img[int(round(py)), int(round(px))])
        assert pixel == ln.color, f"series {i}: pixel {pixel}, colour {ln.color}"
        seen.append(pixel)
    assert len(set(seen)) == 8
    # an explicit colour is skipped by the automatic cycle
    ax2 = Figure(400, 300).ax
    first = ax2.line([0, 1], [0, 1], color=OKABE_ITO[1])
    second = ax2.line([0, 1], [1, 0])
    third = ax2.scatter([0], [0])
    assert len({first.color, second.color, third.color}) == 3
    assert second.color == OKABE_ITO[0] and third.color == OKABE_ITO[2]


# --- legend ----------------------------------------------------------------------------------


def test_legend_has_a_swatch_per_labelled_series():
    fig = Figure(600, 400)
    ax = fig.ax.grid(False)
    x = np.linspace(0, 10, 50)
    labelled = [ax.line(x, 0.1 * x + i, label=f"arm {i}") for i in range(3)]
    hidden = ax.line(x, 0.1 * x + 3)  # no label: no legend entry
    ax.set_ylim(0, 10)  # data in the lower half, the legend goes above it
    ax.legend("upper right")
    img = fig.to_array()
    x0, y0, x1, y1 = ax.legend_rect()
    left, top, right, bottom = ax.plot_rect()
    assert left < x0 < x1 < right and top < y0 < y1 < bottom
    assert right - x1 < 20 and y0 - top < 20  # upper right corner
    region = img[y0 : y1 + 1, x0 : x1 + 1]
    for ln in labelled:
        assert count_color(region, ln.color) >= 10, f"no swatch for {ln.label}"
    assert count_color(region, hidden.color, tol=30) == 0
    # swatches appear in the order the series were added (top to bottom)
    rows = [np.flatnonzero(np.all(region == ln.color, axis=-1).any(axis=1)).mean() for ln in labelled]
    assert rows == sorted(rows)


def test_best_legend_avoids_the_data():
    fig = Figure(600, 400)
    ax = fig.ax
    x = np.linspace(0, 10, 50)
    ax.line(x, 1 + 0.1 * x, label="low")
    ax.scatter(x[::5], 2 + 0 * x[::5], label="points")
    ax.set_ylim(0, 10)
    x0, y0, x1, y1 = ax.legend_rect()
    _, top, _, bottom = ax.plot_rect()
    assert y1 < (top + bottom) / 2  # the data fill the lower part, the legend sits above


# --- bands -----------------------------------------------------------------------------------


def test_band_encloses_its_line():
    fig = Figure(600, 400)
    ax = fig.ax.grid(False)
    ax.legend(None)
    x = np.linspace(0, 6, 200)
    mean = np.sin(x)
    line = ax.line(x, mean, width=2)
    band = ax.band(x, mean - 0.4, mean + 0.4, alpha=0.3)
    assert band.color == line.color  # a band takes its line's colour
    img = fig.to_array()
    fill = blend(line.color, WHITE, 0.3)
    for xv in np.linspace(0.5, 5.5, 8):
        m = np.sin(xv)
        px, py_line = ax.to_px(xv, m)
        _, py_hi = ax.to_px(xv, m + 0.4)  # smaller row index: above the line
        _, py_lo = ax.to_px(xv, m - 0.4)
        c = int(round(px))
        column = img[:, c].astype(int)
        assert has_color(img, px, py_line, line.color)
        for r in list(range(int(py_hi) + 3, int(py_line) - 5)) + list(range(int(py_line) + 6, int(py_lo) - 2)):
            assert np.all(np.abs(column[r] - fill) <= 2), f"x={xv:.2f} row {r}: {column[r]} not band {fill}"
        assert np.all(column[int(py_hi) - 4] == 255) and np.all(column[int(py_lo) + 5] == 255)


# --- bars ------------------------------------------------------------------------------------


def test_bar_heights_are_proportional_to_values():
    fig = Figure(600, 400)
    ax = fig.ax.grid(False)
    ax.legend(None)
    values = {"DDPG": [1.0, 2.0, 4.0], "DDPG+SLAM": [3.0, 0.5, 2.5]}
    bars = ax.bars(["arm A", "arm B", "arm C"], values)
    assert ax.get_ylim()[0] == 0.0  # bars stand on the axis
    assert list(ax.get_xticks()) == [0, 1, 2]
    img = fig.to_array()
    _, base = ax.to_px(0, 0)
    per_unit = base - ax.to_px(0, 1)[1]
    for bar in bars:
        for xc, v in zip(bar.centers, bar.values):
            px, ptop = ax.to_px(xc, v)
            col = np.all(img[:, int(round(px))] == bar.color, axis=-1)
            rows = np.flatnonzero(col)
            height = rows.max() - rows.min() + 1
            assert abs(rows.min() - ptop) <= 1.0
            assert abs(height - v * per_unit) <= 2.0, (bar.label, v, height, v * per_unit)
    # neighbouring bars do not overlap: the two series' centres differ within each group
    assert np.all(np.diff(np.c_[bars[0].centers, bars[1].centers], axis=1) > 0)


def test_bars_validate_their_inputs():
    ax = Figure(400, 300).ax
    with pytest.raises(ValueError, match="series\\['a'\\]"):
        ax.bars(["g1", "g2"], {"a": [1, 2, 3]})
    with pytest.raises(ValueError, match="errors"):
        ax.bars(["g1"], {"a": [1]}, errors={"b": [1]})


# --- heatmap and colour bar ------------------------------------------------------------------


def test_heatmap_pixel_has_its_value_colour():
    values = np.array([[0.0, 1.0, 2.0, 3.0], [4.0, 5.0, 6.0, 7.0], [8.0, np.nan, 10.0, 11.0]])
    for origin in ("lower", "upper"):
        fig = Figure(600, 400)
        ax = fig.ax
        ax.heatmap(values, extent=(0, 4, 0, 3), vmin=0, vmax=8, origin=origin)
        img = fig.to_array()
        for i in range(3):
            for j in range(4):
                ya, yb = (i, i + 1) if origin == "lower" else (3 - i, 2 - i)
                (pxa, pxb), (pya, pyb) = ax.to_px(np.array([j, j + 1.0]), np.array([ya, yb], float))
                if np.isnan(values[i, j]):
                    want = DEFAULT_STYLE.bad_color
                else:
                    want = tuple(int(v) for v in apply_colormap(values[i, j], 0, 8))
                # the centre of the cell and points 2 px inside each of its edges
                xs = [(pxa + pxb) / 2, min(pxa, pxb) + 2, max(pxa, pxb) - 2]
                ys = [(pya + pyb) / 2, min(pya, pyb) + 2, max(pya, pyb) - 2]
                for px in xs:
                    for py in ys:
                        got = tuple(int(v) for v in img[int(round(py)), int(round(px))])
                        assert got == want, (origin, i, j, px, py, got, want)
        # values above vmax take the top colour of the map
        assert tuple(apply_colormap(11.0, 0, 8)) == tuple(colormap_lut("viridis")[255])
        # the heatmap fills the axes exactly: no margin around it
        assert ax.get_xlim() == (0, 4) and ax.get_ylim() == (0, 3)


@pytest.mark.parametrize("cmap", ["viridis", "magma", "gray", "diverging"])
def test_colour_bar_is_monotonic(cmap):
    fig = Figure(600, 400)
    ax = fig.ax
    rng = np.random.default_rng(0)
    ax.heatmap(rng.normal(size=(20, 30)), colormap=cmap, colorbar_label="reward")
    img = fig.to_array()
    x0, y0, x1, y1 = ax.colorbar_rect()
    left, top, right, bottom = ax.plot_rect()
    assert x0 > right and y0 == top and y1 == bottom  # beside the plot, as tall as it
    column = img[y0 : y1 + 1, (x0 + x1) // 2].astype(int)
    lut = colormap_lut(cmap).astype(int)
    # position of each pixel along the colormap: the nearest lookup-table entry
    pos = np.argmin(((column[:, None, :] - lut[None, :, :]) ** 2).sum(-1), axis=1)
    assert np.all(np.diff(pos) <= 0), "colour bar not monotonic (top = vmax)"
    assert pos[0] >= 250 and pos[-1] <= 5
    if cmap in ("viridis", "magma", "gray"):  # perceptual maps: luminance rises with value
        lum = column @ np.array([0.114, 0.587, 0.299])
        assert np.all(np.diff(lum) <= 1.0) and lum[0] - lum[-1] > 100


def test_diverging_heatmap_is_white_at_zero():
    ax = Figure(500, 300).ax
    ax.heatmap(np.array([[-2.0, 0.0, 1.0]]), colormap="diverging")
    img = ax.figure.to_array()
    px, py = ax.to_px(1.5, 0.5)
    assert np.all(img[int(round(py)), int(round(px))] >= 253)


# --- scatter, image panels, stacking ---------------------------------------------------------


def test_scatter_markers_centred_on_their_points():
    fig = Figure(500, 350)
    ax = fig.ax.grid(False)
    pts = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]])
    for k, marker in enumerate(("o", "s", "^", "D")):
        ax.scatter(pts[:, 0] + 4 * k, pts[:, 1], marker=marker, size=10)
    img = fig.to_array()
    for s in ax.series:
        for x, y in zip(s.xs, s.ys):
            assert has_color(img, *ax.to_px(x, y), s.color, radius=1)


def test_image_panel_shows_the_image_pixels():
    rng = np.random.default_rng(1)
    image = rng.integers(0, 256, size=(12, 18, 3), dtype=np.uint8)
    fig = Figure(400, 300)
    ax = fig.ax
    ax.image(image)
    img = fig.to_array()
    for r in range(12):
        for c in range(18):
            px, py = ax.to_px(c + 0.5, r + 0.5)  # y grows downwards in an image panel
            assert np.array_equal(img[int(round(py)), int(round(px))], image[r, c])
    left, top, right, bottom = ax.plot_rect()
    assert (right - left) / (bottom - top) == pytest.approx(18 / 12, rel=0.02)  # aspect kept


def test_stacking_and_panels_place_pixels():
    red = np.zeros((10, 20, 3), np.uint8)
    red[...] = (0, 0, 255)
    blue = np.zeros((6, 5, 3), np.uint8)
    blue[...] = (255, 0, 0)
    h = hstack([red, blue], gap=2)
    assert h.shape == (10, 27, 3)
    assert np.all(h[:, :20] == (0, 0, 255)) and np.all(h[:, 20:22] == 255)
    assert np.all(h[2:8, 22:] == (255, 0, 0)) and np.all(h[:2, 22:] == 255)  # centred
    v = vstack([red, blue])
    assert v.shape == (16, 20, 3) and np.all(v[10:, 7:12] == (255, 0, 0))
    p = panels([Figure(200, 150), red], titles=["a", "b"], cols=1)
    assert p.shape[1] == 200 and p.shape[0] > 150 + 10 + 8
    assert np.all(p[-10:, 90:110] == (0, 0, 255))  # the second panel sits at the bottom, centred


# --- output ----------------------------------------------------------------------------------


def _figure():
    fig = Figure(400, 300, title="t")
    fig.ax.line([0, 1, 2], [0, 1, 0], label="a")
    fig.ax.set_xlabel("x").set_ylabel("y")
    return fig


def test_save_png_is_atomic_and_decodes_to_the_array(tmp_path, monkeypatch):
    fig = _figure()
    path = tmp_path / "fig.png"
    assert save_png(fig, path) == str(path)
    assert np.array_equal(cv2.imread(str(path), cv2.IMREAD_COLOR), fig.to_array())
    assert os.listdir(tmp_path) == ["fig.png"]  # no temporary file left
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask  # not the temp file's 0600
    # a failure before the rename leaves the old file whole and no temporary behind
    old = path.read_bytes()

    def broken_replace(src, dst):
        raise OSError("disk went away")

    monkeypatch.setattr(plot.os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk went away"):
        Figure(300, 200).save_png(path)
    monkeypatch.undo()
    assert path.read_bytes() == old and os.listdir(tmp_path) == ["fig.png"]
    with pytest.raises(FileNotFoundError, match="does not exist"):
        save_png(fig, tmp_path / "missing" / "fig.png")


def test_show_returns_png_of_the_figure_outside_a_notebook():
    fig = _figure()
    data = show(fig)
    decoded = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    assert np.array_equal(decoded, fig.to_array())
    arr = np.full((5, 7, 3), 9, np.uint8)
    assert np.array_equal(cv2.imdecode(np.frombuffer(show(arr), np.uint8), cv2.IMREAD_COLOR), arr)


def test_show_displays_inline_in_a_notebook(monkeypatch):
    display_mod = pytest.importorskip("IPython.display")
    shown = []
    monkeypatch.setattr(plot, "_in_notebook", lambda: True)
    monkeypatch.setattr(display_mod, "display", lambda obj: shown.append(obj))
    fig = _figure()
    assert show(fig) is None  # nothing returned: a notebook would print the bytes
    assert len(shown) == 1 and isinstance(shown[0], display_mod.Image)
    decoded = cv2.imdecode(np.frombuffer(shown[0].data, np.uint8), cv2.IMREAD_COLOR)
    assert np.array_equal(decoded, fig.to_array())


def test_reference_lines_and_text_land_at_their_values():
    fig = Figure(500, 350)
    ax = fig.ax.grid(False)
    ax.line([0, 10], [0, 10], color=OKABE_ITO[0])
    h = ax.hline(7.5, color=OKABE_ITO[1], style="-", width=2)
    v = ax.vline(2.5, color=OKABE_ITO[2], style="-", width=2)
    dashed = ax.hline(2.0, color=OKABE_ITO[3], style="--", width=2)
    img = fig.to_array()
    for x in (1.0, 4.0, 9.0):
        assert has_color(img, *ax.to_px(x, 7.5), h.color)
    for y in (1.0, 5.0, 9.5):
        assert has_color(img, *ax.to_px(2.5, y), v.color)
    # a dashed line has gaps: along it some pixels are background, others its colour
    _, py = ax.to_px(0, 2.0)
    left, _, right, _ = ax.plot_rect()
    row = img[int(round(py)), left + 3 : right - 3]
    on = np.all(row == dashed.color, axis=-1)
    assert 0.3 < on.mean() < 0.9


def test_bad_configuration_names_the_field():
    with pytest.raises(ValueError, match="width"):
        Figure(width=10)
    with pytest.raises(ValueError, match="scale"):
        Figure(scale=0)
    with pytest.raises(ValueError, match="line_width"):
        Style(line_width=0)
    with pytest.raises(ValueError, match="band_alpha"):
        Style(band_alpha=1.5)
    with pytest.raises(ValueError, match="palette"):
        Style(palette=((0, 0, 0), (0, 0, 0)))
    with pytest.raises(ValueError, match="colormap"):
        Figure().ax.heatmap(np.ones((2, 2)), colormap="nope")
    with pytest.raises(ValueError, match="y: length"):
        Figure().ax.line([0, 1, 2], [0, 1])
    with pytest.raises(ValueError, match="loc"):
        Figure().ax.legend("middle")


def test_import_and_render_do_not_load_matplotlib():
    code = (
        "import sys, numpy as np\n"
        "import slamnav.viz.plot as p\n"
        "assert 'IPython' not in sys.modules, 'IPython imported eagerly'\n"
        "f = p.Figure(300, 200, rows=1, cols=2)\n"
        "f[0].line([0, 1], [0, 1], label='a'); f[0].band([0, 1], [0, 0], [1, 1])\n"
        "f[1].heatmap(np.eye(3)); f[1].bars(['a'], {'b': [1]})\n"
        "p.show(f)\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('matplotlib', 'PIL'))\n"
        "assert not bad, bad\n"
    )
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    res = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
