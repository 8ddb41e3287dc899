"""Rules of the ports (see :mod:`laminate.layout.lanes.ports`), measured on the built pouch layers:

- ``mouth_width``: edge style. Each pouch's sealed region (pouch, channel, mouth) crosses the
  part outline, where it is cut open after the release, in one mouth whose open width there (the drawn
  width less one weld) takes the tube laid flat: at least pi OD / 2 + ``ports.mouth_margin_mm``.
  The criterion assumes both plies free round the tube (``plies_free_at_ports``): each drapes
  half the tube's circumference, pi OD / 2, over the flat width. A region that never reaches the
  outline measures 0.
- ``port_separation``: each top-face port from the nearest bottom-face port, centre to centre:
  at least the tube's OD + ``ports.face_clearance_mm`` (edge), the barb's flange +
  ``ports.face_clearance_mm`` (barb), so two tubes or two barbs never share a spot.
- ``barb_land``: barb style. The barb's hole lies inside its pad, and the film between the hole's
  edge and the pad's weld is at least ``ports.barb_land_mm``; a hole reaching the weld measures 0
  or less.
- ``plies_free_at_ports``: no adhesive layer holds either ply under any port's tube zone (an edge
  mouth's insertion depth by its width and welds, a barb pad and its weld:
  :func:`laminate.layout.routes.port_shapes.tube_zone`), mm^2 of adhesive there, at most 0. Both plies free is
  what ``mouth_width`` assumes: each ply then drapes half the tube's circumference, so a mouth
  laid flat pi OD / 2 wide (and its margin) takes the tube without stretching either.
"""

from __future__ import annotations

import shapely
from shapely.geometry import LineString, Point, Polygon

from laminate.rules.checks import AREA_TOL_MM2, RULES, RuleResult, _Context, _Rule
from laminate.rules.welds import _face_of, _weld


def mouth_width(ctx: _Context) -> RuleResult:
    rule = _Rule("mouth_width", RULES["mouth_width"], " mm")
    ports = ctx.design.ports
    if ports.style != "edge":
        return rule.result("no edge mouths (barb ports)")
    need = ports.mouth_need_mm
    edge = ctx.outline.exterior
    for layer in ctx.pouch_layers:
        weld = _weld(ctx, layer, "channel")
        for c in ctx.lam.channels_on(_face_of(ctx, layer)):
            crossing = edge.intersection(ctx.systems[(c.joint, c.face)])
            pieces = [g for g in getattr(crossing, "geoms", [crossing]) if isinstance(g, LineString) and g.length > 0]
            widest = max(pieces, key=lambda g: g.length) if pieces else None
            open_width = widest.length - weld if widest is not None else 0.0
            at = widest.interpolate(0.5, normalized=True) if widest is not None else Point(c.port_centre)
            n_pieces = len(pieces)
            where = lambda layer=layer, c=c, w=open_width, n=n_pieces: (  # noqa: E731
                f"layer {layer.name}: mouth of port {c.label_text()} (joint {c.joint!r}) {w:.3f} mm open at the part edge "
                f"for a {ports.tube_od_mm:g} mm tube laid flat between two free plies (pi OD / 2 + "
                f"{ports.mouth_margin_mm:g} mm margin: each ply drapes half its circumference)"
                + (f", in {n} pieces" if n > 1 else "")
            )
            rule.add(open_width if len(pieces) <= 1 else min(open_width, 0.0), need, where, (at.x, at.y))
    return rule.result("no channels")


def port_separation(ctx: _Context) -> RuleResult:
    rule = _Rule("port_separation", RULES["port_separation"], " mm")
    ports = ctx.design.ports
    size, what = (ports.tube_od_mm, "tube OD") if ports.style == "edge" else (ports.barb_flange_mm, "barb flange")
    need = size + ports.face_clearance_mm
    bottom = ctx.lam.channels_on("bottom")
    if not bottom:
        return rule.result("no bottom-face ports")
    tree = shapely.STRtree([Point(c.port_centre) for c in bottom])
    for c in ctx.lam.channels_on("top"):
        p = Point(c.port_centre)
        other = bottom[int(tree.query_nearest(p)[0])]
        d = float(p.distance(Point(other.port_centre)))
        where = lambda c=c, o=other, d=d: (  # noqa: E731
            f"ports {c.label_text()} and {o.label_text()} {d:.3f} mm apart, centre to centre ({what} {size:g} mm "
            f"+ {ports.face_clearance_mm:g} mm clearance needed), {ctx.near(c.port_centre)}"
        )
        rule.add(d, need, where, ((p.x + other.port_centre[0]) / 2.0, (p.y + other.port_centre[1]) / 2.0))
    return rule.result("no top-face ports")


def barb_land(ctx: _Context) -> RuleResult:
    rule = _Rule("barb_land", RULES["barb_land"], " mm")
    ports = ctx.design.ports
    if ports.style != "barb":
        return rule.result("no barb holes (edge ports)")
    for layer in ctx.pouch_layers:
        weld = _weld(ctx, layer, "pouch")
        for c in ctx.lam.channels_on(_face_of(ctx, layer)):
            if c.hole is None:
                continue
            system = ctx.systems[(c.joint, c.face)]
            # a system in pieces (which the connectivity rule reports) has no one outer edge: no land
            edge = system.exterior if isinstance(system, Polygon) and system.covers(c.hole) else None
            land = (float(c.hole.exterior.distance(edge)) if edge is not None else 0.0) - weld / 2.0
            where = lambda layer=layer, c=c, land=land: (  # noqa: E731
                f"layer {layer.name}: barb hole of port {c.label_text()} (joint {c.joint!r}), {land:.3f} mm of film "
                f"between its edge and the pad's weld"
            )
            rule.add(land, ports.barb_land_mm, where, c.port_centre)
    return rule.result("no channels")


def plies_free(ctx: _Context) -> RuleResult:
    rule = _Rule("plies_free_at_ports", RULES["plies_free_at_ports"], " mm^2", at_most=True)
    zones = [(c, c.tube_zone.intersection(ctx.outline)) for c in ctx.lam.channels if c.tube_zone is not None]
    for layer in (layer for layer in ctx.design.layers if layer.role == "adhesive"):
        material = ctx.lam.material[layer.name]
        for c, zone in zones:
            glued = material.intersection(zone)
            area = float(glued.area) if glued.area > AREA_TOL_MM2 else 0.0
            spot = glued.representative_point() if area else None
            where = f"layer {layer.name}: under the tube zone of port {c.label_text()} (joint {c.joint!r})"
            rule.add(area, 0.0, where, (spot.x, spot.y) if spot is not None else None)
    return rule.result("no adhesive layer or no ports")
