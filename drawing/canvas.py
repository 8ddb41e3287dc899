"""A canvas of primitives in pixel coordinates (x to the right, y down), written as SVG text or
painted to PNG bytes with Pillow. The same items give both, so a picture's SVG and PNG agree.

Items are kept in drawing order, each in an optional named group; consecutive items of one group
become one ``<g id="...">`` in the SVG. Colours are ``#rrggbb``; widths, lengths and font sizes
are pixels of the final picture. Output is deterministic: numbers are written with fixed
decimals, and nothing depends on the time, a hash seed or the machine's fonts (text is set in
DejaVu Sans as matplotlib ships it, see :func:`font`).
"""

from __future__ import annotations

import functools
import importlib.util
import io
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from html import escape
from pathlib import Path
from typing import TYPE_CHECKING, Literal, Protocol

import numpy as np

if TYPE_CHECKING:
    from PIL import Image, ImageDraw, ImageFont

Anchor = Literal["start", "middle", "end"]

SUPERSAMPLE = 2
"""PNGs are painted at this many times their size and reduced with a box filter: the
anti-aliasing Pillow's ImageDraw does not do itself (text is anti-aliased either way)."""
PNG_COMPRESS_LEVEL = 3
"""zlib level of the PNGs: a third faster to write than Pillow's default 6, files 5-8 % larger."""
SVG_FONT = "DejaVu Sans, Verdana, sans-serif"
_PIL_ANCHOR = {"start": "ls", "middle": "ms", "end": "rs"}


FONT_FILE = ("mpl-data", "fonts", "ttf", "DejaVuSans.ttf")
"""DejaVu Sans (free licence, wide Unicode coverage) as matplotlib, a dependency, ships it inside
its package; found without importing matplotlib (~0.1 s)."""


@functools.cache
def font(size_px: float) -> ImageFont.FreeTypeFont:
    """The font every picture is set in, at ``size_px`` pixels: the same file on every machine
    (:data:`FONT_FILE`; Pillow's own font, which lacks dashes and minus signs, if it is missing)."""
    from PIL import ImageFont

    spec = importlib.util.find_spec("matplotlib")
    for folder in (spec.submodule_search_locations or []) if spec else []:
        path = Path(folder).joinpath(*FONT_FILE)
        if path.is_file():
            return ImageFont.truetype(str(path), size_px)
    return ImageFont.load_default(size_px)  # type: ignore[return-value]


def text_width_px(text: str, size_px: float) -> float:
    """Advance width of ``text`` at ``size_px``, px (for laying out legends and labels)."""
    return float(font(size_px).getlength(text))


def _rgb(colour: str, opacity: float = 1.0) -> tuple[int, int, int, int]:
    return int(colour[1:3], 16), int(colour[3:5], 16), int(colour[5:7], 16), round(255 * opacity)


def _num(x: float) -> str:
    text = f"{x:.2f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _points_text(points: np.ndarray) -> str:
    """``x,y x,y ...`` to a hundredth of a pixel (one formatting call for the whole line)."""
    return " ".join(["%.2f,%.2f"] * len(points)) % tuple(np.asarray(points, dtype=float).ravel().tolist())


@dataclass(frozen=True)
class Stroke:
    """How a line is drawn."""

    colour: str
    width_px: float = 1.0
    dash_px: tuple[float, ...] = ()
    """on, off, on, ... lengths along the line, px (empty: solid)"""
    opacity: float = 1.0

    def svg_attributes(self) -> str:
        text = f'stroke="{self.colour}" stroke-width="{_num(self.width_px)}"'
        if self.dash_px:
            text += f' stroke-dasharray="{",".join(_num(d) for d in self.dash_px)}"'
        if self.opacity < 1.0:
            text += f' stroke-opacity="{_num(self.opacity)}"'
        return text

    def pil_width(self, scale: int) -> int:
        return max(1, round(self.width_px * scale))


def dash_runs(points: np.ndarray, pattern: Sequence[float]) -> list[np.ndarray]:
    """The drawn pieces of the polyline ``points`` (N x 2) under the dash ``pattern`` (on, off,
    ... lengths, the pattern restarting at the line's start, as SVG's ``stroke-dasharray``).

    A walk along the segments (a picture's lines are short, a few to a few dozen points: a loop
    beats numpy's per-call cost here)."""
    xy = np.asarray(points, dtype=float).tolist()
    runs: list[list[list[float]]] = []
    phase, left, on = 0, pattern[0], True
    current = [xy[0]] if xy else []
    for (x0, y0), (x1, y1) in itertools.pairwise(xy):
        length = math.hypot(x1 - x0, y1 - y0)
        if length == 0.0:
            continue
        done = 0.0
        while length - done > left:  # a phase ends inside this segment
            done += left
            cut = [x0 + (x1 - x0) * done / length, y0 + (y1 - y0) * done / length]
            if on:
                current.append(cut)
                runs.append(current)
            current = [cut]
            on, phase = not on, (phase + 1) % len(pattern)
            left = pattern[phase]
        left -= length - done
        if on:
            current.append([x1, y1])
    if on and len(current) > 1:
        runs.append(current)
    return [np.array(run) for run in runs]


class _Item(Protocol):
    def svg(self) -> str: ...

    def paint(self, image: Image.Image, draw: ImageDraw.ImageDraw, scale: int) -> None: ...


@dataclass(frozen=True)
class _Lines:
    polylines: tuple[np.ndarray, ...]
    stroke: Stroke

    def svg(self) -> str:
        paths = "".join(f'<polyline points="{_points_text(p)}"/>' for p in self.polylines)
        return f'<g fill="none" {self.stroke.svg_attributes()} stroke-linejoin="round">{paths}</g>'

    def paint(self, image: Image.Image, draw: ImageDraw.ImageDraw, scale: int) -> None:
        fill, width = _rgb(self.stroke.colour, self.stroke.opacity), self.stroke.pil_width(scale)
        for line in self.polylines:
            pieces = dash_runs(line * scale, [d * scale for d in self.stroke.dash_px]) if self.stroke.dash_px else [line * scale]
            for piece in pieces:
                draw.line([tuple(p) for p in piece.tolist()], fill=fill, width=width, joint="curve" if width > 2 else None)


@dataclass(frozen=True)
class _Circles:
    centres: np.ndarray
    radii: np.ndarray
    stroke: Stroke

    def svg(self) -> str:
        circles = "".join(f'<circle cx="{_num(x)}" cy="{_num(y)}" r="{_num(r)}"/>'
                          for (x, y), r in zip(self.centres, self.radii, strict=True))
        return f'<g fill="none" {self.stroke.svg_attributes()}>{circles}</g>'

    def paint(self, image: Image.Image, draw: ImageDraw.ImageDraw, scale: int) -> None:
        fill, width = _rgb(self.stroke.colour, self.stroke.opacity), self.stroke.pil_width(scale)
        for (x, y), r in zip(self.centres * scale, self.radii * scale, strict=True):
            if self.stroke.dash_px:
                angles = np.linspace(0.0, 2.0 * np.pi, max(24, int(r)) + 1)
                ring = np.column_stack([x + r * np.cos(angles), y + r * np.sin(angles)])
                _Lines((ring / scale,), self.stroke).paint(image, draw, scale)
            else:
                draw.ellipse((x - r, y - r, x + r, y + r), outline=fill, width=width)


@dataclass(frozen=True)
class _Polygons:
    rings: tuple[np.ndarray, ...]
    fill: str
    opacity: float
    stroke: Stroke | None

    def svg(self) -> str:
        stroke = self.stroke.svg_attributes() if self.stroke else 'stroke="none"'
        polygons = "".join(f'<polygon points="{_points_text(r)}"/>' for r in self.rings)
        return f'<g fill="{self.fill}" fill-opacity="{_num(self.opacity)}" {stroke}>{polygons}</g>'

    def paint(self, image: Image.Image, draw: ImageDraw.ImageDraw, scale: int) -> None:
        for ring in self.rings:
            xy = [tuple(p) for p in (ring * scale).tolist()]
            draw.polygon(xy, fill=_rgb(self.fill, self.opacity))
        if self.stroke:
            _Lines(tuple(np.vstack([r, r[:1]]) for r in self.rings), self.stroke).paint(image, draw, scale)


@dataclass(frozen=True)
class _Rect:
    box: tuple[float, float, float, float]
    """left, top, right, bottom, px"""
    fill: str | None
    stroke: Stroke | None

    def svg(self) -> str:
        x0, y0, x1, y1 = self.box
        stroke = self.stroke.svg_attributes() if self.stroke else 'stroke="none"'
        return (f'<rect x="{_num(x0)}" y="{_num(y0)}" width="{_num(x1 - x0)}" height="{_num(y1 - y0)}" '
                f'fill="{self.fill or "none"}" {stroke}/>')

    def paint(self, image: Image.Image, draw: ImageDraw.ImageDraw, scale: int) -> None:
        x0, y0, x1, y1 = (v * scale for v in self.box)
        outline = _rgb(self.stroke.colour, self.stroke.opacity) if self.stroke else None
        width = self.stroke.pil_width(scale) if self.stroke else 0
        draw.rectangle((x0, y0, x1, y1), fill=_rgb(self.fill) if self.fill else None, outline=outline, width=width)


@dataclass(frozen=True)
class _Dots:
    xy: np.ndarray
    colours: tuple[str, ...]
    radius_px: float

    def svg(self) -> str:
        return "".join(f'<circle cx="{_num(x)}" cy="{_num(y)}" r="{_num(self.radius_px)}" fill="{c}"/>'
                       for (x, y), c in zip(self.xy, self.colours, strict=True))

    def paint(self, image: Image.Image, draw: ImageDraw.ImageDraw, scale: int) -> None:
        r = self.radius_px * scale
        inks = {c: _rgb(c)[:3] for c in set(self.colours)}  # Pillow parses a colour string per call
        for (x, y), colour in zip((self.xy * scale).tolist(), self.colours, strict=True):
            draw.ellipse((x - r, y - r, x + r, y + r), fill=inks[colour])


@dataclass(frozen=True)
class _Text:
    x: float
    y: float
    text: str
    size_px: float
    colour: str
    anchor: Anchor
    vertical: bool
    """read bottom to top (a y-axis label); then (x, y) is the middle of the text"""

    def svg(self) -> str:
        x, y = _num(self.x), _num(self.y)
        common = f'font-family="{SVG_FONT}" font-size="{_num(self.size_px)}" fill="{self.colour}"'
        if self.vertical:
            return (f'<text x="{x}" y="{y}" {common} text-anchor="middle" dominant-baseline="central" '
                    f'transform="rotate(-90 {x} {y})">{escape(self.text, quote=False)}</text>')
        return f'<text x="{x}" y="{y}" {common} text-anchor="{self.anchor}">{escape(self.text, quote=False)}</text>'

    def paint(self, image: Image.Image, draw: ImageDraw.ImageDraw, scale: int) -> None:
        from PIL import Image, ImageDraw

        face = font(self.size_px * scale)
        fill = _rgb(self.colour)
        if not self.vertical:
            draw.text((self.x * scale, self.y * scale), self.text, fill=fill, font=face, anchor=_PIL_ANCHOR[self.anchor])
            return
        left, top, right, bottom = face.getbbox(self.text, anchor="mm")
        mask = Image.new("L", (int(right - left) + 2, int(bottom - top) + 2), 0)
        ImageDraw.Draw(mask).text((1 - left, 1 - top), self.text, fill=255, font=face, anchor="mm")
        mask = mask.rotate(90, expand=True)
        corner = (round(self.x * scale - mask.width / 2), round(self.y * scale - mask.height / 2))
        image.paste(fill[:3], (*corner, corner[0] + mask.width, corner[1] + mask.height), mask)


@dataclass
class Canvas:
    """A picture ``width_px`` x ``height_px`` on a plain background; add items, then write it."""

    width_px: int
    height_px: int
    background: str = "#ffffff"
    supersample: int = SUPERSAMPLE
    """how many times larger the PNG is painted before it is reduced (1: no anti-aliasing of
    lines and fills, for pictures of axis-aligned lines and thousands of dots)"""
    items: list[tuple[str | None, _Item]] = field(default_factory=list)

    def lines(self, polylines: Sequence[np.ndarray], stroke: Stroke, group: str | None = None) -> None:
        """Open polylines (each N x 2, px); repeat the first point to close one."""
        if len(polylines):
            self.items.append((group, _Lines(tuple(np.asarray(p, dtype=float) for p in polylines), stroke)))

    def circles(self, centres: np.ndarray, radii: np.ndarray, stroke: Stroke, group: str | None = None) -> None:
        if len(centres):
            xy = np.asarray(centres, dtype=float).reshape(-1, 2)
            self.items.append((group, _Circles(xy, np.asarray(radii, dtype=float).ravel(), stroke)))

    def polygons(self, rings: Sequence[np.ndarray], fill: str, opacity: float = 1.0, stroke: Stroke | None = None,
                 group: str | None = None) -> None:
        """Filled polygons (each ring N x 2, px, not closed)."""
        if len(rings):
            self.items.append((group, _Polygons(tuple(np.asarray(r, dtype=float) for r in rings), fill, opacity, stroke)))

    def rect(self, box: tuple[float, float, float, float], fill: str | None = None, stroke: Stroke | None = None,
             group: str | None = None) -> None:
        """A rectangle (left, top, right, bottom, px), filled and/or outlined."""
        self.items.append((group, _Rect(box, fill, stroke)))

    def dots(self, xy: np.ndarray, colours: Sequence[str], radius_px: float, group: str | None = None) -> None:
        """Filled dots at ``xy`` (N x 2, px), one colour each, later ones on top (a scatter plot)."""
        if len(xy):
            self.items.append((group, _Dots(np.asarray(xy, dtype=float), tuple(colours), radius_px)))

    def text(self, x: float, y: float, text: str, size_px: float, colour: str = "#000000", anchor: Anchor = "start",
             vertical: bool = False, group: str | None = None) -> None:
        """``text`` with its baseline at ``y`` and its ``anchor`` at ``x`` (``vertical``: turned to
        read upwards, centred on (x, y))."""
        self.items.append((group, _Text(x, y, text, size_px, colour, anchor, vertical)))

    def svg(self) -> str:
        """The picture as an SVG document; each run of items of one group is a ``<g id=...>``."""
        out = [
            '<?xml version="1.0" encoding="utf-8"?>',
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{self.width_px}" height="{self.height_px}" '
            f'viewBox="0 0 {self.width_px} {self.height_px}">',
            f'<rect width="{self.width_px}" height="{self.height_px}" fill="{self.background}"/>',
        ]
        current: str | None = None
        for group, item in self.items:
            if group != current:
                if current is not None:
                    out.append("</g>")
                if group is not None:
                    out.append(f'<g id="{escape(group, quote=True)}">')
                current = group
            out.append(item.svg())
        if current is not None:
            out.append("</g>")
        out.append("</svg>\n")
        return "\n".join(out)

    def png(self) -> bytes:
        """The picture as PNG bytes (RGB, no metadata chunks)."""
        from PIL import Image, ImageDraw

        scale = self.supersample
        image = Image.new("RGB", (self.width_px * scale, self.height_px * scale), self.background)
        draw = ImageDraw.Draw(image, "RGBA")  # RGBA: translucent fills blend
        for _, item in self.items:
            item.paint(image, draw, scale)
        buffer = io.BytesIO()
        (image.reduce(scale) if scale > 1 else image).save(buffer, "PNG", compress_level=PNG_COMPRESS_LEVEL)
        return buffer.getvalue()
