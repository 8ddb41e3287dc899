"""Which DXF files a build writes into ``cut/``, and what each holds: the list the cut files, the
laser settings, the laser jobs and the fabrication sheet share. Apart from :mod:`export.dxf` so
that reading it (``laminate check`` validates the laser settings) does not import ezdxf."""

from __future__ import annotations

from dataclasses import dataclass

from laminate.layout.layers.paths import BARB_HOLES, RELEASE_LAYER, Laminate, barb_hole_layers
from laminate.layout.layers.registration import FIXTURE_LAYER

RELEASE_FILE = "release.dxf"
COUPON_FILE = "coupon.dxf"
FIXTURE_FILE = "fixture.dxf"
VIEW_FILE = "laminate.dxf"


MIRRORED = "_mirrored"


def cut_file_name(index: int, layer: str, mirrored: bool = False) -> str:
    return f"{index:02d}_{layer}{MIRRORED if mirrored else ''}.dxf"


def mirrored_layers(laminate: Laminate) -> frozenset[str]:
    """The layers whose file is drawn mirrored, as seen from below: each single-lined adhesive,
    cut adhesive up on its liner and turned over onto the stack adhesive down."""
    design = laminate.design
    return frozenset(layer.name for layer in design.layers
                     if layer.role == "adhesive" and design.material_of(layer).liner_of_adhesive().form == "single")


def barb_hole_file_name(index: int, layer: str) -> str:
    """The file of the barb holes cut in the outer ply of the pouch layer at ``index``."""
    return f"{index:02d}_{layer}{BARB_HOLES}.dxf"


@dataclass(frozen=True)
class CutFile:
    """One file of ``cut/``: its name, the laminate layer it holds (None: every layer, for
    viewing), and what it is, as stamped into it."""

    name: str
    layer: str | None
    contents: str
    mirrored: bool = False
    """drawn mirrored left to right about the sheet's vertical centre line (the layer seen from below)"""


def cut_files(laminate: Laminate) -> list[CutFile]:
    """Every DXF the build writes, in job order: the fixture, the barb holes (cut before the plies
    are pressed), the layers, the release, the view. (The test coupon, ``COUPON_FILE``, is
    written beside them; it registers with nothing.)"""
    files = [CutFile(FIXTURE_FILE, FIXTURE_LAYER, "fixture plate: pin holes and the scored sheet outline")]
    files += [
        CutFile(barb_hole_file_name(i, layer), holes, f"barb holes in the outer ply of layer {layer}, before pressing")
        for i, layer, holes in barb_hole_layers(laminate)
    ]
    mirrored = mirrored_layers(laminate)
    files += [
        CutFile(cut_file_name(i, layer.name, layer.name in mirrored), layer.name,
                f"layer {layer.name}" + (", mirrored: seen from below" if layer.name in mirrored else ""), layer.name in mirrored)
        for i, layer in enumerate(laminate.layers, start=1)
    ]
    files.append(CutFile(RELEASE_FILE, RELEASE_LAYER, "release cut through the bonded stack"))
    files.append(CutFile(VIEW_FILE, None, "every layer, for viewing"))
    return files
