# A two-finger gripper: a palm (the base, with the ports) and two 2-joint fingers leaving its
# sides, the second the mirror of the first; every joint folds its finger up, so they close above the palm.
name: gripper_2finger
linkage:
  chain:
    base: {name: palm, length_mm: 70, width_mm: 40}
    branches:
      - parent: palm
        side: left
        at_mm: 40
        stem_mm: 9
        width_mm: 32
        mirror: true
        links:
          - name: proximal
            length_mm: 34
            joint: {name: knuckle, gap_mm: 1.0, pouch: &pouch {length_mm: 8, width_mm: 9}}
          - name: distal
            length_mm: 28
            joint: {name: tip, gap_mm: 1.0, pouch: *pouch}
