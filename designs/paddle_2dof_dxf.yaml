# A 2-joint paddle whose outline is read from a DXF (designs/paddle_2dof_outline.dxf, layer
# OUTLINE: three lines and an arc, drawn in mm as LibreCAD saves them); the links and joints are
# given in the drawing's coordinates.
name: paddle_2dof_dxf
linkage:
  outline:
    file: {path: paddle_2dof_outline.dxf, layer: OUTLINE}
    links:
      - {name: base, at_mm: [20, 20]}
      - {name: blade, at_mm: [67, 20]}
      - {name: tip, at_mm: [120, 20]}
    base: base
    joints:
      - name: j1
        gap_mm: 1.0
        pouch: &pouch {length_mm: 8, width_mm: 9}
        axis: {from_mm: [45, 0], to_mm: [45, 40]}
      - name: j2
        gap_mm: 1.0
        pouch: *pouch
        axis: {from_mm: [88, 0], to_mm: [96, 40]}
