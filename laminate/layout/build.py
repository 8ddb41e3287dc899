"""The layout's one way through: a design to its :class:`~laminate.layout.layers.paths.Laminate`.

``build_laminate(design)`` is a pure function from the validated design to an immutable laminate. It
knows nothing of files; :mod:`export` and :mod:`kinematics` read its result. Each stage runs once,
in order, from the frozen result of the one before.
"""

from __future__ import annotations

from laminate.design.spec import Design
from laminate.layout.lanes.lanes import plan_lanes
from laminate.layout.layers.assemble import build_layers
from laminate.layout.layers.paths import Laminate
from laminate.layout.linkage.links import build_linkage
from laminate.layout.regions.joint_regions import build_regions
from laminate.layout.routes.channels import check_channel_sizes, route_channels


def build_laminate(design: Design) -> Laminate:
    """Every layer's geometry for ``design``. Raises :class:`~laminate.design.errors.DesignError` (a
    :class:`~laminate.layout.lanes.shortfalls.LayoutError`, naming every joint or channel that does
    not fit, from the lane plan or the routes; :func:`laminate.whatif.laid_out.laid_out` adds the fixes).

    The stages run once each, in order, each from the last one's frozen result: the flat
    linkage, the joint regions, the lane plan (ports, corridors, pouch places), the routes
    (channels), then the layers. Channel sizes the films' rules refuse are refused first."""
    check_channel_sizes(design)
    linkage = build_linkage(design)
    regions = build_regions(design, linkage)
    plan = plan_lanes(regions)
    routes = route_channels(plan)
    return build_layers(routes)
