# Template: manipulator_3dof as it is, its three links' lengths and the pouches' lengths varied,
# to reach and hold the reach-and-hold task's two points with 1 g, hanging from its base.
name: template_m3
family: template
template: ../designs/manipulator_3dof.yaml
vary:
  "linkage.chain.links[0].length_mm": [28, 44]
  "linkage.chain.links[1].length_mm": [30, 50]
  "linkage.chain.links[2].length_mm": [28, 44]
  "linkage.chain.links[0].joint.pouch.length_mm": [6, 10]
  "linkage.chain.links[1].joint.pouch.length_mm": [6, 10]
  "linkage.chain.links[2].joint.pouch.length_mm": [6, 10]
sheet_mm: [200, 120]
gravity_direction: [1, 0, 0]
payload_g: 1
targets:
  points_mm: [[125, 15, 40], [135, 20, -5]]
  tolerance_mm: 1.0
objectives: [tracking_mm, area_mm2]
