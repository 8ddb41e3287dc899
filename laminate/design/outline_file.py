"""An outline read from a drawing: one closed loop on a named layer of a DXF (ezdxf) or an SVG
(svgelements), in millimetres, for outlines drawn in popupCAD, LibreCAD or Inkscape.

Units are the file's own: a DXF's ``$INSUNITS`` (mm, cm, m, inches or feet), an SVG's ``width``
and ``height`` in an absolute unit with its ``viewBox`` (svgelements maps every shape, through
every transform, to CSS pixels, 96 to the inch). A file that does not say (``$INSUNITS`` 0, an
SVG sized in px or without a unit) is read only with ``units`` given in the design; ``units``
that contradict the file are refused. An SVG's y axis points down the page: the outline is put
with the page's bottom-left corner at the origin, y up, as the page is seen (Inkscape's rulers
with the origin at the bottom left, and its DXF export, give the same coordinates).

Every curve is flattened (DXF: ezdxf's chord error ``tolerance_mm``; SVG: points
``tolerance_mm`` apart along it); the pieces on the layer are noded and polygonized (shapely), so
a closed polyline and loose lines and arcs meeting end to end both make the loop.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

import shapely
from pydantic import Field
from shapely.geometry import LineString, Polygon

from laminate.design.errors import LocatedProblems
from laminate.design.stack import Strict
from laminate.design.yamlio import FieldPath

Units = Literal["mm", "cm", "m", "in", "px"]
UNIT_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4, "px": 25.4 / 96.0}
# DXF $INSUNITS codes of the units above (0 is "unitless"); feet (2) too, read but not offered.
DXF_UNITS = {1: "in", 2: "ft", 4: "mm", 5: "cm", 6: "m"}
DXF_UNIT_MM = {"in": 25.4, "ft": 304.8, "mm": 1.0, "cm": 10.0, "m": 1000.0}
SVG_UNITS = ("mm", "cm", "in", "pt", "pc", "q")
INKSCAPE_LABEL = "{http://www.inkscape.org/namespaces/inkscape}label"
# Outline vertices are rounded to this, mm: far below a laser's resolution, above float noise
# of flattening and unit scaling.
ROUND_MM = 1e-6
FILE_LOC: FieldPath = ("file",)  # within the outline


class OutlineFile(Strict):
    """Where the outline is drawn: a DXF or SVG file and the layer holding one closed loop."""

    path: str = Field(description="the .dxf or .svg file, relative to the design file's folder")
    layer: str = Field(description="DXF: the layer's name; SVG: the layer (Inkscape label) or the id of the group")
    units: Units | None = Field(
        default=None, description="only for a file that does not say its units (DXF $INSUNITS 0, an SVG sized in px)"
    )
    tolerance_mm: float = Field(default=0.01, gt=0, le=1, description="curves: chord error (DXF) or point spacing (SVG), mm")


def _problem(message: str, field: str) -> LocatedProblems:
    return LocatedProblems([(message, FILE_LOC + (field,))])


def _dxf_pieces(path: Path, spec: OutlineFile) -> list[LineString]:
    import ezdxf
    from ezdxf import path as dxf_path

    try:
        doc = ezdxf.readfile(path)
    except (OSError, ezdxf.DXFError) as err:
        raise _problem(f"cannot read {spec.path} as DXF: {err}", "path") from None
    code = int(doc.header.get("$INSUNITS", 0))
    said = DXF_UNITS.get(code)
    if said is None and spec.units is None:
        raise _problem(f"{spec.path} does not say its units ($INSUNITS {code}); give units (mm, cm, m or in)", "units")
    if said is not None and spec.units is not None and said != spec.units:
        raise _problem(f"{spec.path} is drawn in {said} ($INSUNITS {code}) but units says {spec.units}; remove units", "units")
    scale = DXF_UNIT_MM[said] if said is not None else UNIT_MM[spec.units or "mm"]
    layers = sorted({e.dxf.layer for e in doc.modelspace()})
    on_layer = [e for e in doc.modelspace() if e.dxf.layer.lower() == spec.layer.lower()]
    if not on_layer:
        raise _problem(f"{spec.path} has nothing on layer {spec.layer!r}; its layers: {', '.join(layers) or 'none'}", "layer")
    pieces = []
    for entity in on_layer:
        try:
            drawn = dxf_path.make_path(entity)
        except TypeError:
            continue  # text, dimensions and hatches on the layer are no part of the loop
        points = [(v.x * scale, v.y * scale) for v in drawn.flattening(distance=spec.tolerance_mm / scale)]
        if len(points) > 1:
            pieces.append(LineString(points))
    return pieces


def _svg_scale(svg: object, spec: OutlineFile) -> float:
    """mm per CSS pixel of the drawing, from its width's unit (or ``units``)."""
    import svgelements

    width = getattr(svg, "values", {}).get("width")
    unit = svgelements.Length(width).units if width is not None else None
    said = unit if unit in SVG_UNITS else None
    if said is None and spec.units is None:
        raise _problem(f"{spec.path} is sized {width or 'without width'} (no absolute unit); save it sized in mm, "
                       "or give units: px (CSS pixels, 96 per inch)", "units")
    if said is not None and spec.units is not None:
        raise _problem(f"{spec.path} is sized in {said} (width {width}); remove units", "units")
    if said is None and spec.units != "px":
        raise _problem(f"an SVG's user units are CSS pixels unless its width says otherwise: units must be px, not {spec.units}",
                       "units")
    return UNIT_MM["px"]


def _svg_pieces(path: Path, spec: OutlineFile) -> list[LineString]:
    import svgelements

    try:
        svg = svgelements.SVG.parse(str(path), reify=True)
    except (OSError, ValueError, SyntaxError) as err:  # xml.etree's ParseError is a SyntaxError
        raise _problem(f"cannot read {spec.path} as SVG: {err}", "path") from None
    scale = _svg_scale(svg, spec)
    height_mm = float(svg.height) * scale
    groups = [g for g in svg.elements() if isinstance(g, svgelements.Group) and g is not svg]
    names = [g.values.get(INKSCAPE_LABEL) or g.id for g in groups]
    chosen = [g for g, name in zip(groups, names, strict=True) if spec.layer in (g.id, g.values.get(INKSCAPE_LABEL))]
    if not chosen:
        known = ", ".join(sorted({str(n) for n in names if n})) or "none"
        raise _problem(f"{spec.path} has no layer or group {spec.layer!r}; its layers and groups: {known}", "layer")
    pieces = []
    for shape in chosen[0].select(lambda e: isinstance(e, svgelements.Shape)):
        for sub in svgelements.Path(shape).as_subpaths():
            points: list[tuple[float, float]] = []
            for segment in svgelements.Path(sub).segments():
                if isinstance(segment, svgelements.Move):
                    continue
                n = 1 if isinstance(segment, (svgelements.Line, svgelements.Close)) else \
                    max(2, math.ceil(segment.length() * scale / spec.tolerance_mm))
                points += [(p.x * scale, height_mm - p.y * scale) for p in (segment.point(k / n) for k in range(n + 1))]
            if len(points) > 1:
                pieces.append(LineString(points))
    return pieces


def read_outline(spec: OutlineFile, folder: Path) -> list[list[float]]:
    """The outline's vertices, mm. Raises :class:`LocatedProblems` at the ``file`` fields."""
    path = folder / spec.path
    if not path.is_file():
        raise _problem(f"outline file {spec.path} not found (looked for {path})", "path")
    suffix = path.suffix.lower()
    if suffix not in (".dxf", ".svg"):
        raise _problem(f"outline file {spec.path}: a .dxf or .svg file is read, not {suffix or 'no suffix'}", "path")
    pieces = _dxf_pieces(path, spec) if suffix == ".dxf" else _svg_pieces(path, spec)
    lines = shapely.node(shapely.set_precision(shapely.MultiLineString(pieces), ROUND_MM)) if pieces else None
    faces = list(getattr(shapely.polygonize([lines]), "geoms", [])) if lines is not None else []
    if not faces:
        raise _problem(f"{spec.path}: layer {spec.layer!r} holds no closed loop ({len(pieces)} open piece(s))", "layer")
    united = shapely.union_all(faces)
    if not isinstance(united, Polygon):
        raise _problem(f"{spec.path}: layer {spec.layer!r} holds {len(getattr(united, 'geoms', []))} separate outlines; "
                       "keep one closed loop on it", "layer")
    if list(united.interiors):
        raise _problem(f"{spec.path}: the outline on layer {spec.layer!r} has {len(united.interiors)} hole(s); "
                       "an outline is one loop", "layer")
    ring = shapely.simplify(united, 0.0).exterior.coords[:-1]
    return [[round(float(x), 6), round(float(y), 6)] for x, y in ring]


def outline_points(points: tuple[tuple[float, float], ...], file: OutlineFile | None, folder: Path
                   ) -> tuple[tuple[float, float], ...]:
    """An outline's points: as given, or read from ``file`` (exactly one of them), mm."""
    if (file is None) == (not points):
        raise LocatedProblems([("give points_mm or file, not both" if points else "give points_mm or file",
                                FILE_LOC if file else ("points_mm",))])
    return points if file is None else tuple((x, y) for x, y in read_outline(file, folder))
