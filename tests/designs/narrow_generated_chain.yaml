# A generated chain (random_chain) with every joint's pouch widened past its room: fixing j3
# widens link3, whose corner then moves j2's region by 0.07 mm (regression test of the fixes' rounds).
name: gen_chain
stack: thesis
linkage:
  chain:
    base: {name: base, length_mm: 71.86, width_mm: 73.04}
    links:
    - name: link1
      length_mm: 35.16
      width_mm: 53.8
      joint:
        name: j1
        gap_mm: 1.58
        pouch: {length_mm: 6.0, width_mm: 30.65, seal_margin_mm: 1.75}
    - name: link2
      length_mm: 27.95
      width_mm: 44.51
      joint:
        name: j2
        gap_mm: 1.69
        pouch: {length_mm: 10.0, width_mm: 24.48, seal_margin_mm: 1.96}
        axis_deg: 92.53
      heading_deg: 2.67
    - name: link3
      length_mm: 32.08
      width_mm: 48.82
      joint:
        name: j3
        gap_mm: 1.45
        pouch: {length_mm: 11.42, width_mm: 28.05, seal_margin_mm: 1.0}
    - name: link4
      length_mm: 29.61
      width_mm: 37.74
      joint:
        name: j4
        gap_mm: 0.86
        pouch: {length_mm: 10.73, width_mm: 20.47, seal_margin_mm: 1.01}
        axis_deg: 94.0
      heading_deg: 8.0
    - name: link5
      length_mm: 39.66
      width_mm: 41.87
      joint:
        name: j5
        gap_mm: 1.29
        pouch: {length_mm: 8.18, width_mm: 25.27, seal_margin_mm: 1.01}
      heading_deg: -28.08
    - name: link6
      length_mm: 19.07
      width_mm: 37.02
      joint:
        name: j6
        gap_mm: 1.0
        pouch: {length_mm: 6.39, width_mm: 23.03, seal_margin_mm: 1.85}
      heading_deg: -22.46
channels: {width_mm: 1.15, min_bond_mm: 0.96}
ports: {style: edge, tube_od_mm: 2.0, pad_margin_mm: 0.78, face_clearance_mm: 1.39, barb_flange_mm: 3.24}
fixtures: {moat_mm: 1.5, bridge_width_mm: 1.3, frame_margin_mm: 8.79}
materials:
  tpu: {kerf_mm: 0.113}
sensor: {length_mm: 8.0, width_mm: 9.68, spacing_mm: 1.07}
