# A 4-joint arm whose links taper from the base to the tip and whose axes are oblique to the
# chain (joints 2 and 4), so the flat laminate folds into a twisting reach in 3-D.
name: arm_4dof_oblique
description: >
  Four pouch joints, links tapering 44 -> 38 -> 34 -> 30 -> 27 mm; joints 2 and 4 have axes
  at 60 and 120 degrees to their incoming link, joint 3 follows a 20 degree turn.
linkage:
  chain:
    base: {name: base, length_mm: 40, width_mm: 44}
    links:
      - name: upper
        length_mm: 40
        width_mm: 38
        joint: {name: shoulder, gap_mm: 1.0, pouch: &pouch {length_mm: 8, width_mm: 9}}
      - name: fore
        length_mm: 44
        width_mm: 34
        joint: {name: elbow, axis_deg: 60, gap_mm: 1.0, pouch: *pouch}
      - name: hand
        length_mm: 38
        width_mm: 30
        heading_deg: 20
        joint: {name: wrist, gap_mm: 1.0, pouch: *pouch}
      - name: finger
        length_mm: 30
        width_mm: 27
        joint: {name: tip, axis_deg: 120, gap_mm: 1.0, pouch: *pouch}
