# Reach and hold: a 2-3 joint chain hanging from its base (gravity along +x, the chain's direction,
# as manipulator_3dof is mounted) that brings its tip to two points off the sheet's plane and holds
# 1 g at each. `laminate synthesize tasks/reach_hold_chain.yaml -o out/reach_hold` (README, synthesize).
name: reach_hold
family: chain
joints: [2, 3]
sheet_mm: [200, 120]
stack: thesis
gravity_direction: [1, 0, 0]
payload_g: 1
targets:
  points_mm: [[125, 15, 40], [135, 20, -5]]
  tolerance_mm: 1.0
objectives: [tracking_mm, torque_margin, area_mm2]
