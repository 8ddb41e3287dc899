"""The direct drawing the build's pictures use: SVG that parses with its groups, PNGs read back
with Pillow, dashes, ticks and the colour map."""

from __future__ import annotations

import io
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from PIL import Image

from drawing.axes import Axes, LegendEntry, draw_legend, equal_aspect, nice_ticks, tick_label
from drawing.canvas import Canvas, Stroke, dash_runs
from drawing.colours import VIRIDIS_STOPS, viridis

SVG = "{http://www.w3.org/2000/svg}"


def _pixels(png: bytes) -> np.ndarray:
    image = Image.open(io.BytesIO(png))
    assert image.mode == "RGB"
    return np.asarray(image).astype(int)


@pytest.mark.parametrize("seed", range(20))
def test_ticks_are_round_values_inside_the_range(seed):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-1e3, 1e3) * 10.0 ** rng.integers(-4, 3)
    hi = lo + rng.uniform(1e-3, 1e3) * 10.0 ** rng.integers(-3, 3)
    ticks = nice_ticks(lo, hi, 8)
    assert 2 <= len(ticks) <= 9 and all(lo - 1e-9 * (hi - lo) <= t <= hi + 1e-9 * (hi - lo) for t in ticks)
    step = ticks[1] - ticks[0]
    mantissa = step / 10.0 ** math.floor(math.log10(step))
    assert min(abs(mantissa - m) for m in (1.0, 2.0, 2.5, 5.0, 10.0)) < 1e-6
    assert np.allclose(np.diff(ticks), step)
    labels = [tick_label(t, ticks) for t in ticks]
    assert len(set(labels)) == len(labels)  # enough decimals to tell them apart
    assert all(float(label.replace("\u2212", "-")) == pytest.approx(t, abs=step * 1e-6)
               for label, t in zip(labels, ticks, strict=True))


def test_equal_aspect_makes_one_unit_as_long_both_ways():
    box = (10.0, 20.0, 410.0, 220.0)
    xlim, ylim = equal_aspect(box, (0.0, 10.0), (0.0, 100.0))
    assert (box[2] - box[0]) / (xlim[1] - xlim[0]) == pytest.approx((box[3] - box[1]) / (ylim[1] - ylim[0]))
    assert xlim[0] <= 0.0 and xlim[1] >= 10.0 and ylim == (0.0, 100.0)


def test_dashes_follow_the_line_with_the_pattern():
    line = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])  # 20 px long
    runs = dash_runs(line, (3.0, 2.0))
    lengths = [np.hypot(*np.diff(r, axis=0).T).sum() for r in runs]
    assert len(runs) == 4 and lengths == pytest.approx([3.0, 3.0, 3.0, 3.0])
    assert runs[1][0].tolist() == [5.0, 0.0]
    assert [p.tolist() for p in runs[2]] == [[10.0, 0.0], [10.0, 3.0]]  # a dash runs round the corner's far side
    assert all(np.all((r[:, 1] == 0) | (r[:, 0] == 10.0)) for r in runs)  # on the line
    assert dash_runs(np.array([[1.0, 1.0], [1.0, 1.0]]), (3.0, 2.0)) == []


def test_svg_parses_with_one_group_per_name_in_order():
    canvas = Canvas(200, 100)
    canvas.lines([np.array([[0, 0], [50, 50]])], Stroke("#ff0000", 2.0, (4.0, 2.0)), group="a_cut")
    canvas.circles(np.array([[20, 20]]), np.array([5.0]), Stroke("#ff0000"), group="a_cut")
    canvas.polygons([np.array([[0, 0], [10, 0], [10, 10]])], "#ff00ff", 0.45, group="DRC")
    canvas.text(10, 90, "tip <at rest> & \u2212", 10.0, group="DRC_rule")
    root = ET.fromstring(canvas.svg())
    assert root.tag == SVG + "svg" and root.get("width") == "200" and root.get("height") == "100"
    groups = [g.get("id") for g in root.iter(SVG + "g") if g.get("id")]
    assert groups == ["a_cut", "DRC", "DRC_rule"]
    cut = next(g for g in root.iter(SVG + "g") if g.get("id") == "a_cut")
    assert len(list(cut.iter(SVG + "polyline"))) == 1 and len(list(cut.iter(SVG + "circle"))) == 1
    assert cut.findall(SVG + "g")[0].get("stroke-dasharray") == "4,2"
    assert next(root.iter(SVG + "text")).text == "tip <at rest> & \u2212"


def test_png_paints_lines_dots_and_translucent_fills():
    canvas = Canvas(120, 80, background="#ffffff")
    canvas.lines([np.array([[10, 10], [110, 10]])], Stroke("#0000ff", 4.0))
    canvas.dots(np.array([[30.0, 50.0], [32.0, 50.0]]), ["#ff0000", "#00ff00"], 4.0)  # the second on top
    canvas.polygons([np.array([[70, 40], [110, 40], [110, 70], [70, 70]])], "#ff00ff", 0.5)
    png = canvas.png()
    assert png == canvas.png()  # deterministic
    assert b"tEXt" not in png and b"iTXt" not in png  # no metadata chunks
    pixels = _pixels(png)
    assert pixels.shape == (80, 120, 3)
    assert pixels[10, 60].tolist() == [0, 0, 255]
    assert pixels[50, 32].tolist() == [0, 255, 0]  # the later dot covers the earlier one
    assert pixels[50, 27].tolist() == [255, 0, 0]  # whose far side still shows
    assert pixels[55, 90].tolist() == pytest.approx([255, 128, 255], abs=2)  # half magenta over white
    assert pixels[75, 5].tolist() == [255, 255, 255]


def test_text_and_legends_are_drawn_where_asked():
    canvas = Canvas(300, 200)
    axes = Axes(canvas, (60.0, 20.0, 280.0, 160.0), (0.0, 10.0), (-5.0, 5.0))
    axes.frame("x label", "y label", "a title", grid=True)
    draw_legend(canvas, [LegendEntry("line", Stroke("#ff0000", 3.0)), LegendEntry("marker", marker_colour="#00aa00")],
                (180.0, 30.0), 10.0, "legend")
    pixels = _pixels(canvas.png())
    ink = pixels.sum(axis=2) < 600
    assert ink[:20, 100:240].any()  # the title above the box
    assert ink[165:200, 60:280].any()  # tick labels and the x label below it
    assert ink[20:160, :30].any()  # the vertical y label on the left
    red = (pixels[:, :, 0] > 200) & (pixels[:, :, 1] < 60) & (pixels[:, :, 2] < 60)
    assert red[30:80, 180:300].any() and not red[:, :180].any()


def test_viridis_runs_from_dark_violet_to_yellow():
    assert viridis(np.array([0.0, 1.0, -1.0, 2.0])) == [VIRIDIS_STOPS[0], VIRIDIS_STOPS[-1], VIRIDIS_STOPS[0], VIRIDIS_STOPS[-1]]
    assert viridis(np.array([0.5])) == [VIRIDIS_STOPS[8]]


@pytest.mark.parametrize("seed", range(5))
def test_thinning_keeps_every_pixel_columns_extremes_and_the_order(seed):
    from drawing.panels import thinned

    rng = np.random.default_rng(seed)
    n, columns = int(rng.integers(2000, 20000)), int(rng.integers(50, 400))
    x = np.sort(rng.uniform(0.0, 10.0, n))
    y = np.cumsum(rng.standard_normal(n))
    y[rng.integers(0, n, 20)] = np.nan  # gaps break the line; they must survive
    tx, ty = thinned(x, y, columns)
    assert tx.size <= 4 * columns and np.all(np.diff(tx) >= 0)
    assert np.nanmax(ty) == np.nanmax(y) and np.nanmin(ty) == np.nanmin(y)
    assert tx[0] == x[0] and tx[-1] == x[-1]
    # every kept point is a sample of the line
    assert set(zip(tx.tolist(), np.nan_to_num(ty, nan=1e300).tolist(), strict=True)) <= set(
        zip(x.tolist(), np.nan_to_num(y, nan=1e300).tolist(), strict=True))


def test_panels_draw_each_line_in_its_colour_and_the_same_bytes_twice():
    from drawing.panels import Panel, panels_canvas, series

    t = np.linspace(0.0, 10.0, 10001)
    grid = [[Panel([series(t, np.sin(t), "#ff0000", 2.0, label="sine")], "y", title="top")],
            [Panel([series(t, np.full_like(t, 3.0), "#0000ff", 2.0)], "constant", "time (s)")]]
    png = panels_canvas(grid, (600, 400), "a figure").png()
    assert png == panels_canvas(grid, (600, 400), "a figure").png()
    pixels = _pixels(png)
    red = (pixels[:, :, 0] > 200) & (pixels[:, :, 1] < 80) & (pixels[:, :, 2] < 80)
    blue = (pixels[:, :, 2] > 200) & (pixels[:, :, 0] < 80) & (pixels[:, :, 1] < 80)
    assert red[:200].sum() > 500 and red[200:].sum() == 0  # the sine in the top panel only
    assert blue[200:].sum() > 500 and blue[:200].sum() == 0
    rows = np.nonzero(blue.any(axis=1))[0]
    assert rows.max() - rows.min() <= 4  # a constant is a flat line (its range widened, not divided by zero)
