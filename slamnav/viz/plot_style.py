"""Style of every figure: palette, colormaps, font and sizes.

One style for the whole book, so that figures look alike side by side:

* **Palette.** The eight colours of Okabe & Ito ("Color Universal Design", 2008), chosen to
  stay distinguishable under the common forms of colour blindness. Series that do not name a
  colour take the first palette colour not yet used in their axes, so no two series of one
  axes share a colour. Past eight series the palette repeats in shaded variants (each colour
  mixed towards mid grey), which are still distinct values.
* **Colormaps.** Heatmaps use OpenCV's perceptual colormaps (viridis by default; its
  luminance rises monotonically with the value) plus a ``"gray"`` ramp and a ``"diverging"``
  blue–white–vermillion map for signed quantities such as rewards.
* **Font.** ``cv2.FONT_HERSHEY_SIMPLEX``, anti-aliased, in three sizes (title, label, tick).

All colours are BGR ``(b, g, r)`` tuples of ints in 0..255, OpenCV's order; ``to_bgr`` also
accepts ``"#rrggbb"`` strings. All sizes are in logical pixels and are multiplied by the
figure's ``scale`` (2 gives a "retina" figure with the same layout at twice the resolution).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

FONT = cv2.FONT_HERSHEY_SIMPLEX


def hex_to_bgr(code: str) -> tuple[int, int, int]:
    """``"#rrggbb"`` -> ``(b, g, r)``."""
    s = code.lstrip("#")
    if len(s) != 6:
        raise ValueError(f"color: expected '#rrggbb', got {code!r}")
    r, g, b = (int(s[i : i + 2], 16) for i in (0, 2, 4))
    return (b, g, r)


def to_bgr(color) -> tuple[int, int, int]:
    """Normalise a colour (``"#rrggbb"`` or a BGR triple) to a BGR tuple of ints."""
    if isinstance(color, str):
        return hex_to_bgr(color)
    c = tuple(int(round(float(v))) for v in color)
    if len(c) != 3 or not all(0 <= v <= 255 for v in c):
        raise ValueError(f"color: expected a BGR triple in 0..255, got {color!r}")
    return c  # type: ignore[return-value]


# Okabe–Ito, ordered so that the first few series get the strongest contrasts on white.
OKABE_ITO = tuple(
    hex_to_bgr(h)
    for h in (
        "#0072B2",  # blue
        "#D55E00",  # vermillion
        "#009E73",  # bluish green
        "#E69F00",  # orange
        "#CC79A7",  # reddish purple
        "#56B4E9",  # sky blue
        "#F0E442",  # yellow
        "#000000",  # black
    )
)


def palette_color(i: int, palette=OKABE_ITO) -> tuple[int, int, int]:
    """The ``i``-th series colour: the palette, then shaded variants of it.

    Cycle ``k = i // len(palette)`` mixes the base colour towards mid grey by
    ``t = 1 - 0.6**k`` (0 for the first cycle, 0.4, 0.64, ...)::

        c_i = (1 - t) * palette[i mod n] + t * (128, 128, 128)
    """
    if i < 0:
        raise ValueError(f"i: must be >= 0, got {i}")
    base = np.asarray(palette[i % len(palette)], float)
    t = 1.0 - 0.6 ** (i // len(palette))
    return tuple(int(round(v)) for v in (1 - t) * base + t * 128.0)  # type: ignore[return-value]


def blend(color, background, alpha: float) -> tuple[int, int, int]:
    """The colour a fill of ``color`` at opacity ``alpha`` has over ``background``."""
    c, b = np.asarray(to_bgr(color), float), np.asarray(to_bgr(background), float)
    return tuple(int(round(v)) for v in alpha * c + (1 - alpha) * b)  # type: ignore[return-value]


# --- colormaps -------------------------------------------------------------------------

_CV2_COLORMAPS = {
    "viridis": cv2.COLORMAP_VIRIDIS,
    "magma": cv2.COLORMAP_MAGMA,
    "inferno": cv2.COLORMAP_INFERNO,
    "plasma": cv2.COLORMAP_PLASMA,
    "cividis": cv2.COLORMAP_CIVIDIS,
    "turbo": cv2.COLORMAP_TURBO,
    "jet": cv2.COLORMAP_JET,
    "hot": cv2.COLORMAP_HOT,
    "bone": cv2.COLORMAP_BONE,
}
COLORMAPS = (*_CV2_COLORMAPS, "gray", "gray_r", "diverging")
_LUT_CACHE: dict[str, np.ndarray] = {}


def colormap_lut(name: str) -> np.ndarray:
    """The 256-entry BGR lookup table (shape (256, 3), uint8) of a colormap.

    Entry 0 is the colour of ``vmin`` and entry 255 that of ``vmax``.
    """
    if name in _LUT_CACHE:
        return _LUT_CACHE[name]
    ramp = np.arange(256, dtype=np.uint8)
    if name in _CV2_COLORMAPS:
        lut = cv2.applyColorMap(ramp.reshape(-1, 1), _CV2_COLORMAPS[name]).reshape(256, 3)
    elif name in ("gray", "gray_r"):
        g = ramp if name == "gray" else ramp[::-1]
        lut = np.repeat(g[:, None], 3, axis=1)
    elif name == "diverging":
        # blue (Okabe–Ito) -> white -> vermillion, linear in BGR on each half.
        lo, mid, hi = np.array(OKABE_ITO[0], float), np.full(3, 255.0), np.array(OKABE_ITO[1], float)
        t = np.linspace(0.0, 1.0, 256)[:, None]
        lut = np.where(t < 0.5, lo + (mid - lo) * (t / 0.5), mid + (hi - mid) * ((t - 0.5) / 0.5))
        lut = np.round(lut).astype(np.uint8)
    else:
        raise ValueError(f"colormap: unknown {name!r}; choose one of {COLORMAPS}")
    lut = np.ascontiguousarray(lut, dtype=np.uint8)
    lut.setflags(write=False)
    _LUT_CACHE[name] = lut
    return lut


def colormap_index(values, vmin: float, vmax: float) -> np.ndarray:
    """Lookup-table index of each value: ``round(255 * clip((v - vmin) / (vmax - vmin), 0, 1))``.

    NaN values get index -1 (drawn in the style's ``bad_color``).
    """
    v = np.asarray(values, float)
    span = vmax - vmin if vmax > vmin else 1.0
    t = np.clip((v - vmin) / span, 0.0, 1.0)
    idx = np.round(np.nan_to_num(t, nan=0.0) * 255).astype(np.int64)
    return np.where(np.isnan(v), -1, idx)


def apply_colormap(values, vmin: float, vmax: float, name: str = "viridis",
                   bad_color=(235, 235, 235)) -> np.ndarray:
    """Map values to BGR uint8 colours (shape ``values.shape + (3,)``); NaN -> ``bad_color``."""
    idx = colormap_index(values, vmin, vmax)
    out = np.take(colormap_lut(name), np.clip(idx, 0, 255), axis=0)  # a copy, also for scalars
    out[idx < 0] = to_bgr(bad_color)
    return out


# --- style -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Style:
    """Colours and sizes shared by every figure (sizes in logical pixels; × figure scale).

    Attributes:
        palette: series colours, cycled per axes (Okabe–Ito by default).
        background, text_color, frame_color, grid_color, bad_color: BGR colours.
        title_size, label_size, tick_size: font scales for ``cv2.putText``.
        line_width: default series line width; frame_width, grid_width likewise.
        marker_size: default scatter marker diameter.
        tick_length: length of the tick marks outside the frame.
        pad: gap between text and what it labels.
        data_margin: fraction of the data range added on each side by auto limits.
        tick_spacing_x, tick_spacing_y: wanted pixels between ticks (sets the tick count).
        colorbar_width: width of the colour bar.
        band_alpha: default opacity of shaded bands.
    """

    palette: tuple = OKABE_ITO
    background: tuple = (255, 255, 255)
    text_color: tuple = (34, 34, 34)
    frame_color: tuple = (90, 90, 90)
    grid_color: tuple = (228, 228, 228)
    bad_color: tuple = (235, 235, 235)
    title_size: float = 0.55
    label_size: float = 0.45
    tick_size: float = 0.4
    line_width: int = 2
    frame_width: int = 1
    grid_width: int = 1
    marker_size: int = 7
    tick_length: int = 4
    pad: int = 6
    data_margin: float = 0.05
    tick_spacing_x: int = 80
    tick_spacing_y: int = 40
    colorbar_width: int = 14
    band_alpha: float = 0.25

    def __post_init__(self):
        if len(self.palette) < 2:
            raise ValueError("palette: needs at least 2 colours")
        object.__setattr__(self, "palette", tuple(to_bgr(c) for c in self.palette))
        if len(set(self.palette)) != len(self.palette):
            raise ValueError("palette: colours must be distinct")
        for name in ("background", "text_color", "frame_color", "grid_color", "bad_color"):
            try:
                object.__setattr__(self, name, to_bgr(getattr(self, name)))
            except (ValueError, TypeError) as exc:
                raise ValueError(f"{name}: {exc}") from None
        for name in ("title_size", "label_size", "tick_size"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be > 0, got {getattr(self, name)}")
        for name in ("line_width", "frame_width", "grid_width", "marker_size", "tick_length",
                     "pad", "tick_spacing_x", "tick_spacing_y", "colorbar_width"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{name}: must be an int >= 1, got {v!r}")
        if not 0.0 <= self.data_margin < 0.5:
            raise ValueError(f"data_margin: must be in [0, 0.5), got {self.data_margin}")
        if not 0.0 < self.band_alpha <= 1.0:
            raise ValueError(f"band_alpha: must be in (0, 1], got {self.band_alpha}")

    def series_color(self, i: int) -> tuple[int, int, int]:
        """The ``i``-th automatic series colour (see ``palette_color``)."""
        return palette_color(i, self.palette)


DEFAULT_STYLE = Style()
