# A single joint whose core is 0.4 mm FR4 instead of the thesis's 0.01 in (0.254 mm): every other
# layer is the thesis stack's. Table 1 has no setting for 0.4 mm FR4, so the build derives one by
# the thickness rule (README, "Laser settings that follow thickness") and says so in its source.
name: core_0p4mm
description: Single joint on a 0.4 mm FR4 core (tests the settings that follow thickness).
stack:
  layers:
    - {name: pouch_top, role: pouch, material: tpu, thickness_mm: 0.045, plies: 2}
    - {name: adhesive_top, role: adhesive, material: silicone_adhesive, thickness_mm: 0.05}
    - {name: fr4, role: rigid, material: fr4, thickness_mm: 0.4}
    - {name: adhesive_bottom, role: adhesive, material: silicone_adhesive, thickness_mm: 0.05}
    - {name: pouch_bottom, role: pouch, material: tpu, thickness_mm: 0.045, plies: 2}
linkage:
  chain:
    base: {name: base, length_mm: 40, width_mm: 32}
    links:
      - name: arm
        length_mm: 40
        joint:
          name: joint
          gap_mm: 1.5
          pouch: {length_mm: 12, width_mm: 12}
