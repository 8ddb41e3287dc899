# A generated chain (random_chain) with j2's and j3's pouches widened past their room: widening link1 and
# link2 by 0.01 mm for j2 leaves j3 0.82 mm short, widening link3 by 0.01 mm for j3 leaves j2 0.02 mm short
# (regression test of the fixes' rounds and their margin).
name: gen_chain
stack: thesis
linkage:
  chain:
    base: {name: base, length_mm: 81.32, width_mm: 63.06}
    links:
    - name: link1
      length_mm: 33.59
      width_mm: 43.51
      joint:
        name: j1
        gap_mm: 1.2
        pouch: {length_mm: 11.24, width_mm: 7.19, seal_margin_mm: 1.2}
        axis_deg: 75.31
      heading_deg: -29.38
    - name: link2
      length_mm: 29.4
      width_mm: 43.51
      joint:
        name: j2
        gap_mm: 1.96
        pouch: {length_mm: 8.18, width_mm: 21.23, seal_margin_mm: 1.16}
      heading_deg: 19.67
    - name: link3
      length_mm: 40.69
      width_mm: 39.81
      joint:
        name: j3
        gap_mm: 1.36
        pouch: {length_mm: 6.4, width_mm: 20.67, seal_margin_mm: 1.63}
        axis_deg: 85.85
      heading_deg: -21.79
    - name: link4
      length_mm: 28.9
      width_mm: 38.7
      joint:
        name: j4
        gap_mm: 1.5
        pouch: {length_mm: 6.33, width_mm: 6.81, seal_margin_mm: 1.33}
        axis_deg: 75.13
      heading_deg: -29.74
    - name: link5
      length_mm: 31.89
      width_mm: 42.25
      joint:
        name: j5
        gap_mm: 0.93
        pouch: {length_mm: 8.17, width_mm: 7.92, seal_margin_mm: 1.52}
    - name: link6
      length_mm: 29.21
      width_mm: 42.3
      joint:
        name: j6
        gap_mm: 1.33
        pouch: {length_mm: 9.02, width_mm: 9.76, seal_margin_mm: 1.5}
        axis_deg: 100.87
      heading_deg: 24.69
channels: {width_mm: 1.12, min_bond_mm: 1.36}
ports: {style: edge, tube_od_mm: 1.6, pad_margin_mm: 0.96, face_clearance_mm: 1.3, barb_flange_mm: 3.18}
fixtures: {moat_mm: 2.19, bridge_width_mm: 0.8, frame_margin_mm: 8.0}
sensor: {length_mm: 8.0, width_mm: 7.0, spacing_mm: 1.37}
