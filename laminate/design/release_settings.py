"""The release's two laser processes and their settings, from the design's stack: the film cut
through the bonded films along the part outline and the bridge cut through the whole stack
(see :data:`laminate.design.stack.ReleaseProcess` and docs/model.md §1). The design's own
settings win; otherwise each is derived from the stack's Table 1 rows."""

from __future__ import annotations

from laminate.design.spec import Design
from laminate.design.stack import LaserSetting, Layer, ReleaseProcess, bridge_cut_setting, film_cut_setting

FILM_CUT: ReleaseProcess = "film_cut"
BRIDGE_CUT: ReleaseProcess = "bridge_cut"


def _layers(design: Design, role: str) -> list[Layer]:
    return [layer for layer in design.layers if layer.role == role]


def release_kerfs_mm(design: Design) -> dict[ReleaseProcess, float]:
    """The kerf each release process is compensated for, mm: the widest pouch-film kerf for the
    film cut, the rigid layer's for the bridge cut."""
    films = max(design.material_of(layer).kerf_mm for layer in _layers(design, "pouch"))
    rigid = design.material_of(_layers(design, "rigid")[0]).kerf_mm
    return {FILM_CUT: films, BRIDGE_CUT: rigid}


def film_cut_of(design: Design) -> LaserSetting:
    """The film cut's settings: the design's, or the default from the pouch films' cut-and-bond."""
    film = design.fixtures.release.film
    if film is not None:
        return film
    pouches = _layers(design, "pouch")
    # the hottest cut-and-bond of the pouch films, so every sheet is cut through
    known = [s for s in (design.material_of(layer).setting_for("cut_bond", layer.total_thickness_mm) for layer in pouches)
             if s is not None]
    if not known:
        layer = pouches[0]
        raise design.error(
            f"the release film cut needs a cut_bond setting on a pouch material, and {layer.material!r} has none",
            ("materials", layer.material, "laser"),
        )
    base = max(known, key=lambda s: (s.power_pct / s.speed_pct, s.passes))
    return film_cut_setting(base, len(pouches), bool(_layers(design, "adhesive")))


def bridge_cut_of(design: Design) -> LaserSetting:
    """The bridge cut's settings: the design's, or the default from the rigid layer's cut."""
    bridge = design.fixtures.release.bridge
    if bridge is not None:
        return bridge
    rigid = _layers(design, "rigid")[0]
    cut = design.material_of(rigid).laser.get("cut")
    if cut is None:
        raise design.error(
            f"layer {rigid.name!r} needs a 'cut' laser setting (for its own cuts and the release's bridge cut) "
            f"but material {rigid.material!r} has none",
            ("materials", rigid.material, "laser"),
        )
    return bridge_cut_setting(cut, sum(layer.total_thickness_mm for layer in design.layers))


def release_settings(design: Design) -> dict[ReleaseProcess, LaserSetting]:
    """The design's release settings, or the defaults derived from the stack's Table 1 rows."""
    return {FILM_CUT: film_cut_of(design), BRIDGE_CUT: bridge_cut_of(design)}


def release_weld_width_mm(design: Design) -> float:
    """Width of the melt the film cut leaves along the part edge, mm: its setting's own
    ``bond_width_mm``, else the weld of the pouch films' cut-and-bond it is made from."""
    film = film_cut_of(design)
    if film.bond_width_mm is not None:
        return film.bond_width_mm
    return max(design.material_of(layer).weld_width_mm("cut_bond") for layer in _layers(design, "pouch"))
