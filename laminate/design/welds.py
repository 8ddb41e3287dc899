"""The welds the pouch films' bond process makes, from the stack (a weld is a width, not a
line: docs/model.md §1)."""

from __future__ import annotations

from laminate.design.spec import Design


def bond_weld_mm(design: Design, face: str | None = None) -> float:
    """The widest weld the ``bond`` process makes in the pouch layers on ``face`` (top: above
    the rigid layer, bottom: below; None: every pouch layer), mm."""
    layers = design.layers
    rigid = [layer.role for layer in layers].index("rigid")
    side = layers if face is None else layers[:rigid] if face == "top" else layers[rigid + 1:]
    return max(design.material_of(layer).weld_width_mm("bond") for layer in side if layer.role == "pouch")
