"""The design file's ``ports`` section: how each pouch's channel is plumbed (see
:mod:`laminate.layout.lanes.ports` for where the ports go and :mod:`laminate.layout.routes.port_shapes` for their shapes)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from laminate.design.fields import NAME_PATTERN, Name, Point
from laminate.design.stack import Strict

PortStyle = Literal["edge", "barb"]
# A tube between two free plies (no adhesive holds either round it: the plies_free_at_ports rule)
# has each ply draped over half its circumference, so the mouth laid flat must be pi OD / 2 wide;
# its open width takes the tube with this much to spare, so it slides in over the wall's own
# thickness (assumption: silicone tube walls are 0.3-0.5 mm; the spare lets the flattened wall in
# without stretching the film).
MOUTH_MARGIN_MM = 0.5
# The tool's own default sizes (a mouth's open width, the top-to-bottom port spacing the default
# pitch gives) stand this fraction beyond the limit of the rule that checks them (mouth_width,
# port_separation), clear of the rules' 10 % warning band, so a design that sets neither never
# warns (assumption: half again the band).
DEFAULT_SIZE_MARGIN = 0.15
# How far the tube goes into its mouth: enough to glue it over a length of ~2.5 OD (assumption).
MOUTH_DEPTH_MM = 4.0
# The mouth runs on this far past the part outline, so the blade cut along the part edge opens it
# even a little off the edge and leaves its welded end on the frame (assumption).
MOUTH_PAST_MM = 1.0
# Top and bottom ports stand at least a tube OD plus this apart along the edge, so two tubes
# never share a spot (assumption: finger room to push one in without loosening the other).
FACE_CLEARANCE_MM = 1.0
# A flanged barb (1/16 in hose barb, panel-mount style): its stem through the hole in the outer
# ply, its flange between the plies in the pad (assumption: a typical micro barb's sizes).
BARB_OD_MM = 1.6
BARB_FLANGE_MM = 3.0
# Film between a barb's hole and the weld of its pad, so the hole's cut edge never reaches the
# weld (assumption: twice the weld land of the films).
BARB_LAND_MM = 0.6


class Ports(Strict):
    """Where each pouch's channel is plumbed: one port per pouch and face.

    ``edge`` (default): each channel runs to an outer edge of the port link and ends in a flared
    mouth past the outline, which the release stops short of and a blade cuts open after it; a
    tube laid flat between the plies goes in. ``barb``: each channel ends in a round pad, and a
    hole cut in the pad's outer ply before the plies are heat-pressed takes a flanged barb."""

    style: PortStyle = Field(default="edge", description="edge mouths, or pads for flanged barbs")
    link: Name | None = Field(default=None, pattern=NAME_PATTERN, description="the link the ports are on; default: the base")
    side_at_mm: Point | None = Field(
        default=None,
        description="edge style: the mouths go on the straight edge of the port link nearest this point, any edge no "
        "joint touches (its channels then run clockwise round the wall from it to the next joint); default: the fewest "
        "edges that hold them (a free edge, between two outer corners, first), with the shortest channels",
    )
    tube: str = Field(default="1/16 in OD silicone tube", description="tube the ports are sized for")
    tube_od_mm: float = Field(default=1.6, gt=0, le=20, description="tube outer diameter, mm")
    mouth_margin_mm: float = Field(default=MOUTH_MARGIN_MM, ge=0, le=20,
                                   description="edge style: least open mouth width beyond pi OD / 2 (the flat width of a tube "
                                   "between two free plies, each draping half its circumference), mm")
    mouth_width_mm: float | None = Field(
        default=None, gt=0, le=50,
        description="edge style: each mouth's open width at the edge (inside its welds), mm; the mouth_width rule holds it to "
        "at least pi OD / 2 + mouth_margin_mm; default 15 % more than that",
    )
    pitch_mm: float | None = Field(
        default=None, gt=0, le=100,
        description="centre to centre of neighbouring ports of one face, mm (edge: the two faces' mouths alternate, half "
        "this apart), e.g. to match a manifold; default: the least that keeps the welds, labels and port_separation",
    )
    mouth_depth_mm: float = Field(default=MOUTH_DEPTH_MM, gt=0, le=50,
                                  description="edge style: full-width mouth length the tube goes into, mm")
    mouth_past_mm: float = Field(default=MOUTH_PAST_MM, gt=0, le=20,
                                 description="edge style: how far the mouth runs past the outline, mm")
    face_clearance_mm: float = Field(default=FACE_CLEARANCE_MM, ge=0, le=50,
                                     description="top and bottom ports at least tube OD plus this apart, mm")
    pad_margin_mm: float = Field(default=1.0, ge=0, le=20, description="barb style: pad beyond the barb's flange, radially, mm")
    barb_od_mm: float = Field(default=BARB_OD_MM, gt=0, le=20,
                              description="barb style: barb stem diameter, the hole cut in the outer ply, mm")
    barb_flange_mm: float = Field(default=BARB_FLANGE_MM, gt=0, le=30,
                                  description="barb style: flange diameter, held between the plies in the pad, mm")
    barb_land_mm: float = Field(default=BARB_LAND_MM, ge=0, le=20,
                                description="barb style: least film between the hole and the pad's weld, mm")

    @property
    def mouth_need_mm(self) -> float:
        """The least open width of an edge mouth (the ``mouth_width`` rule's limit), mm: a tube
        between two free plies, each draped over half its circumference, lies pi OD / 2 wide,
        and ``mouth_margin_mm`` to spare."""
        return math.pi * self.tube_od_mm / 2.0 + self.mouth_margin_mm

    @property
    def mouth_open_mm(self) -> float:
        """Each edge mouth's open width at the edge, mm: ``mouth_width_mm``, else
        :attr:`mouth_need_mm` and :data:`DEFAULT_SIZE_MARGIN` more."""
        return self.mouth_width_mm or self.mouth_need_mm * (1.0 + DEFAULT_SIZE_MARGIN)

    @property
    def default_face_spacing_mm(self) -> float:
        """Edge style: how far apart the default pitch puts a top and a bottom mouth, mm: the
        ``port_separation`` rule's tube OD + ``face_clearance_mm`` and :data:`DEFAULT_SIZE_MARGIN`
        more."""
        return (self.tube_od_mm + self.face_clearance_mm) * (1.0 + DEFAULT_SIZE_MARGIN)
