# A tree: a hub (the base, with the ports) and three 2-joint arms, one straight on from its
# end (the chain's links) and one from each side (a branch and its mirror), turned 15 degrees forward.
name: tree_3arms
linkage:
  chain:
    base: {name: hub, length_mm: 80, width_mm: 44}
    links:
      - name: front1
        length_mm: 34
        width_mm: 30
        joint: {name: f1, gap_mm: 1.0, pouch: &pouch {length_mm: 8, width_mm: 9}}
      - name: front2
        length_mm: 28
        joint: {name: f2, gap_mm: 1.0, pouch: *pouch}
    branches:
      - parent: hub
        side: left
        at_mm: 52
        heading_deg: -15
        stem_mm: 9
        width_mm: 30
        mirror: true
        links:
          - name: side1
            length_mm: 34
            joint: {name: s1, gap_mm: 1.0, pouch: *pouch}
          - name: side2
            length_mm: 28
            joint: {name: s2, gap_mm: 1.0, pouch: *pouch}
