"""DXF cut files: one per layer in stacking order, the release cut, the fixture plate, and all
layers together.

Every file: ``$INSUNITS`` millimetres, ``$EXTMIN``/``$EXTMAX`` set from its entities, closed
LWPOLYLINEs for outlines, CIRCLEs for holes, open LWPOLYLINEs only for open paths (second seal
lines, the release's bridge cuts), no vertex repeated, each process on a DXF layer named after it
(in ``laminate.dxf``: ``<layer>_<process>``) whose entities carry ACI and true colour from the pen
table, hairline lineweight, and no path drawn twice. Paths are written marks first, then bonds,
then cuts inside-out, the sheet outline last. Every file also carries the same alignment holes and
registration frame on the DXF layer ``registration`` (not plotted, in a pen no process uses), so
every file has the same extents and each job can be placed where the last one was.
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path

import ezdxf
import numpy as np
from ezdxf.document import Drawing
from ezdxf.entities import LWPolyline
from ezdxf.sections.classes import REQ_R2004, REQUIRED_CLASSES
from shapely import affinity
from shapely.geometry import LineString

from export.files import COUPON_FILE, cut_files
from export.pens import PROCESS_ORDER, PROCESS_PENS, REGISTRATION_PEN, Pen
from laminate.design.provenance import stamp
from laminate.layout.base.shapes import rings
from laminate.layout.coupon import Coupon, build_coupon
from laminate.layout.layers.paths import Circle, Laminate
from laminate.layout.layers.paths import Path as LaserPath
from laminate.layout.layers.registration import REGISTRATION_LAYER, registration_frame

DXF_VERSION = "R2010"
INSUNITS_MM = 4
HAIRLINE = 0  # lineweight in 1/100 mm; 0 is the thinnest a DXF can say
COORD_DIGITS = 6  # round coordinates to 1 nm so float noise cannot change the bytes

@contextlib.contextmanager
def _fixed_metadata() -> Iterator[None]:
    """ezdxf stamps every save with the time and random GUIDs; fix them so builds repeat."""
    previous = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        yield
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = previous


def _new_document(laminate: Laminate, what: str) -> Drawing:
    with _fixed_metadata():
        doc = ezdxf.new(DXF_VERSION, setup=False, units=INSUNITS_MM)
    doc.header["$INSUNITS"] = INSUNITS_MM
    doc.header["$MEASUREMENT"] = 1
    meta = doc.ezdxf_metadata()
    for key, value in {**stamp(laminate.design), "contents": what}.items():
        meta[f"LAMINATE_{key.upper()}"] = value
    return doc


def _add_layer(doc: Drawing, name: str, pen: Pen, plot: bool = True) -> None:
    if name not in doc.layers:
        layer = doc.layers.add(name)
        layer.color = pen.aci
        layer.rgb = pen.rgb
        layer.dxf.lineweight = HAIRLINE
        layer.dxf.plot = int(plot)


def _sort_key(path: LaserPath) -> tuple:
    shape = path.shape
    where: Sequence[float]
    if isinstance(shape, Circle):
        size = math.pi * shape.radius_mm**2
        where = shape.centre
    elif not shape.is_ring:  # a LineString (a LinearRing is one too)
        size, where = 0.0, shape.coords[0]  # an open line encloses nothing
    else:
        size = abs(ezdxf_area(shape.coords))
        where = shape.coords[0]
    return (PROCESS_ORDER.index(path.process), path.kind == "sheet", round(size, 6), round(where[0], 6), round(where[1], 6))


class _Prepared:
    """Each path's sort key and DXF vertices, made once per build: every path is written to its
    layer's file and again to ``laminate.dxf``. Keyed by object identity, for one build's paths."""

    def __init__(self) -> None:
        self._keys: dict[int, tuple] = {}
        self._vertices: dict[int, list] = {}

    def key(self, path: LaserPath) -> tuple:
        if id(path) not in self._keys:
            self._keys[id(path)] = _sort_key(path)
        return self._keys[id(path)]

    def vertices(self, shape: LineString) -> list:
        if id(shape) not in self._vertices:
            self._vertices[id(shape)] = _vertices(shape.coords, shape.is_ring)
        return self._vertices[id(shape)]


def _ordered(paths: Iterable[LaserPath], prepared: _Prepared) -> list[LaserPath]:
    """Marks, then bonds, then cuts; within a process smaller paths first (inside-out)."""
    return sorted(paths, key=prepared.key)


def ezdxf_area(coords: Iterable[Sequence[float]]) -> float:
    pts = list(coords)
    return 0.5 * sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in itertools.pairwise(pts))


def _vertices(coords: Iterable[Sequence[float]], closed: bool) -> list[tuple[float, float, float, float, float]]:
    """Rounded (x, y, start width, end width, bulge) vertices, none repeating the one before
    it (a zero-length segment), and for a closed path without the closing repeat of the first."""
    points: list[tuple[float, float]] = []
    for x, y in coords:
        point = (round(x, COORD_DIGITS), round(y, COORD_DIGITS))
        if not points or point != points[-1]:
            points.append(point)
    if closed and len(points) > 1 and points[-1] == points[0]:
        points.pop()
    return [(x, y, 0.0, 0.0, 0.0) for x, y in points]


def _add_shape(doc: Drawing, shape: Circle | LineString, attribs: dict, prepared: _Prepared | None = None) -> None:
    msp = doc.modelspace()
    if isinstance(shape, Circle):
        centre = (round(shape.centre[0], COORD_DIGITS), round(shape.centre[1], COORD_DIGITS))
        msp.add_circle(centre, round(shape.radius_mm, COORD_DIGITS), dxfattribs=attribs)
        return
    closed = shape.is_ring
    # set at once: ezdxf's append_points copies the whole vertex array for every point it adds
    # (quadratic in the points of a path)
    points = prepared.vertices(shape) if prepared is not None else _vertices(shape.coords, closed)
    msp.add_lwpolyline((), close=closed, dxfattribs=attribs).lwpoints.set(points)


def add_paths(doc: Drawing, paths: Iterable[LaserPath], layer_name: Callable[[LaserPath], str],
              prepared: _Prepared | None = None) -> None:
    """Add each path to the modelspace on DXF layer ``layer_name(path)``."""
    prepared = prepared if prepared is not None else _Prepared()
    for path in _ordered(paths, prepared):
        pen = PROCESS_PENS[path.process]
        name = layer_name(path)
        _add_layer(doc, name, pen)
        _add_shape(doc, path.shape, {"layer": name, "color": pen.aci, "true_color": pen.true_color, "lineweight": HAIRLINE},
                   prepared)


def add_registration(doc: Drawing, laminate: Laminate) -> None:
    """The nominal alignment holes and the registration frame on the non-plotting layer
    ``registration``, in a pen no process uses."""
    pen = REGISTRATION_PEN
    _add_layer(doc, REGISTRATION_LAYER, pen, plot=False)
    attribs = {"layer": REGISTRATION_LAYER, "color": pen.aci, "true_color": pen.true_color, "lineweight": HAIRLINE}
    _add_shape(doc, rings(registration_frame(laminate.sheet))[0], attribs)
    for hole in laminate.holes:
        _add_shape(doc, hole, attribs)


def _extents(doc: Drawing) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The smallest and largest corner of everything in the modelspace (its LWPOLYLINEs have no
    bulges, so their vertices bound them; a CIRCLE is bounded by its centre +- radius): what
    ``ezdxf.appsettings.update_extents`` finds, without building a path for every entity."""
    corners = []
    for entity in doc.modelspace():
        if entity.dxftype() == "CIRCLE":
            (x, y, _), r = entity.dxf.center, entity.dxf.radius
            corners.append(np.array([[x - r, y - r], [x + r, y + r]]))
        else:
            assert isinstance(entity, LWPolyline)  # the only other entity the writer adds
            corners.append(np.asarray(entity.lwpoints.values).reshape(-1, 5)[:, :2])
    points = np.concatenate(corners)
    (x0, y0), (x1, y1) = points.min(axis=0).tolist(), points.max(axis=0).tolist()
    return (x0, y0, 0.0), (x1, y1, 0.0)


def _save(doc: Drawing, path: Path) -> None:
    # ezdxf registers a CLASS per entity type in use from a set, whose order changes with the
    # interpreter's hash seed; registering them first in sorted order fixes the CLASSES section.
    for name in REQUIRED_CLASSES.get(doc.dxfversion, REQ_R2004):
        doc.classes.add_class(name)
    for dxftype in sorted(doc.entitydb.dxf_types_in_use()):
        doc.classes.add_class(dxftype)
    # $EXTMIN / $EXTMAX: laser software places a job by them
    extmin, extmax = _extents(doc)
    msp = doc.modelspace()
    msp.dxf.extmin, msp.dxf.extmax = extmin, extmax
    doc.header["$EXTMIN"], doc.header["$EXTMAX"] = extmin, extmax
    with _fixed_metadata():
        doc.saveas(path, encoding="utf-8")


def mirrored_paths(laminate: Laminate, paths: Iterable[LaserPath]) -> list[LaserPath]:
    """``paths`` mirrored left to right about the sheet's vertical centre line: the layer as seen
    from below. Turned over about that line, a sheet cut from them lies as the layer does in the
    stack, its alignment holes on the pins (the frame, and so every file's extents, is symmetric
    about it)."""
    minx, _, maxx, _ = laminate.sheet.bounds
    axis = (minx + maxx) / 2.0
    out = []
    for path in paths:
        shape = path.shape
        if isinstance(shape, Circle):
            moved: Circle | LineString = dataclasses.replace(shape, centre=(2.0 * axis - shape.centre[0], shape.centre[1]))
        else:
            moved = affinity.scale(shape, xfact=-1.0, yfact=1.0, origin=(axis, 0.0))
        out.append(dataclasses.replace(path, shape=moved))
    return out


def write_coupon(laminate: Laminate, folder: Path, coupon: Coupon | None = None) -> None:
    """``coupon.dxf``: the test coupon (see :mod:`laminate.layout.coupon`), each stock's pieces on DXF
    layers ``<stock>_<process>``, the test joint's on ``joint_<layer>_<process>``. It is cut
    from scraps before anything else and has no registration frame (the test joint registers on
    its own small fixture)."""
    doc = _new_document(laminate, "test coupon: kerf squares, bond and channel ladders, a test joint of the stack")
    add_paths(doc, (coupon or build_coupon(laminate.design)).paths, lambda p: f"{p.layer}_{p.process}")
    _save(doc, folder / COUPON_FILE)


def write_cut_files(laminate: Laminate, out: Path, coupon: Coupon | None = None) -> None:
    """Write every file of :func:`cut_files` into ``out/cut``, and the test coupon (``coupon``: the
    design's, if already built)."""
    folder = out / "cut"
    folder.mkdir(parents=True, exist_ok=True)
    write_coupon(laminate, folder, coupon)
    prepared = _Prepared()
    for file in cut_files(laminate):
        doc = _new_document(laminate, file.contents)
        add_registration(doc, laminate)
        if file.layer is None:
            add_paths(doc, laminate.paths, lambda p: f"{p.layer}_{p.process}", prepared)
        elif file.mirrored:
            add_paths(doc, mirrored_paths(laminate, laminate.paths_of(file.layer)), lambda p: p.process)
        else:
            add_paths(doc, laminate.paths_of(file.layer), lambda p: p.process, prepared)
        _save(doc, folder / file.name)
